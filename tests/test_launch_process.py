"""``auv launch`` with every app a real process: a short rudder-step mission end to end."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from bus.logs import load_log

pytestmark = [pytest.mark.process, pytest.mark.slow]

SHORT = ("apps.helm.plan=[{leg: hold, heading_deg: 280, depth_m: 4, thrust_pct: 58, "
         "duration_s: 15}, {leg: rudder_step, rudder_deg: -10, duration_s: 10}, "
         "{leg: hold, duration_s: 6}]")


def launch(tmp_path, tag, *extra, timeout=180):
    out = tmp_path / tag
    r = subprocess.run([sys.executable, "-m", "apps.cli", "launch", "rudder_steps", "--out",
                        str(out), "--quiet", "--json", "-D", SHORT, *extra],
                       capture_output=True, text=True, cwd=ROOT, timeout=timeout)
    return r, out


@pytest.fixture(scope="module")
def lockstep_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("launch")
    r, out = launch(tmp, "a", "--lockstep", "--seed", "7")
    return r, out


def test_mission_completes_and_leaves_logs(lockstep_run):
    r, out = lockstep_run
    assert r.returncode == 0, r.stderr + r.stdout
    summary = json.loads(r.stdout)
    assert summary["ended"] == "true" and summary["ok"] and summary["failures"] == []
    assert set(summary["exit_codes"].values()) == {0}
    assert [leg["leg"] for leg in summary["legs"]] == ["hold", "rudder_step", "hold"]
    for f in ("rudder_steps.alog", "rudder_steps.rrd", "summary.json", "mission.json"):
        assert (out / f).stat().st_size > 0


def test_rudder_step_held_for_its_full_time_open_loop(lockstep_run):
    _, out = lockstep_run
    log = load_log(out / "rudder_steps.alog")
    steps = log["SYSID_STEP"]
    t0, t1 = float(steps.times[0]), float(steps.times[1])
    assert str(steps.values[0]).startswith("event=start,plane=yaw,index=1,deflection_deg=-10")
    assert str(steps.values[1]) == "event=end,plane=yaw,index=1"
    np.testing.assert_allclose(t1 - t0, 10.0, atol=0.21)  # helm at 5 Hz
    rud = log["DESIRED_RUDDER"]
    inside = (rud.times > t0 + 1e-6) & (rud.times < t1)  # at t0 the loop posts its last value
    assert set(rud.values[inside].tolist()) == {-10.0}
    assert set(rud.sources[inside].tolist()) == {"helm"}  # the heading loop posted nothing

    def flag(name, t):
        s = log[name]
        return str(s.values[np.searchsorted(s.times, t, side="right") - 1])

    for t in np.arange(t0 + 0.1, t1, 1.0):
        assert (flag("HEADING_CONTROL", t), flag("DEPTH_CONTROL", t),
                flag("PITCH_CONTROL", t)) == ("false", "true", "true")
    # the rudder turned the vehicle: negative rudder lowers the heading (caribou §1)
    h = log["NAV_HEADING"]
    assert h.values[np.searchsorted(h.times, t1)] < h.values[np.searchsorted(h.times, t0)] - 20


def test_same_seed_gives_identical_logs(lockstep_run, tmp_path):
    _, out_a = lockstep_run
    r, out_b = launch(tmp_path, "b", "--lockstep", "--seed", "7")
    assert r.returncode == 0

    def body(p, d):
        return [ln.replace(str(d), "RUN") for ln in p.read_text().splitlines()
                if not ln.startswith("%%")]

    a = body(out_a / "rudder_steps.alog", out_a)
    b = body(out_b / "rudder_steps.alog", out_b)
    assert len(a) > 3000 and a == b


def test_real_time_with_warp(tmp_path):
    plan = ("apps.helm.plan=[{leg: hold, heading_deg: 280, depth_m: 4, thrust_pct: 58, "
            "duration_s: 20}]")
    r, out = launch(tmp_path, "w", "--warp", "10", "-D", plan)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["ended"] == "true"
    # 20 s of mission at ×10 take 2 s of wall time from time 0 (the launcher sets time 0 once
    # every app has started up, however long that takes on a busy machine: not counted here)
    assert 2.0 <= s["run_wall_time_s"] < 12.0
    log = load_log(out / "rudder_steps.alog")
    depth = log["NAV_DEPTH"].times
    assert depth[0] < 0.5 and depth[-1] > 19.0  # the simulator was up from time 0 to the end


def test_alog_and_rrd_agree_sample_for_sample(lockstep_run):
    from bus.logs.rrd.layout import has_footer

    _, out = lockstep_run
    alog = load_log(out / "rudder_steps.alog")
    rrd = load_log(out / "rudder_steps.rrd")
    assert has_footer(out / "rudder_steps.rrd")  # closed cleanly on SIGTERM
    assert set(alog.names()) == set(rrd.names())
    for name in alog.names():
        a, b = alog[name], rrd[name]
        assert len(a) == len(b), name
        np.testing.assert_allclose(a.times, b.times, atol=5e-4, err_msg=name)  # alog: 3 decimals
        if a.numeric:
            np.testing.assert_allclose(a.values, b.values, atol=5e-6, err_msg=name)  # 5 decimals
        else:
            assert [str(v).strip() for v in a.values] == [str(v).strip() for v in b.values]
        assert list(a.sources) == list(b.sources), name


def test_logger_sigkilled_mid_mission_leaves_whole_lines_and_a_readable_rrd(tmp_path):
    import os
    import re
    import signal
    import time

    out = tmp_path / "k"
    plan = ("apps.helm.plan=[{leg: hold, heading_deg: 280, depth_m: 4, thrust_pct: 58, "
            "duration_s: 900}]")  # ends at the logger's death: 90 s of wall time at most
    p = subprocess.Popen([sys.executable, "-m", "apps.cli", "launch", "rudder_steps", "--out",
                          str(out), "--quiet", "--json", "-D", plan, "--warp", "10"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    alog = out / "rudder_steps.alog"
    deadline = time.monotonic() + 90  # 40 s of mission: several .rrd sends (rrd_flush_s)
    while time.monotonic() < deadline and (not alog.exists()
                                           or alog.read_text().count("NAV_DEPTH") < 400):
        time.sleep(0.05)
    assert p.poll() is None, "the mission ended before the logger had logged 40 s of it"
    pid = json.loads((out / "pids.json").read_text())["logger"]
    os.kill(pid, signal.SIGKILL)
    stdout, _ = p.communicate(timeout=120)
    summary = json.loads(stdout)
    assert p.returncode == 1 and any(f.startswith("logger exited with status -9")
                                     for f in summary["failures"])
    text = alog.read_text()
    assert text.endswith("\n")
    line = re.compile(r"\d+\.\d{3} +\S+ +\S+ .*")
    body = [ln for ln in text.splitlines() if not ln.startswith("%%")]
    assert len(body) > 300 and all(line.fullmatch(ln) for ln in body)
    rrd = out / "rudder_steps.rrd"
    log = load_log(rrd)  # reads without a footer
    assert len(log["NAV_DEPTH"]) > 10
    rerun = str(Path(sys.executable).parent / "rerun")
    fixed = tmp_path / "fixed.rrd"
    with open(fixed, "wb") as f:
        assert subprocess.run([rerun, "rrd", "optimize", str(rrd)], stdout=f,
                              timeout=120).returncode == 0
    assert subprocess.run([rerun, "rrd", "verify", str(fixed)], capture_output=True,
                          timeout=120).returncode == 0


def test_the_logs_hold_every_message_every_app_posted(lockstep_run):
    import re

    _, out = lockstep_run
    log = load_log(out / "rudder_steps.alog")
    logged: dict[str, int] = {}
    for name in log.names():
        for src in log[name].sources.tolist():
            logged[src] = logged.get(src, 0) + 1
    for app in ("sim", "helm", "heading", "pitch", "depth"):
        text = (out / f"{app}.log").read_text()
        posted = int(re.search(rf"{app}: stopped at .* posted (\d+),", text).group(1))
        assert logged[app] == posted, app
