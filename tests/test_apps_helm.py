"""The helm's plan sequencer and safety supervisor."""

from __future__ import annotations

import pytest
from fakebus import make_app, msg

from apps.helm.app import HelmApp
from apps.helm.plan import Sequencer, parse_plan
from bus.config import ConfigError

PLAN = [
    {"leg": "hold", "heading_deg": 280, "depth_m": 4, "thrust_pct": 58, "duration_s": 5},
    {"leg": "rudder_step", "rudder_deg": -10, "duration_s": 2},
    {"leg": "elevator_step", "elevator_deg": 5, "duration_s": 2},
    {"leg": "thrust", "thrust_pct": 80},
    {"leg": "hold", "until": "settled", "tol_depth_m": 0.1, "settle_s": 1, "timeout_s": 10},
]


def fly(seq, t_end, nav, dt=0.1):
    out = []
    t = 0.0
    while t <= t_end + 1e-9:
        out.append((round(t, 3), seq.update(t, nav)))
        t += dt
    return out


def test_legs_modes_and_markers():
    seq = Sequencer(parse_plan(PLAN))
    cmds = dict(fly(seq, 12.0, {"NAV_DEPTH": 4.0, "NAV_HEADING": 280.0}))
    assert cmds[1.0].heading_control and cmds[1.0].depth_control and cmds[1.0].thrust_pct == 58
    step = cmds[6.0]
    assert not step.heading_control and step.depth_control and step.pitch_control
    assert step.rudder_deg == -10 and step.heading_deg == 280
    assert cmds[5.0].events == ["event=start,plane=yaw,index=1,deflection_deg=-10,duration_s=2"]
    el = cmds[8.0]
    assert el.heading_control and not el.depth_control and not el.pitch_control
    assert el.elevator_deg == 5
    assert cmds[7.0].events == ["event=end,plane=yaw,index=1",
                                "event=start,plane=pitch,index=1,deflection_deg=5,duration_s=2"]
    assert cmds[9.0].events == ["event=end,plane=pitch,index=1"]
    assert cmds[9.0].thrust_pct == 80  # the thrust leg is instantaneous
    # settled at once (depth on goal): done one settle_s later
    assert cmds[10.0].done and cmds[10.0].thrust_pct == 0.0


def test_settled_waits_for_tolerance_or_timeout():
    seq = Sequencer(parse_plan([{"leg": "hold", "depth_m": 4, "until": "settled",
                                 "tol_depth_m": 0.1, "settle_s": 2, "timeout_s": 6}]))
    cmds = dict(fly(seq, 7.0, {"NAV_DEPTH": 5.0}))
    assert not cmds[5.9].done and cmds[6.0].done


@pytest.mark.parametrize("plan, match", [
    ([], r"non-empty list of legs"),
    ([{"heading_deg": 3}], r"plan\[0\]: expected a mapping with 'leg: KIND'"),
    ([{"leg": "hover"}], r"unknown kind 'hover'"),
    ([{"leg": "rudder_step", "rudder_deg": 40}], r"rudder_deg: 40.0 is out of range \[-15"),
    ([{"leg": "hold", "duration_s": -5}], r"duration_s: -5.0 is out of range"),
    ([{"leg": "hold"}], r"hold needs duration_s"),
    ([{"leg": "thrust"}], r"thrust needs thrust_pct"),
    ([{"leg": "hold", "duration_s": 1, "speed": 2}], r"unknown key 'speed'"),
])
def test_bad_plans(plan, match):
    with pytest.raises(ConfigError, match=match):
        parse_plan(plan, "plan")


