"""The figures of a flown mission: the pure half (vehicle.design.flown) and the log half
(apps.launch.summary.goal_steps, allstops) on synthetic logs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from apps.launch.summary import allstops, goal_steps, leg_spans
from bus.logs.types import Log, series_from_lists
from vehicle.design.flown import (
    DEPTH_BAND_M,
    HEADING_BAND_DEG,
    GoalChange,
    Leg,
    change_figures,
    error_stats,
    goal_changes,
    number,
    switched_on,
)


def test_number_takes_finite_numbers_only():
    assert number("4.5") == 4.5 and number(3) == 3.0
    assert [number(x) for x in (None, "", "deep", "nan", "inf", "-inf")] == [None] * 6


def test_switched_on_reads_the_last_post_before_the_legs_middle():
    t, v = np.array([0.0, 10.0, 30.0]), ["false", "true", "false"]
    assert switched_on(t, v, 10.0, 20.0)        # middle 15 s: "true" posted at 10 s
    assert not switched_on(t, v, 0.0, 10.0)     # middle 5 s: "false"
    assert not switched_on(t, v, 20.0, 60.0)    # middle 40 s: "false" posted at 30 s
    assert not switched_on(t + 100.0, v, 0.0, 10.0)  # before the first post


def test_error_stats():
    st = error_stats([1.0, -3.0, 2.0])
    np.testing.assert_allclose([st["rms"], st["max"], st["band"], st["mean"]],
                               [np.sqrt(14 / 3), 3.0, 5.0, 0.0], rtol=1e-12)
    assert error_stats([]) is None


def test_goal_changes_keep_the_previous_goal_over_legs_without_one():
    legs = [Leg(0, 10, {"heading_deg": "280", "depth_m": "4"}),
            Leg(10, 20, {"depth_m": "5"}),              # no heading goal: 280 holds
            Leg(20, 30, {"heading_deg": "280", "depth_m": "5"}),
            Leg(30, 40, {"heading_deg": "300", "depth_m": "nan"})]
    assert goal_changes(legs, "heading") == [GoalChange(3, 30, 40, 280.0, 300.0)]
    assert goal_changes(legs, "depth") == [GoalChange(1, 10, 20, 4.0, 5.0)]


def test_a_heading_change_across_north_is_wrapped():
    """350° → 10° (a +20° step): at 355° (short), then 13° (3° past the goal), then 10.5°;
    and the mirror image 10° → 350°. Unwrapped, the step would read −340° and the overshoot 15°."""
    t = np.arange(0.0, 60.0, 0.1)
    up = np.select([t < 10.0, t < 15.0, t < 20.0], [350.0, 355.0, 13.0], 10.5)
    down = np.select([t < 10.0, t < 15.0, t < 20.0], [10.0, 15.0, 347.0], 350.5)
    for y, old, new in ((up, 350.0, 10.0), (down, 10.0, 350.0)):
        f = change_figures(t, y, GoalChange(1, 10.0, 60.0, old, new), "heading")
        assert f.band == HEADING_BAND_DEG and f.settled
        assert f.overshoot == pytest.approx(3.0, abs=1e-9)
        assert f.settling_s == pytest.approx(10.0, abs=1e-6)  # the first sample at 10.5°
        assert f.final_error == pytest.approx(0.5, abs=1e-9)


def test_a_depth_change_that_never_settles_is_censored():
    t = np.arange(0.0, 100.0, 0.1)
    f = change_figures(t, np.where(t < 50, 4.0, 4.85), GoalChange(1, 50.0, 100.0, 4.0, 5.0),
                       "depth")
    assert f.band == DEPTH_BAND_M and not f.settled
    assert f.settling_s == pytest.approx(50.0) and f.overshoot == 0.0
    with pytest.raises(ValueError, match="no samples"):
        change_figures(t, t, GoalChange(1, 200.0, 300.0, 4.0, 5.0), "depth")


def _log(control: str | None, stops=()) -> Log:
    names, times, values = [], [], []
    for t0, kv in ((0.0, "index=1,leg=hold,heading_deg=280,depth_m=4"),
                   (50.0, "index=2,leg=hold,heading_deg=280,depth_m=5")):
        names.append("HELM_LEG"), times.append(t0), values.append(kv)
        if control is not None:
            names.append("DEPTH_CONTROL"), times.append(t0), values.append(control)
    for t in np.arange(0.0, 100.0, 0.5):
        d = 4.0 if t < 50 else 5.0 + 0.3 * np.exp(-(t - 50.0) / 5.0) * np.sin((t - 50.0) / 2)
        names.append("NAV_DEPTH"), times.append(float(t)), values.append(float(d))
    for t, v in stops:
        names.append("HELM_ALLSTOP"), times.append(t), values.append(v)
    kinds = {"HELM_LEG": "string", "DEPTH_CONTROL": "string", "NAV_DEPTH": "double",
             "HELM_ALLSTOP": "string"}
    return Log(Path("synthetic.alog"), "alog",
               series_from_lists(names, times, values, ["x"] * len(names), kinds))


def test_goal_steps_from_a_log_need_the_loop_on_when_the_log_says():
    on = goal_steps(_log("true"), "depth")
    assert [(i, c.old, c.new) for i, c, _f in on] == [(2, 4.0, 5.0)]
    f = on[0][2]
    # largest excursion past 5 m: 0.3 e^{-s/5} sin(s/2), at tan(s/2) = 2.5 (sampled each 0.5 s)
    s = np.arange(0.0, 50.0, 0.5)
    assert f.overshoot == pytest.approx(np.max(0.3 * np.exp(-s / 5) * np.sin(s / 2)), rel=1e-9)
    assert goal_steps(_log("false"), "depth") == []
    assert len(goal_steps(_log(None), "depth")) == 1     # another helm's log: no switch posted
    assert goal_steps(_log("true"), "heading") == []     # no NAV_HEADING, no heading change
    with pytest.raises(ValueError, match="loop"):
        goal_steps(_log("true"), "pitch")
    assert [lg.t1 for lg in leg_spans(_log("true"))] == [50.0, 99.5]


def test_allstops_leave_out_the_clearing():
    log = _log("true", [(60.0, "depth 5.0 m over max"), (61.0, "cleared"), (70.0, "timeout")])
    assert allstops(log) == ["depth 5.0 m over max", "timeout"]
    assert allstops(_log("true")) == []
