"""The pitch plane's constant heave force Z0 (``problem.FORCE``), fitted with the elevator offset.

A vehicle that is not neutral (net buoyancy W − B ≠ 0) trims at an angle of attack, where the
plane model of eq. 5.104, linear about w = θ = δe = 0, is not at rest; with the offset and Z0
any trim is a rest point (two constants for the heave and pitch equations).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from vehicle.linear.plane import plane_tf
from vehicle.model.files import load_vehicle
from vehicle.sysid import model as pm
from vehicle.sysid.identify import identify
from vehicle.sysid.options import Options, SysidError, free_list
from vehicle.sysid.synth import ELEVATOR_STEPS, simulate_mission

sys.path.insert(0, str(Path(__file__).parent))
from equivalent_linear import twin_pitch_at_trim  # noqa: E402

VEH = load_vehicle("caribou_extended")
TRUTH = VEH.linear_sets["C1_3"]  # T9.3


def test_offset_and_heave_force_make_the_twins_trim_a_rest_point():
    # the twin's own linearisation at its absolute open-loop trim (w 0.052 m/s, θ 4.17°
    # nose down): not at rest with the offset alone (tests/test_sysid_trim.py), at rest with
    # the offset and Z0 solved from the heave and pitch equations
    U = 1.4
    x, params, mass = twin_pitch_at_trim(U)
    A, B = pm.continuous("pitch", params, U, mass)
    F = pm.force_input("pitch", params, U, mass)
    # A x + B δ0 + F Z0 = 0 on the (w, q) rows; the θ row is q = 0
    off, z0 = np.linalg.solve(np.column_stack([B[0][:2], F[0][:2]]), -(A[0] @ x)[:2])
    Phi, G0, G1 = pm.discretize(A, B, 0.1)
    Gf = pm.discretize(A, B, 0.1, F)[3]
    S = pm.simulate(Phi, G0, G1, x[None], np.full((1, 101), off), bias=Gf * z0)
    assert_allclose(S[0, 0], np.broadcast_to(x, (101, 3)), atol=1e-12)
    # a constant heave force of the size of the twin's 2.2 kg net buoyancy and crossflow
    assert -60.0 < z0 < 60.0 and z0 != 0.0


def _fit(heave_force_N: float, seed: int, **opts):
    sig = simulate_mission(VEH, TRUTH, ELEVATOR_STEPS, rng=np.random.default_rng(seed),
                           heave_force_N=heave_force_N)
    o = Options(plane="pitch", offset_deg=0.0, **opts)
    return identify([("synth", sig)], VEH, VEH.linear_sets["A"], o)


def _roots(lin):
    tf = plane_tf(lin, VEH.linear_mass, "pitch")
    p = tf.poles()
    return np.sort_complex(p[np.abs(p) > 1e-9]), np.sort_complex(tf.zeros())


@pytest.mark.slow
def test_the_fit_recovers_a_known_heave_force_and_the_coefficients():
    # a vehicle 2 kg buoyant (Z0 = −19.6 N), steps 3-15°, rate noise 0.1 deg/s, the defaults
    ident = _fit(-19.6, seed=11)
    assert "Z0" in ident.free
    assert ident.result.force == pytest.approx(-19.6, abs=1.0)
    got, want = _roots(ident.fitted_set), _roots(TRUTH)
    for g, w in zip(got, want, strict=True):
        assert_allclose(np.abs(g - w) / np.abs(w), 0.0, atol=0.05)
    for k in ("Zw", "Zq", "Zde"):  # the heave equation (the moment one is scaled, see docs)
        assert_allclose(ident.result.params[k], getattr(TRUTH.pitch, k), rtol=0.06)
    # held at 0 (a neutral vehicle assumed) the same log is misfitted by far
    held = _fit(-19.6, seed=11, fix={"Z0": None})
    assert held.result.force == 0.0 and "Z0" not in held.free
    bad = _roots(held.fitted_set)
    assert max(float(np.max(np.abs(g - w) / np.abs(w)))
               for g, w in zip(bad, want, strict=True)) > 0.3


def test_yaw_has_no_heave_force():
    with pytest.raises(SysidError, match="unknown yaw parameter"):
        free_list("yaw", free=("Z0",))
    assert "Z0" in free_list("pitch", estimate_force=True)[0]
    assert "Z0" not in free_list("pitch", fix=("Z0",), estimate_force=True)[0]

