"""At the MOOS border: units of routes, one writer per actuator, speed support, geodesy."""

from __future__ import annotations

import numpy as np
import pytest

from apps.launch.mission import MissionError, load_mission
from apps.moosbridge.app import MoosBridgeApp, MoosBridgeConfig
from apps.moosbridge.geodesy import DEFAULT_ORIGIN, Geodesy, utm_zone
from bus.config import from_mapping


def bridge_config(**kw):
    cfg = from_mapping(MoosBridgeConfig, kw, "test")
    MoosBridgeApp.check_config(cfg)
    return cfg


@pytest.mark.parametrize("route, side, names", [
    ("DESIRED_SPEED->DESIRED_THRUST", "from_moos", "DESIRED_SPEED (m/s) and DESIRED_THRUST (%)"),
    ("NAV_HEADING->NAV_YAW", "to_moos", "NAV_HEADING (deg) and NAV_YAW (rad)"),
    ("NAV_*->NAV_YA*", "to_moos", "NAV_W (m/s) and NAV_YAW (rad)"),
])
def test_a_route_between_units_is_refused_naming_it(route, side, names):
    with pytest.raises(ValueError, match=rf"{side}: route '{route.replace('*', '[*]')}' joins "
                                         rf"{names.replace('(', '[(]').replace(')', '[)]')}"):
        bridge_config(**{side: [route]})


def test_routes_of_one_unit_pass():
    bridge_config(from_moos=["DESIRED_SPEED", "DESIRED_HEADING->DESIRED_HEADING"],
                  to_moos=["NAV_*", "NAV_DEPTH->NAV_ALTITUDE"])  # m and m: passes


def test_mission_refuses_the_unit_crossing_route_before_any_process():
    with pytest.raises(MissionError, match=r"apps.moosbridge: from_moos: route "
                                           r"'DESIRED_SPEED->DESIRED_THRUST' joins"):
        load_mission("moos_heading_change",
                     ["apps.moosbridge.from_moos=[DESIRED_HEADING, DESIRED_DEPTH, "
                      "DESIRED_SPEED->DESIRED_THRUST]"])


def test_the_mission_tells_the_bridge_who_writes_what():
    m = load_mission("moos_heading_change", ["apps.moosbridge.from_moos=[DESIRED_*]"])
    bridge = next(a for a in m.apps if a.kind == "moosbridge").config
    owners = bridge.owners()
    assert owners["DESIRED_RUDDER"] == "heading, helm"
    assert owners["DESIRED_ELEVATOR"] == "pitch, helm"
    # the external leg leaves its goals to the outside: the helm does not own them
    assert not {"DESIRED_HEADING", "DESIRED_DEPTH", "DESIRED_THRUST"} & set(owners)
    m = load_mission("moos_heading_change", ["apps.moosbridge.moos_owns=[DESIRED_RUDDER]"])
    bridge = next(a for a in m.apps if a.kind == "moosbridge").config
    assert "DESIRED_RUDDER" not in bridge.owners()


def test_speed_needs_a_speed_loop():
    with pytest.raises(MissionError, match=r"DESIRED_SPEED \(m/s\) is imported, but no app "
                                           r"here turns a speed into thrust: add `speed: \{\}`"):
        load_mission("moos_heading_change",
                     ["apps.moosbridge.from_moos=[DESIRED_HEADING, DESIRED_DEPTH, "
                      "DESIRED_SPEED]"])
    with pytest.raises(MissionError, match=r"plan\[0\]: speed_mps needs a speed loop"):
        load_mission("heading_change", ["apps.helm.plan.0.speed_mps=1.2",
                                        "apps.helm.plan.0.thrust_pct=null"])
    m = load_mission("heading_change", ["apps.helm.plan.0.speed_mps=1.2",
                                        "apps.helm.plan.0.thrust_pct=null", "apps.speed={}"])
    helm = next(a for a in m.apps if a.kind == "helm").config
    assert helm.speed_app == "speed"
    # a speed app owns DESIRED_THRUST: the bridge would not import MOOS's
    m = load_mission("moos_heading_change", ["apps.speed={}"])
    assert next(a for a in m.apps if a.kind == "moosbridge").config.owners()[
        "DESIRED_THRUST"] == "speed"


def test_geodesy_is_utm_about_the_origin():
    g = Geodesy(*DEFAULT_ORIGIN)
    assert g.zone == 19
    np.testing.assert_allclose(g.to_lat_long(0.0, 0.0), DEFAULT_ORIGIN, atol=1e-9)
    rng = np.random.default_rng(27)
    for x, y in rng.uniform(-5000, 5000, (20, 2)):
        np.testing.assert_allclose(g.to_local(*g.to_lat_long(x, y)), (x, y), atol=1e-6)
    lat, lon = g.to_lat_long(0.0, 1000.0)  # 1 km north: about 1/111.1 of a degree
    np.testing.assert_allclose(lat - DEFAULT_ORIGIN[0], 1000.0 / 111_080.0, rtol=3e-3)
    # CMOOSGeodesy::LLtoUTM's zone rules (Norway, Svalbard), and the southern hemisphere
    assert (utm_zone(60.0, 5.0), utm_zone(78.0, 10.0), utm_zone(0.0, -179.9)) == (32, 33, 1)
    south = Geodesy(-33.9, 18.4)
    np.testing.assert_allclose(south.to_lat_long(0.0, 0.0), (-33.9, 18.4), atol=1e-9)


