"""The real MOOS-IvP apps fly the Caribou through the bridge (docs/moos/caribou.moos, .bhv).

pHelmIvP (BHV_ConstantDepth, BHV_ConstantHeading, BHV_ConstantSpeed) posts DESIRED_DEPTH,
DESIRED_HEADING and DESIRED_SPEED; with no MOOS-side controller the Caribou's own loops (and
its speed loop) meet the goals. pNodeReporter's NODE_REPORT_LOCAL carries LAT/LON (from the
bridge's NAV_LAT/NAV_LONG), alogscan reads our .alog with `auv log info`'s counts, and
pLogger's log of the same run lines up with ours by LOGSTART. Then the faults of issue 27:
the helm alone with no speed support, and a second writer of the fins (pMarinePIDV22).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from moosivp import MoosIvp

from apps.moosbridge.geodesy import Geodesy
from bus.logs import load_log

pytestmark = [pytest.mark.moosivp, pytest.mark.process, pytest.mark.slow]
WARP = 5.0
GOALS = {"heading": 300.0, "depth": 5.0, "speed": 1.5}  # docs/moos/caribou.bhv
DURATION_S = 160.0  # mission seconds of the external leg (32 s of wall time at warp 5)
SETTLED_S = 30.0    # its last seconds, where the goals are checked
STALE_S = 8.0       # 1.6 s of wall time at warp 5 (tests/test_moos_mission_process.py)
STALE_KEYS = ("apps.helm.plan.0.stale_s", "apps.helm.nav_stale_s", "apps.heading.stale_s",
              "apps.pitch.stale_s", "apps.depth.stale_s", "apps.speed.stale_s",
              "apps.sim.command_timeout_s")
ANSI = re.compile(r"\x1b\[[0-9;]*m")


@pytest.fixture
def moos(moosivp_bin, tmp_path):
    made: list[MoosIvp] = []

    def make(*apps, extra: str = "", bhv: str | None = None) -> MoosIvp:
        m = MoosIvp(moosivp_bin, tmp_path, WARP, extra, bhv).start(*apps)
        made.append(m)
        return m

    yield make
    for m in made:
        m.stop()


def launch(mission: str, moos: MoosIvp, out: Path, *overrides: str,
           duration: float = DURATION_S) -> tuple[int, dict]:
    r = subprocess.run([sys.executable, "-m", "apps.cli", "launch", mission, "--warp",
                        f"{WARP:g}", "--out", str(out), "--json", "--quiet",
                        "-D", f"apps.moosbridge.server=127.0.0.1:{moos.db.port}",
                        "-D", f"apps.helm.plan.0.duration_s={duration}",
                        *[a for k in STALE_KEYS for a in ("-D", f"{k}={STALE_S}")],
                        *[a for o in overrides for a in ("-D", o)]],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    try:
        return r.returncode, json.loads(r.stdout)
    except json.JSONDecodeError:
        pytest.fail(f"launch printed no summary ({r.returncode}): {r.stdout[-2000:]}"
                    f"{r.stderr[-2000:]}")


def report(text: str) -> dict[str, str]:
    return dict(p.split("=", 1) for p in text.split(",") if "=" in p)


def window(s, t0, t1):
    m = (s.times >= t0) & (s.times <= t1)
    return s.times[m], s.values[m]


#: A second pNodeReporter that computes LAT/LON itself from X/Y with MOOSGeodesy (crossfill
#: policy "local"), to check the bridge's projection against MOOS-IvP's own.
GEO_REPORTER = """
ProcessConfig = pNodeReporterGeo
{
  AppTick = 4
  platform_type = UUV
  crossfill_policy = local
  node_report_output = NODE_REPORT_GEO
}
"""


def test_phelmivp_flies_the_caribou_with_our_speed_loop(moos, tmp_path):
    m = moos("pHelmIvP", "pNodeReporter", ("pNodeReporter", "pNodeReporterGeo"), "pLogger",
             extra=GEO_REPORTER)
    out = tmp_path / "run"
    code, summary = launch("moos_ivp_helm", m, out,
                           "apps.moosbridge.from_moos=[DESIRED_HEADING, DESIRED_DEPTH, "
                           "DESIRED_SPEED, NODE_REPORT_LOCAL, NODE_REPORT_GEO]")
    assert code == 0 and summary["ok"] and summary["ended"] == "true", summary
    log = load_log(out / "moos_ivp_helm.alog")
    # the goals are pHelmIvP's, the thrust our speed loop's (no MOOS-side controller)
    for name in ("DESIRED_HEADING", "DESIRED_DEPTH", "DESIRED_SPEED"):
        assert set(log[name].sources) == {"moosbridge:pHelmIvP"}, name
    thrust = log["DESIRED_THRUST"]
    assert set(thrust.sources) <= {"speed", "helm"}
    assert (thrust.sources == "speed").sum() > 100
    # the three goals met over the settled window (the 2 deg, 0.1 m, 0.1 m/s)
    t0, t1 = DURATION_S - SETTLED_S, DURATION_S
    _, h = window(log["NAV_HEADING"], t0, t1)
    _, d = window(log["NAV_DEPTH"], t0, t1)
    _, u = window(log["NAV_SPEED"], t0, t1)
    assert min(h.size, d.size, u.size) > 200
    assert np.abs((h - GOALS["heading"] + 180.0) % 360.0 - 180.0).max() < 2.0
    assert np.abs(d - GOALS["depth"]).max() < 0.1
    assert np.abs(u - GOALS["speed"]).max() < 0.1
    # the per-leg summary measures the external leg against the goals that arrived
    leg = summary["legs"][0]
    assert leg["leg"] == "external"
    for key, bound in (("speed_mps", 0.3), ("heading_deg", 10.0), ("depth_m", 0.5)):
        assert 0.0 < leg[key]["rms"] < bound, (key, leg[key])  # from 20 s in: the transient
    # it really moved there: the simulator started at 280 deg and 4 m
    sim = json.loads((out / "mission.json").read_text())["apps"]["sim"]["config"]
    assert (sim["start_heading_deg"], sim["start_depth_m"]) == (280.0, 4.0)

    # pNodeReporter: LAT/LON in NODE_REPORT_LOCAL (the bridge's NAV_LAT/NAV_LONG), at the
    # place MOOSGeodesy itself gives X/Y (the second reporter's own UTM2LatLong); a flat-earth
    # projection would be ~5 m (4e-5 deg) off at 200 m from the origin
    geo = Geodesy(42.358456, -71.087589)
    for var in ("NODE_REPORT_LOCAL", "NODE_REPORT_GEO"):
        reps = [report(v) for v in log[var].values]
        reps = [r for r in reps if "LAT" in r and "X" in r]
        assert len(reps) > 50, var
        xy = np.array([[float(r["X"]), float(r["Y"])] for r in reps])
        ll = np.array([[float(r["LAT"]), float(r["LON"])] for r in reps])
        want = np.array([geo.to_lat_long(x, y) for x, y in xy])
        np.testing.assert_allclose(ll, want, atol=1e-6, err_msg=var)  # 0.1 m
        assert np.ptp(xy, axis=0).max() > 100.0  # ... and they follow the vehicle

    # alogscan reads our .alog with the counts of `auv log info`
    scan = ANSI.sub("", m.tool("alogscan", str(out / "moos_ivp_helm.alog"), "--nocolors"))
    counts = {}
    for line in scan.splitlines():
        f = line.split()
        if len(f) >= 5 and re.fullmatch(r"[\d,]+", f[1]) and f[0] != "-------------":
            counts[f[0]] = int(f[1].replace(",", ""))
    info = json.loads(subprocess.run(
        [sys.executable, "-m", "apps.cli", "log", "info", str(out / "moos_ivp_helm.alog"),
         "--json"], capture_output=True, text=True, cwd=ROOT, timeout=120).stdout)
    ours = {k: v["count"] for k, v in info["variables"].items()}
    assert len(ours) > 30 and counts == ours
    assert not [w for w in info["warnings"] if w["kind"] == "before_start"]

    # pLogger's log of the same run lines up with ours by LOGSTART: our NAV_X, relayed to
    # MOOS with its time, is at the same MOOS time in both
    m.stop()
    plog = load_log(next(tmp_path.glob("CARIBOU_MOOS*/*.alog")))
    ox, px = log["NAV_X"], plog["NAV_X"]
    assert len(px) > 200
    ours_at = dict(zip(np.round(ox.values, 5), ox.times + log.logstart, strict=False))
    diffs = [t + plog.logstart - ours_at[v] for v, t in zip(np.round(px.values, 5), px.times,
                                                           strict=True) if v in ours_at]
    assert len(diffs) > 200
    assert np.abs(diffs).max() < 0.02  # LOGSTART to 10 ms in both, times to 1 ms


def test_the_helm_alone_without_speed_support_is_not_a_success(moos, tmp_path):
    # the community before issue 27: thrust goals only, and pHelmIvP posts none
    m = moos("pHelmIvP")
    out = tmp_path / "run"
    code, summary = launch("moos_heading_change", m, out, duration=60.0)
    assert code != 0 and not summary["ok"], summary
    assert summary["ended"] == ("aborted: leg 1 (external): no DESIRED_SPEED or DESIRED_THRUST "
                                "from outside "
                                "within wait_s 10 s")
    # (pHelmIvP's heading and depth did come: the helm names only the missing drive.) It
    # waited for the goals with no all-stop before: its one warning is the abort. (Read from
    # the helm's own output: the run is 2 s of wall time, and a loaded machine's logger may
    # join later than that.)
    warnings = [ln for ln in (out / "helm.log").read_text().splitlines() if "warning:" in ln]
    assert warnings == [f"helm: warning: {summary['ended'][len('aborted: '):]}"], warnings


def test_a_second_writer_of_the_fins_is_not_imported(moos, tmp_path):
    pid = """
