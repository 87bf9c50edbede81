"""A secure mission with a MOOS bridge: the bridge gets the rights its routes need (the goals it
imports) and nothing more."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import ROOT, wait_for
from moosdb import connected

from bus.community import Community
from bus.logs import load_log
from bus.netconf import NetConfig, security_from_file

pytestmark = [pytest.mark.moos, pytest.mark.process, pytest.mark.slow]


def test_secure_bridge_brings_the_goals_and_cannot_move_a_fin(moosdb, tmp_path):
    posts = ["--post", "DESIRED_HEADING=300", "--post", "DESIRED_DEPTH=5",
             "--post", "DESIRED_THRUST=58"]
    foreign = moosdb.client(*posts, seconds=120, rate=20)
    wait_for(lambda: connected(foreign), 10)
    out = tmp_path / "sec"
    p = subprocess.Popen([sys.executable, "-m", "apps.cli", "launch", "moos_heading_change",
                          "--secure", "--warp", "5", "--out", str(out), "--quiet", "--json",
                          "-D", f"apps.moosbridge.server=127.0.0.1:{moosdb.port}",
                          "-D", "apps.helm.plan.0.duration_s=60",
                          "-D", "apps.helm.plan.0.stale_s=8", "-D", "apps.helm.nav_stale_s=8"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        wait_for(lambda: (out / "moosbridge.secure.json").exists()
                 and (out / "mission.json").exists(), timeout=30)
        info = json.loads((out / "mission.json").read_text())
        rights = json.loads((out / "moosbridge.secure.json").read_text())["writers"]
        assert sorted(v for v, w in rights.items() if "moosbridge" in w) == [
            "DESIRED_DEPTH", "DESIRED_HEADING", "DESIRED_THRUST"]
        wait_for(lambda: (out / "moos_heading_change.alog").exists()
                 and "DESIRED_HEADING" in (out / "moos_heading_change.alog").read_text(),
                 timeout=60)
        # the bridge's own credentials do not move a fin
        sec = security_from_file(str(out / "moosbridge.secure.json"))
        net = NetConfig(connect=(f"tcp/127.0.0.1:{info['port']}",), security=sec)
        with Community("rogue", info["community"], net=net) as c:
            time.sleep(1.0)  # let the members' subscriptions reach us
            for _ in range(100):
                c.notify("DESIRED_RUDDER", 15.0)
                c.notify("DESIRED_ELEVATOR", -15.0)
                time.sleep(0.02)
        summary = json.loads(p.communicate(timeout=180)[0])
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 0 and summary["ok"] and summary["ended"] == "true", summary
    log = load_log(out / "moos_heading_change.alog")
    for name in ("DESIRED_HEADING", "DESIRED_DEPTH"):  # blocked before issue 27
        # a goal stamped before time 0 keeps its own time in the aux (";t=…", issue 27)
        assert {src.split(";")[0] for src in log[name].sources} == {"moosbridge:moos-client"}, \
            name
    assert "DRIVE" in set(log["HELM_STATE"].values)
    assert set(log["DESIRED_RUDDER"].sources) <= {"heading", "helm"}
    assert set(log["DESIRED_ELEVATOR"].sources) <= {"pitch", "helm"}
    assert float(np.max(np.abs(log["ACTUAL_RUDDER"].values))) < 12.0
