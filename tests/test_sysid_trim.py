"""The pitch fit about the log's trim (``Options.about_trim``, ``data.operating_point``).

The plane model (eq. 5.104) has no constant force, so a vehicle that trims at an angle of
attack (the field twin: net buoyancy and the nonlinear crossflow) is not at rest in it when
started from its absolute state; about its trim it is.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from numpy.testing import assert_allclose

from vehicle.model.files import load_vehicle
from vehicle.sysid import model as pm
from vehicle.sysid.data import operating_point, prepare_window
from vehicle.sysid.signals import Signal
from vehicle.sysid.windows import Window

sys.path.insert(0, str(Path(__file__).parent))
from equivalent_linear import twin_pitch_at_trim  # noqa: E402


def _sig(t, v):
    return Signal(t, np.asarray(v, dtype=float), np.array(["s"] * len(t)))


def _log():
    t = 0.1 * np.arange(400)
    step = (t >= 20.0) & (t < 30.0)
    return {"NAV_W": _sig(t, np.full(t.size, -0.05)),  # bus: down; model w = +0.05
            "NAV_PITCH": _sig(t, np.full(t.size, -2.0)),  # bus nose up; model θ = +2°
            "NAV_PITCH_RATE": _sig(t, np.zeros(t.size)),
            "DESIRED_ELEVATOR": _sig(t, np.where(step, 3.3, 0.3))}


def test_operating_point_is_the_state_and_command_before_the_steps():
    w, th, de = operating_point(_log(), [Window("pitch", 1, 20.0, 30.0)])
    assert_allclose([w, math.degrees(th), math.degrees(de)], [0.05, 2.0, 0.3], atol=1e-9)


def test_the_window_starts_at_rest_about_the_trim():
    veh = load_vehicle("caribou_extended")
    sig, win = _log(), Window("pitch", 1, 20.0, 30.0)
    absolute = prepare_window(sig, win, veh.actuator, 0.1)
    about = prepare_window(sig, win, veh.actuator, 0.1, trim=operating_point(sig, [win]))
    assert_allclose(absolute.x0, [0.05, 0.0, math.radians(2.0)], atol=1e-9)
    assert_allclose(about.x0, 0.0, atol=1e-9)
    assert_allclose(about.velocity, 0.0, atol=1e-12)
    assert_allclose(np.degrees(about.deflection - absolute.deflection), -0.3, atol=1e-9)


def test_the_twins_linearisation_is_not_at_rest_at_its_absolute_trim():
    # the twin trims at 1.4 m/s with w = 0.052 m/s and θ = 4.2° nose down (open loop, duct
    # centred); its own linearisation started there, with the elevator offset that best
    # balances both equations, still pitches up at 0.44 deg/s² and has turned 1.6° in 10 s
    U = 1.4
    x, params, mass = twin_pitch_at_trim(U)
    A, B = pm.continuous("pitch", params, U, mass)
    assert_allclose([x[0], math.degrees(x[2])], [0.0524, 4.17], atol=0.005)
    f = A[0] @ x
    off = -np.dot(f[:2], B[0][:2]) / np.dot(B[0][:2], B[0][:2])
    drift = f + B[0] * off
    assert abs(math.degrees(drift[1])) > 0.3  # deg/s²: the vehicle itself is at rest
    Phi, G0, G1 = pm.discretize(A, B, 0.1)
    S = pm.simulate(Phi, G0, G1, x[None], np.full((1, 101), off))
    assert abs(math.degrees(S[0, 0, 100, 2] - x[2])) > 1.0  # deg in 10 s
    about = pm.simulate(Phi, G0, G1, np.zeros((1, 3)), np.zeros((1, 101)))
    assert_allclose(about, 0.0, atol=1e-15)  # about the trim: at rest
