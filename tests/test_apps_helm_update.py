"""Live goals: the helm's HELM_UPDATE (apps.helm.update) and hold legs ``until: forever``."""

from __future__ import annotations

import json

import pytest
from fakebus import make_app, msg

from apps.helm.app import HelmApp
from apps.helm.plan import Sequencer, parse_plan
from apps.helm.update import parse_update
from bus.config import ConfigError

PLAN = [{"leg": "hold", "heading_deg": 280, "depth_m": 4, "thrust_pct": 58, "duration_s": 20},
        {"leg": "hold", "depth_m": 5, "duration_s": 20}]
NAV = [msg("NAV_DEPTH", 4.0, 0.0), msg("NAV_HEADING", 280.0, 0.0)]


def nav(t):
    """Fresh navigation at ``t`` (the helm all-stops on stale navigation)."""
    return [msg("NAV_DEPTH", 4.0, t - 0.05), msg("NAV_HEADING", 280.0, t - 0.05)]


def test_parse_update_short_and_long_keys():
    assert parse_update("heading=320,depth=6,thrust=60") == {
        "heading_deg": 320.0, "depth_m": 6.0, "thrust_pct": 60.0}
    assert parse_update(" heading_deg = 12.5 ") == {"heading_deg": 12.5}
    assert parse_update("thrust_pct=0,depth_m=0") == {"thrust_pct": 0.0, "depth_m": 0.0}
    assert parse_update("speed=1.5") == parse_update("speed_mps=1.5") == {"speed_mps": 1.5}


@pytest.mark.parametrize("text, match", [
    ("", r"empty; expected key=value"),
    ("heading", r"'heading': expected key=value"),
    ("colour=2", r"unknown key 'colour'; valid keys: heading, depth, thrust, speed"),
    ("speed=9", r"speed_mps: 9.0 is out of range \[0.0, 5.0\] m/s"),
    ("thrust=50,speed=1.5", r"give thrust \(%\) or speed \(m/s\), not both"),
    ("heading=abc", r"heading_deg: expected a number, got str 'abc'"),
    ("heading=400", r"heading_deg: 400.0 is out of range \[0.0, 360.0\] deg"),
    ("thrust=-5", r"thrust_pct: -5.0 is out of range \[0.0, 100.0\] %"),
    ("depth=nan", r"depth_m: expected a finite number"),
    ("depth=6,depth_m=7", r"'depth_m' given twice"),
    ("depth=60", r"60 m is beyond the helm's max_depth_m 50"),
])
def test_parse_update_rejects_like_a_mission_file(text, match):
    with pytest.raises(ConfigError, match=match):
        parse_update(text, max_depth_m=50.0)


def test_update_changes_the_leg_in_progress_and_is_marked():
    app, com = make_app(HelmApp, plan=PLAN)
    app.step(0.0, NAV)
    assert com.last("DESIRED_HEADING") == 280.0
    n = len(com.posts)
    app.step(5.0, [*nav(5.0), msg("HELM_UPDATE", "heading=320,thrust=60", 4.9, "poke")])
    assert com.last("DESIRED_HEADING") == 320.0 and com.last("DESIRED_THRUST") == 60.0
    assert com.last("DESIRED_DEPTH") == 4.0  # not given: unchanged
    assert com.last("HELM_LEG") == ("index=1,leg=hold,heading_deg=320.0,depth_m=4.0,"
                                    "thrust_pct=60.0,update=1")
    assert "HELM_LEG" in com.names_since(n)
    cast = app.appcast()
    assert cast["updates"] == {"accepted": 1, "rejected": 0, "last": "heading=320,thrust=60"}
    assert cast["goals"]["heading_deg"] == 320.0
    # the next leg sets only depth: the updated heading and thrust carry on, as a leg's would
    app.step(20.0, nav(20.0))
    assert com.last("DESIRED_DEPTH") == 5.0 and com.last("DESIRED_HEADING") == 320.0
    assert com.last("DESIRED_THRUST") == 60.0


def test_speed_update_drives_the_speed_loop_and_a_thrust_takes_over_again():
    """MOOS-IvP's ``speed=``: with a speed loop the goal goes to DESIRED_SPEED and the loop is
    enabled; a later thrust replaces it (one drive at a time)."""
    app, com = make_app(HelmApp, plan=PLAN, speed_app="speed")
    app.step(0.0, NAV)
    assert com.last("SPEED_CONTROL") == "false" and com.last("DESIRED_THRUST") == 58.0
    app.step(5.0, [*nav(5.0), msg("HELM_UPDATE", "speed=1.6", 4.9, "poke")])
    assert com.last("DESIRED_SPEED") == 1.6 and com.last("SPEED_CONTROL") == "true"
    assert com.last("HELM_LEG") == ("index=1,leg=hold,heading_deg=280.0,depth_m=4.0,"
                                    "thrust_pct=None,speed_mps=1.6,update=1")
    assert app.appcast()["goals"]["speed_mps"] == 1.6
    app.step(6.0, [*nav(6.0), msg("HELM_UPDATE", "thrust=40", 5.9, "poke")])
    assert com.last("DESIRED_THRUST") == 40.0 and com.last("SPEED_CONTROL") == "false"
    assert "speed_mps" not in app.appcast()["goals"]


