"""Reaching a running mission by its folder: ``auv poke/scope --run DIR``, ``launch --port``,
live goals through ``HELM_UPDATE``, and tools that say so when nobody is there."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, wait_for

from bus.logs import load_log
from bus.netconf import free_port

#: Mission seconds given to the turn from 280° to 320° and its settling (gains B settle within
#: 2° about 50 s after the update at warp 5; the margin is for a loaded machine).
SETTLE_S = 100.0
#: Mission seconds of the straight run's leg: the update, its settling and a 60 s window to
#: judge (the update lands about 7 s in, ~1.5 s of wall time after the first leg; 220 s leaves
#: it 10 s of wall time more on a loaded machine). The mission file's 300 s would only add
#: 16 s of wall time.
DURATION_S = 220.0


def auv(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "apps.cli", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=ROOT)


def test_poke_with_nobody_there_exits_1_with_one_line():
    # --wait 1: nobody comes; the default 10 s would only make the test wait longer
    r = auv("poke", "--community", "nobody", "--port", str(free_port()), "--wait", "1", "X=1")
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "no member of community 'nobody'" in lines[0] and "nothing posted" in lines[0]
    assert "(waited 1 s)" in lines[0]
    assert r.stdout == ""


def test_scope_once_with_nobody_there_says_so():
    port = free_port()
    r = auv("scope", "--community", "nobody", "--port", str(port), "--once", "--wait", "0.5")
    assert r.returncode == 1
    assert f"community 'nobody' on 127.0.0.1 port {port}: no member alive" in r.stderr


def test_run_folder_errors(tmp_path):
    r = auv("poke", "--run", str(tmp_path / "missing"), "X=1")
    assert r.returncode == 2 and "no such folder" in r.stderr
    r = auv("scope", "--run", str(tmp_path), "--once")
    assert r.returncode == 2 and "no mission.json there" in r.stderr
    (tmp_path / "mission.json").write_text(json.dumps({"community": "c", "port": 9}))
    r = auv("poke", "--run", str(tmp_path), "--port", "9400", "X=1")
    assert r.returncode == 2 and "leave out --community, --port" in r.stderr
    (tmp_path / "launch.secure.json").write_text("{}")
    r = auv("poke", "--run", str(tmp_path), "X=1")
    assert r.returncode == 2 and "a secure run" in r.stderr


def test_poke_refuses_text_for_a_declared_double():
    r = auv("poke", "--community", "nobody", "--port", str(free_port()), "DESIRED_HEADING=abc")
    assert r.returncode == 2
    assert "DESIRED_HEADING is a double (deg) in helm's interface" in r.stderr


def test_launch_port_taken_exits_2(tmp_path):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        r = auv("launch", "straight_run", "--port", str(s.getsockname()[1]), "--out",
                str(tmp_path / "run"))
    assert r.returncode == 2 and "cannot listen on 127.0.0.1" in r.stderr
    assert not (tmp_path / "run").exists()


@pytest.mark.process
@pytest.mark.slow
def test_helm_update_steers_a_running_vehicle(tmp_path):
    """Done when (issue 20): during ``auv launch straight_run --warp 5 -D gains=B``,
    ``auv poke --run DIR HELM_UPDATE=heading=320`` turns the vehicle to 320° within 2°."""
    run = tmp_path / "run"
    port = free_port()
    err = open(tmp_path / "launch.err", "w")  # noqa: SIM115
    p = subprocess.Popen([sys.executable, "-m", "apps.cli", "launch", "straight_run", "--warp",
                          "5", "-D", "gains=B", "-D",
                          f"apps.helm.plan.0.duration_s={DURATION_S:g}", "--port", str(port),
                          "--out", str(run)],
                         stdout=subprocess.PIPE, stderr=err, text=True, cwd=ROOT)
    try:
        alog = run / "straight_run.alog"
        # the helm flies its first leg (a HELM_LEG line in the log): poke from then on
        wait_for(lambda: alog.exists() and " HELM_LEG " in alog.read_text(), timeout=180,
                 every=0.5)
        meta = json.loads((run / "mission.json").read_text())
        assert meta["port"] == port
        r = auv("poke", "--run", str(run), "HELM_UPDATE=heading=320")
        assert r.returncode == 0, r.stderr
        assert r.stdout.startswith("HELM_UPDATE = 'heading=320' (string) at t=")
        s = auv("scope", "--run", str(run), "--once", "--wait", "2", "HELM_*")
        assert s.returncode == 0 and "helm" in s.stderr and "alive" in s.stderr
        out, _ = p.communicate(timeout=600)
    finally:
        if p.poll() is None:
            p.terminate()
            p.wait(30)
        err.close()
    launch_err = (tmp_path / "launch.err").read_text()
    assert p.returncode == 0, launch_err + out
    assert out.startswith("mission straight_run finished: ")
    assert f"on port {port}" in launch_err.splitlines()[0]
    log = load_log(alog)
    t_up = float(log["HELM_UPDATE"].times[0])
    legs = log["HELM_LEG"]
    assert str(legs.values[-1]).startswith("index=1,leg=hold,heading_deg=320.0,")
    assert str(legs.values[-1]).endswith(",update=1")
    h = log["NAV_HEADING"]
    t, hdg = h.times, h.values.astype(float)
    end = float(log["MISSION_DONE"].times[0])
    window = (t >= t_up + SETTLE_S) & (t < end)
    assert end - (t_up + SETTLE_S) > 60.0, f"update at t = {t_up:.1f} s: too late to judge"
    err_deg = (hdg[window] - 320.0 + 180.0) % 360.0 - 180.0
    assert np.max(np.abs(err_deg)) < 2.0, (t_up, np.max(np.abs(err_deg)))
    before = (t > 5.0) & (t < t_up)
    assert np.all(np.abs((hdg[before] - 280.0 + 180.0) % 360.0 - 180.0) < 15.0)
