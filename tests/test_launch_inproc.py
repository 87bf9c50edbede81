"""``auv launch --inproc`` (apps.launch.inproc): the same .alog as the processes in lockstep for
every mission file, the command line, and failures as the launcher reports them.

The identity test flies every mission in missions/ with both runners and the same seed.
``rudder_steps`` (the main mission: settled legs, MISSION_DONE, the last relay) flies whole;
the others with every leg longer than 15 s cut to 15 s (tailcone_bench's one leg to 20 s, at
its 40 Hz tick), which keeps every leg kind and every app while the ten multi-process launches
stay well under a minute on two idle cores. The logs must be equal line for line, the header
and the run folder's path aside.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from apps.launch.inproc import launch_inproc
from apps.launch.mission import MISSIONS_DIR, load_mission

ROOT = Path(__file__).resolve().parents[1]
ALL_MISSIONS = sorted(p.stem for p in MISSIONS_DIR.glob("*.yaml") if not p.stem.startswith("_"))
# a MOOSDB has no lockstep clock: missions with the MOOS bridge fly in real time only, and both
# lockstep runners refuse them (test_moos_missions_are_refused_by_inproc)
REAL_TIME_ONLY = sorted(n for n in ALL_MISSIONS
                        if any(a.kind == "moosbridge" for a in load_mission(n).apps))
MISSIONS = [n for n in ALL_MISSIONS if n not in REAL_TIME_ONLY]
WHOLE = {"rudder_steps"}
CAP_S = {"tailcone_bench": 20.0}


def shortened(name: str) -> list[str]:
    """``-D`` overrides cutting the mission's long legs (none for the missions flown whole)."""
    if name in WHOLE:
        return []
    plan = next(a.config.plan for a in load_mission(name).apps if a.kind == "helm")
    cap = CAP_S.get(name, 15.0)
    return [f"apps.helm.plan.{i}.duration_s={cap:g}" for i, leg in enumerate(plan)
            if (getattr(leg, "duration_s", None) or 0.0) > cap]


def alog_lines(run_dir: Path, stem: str) -> list[str]:
    text = (run_dir / f"{stem}.alog").read_text()
    return [ln.replace(str(run_dir), "RUN") for ln in text.splitlines()
            if not ln.startswith("%%")]


def test_every_mission_is_in_the_identity_test():
    assert len(MISSIONS) >= 10 and "tailcone_bench" in MISSIONS
    assert REAL_TIME_ONLY == ["moos_heading_change", "moos_ivp_helm"]  # the MOOS bridge: real time
    assert shortened("rudder_steps") == []
    assert "apps.helm.plan.0.duration_s=15" in shortened("straight_run")


@pytest.mark.parametrize("name", REAL_TIME_ONLY)
def test_moos_missions_are_refused_by_inproc(name, tmp_path):
    p = subprocess.run([sys.executable, "-m", "apps.cli", "launch", name, "--inproc", "--quiet",
                        "--out", str(tmp_path)], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert "moosbridge runs with the real clock" in p.stderr
    assert "--warp N" in p.stderr


@pytest.mark.process
@pytest.mark.slow
@pytest.mark.parametrize("name", MISSIONS)
def test_inproc_alog_equals_the_lockstep_processes(name, tmp_path):
    ov = [*shortened(name), "seed=7"]
    base = [sys.executable, "-m", "apps.cli", "launch", name, "--quiet", *sum(
        (["-D", o] for o in ov), [])]
    for runner in ("--lockstep", "--inproc"):
        p = subprocess.run([*base, runner, "--out", str(tmp_path / runner[2:])], cwd=ROOT,
                           capture_output=True, text=True, timeout=600)
        # on a loaded machine an app process may take more than the launcher's 5 s to stop
        # after the mission (it is then killed: the logger, stopped last, has every line)
        failed = [ln for ln in p.stdout.splitlines() if ln.startswith("FAILED:")]
        slow_stop = failed and all("did not stop within" in ln for ln in failed)
        assert p.returncode == 0 or (runner == "--lockstep" and slow_stop), \
            (runner, p.stdout[-2000:], p.stderr[-2000:])
    a = alog_lines(tmp_path / "lockstep", name)
    b = alog_lines(tmp_path / "inproc", name)
    assert len(a) > 100
    first = next((i for i, (x, y) in enumerate(zip(a, b, strict=False)) if x != y), None)
    assert first is None and len(a) == len(b), \
        f"line {first}: {a[first] if first is not None else len(a)!r} vs " \
        f"{b[first] if first is not None else len(b)!r}"
    meta = json.loads((tmp_path / "inproc" / "mission.json").read_text())
    assert meta["runner"] == "inproc" and meta["seed"] == 7


def test_launch_inproc_command_line(tmp_path):
    out = tmp_path / "run"
    p = subprocess.run([sys.executable, "-m", "apps.cli", "launch", "straight_run", "--inproc",
                        "-D", "apps.helm.plan.0.duration_s=8", "--no-rrd", "--out", str(out),
                        "--json"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    s = json.loads(p.stdout)
    assert s["ok"] and s["ended"] == "true" and s["sim_time_s"] == pytest.approx(8.3)
    assert (out / "straight_run.alog").stat().st_size > 0
    assert not (out / "straight_run.rrd").exists()          # --no-rrd
    assert "DESIRED_PITCH" in (out / "apps.log").read_text()  # the apps' warnings, as <app>.log
    p = subprocess.run([sys.executable, "-m", "apps.cli", "launch", "straight_run", "--inproc",
                        "--secure"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "Zenoh links" in p.stderr


def test_an_app_that_raises_is_a_process_that_died(tmp_path, monkeypatch):
    """The helm's required app dies at 5 s: the helm all-stops ("app lost"), the run goes on
    for the 3 s of grace time, the failure and its traceback are in the result."""
    from apps.heading.app import HeadingApp

    real = HeadingApp.compute

    def compute(self, dt):
        if self.t >= 5.0:
            raise ZeroDivisionError("planted failure")
        return real(self, dt)

    monkeypatch.setattr(HeadingApp, "compute", compute)
    m = load_mission("straight_run", ["apps.helm.plan.0.duration_s=60"])
    res = launch_inproc(m, tmp_path / "run", progress=lambda _l: None,
                        record=("HELM_ALLSTOP", "DESIRED_THRUST"))
    assert not res.ok and res.failures[0].startswith("heading failed at t = 5.0 s")
    assert "ZeroDivisionError: planted failure" in res.failures[0]
    assert "planted failure" in res.events[0] and "Traceback" in res.events[0]
    assert res.ended.startswith("stopped after a failure")
    assert res.sim_time == pytest.approx(8.0, abs=0.11)
    assert res.exit_codes["heading"] == 1 and res.exit_codes["sim"] == 0
    stops = res.recorded["HELM_ALLSTOP"]
    assert list(stops.values) == ["app lost: heading"]
    thrust = res.recorded["DESIRED_THRUST"]
    assert float(thrust.values[-1]) == 0.0 and float(thrust.times[0]) < 5.0


def test_a_failed_start_up_starts_nothing(tmp_path, monkeypatch):
    from apps.sim.app import SimApp

    def boom(self):
        raise ValueError("no such thing")

    monkeypatch.setattr(SimApp, "on_start_up", boom)
    res = launch_inproc(load_mission("straight_run"), tmp_path / "run", progress=lambda _l: None)
    assert res.failures == ["sim failed at start-up: no such thing"]
    assert res.ended == "start-up failed" and res.sim_time == 0.0 and not res.ok
