"""The design tools' flights (apps.launch.flights): the lockstep timing the tuner's delay model
assumes, the steps flown by the apps against the Padé polynomials, the clip and rate limit the
polynomials leave out, the tuner's check, and the overshoot of a flown plan.

Every flight runs the real apps in this process (apps.launch.inproc); the missions are short
(tens of seconds of mission time, well under a second each on an idle machine)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from apps.launch.flights import StepCheck, flown_overshoot, fly, gain_overrides
from apps.launch.mission import override
from vehicle.design import objective as dt
from vehicle.design import responses
from vehicle.design.goals import TuneGoals
from vehicle.design.sampled import loop_delays
from vehicle.design.search import tune
from vehicle.model.files import load_vehicle

VEH = load_vehicle("caribou_extended")
A = VEH.linear_sets["A"]


@pytest.fixture(scope="module")
def check_a(tmp_path_factory):
    """The goals' steps on set A (20° heading, 1 m depth; 10 s before, 120 s after)."""
    with StepCheck(VEH, {"A": A}, TuneGoals(),
                   workdir=tmp_path_factory.mktemp("steps")) as chk:
        yield chk


def test_one_tick_transport_then_hold(tmp_path):
    """The delays of vehicle.design.sampled.loop_delays, seen in the flown community: the
    helm's new heading goal posted at t reaches the heading app at t + T, whose rudder acts on
    the vehicle from t + 2T (one tick of transport, then the simulator's hold)."""
    g = VEH.gain_sets["A1"]
    g = replace(g, heading=replace(g.heading, kd=0.0, ki=0.0))
    with StepCheck(VEH, {"A": A}, TuneGoals(heading_step_deg=2.0), lead_s=2.0, hold_s=3.0,
                   workdir=tmp_path) as chk:
        _res, log = fly(str(chk.mission), [override("apps.sim.set", "check_0"),
                                           override("apps.helm.plan.1.heading_deg", 282.0),
                                           *gain_overrides(g)], tmp_path / "run",
                        record=("DESIRED_HEADING", "DESIRED_RUDDER", "NAV_HEADING",
                                "HELM_LEG", "MISSION_DONE"))
    goal, rud, hdg = log["DESIRED_HEADING"], log["DESIRED_RUDDER"], log["NAV_HEADING"]
    t_goal = float(goal.times[np.flatnonzero(goal.values == 282.0)[0]])
    assert t_goal == pytest.approx(2.2)  # the helm (5 Hz) starts its first leg at 0.2 s
    before = rud.values[rud.times <= t_goal + 1e-9].astype(float)
    np.testing.assert_allclose(before, 0.0, atol=1e-12)  # at 280°: no rudder yet
    first = float(rud.values[np.argmin(abs(rud.times - (t_goal + 0.1)))])
    # Kp on the 2° error (rad per rad: deg per deg); positive turns the heading up
    assert first == pytest.approx(g.heading.kp * 2.0, abs=1e-6)
    h = hdg.values.astype(float)
    np.testing.assert_allclose(h[hdg.times <= t_goal + 0.2 + 1e-9], 280.0, atol=1e-9)
    assert abs(h[-1] - 280.0) > 0.01


@pytest.mark.parametrize("gains_name", ["A1", "B"])
def test_small_step_agrees_with_the_pade_polynomials(gains_name, tmp_path):
    """No clip or rate limit at a 2° step: the flown apps and the Padé loop agree to 0.2 % of
    the step, and both differ from the delay-free loop by less than 0.5 %."""
    g = VEH.gain_sets[gains_name]
    inner, _ = loop_delays(0.1, 0.2)
    pl = dt.plant_polys(A, VEH.linear_mass, VEH.actuator)
    cont = responses.loop_step_figures(dt.loop_polys("heading", pl, g), 200.0, 2048).overshoot
    pl = dt.plant_polys(A, VEH.linear_mass, VEH.actuator, inner)
    pade = responses.loop_step_figures(dt.loop_polys("heading", pl, g), 200.0, 2048).overshoot
    with StepCheck(VEH, {"A": A}, TuneGoals(heading_step_deg=2.0), workdir=tmp_path) as chk:
        flown = chk.step_overshoot("A", g, "heading")
    assert flown == pytest.approx(pade, abs=2e-3)
    assert abs(pade - cont) < 5e-3


