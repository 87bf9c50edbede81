"""The sampled loop (vehicle.design.sampled): Padé delays, the lockstep timing of the emulation,
its agreement with the tuner's polynomials, and the tuner's sampled-loop overshoot check."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from vehicle.design import objective as dt
from vehicle.design import polys as tm
from vehicle.design import responses
from vehicle.design.goals import TuneGoals
from vehicle.design.sampled import Leg, fly, loop_delays, pade, plan_overshoot, step_overshoot
from vehicle.design.search import sampled_overshoots, tune
from vehicle.model.files import load_vehicle

VEH = load_vehicle("caribou_extended")
A = VEH.linear_sets["A"]


def test_pade_unit_gain_and_phase_of_the_delay():
    num, den = pade(0.15)
    w = np.array([0.1, 1.0, 3.0])
    h = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    np.testing.assert_allclose(np.abs(h), 1.0, rtol=1e-12)          # all-pass
    # phase −2 atan(wτ/2) ≈ −wτ to within (wτ)³/12
    np.testing.assert_allclose(np.angle(h), -w * 0.15, atol=(3.0 * 0.15) ** 3 / 12 + 1e-12)
    n0, d0 = pade(0.0)
    assert n0.tolist() == [1.0] and d0.tolist() == [1.0]
    with pytest.raises(ValueError, match="delay"):
        pade(-0.1)


def test_loop_delays_of_the_lockstep_community():
    assert loop_delays(0.1, 0.2) == pytest.approx((0.15, 0.15))    # 1.5 T; (P + T)/2
    assert loop_delays(0.1, 0.1) == pytest.approx((0.15, 0.1))
    with pytest.raises(ValueError, match="depth tick"):
        loop_delays(0.1, 0.05)


def test_one_tick_transport_then_hold():
    """A heading goal change seen at t_k moves the rudder posted at t_k, which acts from t_k."""
    g = VEH.gain_sets["A1"]
    g = replace(g, heading=replace(g.heading, kd=0.0, ki=0.0))
    r = fly(VEH, A, g, [Leg(280.0, 4.0, 1.0), Leg(282.0, 4.0, 1.0)])
    t, rud = r["t"], r["rudder"]
    np.testing.assert_allclose(rud[t < 1.05], 0.0, atol=1e-15)
    # the controller at t = 1.1 s sees the goal the helm posted at 1.0 s
    i = int(np.argmin(abs(t - 1.1)))
    assert rud[i] == pytest.approx(-g.heading.kp * math.radians(-2.0), rel=1e-9)
    # the vehicle has not moved by then: the command acts from 1.1 s on
    np.testing.assert_allclose(r["heading_deg"][t <= 1.1 + 1e-9], 280.0, atol=1e-9)
    assert abs(r["heading_deg"][-1] - 280.0) > 0.01


@pytest.mark.parametrize("gains_name", ["A1", "B"])
def test_small_step_agrees_with_the_pade_polynomials(gains_name):
    """No clip or rate limit at a 2° step: the emulation and the Padé loop agree to 0.2 % of
    the step, and both differ from the delay-free loop by less than 0.5 %."""
    g = VEH.gain_sets[gains_name]
    inner, _ = loop_delays(0.1, 0.2)
    cont = responses.step_figures(dt.loop_polys("heading", dt.plant_polys(A, VEH.linear_mass,
                                                                   VEH.actuator), g),
                           200.0, 2048).overshoot
    padé = responses.step_figures(dt.loop_polys("heading", dt.plant_polys(A, VEH.linear_mass,
                                                                   VEH.actuator, inner), g),
                           200.0, 2048).overshoot
    emu = step_overshoot(VEH, A, g, "heading", 2.0)
    assert emu == pytest.approx(padé, abs=2e-3)
    assert abs(padé - cont) < 5e-3


def test_large_steps_saturate_and_overshoot_more():
    """Kp·20° > 15°: the clip and the 15°/s rate limit add overshoot a linear loop cannot show."""
    g = VEH.gain_sets["B"]
    g = replace(g, heading=replace(g.heading, kp=0.9))   # a tuned heading Kp (forward design)
    small = step_overshoot(VEH, A, g, "heading", 2.0)
    large = step_overshoot(VEH, A, g, "heading", 20.0)
    assert g.heading.kp * 20.0 > 15.0
    assert large > small + 2e-3


def test_tuner_sampled_check_meets_the_goal_or_undoes_the_re_search():
    """Depth on A: the re-search with a tighter polynomial bound brings the emulated 1 m step
    within its goal. Heading (a crude 6-generation search): a tighter bound does not halve the
    excess, so the re-search is undone — the result keeps the first heading gains."""
    goals = TuneGoals(overshoot={"heading": 0.07, "depth": 0.05})
    sets = {"A": A}
    res = tune(sets, VEH.linear_mass, VEH.actuator, goals, maxiter=6, popsize=5, seed=0,
               sampled=VEH, rounds=2)
    first, last = res.calibration[0], res.calibration[-1]
    assert first["bound"] == goals.overshoot and len(res.calibration) >= 2
    again = sampled_overshoots(VEH, sets, res.gains, goals)
    for loop in goals.overshoot:
        assert again[loop] == pytest.approx(last["sampled"][loop], rel=1e-9)
    assert first["sampled"]["depth"] > 1.02 * 0.05 >= last["sampled"]["depth"]
    assert last["sampled"]["depth"] == pytest.approx(again["depth"])
    assert last["bound"]["depth"] < 0.05                       # tightened
    assert last["sampled"]["heading"] == pytest.approx(first["sampled"]["heading"], rel=1e-12)
    assert last["bound"]["heading"] == 0.07                    # undone: the goal's own bound


def test_fly_rejects_bad_arguments():
    with pytest.raises(ValueError, match="model"):
        fly(VEH, A, VEH.gain_sets["A1"], [Leg(280.0, 4.0, 1.0)], model="bench")
    with pytest.raises(ValueError, match="leg"):
        fly(VEH, A, VEH.gain_sets["A1"], [])
    with pytest.raises(ValueError, match="loop"):
        step_overshoot(VEH, A, VEH.gain_sets["A1"], "pitch", 1.0)


def test_plan_overshoot_is_the_worst_step_of_the_plan():
    g = VEH.gain_sets["B"]
    one = step_overshoot(VEH, A, g, "depth", 1.0, hold_s=60.0, lead_s=10.0)
    plan = [Leg(280.0, 4.0, 10.0), Leg(280.0, 5.0, 60.0), Leg(280.0, 4.5, 60.0)]
    got = plan_overshoot(VEH, A, g, plan, "depth")
    # the 1 m step is the first change; the second (0.5 m back up) overshoots less
    assert got == pytest.approx(one * 1.0, rel=1e-9)
    assert plan_overshoot(VEH, A, g, plan, "heading") == 0.0      # heading goal never changes
    with pytest.raises(ValueError, match="loop"):
        plan_overshoot(VEH, A, g, plan, "pitch")


def test_rate_filter_factor_matches_the_filtered_difference_of_white_noise():
    from vehicle.control import lowpass_step
    from vehicle.design.goals import rate_filter_factor

    rng = np.random.default_rng(11)
    n = rng.standard_normal(200_001)
    x = np.diff(n)                                   # √2 RMS, lag-one covariance −1
    for tau in (0.3, 0.6, 2.0):
        y, out = 0.0, np.empty(x.size)
        for i, xi in enumerate(x):
            y = lowpass_step(y, xi, 0.2, tau)
            out[i] = y
        got = np.std(out[1000:]) / np.std(x)
        assert got == pytest.approx(rate_filter_factor(0.2, tau), rel=0.02)
    assert rate_filter_factor(0.2, 0.0) == 1.0
    with pytest.raises(ValueError, match="period"):
        rate_filter_factor(0.0, 0.6)


def test_depth_loop_with_the_rate_filter():
    """τ → 0 gives the unfiltered loop; a filter keeps a unit steady depth step."""
    g = VEH.gain_sets["A1"]
    pl = dt.plant_polys(A, VEH.linear_mass, VEH.actuator)
    base = dt.loop_polys("depth", pl, g, "error", "measurement")
    tiny = dt.loop_polys("depth", pl, g, "error", "measurement", rate_tau=1e-9)
    np.testing.assert_allclose(np.sort_complex(tm.closed_loop_roots(tiny))[-6:],
                               np.sort_complex(tm.closed_loop_roots(base))[-6:], rtol=1e-5)
    filt = dt.loop_polys("depth", pl, g, "error", "measurement", rate_tau=0.6)
    roots = tm.closed_loop_roots(filt)
    assert roots.size == tm.closed_loop_roots(base).size + 1 and np.all(roots.real < 0)
    ch, _ = tm.strip_origin(filt.char)
    r, _ = tm.strip_origin(filt.r_num)
    assert np.polyval(r, 0.0) / np.polyval(ch, 0.0) == pytest.approx(1.0, rel=1e-9)
    # the emulated 1 m step with the filter agrees with the check the tuner runs
    goals = TuneGoals(desired_rate_tau_s=0.6)
    got = sampled_overshoots(VEH, {"A": A}, g, goals)["depth"]
    assert got == pytest.approx(step_overshoot(VEH, A, g, "depth", 1.0,
                                               desired_rate_tau=0.6), rel=1e-12)