def test_alog_starts_at_logstart_in_moos_time(tmp_path):
    from fakebus import FakeCommunity

    from apps.logger.app import LoggerApp
    from bus.logs import load_log
    from bus.wire import Message

    cfg = from_mapping(LoggerApp.Config, {"out_dir": str(tmp_path), "stem": "w", "rrd": False},
                       "test")
    com = FakeCommunity()
    com.frame_mode = True  # the logger's clock is its tick
    app = LoggerApp(cfg, com)
    app.time_origin, app.warp = 1_700_000_000.25, 5.0
    app.on_start_up()
    app.t = 2.0
    early = Message("DESIRED_THRUST", 40.0, "D", -25.9, "moosbridge", "pMarinePIDV22")
    late = Message("NAV_DEPTH", 4.0, "D", 1.5, "sim")
    app.on_new_mail([early, late])
    app.after_tick()
    app.on_shutdown()
    log = load_log(tmp_path / "w.alog")
    # pLogger: LOGSTART is MOOS time (epoch x warp); it prints 12 significant digits
    np.testing.assert_allclose(log.logstart, 1_700_000_000.25 * 5.0, atol=0.01)
    thrust = log["DESIRED_THRUST"]
    assert list(thrust.times) == [2.0]  # when it reached the logger, not before LOGSTART
    assert list(thrust.sources) == ["moosbridge:pMarinePIDV22;t=-25.900"]
    assert list(log["NAV_DEPTH"].times) == [1.5]
    assert app.status()["before_t0"] == 1


def test_a_secure_bridge_may_write_the_goals_it_imports_and_nothing_more():
    from apps.launch.crosscheck import steering_writers

    m = load_mission("moos_heading_change", ["security.enabled=true"])
    w = steering_writers(m.apps)
    assert w["DESIRED_HEADING"] == w["DESIRED_DEPTH"] == ("helm", "moosbridge")
    assert w["DESIRED_THRUST"] == ("helm", "moosbridge")
    assert w["DESIRED_RUDDER"] == ("heading", "helm") and w["DESIRED_SPEED"] == ("helm",)
    # DESIRED_* from MOOS: still only the goals; the fins stay the controllers'
    m = load_mission("moos_heading_change", ["apps.moosbridge.from_moos=[DESIRED_*]",
                                             "apps.speed={}"])
    w = steering_writers(m.apps)
    assert w["DESIRED_SPEED"] == ("helm", "moosbridge")
    assert w["DESIRED_THRUST"] == ("helm", "speed")  # the speed loop owns it
    assert "moosbridge" not in w["DESIRED_RUDDER"] + w["DESIRED_ELEVATOR"] + w["DESIRED_PITCH"]


def test_launch_refuses_a_unit_crossing_route_before_starting_anything(tmp_path):
    import subprocess
    import sys

    from conftest import ROOT

    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "apps.cli", "launch", "moos_heading_change",
                        "--out", str(out), "-D", "apps.moosbridge.from_moos=[DESIRED_HEADING, "
                        "DESIRED_DEPTH, DESIRED_SPEED->DESIRED_THRUST]"],
                       capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert ("route 'DESIRED_SPEED->DESIRED_THRUST' joins DESIRED_SPEED (m/s) and "
            "DESIRED_THRUST (%)") in r.stderr
    assert not out.exists()  # refused before any process


def test_lat_long_feed_projects_pairs_from_many_threads():
    import threading

    from conftest import wait_for

    from apps.moosbridge.geodesy import LatLongFeed

    got = []
    feed = LatLongFeed(*DEFAULT_ORIGIN, lambda lat, lon, t: got.append((lat, lon, t)))

    def writer(k):  # as Zenoh's callback threads: NAV_X and NAV_Y from several at once
        for i in range(300):
            feed.put("NAV_X" if (i + k) % 2 else "NAV_Y", 100.0, float(i))

    threads = [threading.Thread(target=writer, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    feed.put("NAV_X", 0.0, 1000.0)
    feed.put("NAV_Y", 1000.0, 1000.0)
    wait_for(lambda: got and got[-1][2] == 1000.0, 10)
    feed.close()
    np.testing.assert_allclose(got[-1][:2], Geodesy(*DEFAULT_ORIGIN).to_lat_long(0.0, 1000.0))
    assert all(np.isfinite(g[:2]).all() for g in got)
