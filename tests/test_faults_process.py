"""Process faults (issue 8): SIGKILL or SIGSTOP an app mid-mission; restart on failure."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import ROOT

from bus.logs import load_log

pytestmark = [pytest.mark.process, pytest.mark.slow]

PLAN = ("apps.helm.plan=[{leg: hold, heading_deg: 280, depth_m: 4, thrust_pct: 58, "
        "duration_s: 40}]")


def start(tmp_path, tag, *extra):
    out = tmp_path / tag
    p = subprocess.Popen([sys.executable, "-m", "apps.cli", "launch", "rudder_steps", "--out",
                          str(out), "--quiet", "--json", "-D", PLAN, "--warp", "5", *extra],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    return p, out


def wait_mission_time(out, t_min, timeout=60):
    alog = out / "rudder_steps.alog"
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if alog.exists():
            lines = [ln for ln in alog.read_text().splitlines()[-5:] if not ln.startswith("%")]
            if lines and float(lines[-1].split()[0]) >= t_min:
                return
        time.sleep(0.05)
    raise AssertionError("mission did not reach its time")


def finish(p):
    out, err = p.communicate(timeout=120)
    return json.loads(out), err


def at(log, name, value):
    s = log[name]
    return [float(t) for t, v in zip(s.times, s.values, strict=True) if str(v) == value]


@pytest.mark.parametrize("victim", ["sim", "heading", "pitch", "depth"])
def test_sigkill_of_an_app_brings_an_all_stop_within_1s(tmp_path, victim):
    p, out = start(tmp_path, victim)
    wait_mission_time(out, 8.0)
    pid = json.loads((out / "pids.json").read_text())[victim]
    os.kill(pid, signal.SIGKILL)
    t_kill = time.monotonic()
    summary, _ = finish(p)
    assert p.returncode == 1
    assert any(f.startswith(f"{victim} exited with status -9") for f in summary["failures"])
    log = load_log(out / "rudder_steps.alog")
    stops = at(log, "HELM_ALLSTOP", f"app lost: {victim}")
    assert stops, log["HELM_ALLSTOP"].values if "HELM_ALLSTOP" in log else "no all-stop"
    # the victim's last post vs the helm's reaction, in mission time (warp 5: 1 s = 0.2 s wall)
    last = max(float(s.times[-1]) for n in log.names() if len(s := log[n])
               and victim in set(s.sources.tolist()))
    assert stops[0] - last < 1.0 * 5
    thrust = log["DESIRED_THRUST"]
    after = thrust.times > stops[0]
    assert after.any() and np.all(thrust.values[after] == 0.0)
    assert time.monotonic() - t_kill < 30


def test_sigstop_is_seen_within_the_lease(tmp_path):
    p, out = start(tmp_path, "stop")
    wait_mission_time(out, 8.0)
    pid = json.loads((out / "pids.json").read_text())["pitch"]
    os.kill(pid, signal.SIGSTOP)
    try:
        summary, _ = finish(p)
    finally:
        with contextlib.suppress(ProcessLookupError):  # the launcher ended it already
            os.kill(pid, signal.SIGCONT)
    assert p.returncode == 1
    assert any("pitch lost: no liveliness" in f for f in summary["failures"])
    log = load_log(out / "rudder_steps.alog")
    stops = at(log, "HELM_ALLSTOP", "app lost: pitch")
    el = log["DESIRED_ELEVATOR"]
    last_pitch = float(el.times[el.sources == "pitch"][-1])
    assert stops and 0.0 < stops[0] - last_pitch < 3.0 * 5  # 2 s lease + a tick, ×5 warp


def test_restart_on_failure_brings_the_app_back_and_the_mission_finishes(tmp_path):
    p, out = start(tmp_path, "restart", "-D", "apps.heading.restart=on-failure")
    wait_mission_time(out, 8.0)
    pid = json.loads((out / "pids.json").read_text())["heading"]
    os.kill(pid, signal.SIGKILL)
    summary, _ = finish(p)
    assert p.returncode == 0, summary
    assert summary["ended"] == "true" and summary["restarts"] == {"heading": 1}
    log = load_log(out / "rudder_steps.alog")
    assert at(log, "HELM_ALLSTOP", "app lost: heading")
    cleared = at(log, "HELM_ALLSTOP", "cleared")
    assert cleared and cleared[-1] > at(log, "HELM_ALLSTOP", "app lost: heading")[0]
    rud = log["DESIRED_RUDDER"]
    assert rud.times[(rud.sources == "heading")][-1] > cleared[-1]  # posting again


def test_killing_the_first_started_process_leaves_the_others_talking(tmp_path):
    """The launcher started first and holds the rendezvous port; the apps' mesh outlives it."""
    p, out = start(tmp_path, "first", "-D", "apps.helm.plan.0.duration_s=600")
    wait_mission_time(out, 8.0)
    pids = json.loads((out / "pids.json").read_text())
    p.send_signal(signal.SIGKILL)
    p.wait(10)
    t_kill_log = None
    try:
        alog = out / "rudder_steps.alog"
        t_kill_log = float([ln for ln in alog.read_text().splitlines()
                            if not ln.startswith("%")][-1].split()[0])
        # every app keeps posting and the logger keeps recording: wait (a busy machine may
        # take long) until each has 10 s of mission time after the kill in the log
        wanted = (("NAV_DEPTH", "sim"), ("DESIRED_RUDDER", "heading"),
                  ("DESIRED_PITCH", "depth"), ("DESIRED_THRUST", "helm"))
        deadline = time.monotonic() + 90
        while True:
            log = load_log(alog)  # a half-written last line is left out, not an error
            last = {(n, src): float(log[n].times[log[n].sources == src][-1])
                    if n in log and (log[n].sources == src).any() else -1.0
                    for n, src in wanted}
            behind = [k for k, t in last.items() if t <= t_kill_log + 10.0]
            if not behind or time.monotonic() > deadline:
                break
            time.sleep(0.5)
        assert not behind, (t_kill_log, last)
    finally:
        for pid in pids.values():
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGTERM)
        time.sleep(1.0)
        for pid in pids.values():
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)


def test_sigkill_of_the_helm_makes_the_simulator_fail_safe(tmp_path):
    p, out = start(tmp_path, "helm")
    wait_mission_time(out, 8.0)
    os.kill(json.loads((out / "pids.json").read_text())["helm"], signal.SIGKILL)
    summary, _ = finish(p)
    assert p.returncode == 1
    assert any(f.startswith("helm exited with status -9") for f in summary["failures"])
    log = load_log(out / "rudder_steps.alog")
    last_helm = float(log["DESIRED_THRUST"].times[-1])
    safe = at(log, "SIM_FAILSAFE", "stale commands set to 0: DESIRED_THRUST")
    assert safe and 2.5 < safe[0] - last_helm < 3.5  # command_timeout_s = 3
    thr = log["ACTUAL_THRUST"]
    assert np.all(thr.values[thr.times > safe[0]] == 0.0)
