"""``moos_heading_change``: a MOOS client that is not ours (libMOOS's moos-client) sets the
goals in a real MOOSDB, the bridge brings them in, the helm's external leg leaves them to it,
and our controllers fly the nonlinear Caribou onto them."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, wait_for
from moosdb import connected, mail_of

from bus.logs import load_log

pytestmark = [pytest.mark.moos, pytest.mark.process, pytest.mark.slow]
ASKED = {"DESIRED_HEADING": 300.0, "DESIRED_DEPTH": 5.0, "DESIRED_THRUST": 58.0}
DURATION_S = 160.0  # mission seconds of the external leg (32 s of wall time at warp 5)
SETTLED_S = 30.0    # the last seconds of it, where heading and depth are checked
STALE_S = 8.0       # mission seconds (1.6 s of wall time at warp 5), see below
STALE_KEYS = ("apps.helm.plan.0.stale_s", "apps.helm.nav_stale_s", "apps.heading.stale_s",
              "apps.pitch.stale_s", "apps.depth.stale_s", "apps.sim.command_timeout_s")


def test_moos_client_flies_the_heading_change(moosdb, tmp_path):
    posts = [a for k, v in ASKED.items() for a in ("--post", f"{k}={v:g}")]
    # 20 Hz of wall time is 4 Hz of mission time at warp 5
    foreign = moosdb.client(*posts, "--listen", "NAV_HEADING", seconds=120, rate=20)
    wait_for(lambda: connected(foreign), 10)
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "apps.cli", "launch", "moos_heading_change",
                        "--warp", "5", "--out", str(out), "--json", "--quiet",
                        "-D", f"apps.moosbridge.server=127.0.0.1:{moosdb.port}",
                        "-D", f"apps.helm.plan.0.duration_s={DURATION_S}",
                        # at warp 5 the 2-3 s stale limits are 0.4-0.6 s of wall time, which
                        # a loaded 2-core machine can stall: one such stall mid-run resets the
                        # integrators (PID_STALE) and B trims the rudder offset again only
                        # slowly. The test's limits are 1.6 s of wall time
                        *[a for k in STALE_KEYS for a in ("-D", f"{k}={STALE_S}")]],
                       capture_output=True, text=True, cwd=ROOT, timeout=240)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    summary = json.loads(r.stdout)
    assert summary["ok"] and summary["ended"] == "true", summary
    log = load_log(out / "moos_heading_change.alog")
    # the goals came from the foreign client only: from DRIVE to DONE the helm posted none
    # (an all-stop would have posted thrust 0; the settled window below must be free of one)
    st = log["HELM_STATE"]
    assert "DRIVE" in st.values and st.values[-1] == "DONE"  # (WAITING first if nav was late)
    t_drive = st.times[list(st.values).index("DRIVE")]
    stops = st.times[st.values == "ALLSTOP"]
    assert not (stops > DURATION_S - SETTLED_S - 20.0).any(), list(
        zip(st.times, st.values, strict=True))
    for name, v in ASKED.items():
        s = log[name]
        flying = (s.times > t_drive) & (s.times < st.times[-1])
        if name == "DESIRED_THRUST":  # the helm's own: zeros of an all-stop, if any
            assert not s.values[flying & (s.sources == "helm")].any()
            flying &= s.sources != "helm"
        assert set(s.sources[flying]) == {"moosbridge:moos-client"}, (name, set(s.sources))
        np.testing.assert_allclose(s.values[flying], v)
    t0 = DURATION_S - SETTLED_S
    h, d = log["NAV_HEADING"], log["NAV_DEPTH"]
    hw = (h.times >= t0) & (h.times <= DURATION_S)
    dw = (d.times >= t0) & (d.times <= DURATION_S)
    assert hw.sum() > 200 and dw.sum() > 200
    err_h = (h.values[hw] - ASKED["DESIRED_HEADING"] + 180.0) % 360.0 - 180.0
    err_d = d.values[dw] - ASKED["DESIRED_DEPTH"]
    assert np.abs(err_h).max() < 2.0, np.abs(err_h).max()   # the 2 deg
    assert np.abs(err_d).max() < 0.1, np.abs(err_d).max()   # and 0.1 m
    # it really moved there: the simulator started at 280 deg and 4 m (read from the run's
    # record, not from the log, which a loaded machine's logger may join some seconds late)
    sim = json.loads((out / "mission.json").read_text())["apps"]["sim"]["config"]
    assert (sim["start_heading_deg"], sim["start_depth_m"]) == (280.0, 4.0)
    # and the MOOS side saw our navigation (pMarineViewer's NAV_HEADING)
    nav = [m for m in mail_of(foreign) if m[0] == "NAV_HEADING"]
    assert len(nav) > 100 and {m[1] for m in nav} == {"moosbridge"}
