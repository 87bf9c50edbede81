"""``auv launch MISSION --inproc``: a mission's apps in this one process, on an in-memory bus.

:func:`launch_inproc` does what :func:`apps.launch.launcher.launch` does with processes, with
the same app classes on a :class:`bus.local.LocalLockstep`: for the same seed the ``.alog`` is
the one the processes write, line for line (its header and the run folder's path aside), and
Zenoh is never imported. What it does step by step, and how a failing app is treated:
docs/architecture.md ("Clocks", in one process). An app whose start-up fails is reported and
nothing runs; one whose tick raises stays dead (no ``restart: on-failure`` here) and the run
ends :data:`~apps.launch.launcher.GRACE_S` mission seconds later. What the apps print goes to
``apps.log`` in the run folder.
"""

from __future__ import annotations

import contextlib
import gc
import json
import resource
import sys
import time
import uuid
from pathlib import Path

from apps.launch.launcher import GRACE_S, RunResult
from apps.launch.mission import Mission, app_class
from bus.config import ConfigError, from_mapping, plain
from bus.local import LocalLockstep

__all__ = ["launch_inproc"]


def _cpu_s() -> float:
    me = resource.getrusage(resource.RUSAGE_SELF)
    return me.ru_utime + me.ru_stime


def launch_inproc(mission: Mission, out: Path | None = None, *, progress=print,
                  rrd: bool | None = None, timing: bool = False,
                  record: tuple[str, ...] = ()) -> RunResult:
    """Fly ``mission`` in this process; returns when it is over (see the module docstring).

    Parameters
    ----------
    mission:
        A validated mission (its clock is run in lockstep with its tick, whatever its mode).
    out:
        Run folder (default ``runs/<name>-<time>``); created.
    progress:
        Called with one line of text for each event.
    rrd:
        Whether the logger writes the ``.rrd`` too (None: as the mission says).
    timing:
        Measure each app's wall time per tick (``RunResult.tick_ms``).
    record:
        Variable names or patterns to keep in memory, as posted (``RunResult.recorded``, a
        :class:`bus.logs.types.Log`): figures without writing and reading back an ``.alog``
        (whose doubles are rounded to 5 decimals, times to the ms).
    """
    t_wall0 = time.monotonic()
    stamp = time.strftime("%Y%m%d-%H%M%S")
    run_dir = Path(out) if out else Path("runs") / f"{mission.name}-{stamp}"
    run_dir.mkdir(parents=True, exist_ok=True)
    terminal = sys.stderr

    def say(line: str) -> None:  # the caller's progress, on the caller's stderr
        with contextlib.redirect_stderr(terminal):
            progress(line)

    # what the apps print (their warnings) goes to the run folder, as a process's <app>.log
    with open(run_dir / "apps.log", "w", encoding="utf-8") as log, \
            contextlib.redirect_stderr(log):
        return _launch(mission, run_dir, say, rrd, timing, record, t_wall0)


def _launch(mission: Mission, run_dir: Path, progress, rrd, timing, record,
            t_wall0: float) -> RunResult:
    community = f"{mission.name.replace('_', '-')}-{uuid.uuid4().hex[:8]}"
    res = RunResult(run_dir, community)
    tick = mission.clock.tick
    origin = time.time()
    (run_dir / "mission.json").write_text(json.dumps(
        {"name": mission.name, "path": mission.path, "community": community, "runner": "inproc",
         "clock": {**plain(mission.clock), "mode": "lockstep"}, "seed": mission.seed,
         "time_origin": origin,
         "apps": {a.name: {"kind": a.kind, "config": plain(a.config)} for a in mission.apps}},
        indent=2, default=str))
    lock = LocalLockstep(community, tick, timing=timing)
    done: list[str] = []
    observer = lock.add_observer("launch")
    observer.register("MISSION_DONE", callback=lambda m: done.append(str(m.value)))
    recorder = lock.add_recorder(tuple(record)) if record else None
    started = []
    try:
        for a in mission.apps:
            cls = app_class(a.kind)
            cfg = plain(a.config)
            if a.kind == "logger":
                cfg["out_dir"] = str(run_dir)
                cfg["stem"] = mission.name
                if rrd is not None:
                    cfg["rrd"] = bool(rrd)
            # through JSON, as the launcher hands it to the app's process
            config = from_mapping(cls.Config, json.loads(json.dumps(cfg)), f"apps.{a.name}")
            period = max(1, round(1.0 / (float(getattr(config, "app_tick", 10.0)) * tick)))
            app = cls(config, lock.member(a.name, period), a.name)
            app.time_origin = origin
            try:
                app.on_start_up()
            finally:
                started.append((app, period))
    except (ConfigError, ValueError, OSError) as exc:
        res.failures.append(f"{a.name} failed at start-up: {exc}")
        progress(f"launch: {res.failures[-1]}")
    if res.failures:
        for app, _p in started:
            app.on_shutdown()
        res.ended = "start-up failed"
        res.wall_time = time.monotonic() - t_wall0
        return res
    for app, period in started:
        lock.add(app, period)
    progress(f"launch: {len(started)} apps in this process, community {community} "
             f"(run folder {run_dir}); mission running")
    gc.freeze()  # start-up's objects: no full collector passes over them during the run
    end_at: list[float] = []
    failed: set[str] = set()

    def keep_going(t: float) -> bool:
        if len(lock.errors) > len(failed):
            for name, (at, exc, _tb) in lock.errors.items():
                if name not in failed:
                    failed.add(name)
                    res.failures.append(f"{name} failed at t = {at:.1f} s: "
                                        f"{type(exc).__name__}: {exc}")
                    res.events.append(f"{name}: {lock.errors[name][2].rstrip()}")
                    progress(f"launch: {res.failures[-1]}")
                    if not end_at:
                        end_at.append(at + GRACE_S)
        return not done and t < mission.timeout_s and not (end_at and t >= end_at[0])

    def on_poll(t: float) -> None:
        progress(f"launch: t = {t:7.1f} s")

    t_run, cpu_run = time.monotonic(), _cpu_s()
    try:
        lock.run(keep_going, on_poll, poll_s=2.0)
    except KeyboardInterrupt:
        res.ended = "interrupted"
    res.run_wall_time = time.monotonic() - t_run
    res.run_cpu = {"launch": round(_cpu_s() - cpu_run, 4)}
    if end_at and not done:
        res.ended = res.ended or f"stopped after a failure: {res.failures[0]}"
    elif not done and not res.ended:
        res.ended = f"timeout after {mission.timeout_s:g} s of mission time"
        progress(f"launch: {res.ended}")
    res.sim_time = lock.t
    lock.finish()
    gc.unfreeze()  # a worker runs many missions: let this one's objects go
    for name, (_at, exc, tb) in lock.errors.items():
        if name not in failed:
            res.failures.append(f"{name} failed at its stop: {type(exc).__name__}: {exc}")
            res.events.append(f"{name}: {tb.rstrip()}")
    res.exit_codes = {app.name: 1 if app.name in lock.errors else 0 for app, _p in started}
    res.tick_ms = lock.tick_ms()
    if recorder is not None:
        res.recorded = recorder.take_log(run_dir / f"{mission.name}.recorded")
    res.wall_time = time.monotonic() - t_wall0
    res.mission_done = done[-1] if done else ""
    if not res.ended:
        res.ended = res.mission_done or "stopped"
    return res

