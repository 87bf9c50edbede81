"""The nonlinear model and its §5 linearisation agree for small steps (issue 19 item 6).

±2° rudder and elevator steps at 1.0, 1.5 and 2.0 m/s from the nonlinear model's own straight
trim: its yaw and pitch rates over 10 s against the §5 build-up's linear model with the
crossflow drag linearised at the step's own amplitude (tests/equivalent_linear.py). Bound: 5 %
RMS of the response; measured ≤ 3 %.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from equivalent_linear import (
    crossflow_gain,
    equivalent_buildup,
    linear_mass_of,
    linear_step_response,
    straight_trim,
)

from vehicle.linear import buildup as lb
from vehicle.linear.plane import pitch_state_space, yaw_state_space
from vehicle.model.dynamics import build_model, derivative
from vehicle.model.files import load_vehicle
from vehicle.model.integrate import simulate

VEH = load_vehicle("caribou_extended")
MODEL = build_model(VEH)
H, SECONDS = 0.01, 10.0
STEP = math.radians(2.0)
RATE = {"yaw": 11, "pitch": 10}  # r, q in the model state


def _nonlinear_rate(trim, plane, deflection):
    """Rate response (n + 1,) to a duct step held from t = 0, minus the undisturbed run."""
    n = round(SECONDS / H)
    inputs = (trim.thrust, deflection, 0.0) if plane == "yaw" else (trim.thrust, 0.0, deflection)
    step = simulate(trim.state, inputs, MODEL, H, n)
    base = simulate(trim.state, (trim.thrust, 0.0, 0.0), MODEL, H, n)
    return step[:, RATE[plane]] - base[:, RATE[plane]]


def _rms_ratio(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2)))


@pytest.fixture(scope="module")
def trims():
    return {U: straight_trim(VEH, U, MODEL) for U in (1.0, 1.5, 2.0)}


@pytest.mark.parametrize("U", [1.0, 1.5, 2.0])
def test_small_steps_agree_with_the_buildup_within_5pct(trims, U):
    trim = trims[U]
    worst = 0.0
    for plane in ("yaw", "pitch"):
        for deflection in (STEP, -STEP):
            eq = equivalent_buildup(VEH, trim, plane, deflection, SECONDS, H)
            nonlinear = _nonlinear_rate(trim, plane, deflection)
            err = _rms_ratio(nonlinear, eq.response[:, 1])
            worst = max(worst, err)
            assert err < 0.05, (plane, math.degrees(deflection), err)
            # the crossflow gains are those of a 2° step: a few cm/s and hundredths of rad/s
            assert 0.01 < eq.buildup.c_v < 0.2 and 0.005 < eq.buildup.c_r < 0.1
            # the signs of §1: positive rudder, nose to starboard (r < 0); positive elevator,
            # nose up (q < 0)
            assert np.sign(nonlinear[-1]) == -np.sign(deflection)
    assert worst < 0.035  # measured 1.0–2.9 %


def test_with_the_tables_fixed_crossflow_speeds_small_steps_differ_more(trims):
    # T5.3's c_v = 0.12 m/s, c_r = 0.06 rad/s are the amplitude of a 2° turn at 1.5 m/s; at
    # 1.0 m/s the turn is slower (r ≈ 0.037 rad/s) and the fixed build-up damps it 12 % too much.
    trim = trims[1.0]
    b = lb.analytic_buildup(lb.inputs_from_vehicle(VEH), 1.0,
                            lb.propeller_thrust(VEH, trim.thrust_pct, 1.0))
    lin = lb.linear_set_from_buildup(b, VEH, trim.thrust_pct)
    fixed = linear_step_response(yaw_state_space(lin, linear_mass_of(VEH)), STEP,
                                 round(SECONDS / H), H)
    nonlinear = _nonlinear_rate(trim, "yaw", STEP)
    assert _rms_ratio(nonlinear, fixed[:, 1]) > 0.08
    assert abs(fixed[-1, 1]) < abs(nonlinear[-1])  # over-damped
    eq = equivalent_buildup(VEH, trim, "yaw", STEP, SECONDS, H)
    assert eq.buildup.c_r < 0.06 and _rms_ratio(nonlinear, eq.response[:, 1]) < 0.03


def test_straight_trim_is_steady(trims):
    for U, trim in trims.items():
        d = derivative(trim.state, (trim.thrust, 0.0, 0.0), MODEL)
        np.testing.assert_allclose(d[6:12], 0.0, atol=1e-9)
        assert trim.state[6] == U
        # 2.2 kg of net buoyancy: the trim needs an angle of attack, whose Munk moment the
        # keel balances: w ≈ 0.04–0.07 m/s, θ ≈ 4.5–5.3° nose down (positive θ)
        assert 0.03 < trim.state[8] < 0.08 and 4.0 < math.degrees(trim.state[4]) < 6.0
        # thrust near the build-up's trim (which ignores the angle of attack's drag)
        np.testing.assert_allclose(trim.thrust_pct, lb.trim_thrust(VEH, U)[1], atol=1.5)
    with pytest.raises(ValueError, match="positive"):
        straight_trim(VEH, 0.0, MODEL)
    with pytest.raises(ValueError, match="no straight trim"):
        straight_trim(VEH, 4.0, MODEL)  # beyond full thrust


def test_crossflow_gain():
    # about 0: Σ|x|³/Σx²; a constant excursion A gives A; about x0 ≫ Δx the tangent 2|x0|
    np.testing.assert_allclose(crossflow_gain(0.0, [0.1, 0.1, -0.1]), 0.1, rtol=1e-12)
    ramp = np.linspace(0.0, 1.0, 100001)
    np.testing.assert_allclose(crossflow_gain(0.0, ramp), 0.75, rtol=1e-3)
    np.testing.assert_allclose(crossflow_gain(1.0, [1e-6, -1e-6]), 2.0, rtol=1e-5)
    assert crossflow_gain(0.05, []) == pytest.approx(0.1)
    # crossing zero from w0 = 0.05 by −0.058 (a +2° elevator step): a much smaller slope
    assert crossflow_gain(0.05, [-0.058]) < 0.5 * crossflow_gain(0.05, [0.058])


def test_equivalent_buildup_rejects_a_bad_plane(trims):
    with pytest.raises(ValueError, match="plane must be"):
        equivalent_buildup(VEH, trims[1.5], "roll", STEP)
    eq = equivalent_buildup(VEH, trims[1.5], "pitch", STEP)
    ss = pitch_state_space(eq.linear_set, linear_mass_of(VEH))
    np.testing.assert_allclose(linear_step_response(ss, STEP, 1000, H), eq.response)
    assert 1 < eq.iterations < 30
