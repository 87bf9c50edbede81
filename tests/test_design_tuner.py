"""The gain tuner on model A (issue 7 item 2): stable at every speed set, better than A1 by its
own measure, the thesis's structure kept, integrals that trim the field biases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vehicle.design import analysis as design
from vehicle.design import objective as dt
from vehicle.design import search as ds
from vehicle.design.goals import TuneGoals, integral_limits
from vehicle.design.robust import resolve_sets
from vehicle.design.trim import depth_integral_need, heading_integral_need, steady_error
from vehicle.model.files import load_vehicle

VEH = load_vehicle("caribou_extended")
SPEEDS = ["C1_0", "C1_5", "C2_0", "1.0", "2.0"]


@pytest.fixture(scope="module")
def sets():
    return resolve_sets(VEH, "A", SPEEDS)


@pytest.fixture(scope="module")
def plants(sets):
    return [dt.plant_polys(lin, VEH.linear_mass, VEH.actuator) for lin in sets.values()]


@pytest.fixture(scope="module")
def tuned(sets):
    """A smaller search than ``tune``'s default (30 generations of 8 per parameter): every
    property below already holds at 12 × 6 (less than half the time); the default search is
    flown whole by tests/test_forward_design_trim.py's default ``auv forward-design``."""
    lines = []
    res = ds.tune(sets, VEH.linear_mass, VEH.actuator, maxiter=12, popsize=6,
                  progress=lines.append)
    assert any("generation" in s for s in lines) and any("evaluations" in s for s in lines)
    return res


@pytest.mark.slow
def test_tuned_gains_stable_at_every_speed_set(tuned, sets):
    assert list(sets) == ["A", "C1_0", "C1_5", "C2_0", "A@1", "A@2"]
    for name, lin in sets.items():
        res = design.analyse_loops(lin, VEH.linear_mass, tuned.gains, VEH.actuator)
        for loop, a in res.items():
            nz = a.poles[np.abs(a.poles) > 1e-9]
            assert np.all(nz.real < 0.0), (name, loop, nz)


@pytest.mark.slow
def test_all_goals_met_and_better_than_a1(tuned, plants):
    goals = TuneGoals()
    assert tuned.feasible and tuned.cascade == "joint"
    a1 = VEH.gain_sets["A1"]
    for loop in ("heading", "pitch", "depth"):
        new, old = tuned.score(loop), dt.loop_score(loop, a1, plants, goals)
        assert new.feasible, (loop, new.broken)
        assert new.min_zeta_slow >= goals.zeta_slow
        if loop != "pitch":  # pitch is chosen for the depth loop's objective (joint stage)
            assert new.cost < old.cost, loop
    # the heading loop's slowest pole (the trim mode) is ~10x faster than A1's −0.0015 (§8)
    h_new = tuned.score("heading").min_sigma
    h_a1 = dt.loop_score("heading", a1, plants, goals).min_sigma
    assert h_new > 5.0 * h_a1
    # depth: more integral action Kp_θ Ki_d than A1 with a faster-or-equal slowest pole
    g = tuned.gains
    assert g.pitch.kp * g.depth.ki > a1.pitch.kp * a1.depth.ki
    assert tuned.score("depth").sigma > 0.9 * dt.loop_score("depth", a1, plants, goals).sigma


@pytest.mark.slow
def test_structure_and_integral_limits(tuned, sets):
    g = tuned.gains
    assert g.pitch.ki == 0.0 and g.depth.kd == 0.0  # PD pitch, PI depth (T10.1)
    for loop, bounds in dt.BOUNDS.items():
        for k, lo, hi in bounds:
            assert lo <= getattr(getattr(g, loop), k) <= hi, (loop, k)
    h, d = integral_limits(TuneGoals(), g.pitch.kp, [lin.U for lin in sets.values()])
    assert g.heading.ki_limit == pytest.approx(h) and g.depth.ki_limit == pytest.approx(d)
    # an 8° rudder bias and the depth trim at the slowest set (1.0 m/s) are trimmed to zero
    bias = heading_integral_need(math.radians(8.0))
    assert steady_error(bias, g.heading.ki_limit, g.heading.kp, g.heading.ki) == 0.0
    need = depth_integral_need(g.pitch.kp, math.radians(0.9) * 2.25, 0.0)
    assert steady_error(need, g.depth.ki_limit, g.depth.kp, g.depth.ki) == 0.0
    a1 = VEH.gain_sets["A1"]
    assert steady_error(bias, a1.heading.ki_limit, a1.heading.kp, a1.heading.ki) > 0.15


def test_objective_sigma_is_the_literal_measure(plants):
    goals = TuneGoals(objective={"heading": "sigma", "pitch": "sigma", "depth": "sigma"})
    a1 = VEH.gain_sets["A1"]
    sc = dt.loop_score("heading", a1, plants, goals)
    assert sc.merit == pytest.approx(-math.log(sc.sigma))
    sc = dt.loop_score("heading", a1, plants, TuneGoals())
    assert sc.merit == pytest.approx(-math.log(a1.heading.ki))
    sc = dt.loop_score("depth", a1, plants, TuneGoals())
    assert sc.merit == pytest.approx(-math.log(a1.depth.ki * a1.pitch.kp))


def test_penalty_names_what_is_missed(plants):
    import dataclasses

    a1 = VEH.gain_sets["A1"]
    hot = dataclasses.replace(a1, heading=dataclasses.replace(a1.heading, kp=3.0, kd=0.2))
    sc = dt.loop_score("heading", hot, plants, TuneGoals())
    assert sc.penalty > 0.0 and not sc.feasible
    assert any(b.endswith(("zeta_all", "gain_margin", "phase_margin", "stable"))
               for b in sc.broken)
    wound = dataclasses.replace(a1, depth=dataclasses.replace(a1.depth, kp=0.45))
    assert "all:saturation" in dt.loop_score("depth", wound, plants, TuneGoals()).broken


@pytest.mark.slow
def test_stage_is_deterministic_and_sequential_cascade_fails(plants):
    goals = TuneGoals()
    a = ds.tune_stage(("heading",), ds.START, plants, goals, seed=3, maxiter=4, popsize=5)
    b = ds.tune_stage(("heading",), ds.START, plants, goals, seed=3, maxiter=4, popsize=5)
    assert a.values == b.values
    # literal order: pitch to its own σ optimum first leaves the depth loop no room
    p = ds.tune_stage(("pitch",), ds.START, plants, goals, maxiter=15, popsize=6)
    base = ds.with_values(ds.START, p.values)
    d = ds.tune_stage(("depth",), base, plants, goals, maxiter=10, popsize=6)
    assert p.feasible and not d.feasible


def test_tune_rejects_bad_arguments(sets):
    with pytest.raises(ValueError, match="cascade"):
        ds.tune(sets, VEH.linear_mass, VEH.actuator, cascade="parallel")
    with pytest.raises(ValueError, match="no linear sets"):
        ds.tune({}, VEH.linear_mass, VEH.actuator)
    with pytest.raises(ValueError, match="unknown loop"):
        ds.with_values(ds.START, {"roll": {"kp": 1.0}})