def test_speed_update_without_a_speed_loop_is_refused():
    app, com = make_app(HelmApp, plan=PLAN)
    app.step(0.0, NAV)
    app.step(1.0, [*nav(1.0), msg("HELM_UPDATE", "speed=1.5", 0.9, "poke")])
    warn = app.appcast()["run_warnings"]["HELM_UPDATE"]
    assert "needs a speed loop" in warn and "add `speed: {}` to apps" in warn
    assert com.last("DESIRED_THRUST") == 58.0 and "DESIRED_SPEED" not in com.names_since(0)


def test_bad_update_changes_nothing_and_warns_until_a_good_one():
    app, com = make_app(HelmApp, plan=PLAN)
    app.step(0.0, NAV)
    n = len(com.posts)
    app.step(1.0, [*nav(1.0), msg("HELM_UPDATE", "heading=abc,depth=6", 0.9, "poke")])
    assert com.last("DESIRED_HEADING") == 280.0 and com.last("DESIRED_DEPTH") == 4.0
    assert "HELM_LEG" not in com.names_since(n)
    warn = app.appcast()["run_warnings"]["HELM_UPDATE"]
    assert "heading_deg: expected a number" in warn and warn.endswith("nothing changed")
    assert app.appcast()["updates"]["rejected"] == 1
    app.step(2.0, [*nav(2.0), msg("HELM_UPDATE", "depth=6", 1.9, "poke")])
    assert com.last("DESIRED_DEPTH") == 6.0
    assert "HELM_UPDATE" not in app.appcast()["run_warnings"]
    # APPCAST is JSON text on the bus
    assert json.loads(com.last("APPCAST"))["updates"]["accepted"] == 1


def test_update_before_the_first_leg_and_after_the_end_is_refused():
    app, com = make_app(HelmApp, plan=PLAN[:1])
    app.step(0.0, [msg("HELM_UPDATE", "heading=10", 0.0, "poke")])  # no navigation yet
    assert "no leg has started yet" in app.appcast()["run_warnings"]["HELM_UPDATE"]
    app.step(0.1, NAV)
    app.step(25.0, nav(25.0))
    assert com.last("MISSION_DONE") == "true"
    app.step(25.2, [*nav(25.2), msg("HELM_UPDATE", "heading=10", 25.1)])
    assert "the mission is over" in app.appcast()["run_warnings"]["HELM_UPDATE"]
    assert com.last("DESIRED_HEADING") == 280.0


def test_until_settled_starts_over_on_new_goals():
    seq = Sequencer(parse_plan([{"leg": "hold", "heading_deg": 280, "depth_m": 4,
                                 "until": "settled", "settle_s": 2, "timeout_s": 100}]))
    from apps.helm.update import apply_update

    nav = {"NAV_DEPTH": 4.0, "NAV_HEADING": 280.0}
    seq.update(0.0, nav)
    seq.update(1.5, nav)
    apply_update(seq, {"heading_deg": 300.0})
    assert not seq.update(2.5, nav).done  # on the old goal but off the new one
    nav["NAV_HEADING"] = 300.0
    seq.update(3.0, nav)
    assert not seq.update(4.9, nav).done
    assert seq.update(5.0, nav).done


def test_hold_until_forever():
    seq = Sequencer(parse_plan([{"leg": "hold", "heading_deg": 90, "until": "forever"}]))
    for t in (0.0, 1e3, 1e7):
        cmd = seq.update(t, {"NAV_DEPTH": 4.0})
        assert not cmd.done and cmd.heading_deg == 90 and cmd.heading_control
    with pytest.raises(ConfigError, match=r"until: forever runs until the mission is stopped"):
        parse_plan([{"leg": "hold", "until": "forever", "duration_s": 5}])
    with pytest.raises(ConfigError, match=r"'sometimes' is not one of time, settled, forever"):
        parse_plan([{"leg": "hold", "until": "sometimes"}])


def test_launch_summary_cuts_the_leg_at_an_update(tmp_path):
    from apps.launch.summary import format_summary, leg_summary
    from bus.logs import load_log
    from bus.logs.alog.write import AlogWriter

    path = tmp_path / "run.alog"
    w = AlogWriter(path, logstart=1000.0)
    rows = [("HELM_LEG", 0.0, "index=1,leg=hold,heading_deg=280.0,depth_m=4.0,thrust_pct=58.0",
             "helm", None), ("HEADING_CONTROL", 0.0, "true", "helm", None)]
    for k in range(1000):  # 280° until t = 50 s, then 321°: one degree off the new goal
        t = 0.1 * k
        rows.append(("NAV_HEADING", t, 280.0 if t < 50.0 else 321.0, "sim", None))
    rows.append(("HELM_LEG", 50.0, "index=1,leg=hold,heading_deg=320.0,depth_m=4.0,"
                 "thrust_pct=58.0,update=1", "helm", None))
    rows.append(("MISSION_DONE", 99.95, "true", "helm", None))
    w.write_many(sorted(rows, key=lambda r: r[1]))
    w.close()
    out = leg_summary(load_log(path), settle_s=10.0)
    assert [(r["index"], r.get("update")) for r in out] == [(1, None), (1, 1)]
    assert out[0]["heading_deg"]["max"] == pytest.approx(0.0, abs=1e-9)
    assert out[1]["heading_deg"]["rms"] == pytest.approx(1.0, abs=1e-9)
    assert " 1 hold (upd 1)       50.0    100.0" in format_summary(out)
