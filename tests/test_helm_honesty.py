"""A run that did not fly its plan does not report success (the helm's verdicts, the summary)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fakebus import make_app, msg

from apps.helm.app import HelmApp
from apps.launch.summary import format_summary, leg_summary
from bus.logs.types import Log, Series

EXT = [{"leg": "external", "duration_s": 30, "stale_s": 1.0, "wait_s": 5.0}]


def nav(app, t):
    app.step(t, [msg("NAV_DEPTH", 4.0, t)])


def send(app, t, **goals):
    for k, v in goals.items():
        app.on_goal(msg(f"DESIRED_{k.upper()}", v, t, "moosbridge"))


def test_goals_that_never_come_abort_after_wait_s():
    app, com = make_app(HelmApp, plan=EXT)
    for k in range(50):  # pHelmIvP posts heading and depth, but nothing drives the propeller
        t = 0.1 * k
        send(app, t, heading=300.0, depth=5.0)
        nav(app, t)
        assert com.last("HELM_STATE") == "WAITING"
        assert "MISSION_DONE" not in com.names_since(0)
    send(app, 5.0, heading=300.0, depth=5.0)
    nav(app, 5.0)
    assert com.last("MISSION_DONE") == ("aborted: leg 1 (external): no DESIRED_SPEED or "
                                        "DESIRED_THRUST from outside within wait_s 5 s")
    assert com.last("DESIRED_THRUST") == 0.0 and com.last("SPEED_CONTROL") == "false"


def test_a_leg_mostly_in_allstop_ends_the_mission_aborted():
    app, com = make_app(HelmApp, plan=EXT)
    t = 0.0
    while t < 30.05:
        if t < 10.0:  # goals for the first 10 s of 30, then they stop
            send(app, t, heading=300.0, depth=5.0, thrust=60.0)
        nav(app, t)
        t = round(t + 0.1, 6)
    done = com.last("MISSION_DONE")
    assert done.startswith("aborted: leg 1 (external) spent 19.")
    assert "of its 30.0 s in all-stop (goals stale: no DESIRED_HEADING" in done
    assert com.last("HELM_STATE") == "ALLSTOP"


def test_a_leg_flown_with_a_short_allstop_is_a_success():
    app, com = make_app(HelmApp, plan=EXT, speed_app="speed")
    t = 0.0
    while t < 30.05:
        if not 10.0 <= t < 13.0:  # 3 s of stale goals: all-stop for about 2 s
            send(app, t, heading=300.0, depth=5.0, speed=1.5)
            app.on_goal(msg("DESIRED_THRUST", 60.0, t, "speed"))  # the speed loop answers
        nav(app, t)
        t = round(t + 0.1, 6)
    assert com.last("MISSION_DONE") == "true"
    assert com.last("SPEED_CONTROL") == "false"  # mission over
    stops = [(v, t) for n, v, t in com.posts if n == "HELM_ALLSTOP"]
    assert [v.split(":")[0] for v, _ in stops] == ["goals stale", "cleared"]
    assert 1.5 < stops[1][1] - stops[0][1] < 2.5


def test_both_drives_from_outside_are_refused_naming_them():
    app, com = make_app(HelmApp, plan=EXT, speed_app="speed")
    send(app, 0.0, heading=300.0, depth=5.0, speed=1.5)
    nav(app, 0.0)
    assert com.last("HELM_STATE") == "DRIVE" and com.last("SPEED_CONTROL") == "true"
    app.on_goal(msg("DESIRED_THRUST", 61.0, 0.1, "speed"))  # our speed loop: not a goal
    nav(app, 0.2)
    assert com.last("HELM_STATE") == "DRIVE"
    send(app, 0.3, thrust=40.0)  # pMarinePIDV22's thrust as well
    nav(app, 0.4)
    assert com.last("MISSION_DONE") == (
        "aborted: leg 1 (external): refused: both DESIRED_SPEED (m/s, from moosbridge) and "
        "DESIRED_THRUST (%, from moosbridge) come from outside; an external leg takes one "
        "drive (route DESIRED_SPEED for the speed loop, or DESIRED_THRUST)")


def test_speed_goals_without_a_speed_loop_hold_the_vehicle_stopped():
    app, com = make_app(HelmApp, plan=EXT)  # no speed app in this community
    send(app, 0.0, heading=300.0, depth=5.0, speed=1.5)
    nav(app, 0.0)
    assert com.last("HELM_STATE") == "ALLSTOP"
    assert "no speed loop here turns it into thrust" in com.last("HELM_ALLSTOP")


def _series(name, times, values):
    text = isinstance(values[0], str)
    n = len(times)
    return Series(name, "string" if text else "double", np.asarray(times, float),
                  np.asarray(values, dtype=object if text else float),
                  np.full(n, "test", dtype=object), np.zeros(n, dtype=np.int64))


def test_summary_of_an_external_leg_is_against_the_goals_that_arrived():
    t = np.arange(0.0, 60.0, 0.5)
    goal_h = np.where(t < 30.0, 280.0, 300.0)
    series = [
        _series("HELM_LEG", [0.0], ["index=1,leg=external,goals=bus,stale_s=2,wait_s=10"]),
        _series("MISSION_DONE", [60.0], ["true"]),
        _series("DESIRED_HEADING", t, goal_h),
        _series("NAV_HEADING", t + 0.1, goal_h + 1.0),  # 1 deg off, whatever the goal
        _series("DESIRED_DEPTH", t, np.full_like(t, 5.0)),
        _series("NAV_DEPTH", t + 0.1, np.full_like(t, 5.2)),
        _series("DESIRED_SPEED", t, np.full_like(t, 1.5)),
        _series("NAV_SPEED", t + 0.1, np.full_like(t, 1.45)),
    ]
    log = Log(Path("test.alog"), "alog", {s.name: s for s in series})
    row = leg_summary(log, settle_s=10.0)[0]
    np.testing.assert_allclose(row["heading_deg"]["rms"], 1.0, atol=1e-9)
    np.testing.assert_allclose(row["depth_m"]["max"], 0.2, atol=1e-9)
    np.testing.assert_allclose(row["speed_mps"]["mean"], -0.05, atol=1e-9)
    table = format_summary([row])
    assert "speed RMS/max m/s" in table and "1.000/1.000" in table
    assert table.splitlines()[1].split()[4:6] == ["0.200/0.200", "1.000/1.000"]


if __name__ == "__main__":
    pytest.main([__file__])
