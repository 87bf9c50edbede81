"""The helm's ``external`` leg: goals from someone else, the helm's safety kept."""

from __future__ import annotations

import math
import time

import pytest
from conftest import wait_for
from fakebus import FakeCommunity, make_app, msg

from apps.helm.app import HelmApp
from apps.helm.plan import Sequencer, parse_plan
from bus.config import ConfigError, from_mapping

PLAN = [{"leg": "hold", "heading_deg": 280, "depth_m": 4, "thrust_pct": 58, "duration_s": 1},
        {"leg": "external", "duration_s": 10, "stale_s": 1.0},
        {"leg": "hold", "duration_s": 5}]


def goals(app, t, heading=300.0, depth=5.0, thrust=60.0, src="moosbridge"):
    for name, v in (("DESIRED_HEADING", heading), ("DESIRED_DEPTH", depth),
                    ("DESIRED_THRUST", thrust)):
        app.on_goal(msg(name, v, t, src))


def test_external_leg_posts_no_goals_and_keeps_the_loops_on():
    app, com = make_app(HelmApp, plan=PLAN)
    assert {"DESIRED_HEADING", "DESIRED_DEPTH", "DESIRED_THRUST"} <= set(com.patterns)
    app.step(0.0, [msg("NAV_DEPTH", 4.0, 0.0)])
    assert com.last("DESIRED_HEADING") == 280 and com.last("DESIRED_THRUST") == 58
    goals(app, 1.0)
    i = len(com.posts)
    for k in range(2, 20):
        t = 0.5 * k
        goals(app, t)
        app.step(t, [msg("NAV_DEPTH", 4.0, t)])
    names = com.names_since(i)
    assert "HELM_LEG" in names and com.last("HELM_STATE") == "DRIVE"
    assert not {"DESIRED_HEADING", "DESIRED_DEPTH", "DESIRED_THRUST"} & set(names)
    assert com.last("HEADING_CONTROL") == com.last("DEPTH_CONTROL") == "true"
    assert com.last("PITCH_CONTROL") == "true"
    # the next hold leg takes the goals back (the last ones the helm had: 280°, 4 m, 58 %)
    for k in range(22, 26):
        app.step(0.5 * k, [msg("NAV_DEPTH", 4.0, 0.5 * k)])
    assert com.last("DESIRED_HEADING") == 280 and com.last("DESIRED_THRUST") == 58


def test_stale_or_missing_goals_all_stop_until_fresh():
    app, com = make_app(HelmApp, plan=PLAN)
    app.step(0.0, [msg("NAV_DEPTH", 4.0, 0.0)])
    app.step(1.0, [msg("NAV_DEPTH", 4.0, 1.0)])  # the external leg begins: no goals yet
    assert com.last("HELM_STATE") == "WAITING"  # for its first goals (wait_s): no all-stop
    assert "HELM_ALLSTOP" not in com.names_since(0)
    assert com.last("HEADING_CONTROL") == "true"
    goals(app, 1.1)
    app.step(1.2, [msg("NAV_DEPTH", 4.0, 1.2)])
    assert com.last("HELM_STATE") == "DRIVE"
    app.step(2.3, [msg("NAV_DEPTH", 4.0, 2.3)])  # goals 1.2 s old
    assert com.last("HELM_ALLSTOP") == ("goals stale: no DESIRED_HEADING from outside for "
                                        "more than 1 s")
    assert com.last("DESIRED_THRUST") == 0.0 and com.last("HEADING_CONTROL") == "false"
    goals(app, 2.3)
    app.step(2.4, [msg("NAV_DEPTH", 4.0, 2.4)])
    assert com.last("HELM_ALLSTOP") == "cleared" and com.last("HELM_STATE") == "DRIVE"
    app.on_goal(msg("DESIRED_HEADING", 300.0, 3.2))  # only the heading keeps coming
    app.step(3.5, [msg("NAV_DEPTH", 4.0, 3.5)])
    assert "no DESIRED_DEPTH from outside" in com.last("HELM_ALLSTOP")
    # the helm's own posts and strings are not goals
    app.on_goal(msg("DESIRED_DEPTH", 5.0, 3.5, src="helm"))
    app.on_goal(msg("DESIRED_THRUST", "fast", 3.5))
    app.step(3.6, [msg("NAV_DEPTH", 4.0, 3.6)])
    assert com.last("HELM_STATE") == "ALLSTOP"
    assert com.stats["rejected_goal_type"] == 1


def test_goal_beyond_max_depth_and_stale_nav_stop_the_vehicle():
    app, com = make_app(HelmApp, plan=PLAN, max_depth_m=20.0, nav_stale_s=1.0)
    app.step(0.0, [msg("NAV_DEPTH", 4.0, 0.0)])
    goals(app, 1.0, depth=50.0)
    app.step(1.0, [msg("NAV_DEPTH", 4.0, 1.0)])
    assert com.last("HELM_ALLSTOP") == "goal DESIRED_DEPTH 50 m beyond max_depth_m 20"
    goals(app, 1.5)
    app.step(1.5, [msg("NAV_DEPTH", 4.0, 1.5)])
    assert com.last("HELM_STATE") == "DRIVE"
    goals(app, 3.0)
    app.step(3.0, [])  # navigation 1.5 s old
    assert com.last("HELM_ALLSTOP").startswith("nav stale")
    goals(app, 3.2)
    app.step(3.2, [msg("NAV_DEPTH", 25.0, 3.2)])  # too deep: latched
    assert com.last("MISSION_DONE").startswith("aborted: depth 25.00 m")


@pytest.mark.parametrize("lockstep", [False, True])
def test_outside_thrust_is_answered_with_zero_in_allstop(lockstep):
    cfg = from_mapping(HelmApp.Config, {"plan": PLAN, "nav_stale_s": 1.0}, "test")
    com = FakeCommunity()
    com.frame_mode = lockstep  # real time: answered by the helm's own thread, not Zenoh's
    app = HelmApp(cfg, com)
    app.on_start_up()
    app.step(0.0, [msg("NAV_DEPTH", 4.0, 0.0)])
    goals(app, 1.0)
    app.step(1.0, [msg("NAV_DEPTH", 4.0, 1.0)])
    n = len(com.posts)
    app.on_goal(msg("DESIRED_THRUST", 60.0, 1.05))  # flying: no answer
    time.sleep(0.05)
    assert len(com.posts) == n
    app.step(2.5, [])  # navigation stale: all-stop
    assert com.last("HELM_STATE") == "ALLSTOP"
    n = len(com.posts)
    app.on_goal(msg("DESIRED_THRUST", 60.0, 2.6))
    wait_for(lambda: len(com.posts) > n, 2.0)
    name, value, t = com.posts[-1]
    assert (name, value) == ("DESIRED_THRUST", 0.0)
    assert t > 2.6 and t == math.nextafter(2.6, math.inf)  # sorts right after the outside one
    app.on_goal(msg("DESIRED_THRUST", 0.0, 2.7))  # a zero needs no answer
    time.sleep(0.05)
    assert len(com.posts) == n + 1


def test_external_leg_rejects_goals_of_its_own():
    with pytest.raises(ConfigError, match=r"plan\[0\].*external takes its goals from the bus; "
                                          r"heading_deg"):
        parse_plan([{"leg": "external", "heading_deg": 10}], "plan")
    seq = Sequencer(parse_plan([{"leg": "external", "duration_s": 2}]))
    cmd = seq.update(0.0, {})
    assert cmd.external and cmd.heading_deg is None and cmd.depth_m is None
    assert cmd.heading_control and cmd.depth_control and cmd.pitch_control
    assert seq.update(2.0, {}).done
