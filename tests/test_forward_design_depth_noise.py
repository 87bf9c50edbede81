"""The tuner bounds the depth motion the elevator's noise jitter drives (issue 25 item 3).

On the field twin the tuner met its fin-jitter bound (0.8 × A1's) with a pitch loop at its
search floor (Kp 0.1): 20 % less jitter through a depth hold six times softer (elevator per
metre ``Kp_θ·Kp_d`` 0.018 against A1's 0.104). Flown, the straight run's depth wandered with a
75 s period: 0.0625 m RMS about the mean against A1's 0.028 (band 0.130 against 0.0896 m).
``TuneGoals.depth_noise_m`` bounds that wander, :func:`vehicle.design.objective.depth_noise`
computes it from the tuner's own loop model.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.linalg import expm, solve_discrete_lyapunov
from scipy.signal import tf2ss

from vehicle.design import responses
from vehicle.design.goals import TuneGoals, deflection_noise
from vehicle.design.objective import (
    depth_noise,
    goal_delays,
    loop_polys,
    loop_score,
    plant_polys,
)
from vehicle.model.files import load_vehicle
from vehicle.model.params import PIDGains

VEH = load_vehicle("caribou_field")
#: The goals forward-design derived on the twin (its step missions' rate noise 1.39 deg/s,
#: the 0.3 s latency the pitch fit found, 0.6 s desired-rate low-pass).
GOALS = TuneGoals(noise_rate_dps=1.39, nav_latency_s=0.3, desired_rate_tau_s=0.6)
A1 = VEH.gain_sets["A1"]
#: The pitch and depth gains the tuner ended with on the twin before the goal.
SOFT = dataclasses.replace(A1, pitch=PIDGains(0.1, 1.535, 0.0, 0.0),
                           depth=PIDGains(0.1816, 0.0, 0.00425, 0.213))


def _depth_loop(gains, goals, set_name="C1_3"):
    inner, depth = goal_delays(goals)
    plants = plant_polys(VEH.linear_sets[set_name], VEH.linear_mass, VEH.actuator, inner)
    return plants, loop_polys("depth", plants, gains, goals.pitch_path, goals.ref_path, depth,
                              goals.desired_rate_tau_s)


def deflection_noise_deg(gains, goals):
    return deflection_noise("depth", gains, goals)


def test_h2_norm_matches_closed_forms():
    # 1/(s + a): ∫ dω/2π /(ω² + a²) = 1/(2a)
    assert responses.h2_norm(np.array([1.0]), np.array([1.0, 0.5])) == pytest.approx(1.0)
    # ω²/(s² + 2ζωs + ω²): ‖H‖² = ω/(4ζ)
    w, z = 2.0, 0.3
    got = responses.h2_norm(np.array([w * w]), np.array([1.0, 2 * z * w, w * w]))
    assert got == pytest.approx(math.sqrt(w / (4 * z)), rel=1e-9)
    assert responses.h2_norm(np.array([1.0]), np.array([1.0, -0.1])) == math.inf
    assert responses.h2_norm(np.array([1.0, 0.0]), np.array([1.0, 1.0])) == math.inf


def test_depth_noise_is_the_sampled_jitter_held_each_tick():
    # The continuous white-noise figure against the exact variance of the depth sampled at
    # the ticks with the jitter held over each (discrete Lyapunov): equal while the depth
    # loop is far slower than the 10 Hz tick.
    _, loop = _depth_loop(A1, dataclasses.replace(GOALS, desired_rate_tau_s=0.0))
    num, char = responses.cancel_origin(loop.d_num, loop.char, "disturbance")
    A, B, C, _ = tf2ss(num, char)
    T, m = GOALS.tick, A.shape[0]
    M = np.zeros((m + 1, m + 1))
    M[:m, :m], M[:m, m] = A * T, B[:, 0] * T
    E = expm(M)
    Ad, Bd = E[:m, :m], E[:m, m:]
    W = solve_discrete_lyapunov(Ad, Bd @ Bd.T)
    per_rad = math.sqrt(float((C @ W @ C.T)[0, 0]))
    goals = dataclasses.replace(GOALS, desired_rate_tau_s=0.0)
    got = depth_noise(loop, A1, goals)
    sigma = math.radians(deflection_noise_deg(A1, goals))
    assert got == pytest.approx(sigma * per_rad, rel=0.05)


def test_the_soft_pitch_loop_drives_twice_a1s_depth_wander_with_less_jitter():
    a1_goals = dataclasses.replace(GOALS, desired_rate_tau_s=0.0)  # A1 flies without
    _, la = _depth_loop(A1, a1_goals)
    _, ls = _depth_loop(SOFT, GOALS)
    assert deflection_noise_deg(SOFT, GOALS) < 0.85 * deflection_noise_deg(A1, a1_goals)
    wa, ws = depth_noise(la, A1, a1_goals), depth_noise(ls, SOFT, GOALS)
    # flown on the twin: 0.0625 against 0.028 m RMS about the mean (ratio 2.2)
    np.testing.assert_allclose(wa, 0.040, rtol=0.05)
    np.testing.assert_allclose(ws / wa, 2.16, rtol=0.05)


def test_loop_score_reports_the_depth_noise_goal():
    a1_goals = dataclasses.replace(GOALS, desired_rate_tau_s=0.0)
    plants, la = _depth_loop(A1, a1_goals)
    bound = 0.8 * depth_noise(la, A1, a1_goals)
    goals = dataclasses.replace(GOALS, depth_noise_m=bound)
    soft = loop_score("depth", SOFT, [plants], goals)
    assert "0:noise_depth" in soft.broken
    _, ls = _depth_loop(SOFT, GOALS)
    free = loop_score("depth", SOFT, [plants], dataclasses.replace(goals, depth_noise_m=1.0))
    assert "0:noise_depth" not in free.broken
    np.testing.assert_allclose(soft.penalty - free.penalty,
                               depth_noise(ls, SOFT, GOALS) / bound - 1.0, rtol=1e-9)


def test_depth_noise_goal_rejects_a_negative_bound():
    with pytest.raises(ValueError, match="depth_noise_m must be >= 0"):
        TuneGoals(depth_noise_m=-0.01)


@pytest.mark.slow
def test_the_tuner_on_t93s_sets_no_longer_ends_at_the_pitch_floor():
    # T9.3's day-2 sets themselves (not a fit) with the goals forward-design derived on the
    # twin: without the depth-noise goal the search ends at pitch Kp 0.1 and twice A1's
    # wander (0.078 against 0.040 m), so the fitted pitch plane is not what softens the loop.
    from vehicle.design.search import START, tune_stage, with_values

    goals = dataclasses.replace(GOALS, rudder_bias_deg=8.5, elevator_trim_deg=0.279,
                                pitch_trim_deg=1.99, trim_speed=1.43,
                                overshoot={"heading": 0.1, "depth": 0.1},
                                deflection_noise_deg=2.26, trim_s=200.0)
    inner = goal_delays(goals)[0]
    plants = [plant_polys(VEH.linear_sets[k], VEH.linear_mass, VEH.actuator, inner)
              for k in ("C1_3", "C1_0", "C2_0")]
    a1_goals = dataclasses.replace(goals, desired_rate_tau_s=0.0)
    _, la = _depth_loop(A1, a1_goals)
    wa = depth_noise(la, A1, a1_goals)
    base = with_values(START, {"heading": {"kp": 0.48, "kd": 1.48, "ki": 0.0115}})
    st = tune_stage(("pitch", "depth"), base, plants,
                    dataclasses.replace(goals, depth_noise_m=0.8 * wa), maxiter=10, popsize=6)
    gains = with_values(base, st.values)
    _, lp = _depth_loop(gains, goals)
    assert gains.pitch.kp > 0.3
    assert depth_noise(lp, gains, goals) < 1.1 * wa