def test_large_steps_saturate_and_overshoot_more(check_a, tmp_path):
    """Kp·20° > 15°: the clip and the 15°/s rate limit add overshoot a linear loop cannot show."""
    g = VEH.gain_sets["B"]
    g = replace(g, heading=replace(g.heading, kp=0.9))   # a tuned heading Kp (forward design)
    with StepCheck(VEH, {"A": A}, TuneGoals(heading_step_deg=2.0), workdir=tmp_path) as chk:
        small = chk.step_overshoot("A", g, "heading")
    large = check_a.step_overshoot("A", g, "heading")
    assert g.heading.kp * 20.0 > 15.0
    assert large > small + 2e-3


@pytest.mark.slow
def test_tuner_check_meets_the_goal_or_undoes_the_re_search(tmp_path):
    """Depth on A: the re-search with a tighter polynomial bound brings the flown 1 m step
    within its goal. Heading (a crude 6-generation search): a tighter bound does not halve the
    excess, so the re-search is undone — the result keeps the first heading gains."""
    goals = TuneGoals(overshoot={"heading": 0.07, "depth": 0.05})
    with StepCheck(VEH, {"A": A}, goals, workdir=tmp_path) as chk:
        res = tune({"A": A}, VEH.linear_mass, VEH.actuator, goals, maxiter=6, popsize=5,
                   seed=0, sampled=chk, rounds=2)
        again = chk(res.gains)
    first, last = res.calibration[0], res.calibration[-1]
    assert first["bound"] == goals.overshoot and len(res.calibration) >= 2
    for loop in goals.overshoot:
        assert again[loop] == pytest.approx(last["sampled"][loop], rel=1e-9)
    assert first["sampled"]["depth"] > 1.02 * 0.05 >= last["sampled"]["depth"]
    assert last["bound"]["depth"] < 0.05                       # tightened
    assert last["sampled"]["heading"] == pytest.approx(first["sampled"]["heading"], rel=1e-12)
    assert last["bound"]["heading"] == 0.07                    # undone: the goal's own bound


def test_check_rejects_bad_arguments(check_a):
    with pytest.raises(ValueError, match="loop"):
        check_a.step_overshoot("A", VEH.gain_sets["A1"], "pitch")
    with pytest.raises(KeyError):
        check_a.step_overshoot("C2_0", VEH.gain_sets["A1"], "heading")


def test_flown_overshoot_is_the_worst_step_of_the_plan(check_a, tmp_path):
    """A plan 4 → 5 → 4.5 m: the 1 m step is the first change and overshoots the most; the
    figure equals the check's own 1 m step; heading never changes: 0."""
    g = VEH.gain_sets["B"]
    one = check_a.step_overshoot("A", g, "depth") * 1.0
    plan = ("[{leg: hold, heading_deg: 280, depth_m: 4.0, thrust_pct: 58, duration_s: 10}, "
            "{leg: hold, depth_m: 5.0, duration_s: 120}, {leg: hold, depth_m: 4.5, "
            "duration_s: 60}]")
    _res, log = fly(str(check_a.mission), [override("apps.sim.set", "check_0"),
                                           f"apps.helm.plan={plan}", "timeout_s=400",
                                           *gain_overrides(g)],
                    tmp_path / "plan")
    assert flown_overshoot(log, "depth") == pytest.approx(one, abs=1e-6)
    assert flown_overshoot(log, "heading") == 0.0
    with pytest.raises(ValueError, match="loop"):
        flown_overshoot(log, "pitch")