ProcessConfig = pMarinePIDV22
{
  AppTick = 10
  depth_control = true
  active_start  = true
  speed_factor  = 20
  yaw_pid_kp = 0.5
  yaw_pid_kd = 0.0
  yaw_pid_ki = 0.0
  yaw_pid_integral_limit = 0.07
  z_to_pitch_pid_kp = 0.12
  z_to_pitch_pid_kd = 0.0
  z_to_pitch_pid_ki = 0.004
  z_to_pitch_pid_integral_limit = 0.05
  pitch_pid_kp = 0.5
  pitch_pid_kd = 1.0
  pitch_pid_ki = 0.0
  pitch_pid_integral_limit = 0
  maxrudder = 100
  maxthrust = 100
  maxpitch = 15
  maxelevator = 13
}
"""
    m = moos("pHelmIvP", "pMarinePIDV22", extra=pid)
    out = tmp_path / "run"
    code, summary = launch("moos_ivp_helm", m, out, "apps.moosbridge.from_moos=[DESIRED_*]",
                           duration=60.0)
    assert code == 0 and summary["ok"], summary
    log = load_log(out / "moos_ivp_helm.alog")
    for fin, owner in (("DESIRED_RUDDER", "heading"), ("DESIRED_ELEVATOR", "pitch"),
                       ("DESIRED_THRUST", "speed")):
        assert not any(s.startswith("moosbridge") for s in log[fin].sources), fin
        assert owner in set(log[fin].sources)
    text = (out / "moosbridge.log").read_text()
    for fin in ("DESIRED_RUDDER", "DESIRED_ELEVATOR", "DESIRED_THRUST"):
        assert text.count(f"not importing {fin} from MOOS") == 1, fin
    cast = [json.loads(v) for v, s in zip(log["APPCAST"].values, log["APPCAST"].sources,
                                          strict=True) if s == "moosbridge"]
    refused = cast[-1]["refused_owned"]
    assert min(refused.get(f, 0) for f in ("DESIRED_RUDDER", "DESIRED_ELEVATOR",
                                           "DESIRED_THRUST")) > 20
    assert set(log["DESIRED_SPEED"].sources) == {"moosbridge:pHelmIvP"}


WAYPOINTS = [(-80.0, 20.0), (-80.0, -60.0)]  # m east/north of the start (heading 280 deg)
WAYPOINT_BHV = """
initialize DEPLOY = true
initialize MOOS_MANUAL_OVERRIDE = false