def test_allstop_on_stale_nav_and_lost_app():
    app, com = make_app(HelmApp, plan=PLAN, nav_stale_s=1.0, required_apps=["sim"])
    app.step(0.0, [])
    assert com.last("HELM_STATE") == "WAITING" and com.last("DESIRED_THRUST") == 0.0
    app.step(0.1, [msg("NAV_DEPTH", 4.0, 0.1), msg("NAV_HEADING", 280.0, 0.1)])
    assert com.last("HELM_STATE") == "DRIVE" and com.last("DESIRED_THRUST") == 58
    app.step(1.5, [])
    assert com.last("HELM_STATE") == "ALLSTOP"
    assert com.last("HELM_ALLSTOP").startswith("nav stale")
    assert com.last("DESIRED_THRUST") == 0.0 and com.last("HEADING_CONTROL") == "false"
    assert com.last("DESIRED_RUDDER") == 0.0 and com.last("DESIRED_ELEVATOR") == 0.0
    app.step(1.6, [msg("NAV_DEPTH", 4.0, 1.6)])  # fresh navigation: the plan goes on
    assert com.last("HELM_ALLSTOP") == "cleared" and com.last("HELM_STATE") == "DRIVE"
    app2, com2 = make_app(HelmApp, plan=PLAN, required_apps=["sim"])
    app2.step(0.1, [msg("NAV_DEPTH", 4.0, 0.1)])
    com2.alive_watchers[0]("sim", False, 0.0)
    app2.step(0.2, [msg("NAV_DEPTH", 4.0, 0.2)])
    assert com2.last("HELM_ALLSTOP") == "app lost: sim"
    assert com2.last("DESIRED_THRUST") == 0.0
    com2.alive_watchers[0]("sim", True, 0.3)  # restarted
    app2.step(0.4, [msg("NAV_DEPTH", 4.0, 0.4)])
    assert com2.last("HELM_ALLSTOP") == "cleared" and com2.last("DESIRED_THRUST") == 58


def test_navigation_gone_for_good_aborts_the_mission():
    """A stale-navigation all-stop that lasts nav_abort_s ends the run (latched), where a timed
    leg would otherwise wait for the mission's timeout."""
    app, com = make_app(HelmApp, plan=PLAN, nav_stale_s=1.0, nav_abort_s=5.0)
    app.step(0.1, [msg("NAV_DEPTH", 4.0, 0.1), msg("NAV_HEADING", 280.0, 0.1)])
    app.step(6.0, [])  # 5.9 s without navigation: stale, not yet lost
    assert com.last("HELM_ALLSTOP").startswith("nav stale")
    assert "MISSION_DONE" not in com.names_since(0)
    app.step(6.2, [])  # 6.1 s > 1 + 5
    assert com.last("MISSION_DONE") == ("aborted: nav lost: no NAV_DEPTH for 6.1 s "
                                        "(nav_stale_s 1 + nav_abort_s 5)")
    app.step(6.3, [msg("NAV_DEPTH", 4.0, 6.3)])  # latched: navigation back changes nothing
    assert com.last("HELM_STATE") == "ALLSTOP" and com.last("DESIRED_THRUST") == 0.0


def test_apps_leaving_after_the_plan_is_done_are_the_end_not_an_allstop():
    plan = [{"leg": "hold", "heading_deg": 280, "depth_m": 4, "thrust_pct": 58, "duration_s": 1}]
    app, com = make_app(HelmApp, plan=plan, nav_stale_s=1.0, required_apps=["sim"])
    app.step(0.1, [msg("NAV_DEPTH", 4.0, 0.1), msg("NAV_HEADING", 280.0, 0.1)])
    app.step(1.2, [msg("NAV_DEPTH", 4.0, 1.2)])
    assert com.last("HELM_STATE") == "DONE" and com.last("MISSION_DONE") == "true"
    com.alive_watchers[0]("sim", False, 1.3)  # the launcher stops the apps at the end
    app.step(1.4, [])
    app.step(3.0, [])  # and navigation ends with the simulator
    assert com.last("HELM_STATE") == "DONE"
    assert "HELM_ALLSTOP" not in {n for n, _v, _t in com.posts}
    assert com.last("DESIRED_THRUST") == 0.0


def test_allstop_beyond_max_depth_closes_an_open_step():
    plan = [{"leg": "rudder_step", "rudder_deg": 5, "duration_s": 30}]
    app, com = make_app(HelmApp, plan=plan, max_depth_m=10.0)
    app.step(0.1, [msg("NAV_DEPTH", 4.0, 0.1)])
    app.step(0.2, [msg("NAV_DEPTH", 12.0, 0.2)])
    steps = [v for n, v, _ in com.posts if n == "SYSID_STEP"]
    assert steps[-1] == "event=end,plane=yaw,index=1"
    assert "beyond max_depth_m 10" in com.last("HELM_ALLSTOP")
    assert com.last("MISSION_DONE").startswith("aborted: depth 12.00 m")
    app.step(0.3, [msg("NAV_DEPTH", 4.0, 0.3)])  # latched: stays stopped
    assert com.last("HELM_STATE") == "ALLSTOP" and com.last("DESIRED_THRUST") == 0.0