Behavior = BHV_ConstantDepth
{
  name      = depth
  pwt       = 100
  condition = DEPLOY = true
  depth     = 5
  duration  = no-time-limit
}

Behavior = BHV_Waypoint
{
  name      = waypt
  pwt       = 100
  condition = DEPLOY = true
  speed     = 1.5
  capture_radius = 5
  slip_radius = 12
  points    = POINTS
}
""".replace("POINTS", ":".join(f"{x:g},{y:g}" for x, y in WAYPOINTS))


def test_a_bhv_waypoint_leg_passes_its_points(moos, tmp_path):
    m = moos("pHelmIvP", bhv=WAYPOINT_BHV)
    out = tmp_path / "run"
    # the second point is passed about 115 s in (82 + 80 m at 1.5 m/s and the turns): 150 s
    code, summary = launch("moos_ivp_helm", m, out, duration=150.0)
    assert code == 0 and summary["ok"], summary
    log = load_log(out / "moos_ivp_helm.alog")
    assert set(log["DESIRED_SPEED"].sources) == {"moosbridge:pHelmIvP"}
    x, y = log["NAV_X"], log["NAV_Y"]
    n = min(len(x), len(y))
    track = np.column_stack([x.values[:n], y.values[:n]])
    passed = []
    for px, py in WAYPOINTS:
        d = np.hypot(track[:, 0] - px, track[:, 1] - py)
        passed.append((float(d.min()), float(x.times[int(np.argmin(d))])))
    assert all(d < 5.0 for d, _ in passed), passed  # within the capture radius
    assert passed[0][1] < passed[1][1]  # in order
