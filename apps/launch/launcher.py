"""The launcher (pAntler's role): every app of a mission its own process, to the end.

:func:`launch` validates nothing itself (give it a :class:`~apps.launch.mission.Mission`),
makes the run folder, writes each app's configuration there, opens its own session on the
community's rendezvous port (so it is the first member), starts the apps, waits until all are
alive, then runs the clock — the lockstep master, or real time with a warp — until the helm
posts MISSION_DONE or the timeout. It watches the processes all along: an app that exits is
reported at once and, with ``restart: on-failure``, started again. At the end it stops the apps
with SIGTERM (the logger last, so that it records everything), kills what does not stop within
5 s, and returns a :class:`RunResult`.
"""

from __future__ import annotations

import gc
import json
import os
import secrets
import signal
import subprocess
import sys
import threading
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from apps.launch.mission import Mission
from bus.clock import clear_origin, publish_origin, ready_apps
from bus.clock_master import LockstepMaster
from bus.community import Community
from bus.config import plain
from bus.netconf import NetConfig, free_port, security_from_file
from bus.ticks import TickTiming

#: Real time: wall seconds from "every app ready" to community time 0 (the apps read the origin).
ORIGIN_MARGIN_S = 0.5
#: Seconds the apps may take to be alive, and then to be ready, before the launch gives up.
STARTUP_TIMEOUT_S = 60.0
#: Mission seconds the run goes on after an app failed for good (the helm's all-stop and the
#: others' reactions get into the logs), before every app is stopped.
GRACE_S = 3.0
#: Wall seconds an app whose liveliness is gone may take to exit before it is called hung: a
#: killed process loses its token at once but is reaped a little later on a busy machine, and
#: its exit status is the better report.
HUNG_AFTER_S = 1.0


@dataclass
class RunResult:
    """What happened: the run folder, how it ended, per-app exit codes and events."""

    run_dir: Path
    community: str
    ended: str = ""
    mission_done: str = ""
    sim_time: float = 0.0
    wall_time: float = 0.0
    exit_codes: dict[str, int | None] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)
    restarts: dict[str, int] = field(default_factory=dict)
    #: Failures handled by a restart policy, and other notes.
    events: list[str] = field(default_factory=list)
    #: Lockstep: mean ms from a tick to each app's end-of-tick frame (its scheduled ticks).
    tick_ms: dict[str, float] = field(default_factory=dict)
    #: Wall seconds from "all apps alive" to the end of the mission (excludes start and stop).
    run_wall_time: float = 0.0
    #: CPU seconds (user + system) over that same span (Linux), per app and ``launch``.
    run_cpu: dict[str, float] = field(default_factory=dict)
    #: In-process runs asked to record variables: them, as posted (a ``bus.logs.Log``).
    recorded: object = None
    #: Real time: how each app kept its ticks (:meth:`bus.ticks.TickTiming.as_dict`), read
    #: from its log's last line; empty in lockstep, where the clock waits for every app.
    ticks: dict[str, dict] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True if the mission finished and no app failed."""
        return self.mission_done == "true" and not self.failures


class _Proc:
    def __init__(self, name: str, argv: list[str], log: Path) -> None:
        self.name, self.argv, self.log = name, argv, log
        self.popen: subprocess.Popen | None = None
        self.started = 0
        self.alive_pid: int | None = None  # the pid that was last seen alive on the bus
        self.lost_since: float | None = None  # wall time its liveliness was first missed

    def start(self) -> None:
        f = open(self.log, "ab")  # noqa: SIM115 - handed to the child
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        self.popen = subprocess.Popen(self.argv, stdout=f, stderr=subprocess.STDOUT, env=env,
                                      start_new_session=True)
        f.close()
        self.started += 1


def launch(mission: Mission, out: Path | None = None, *, progress=print,
           port: int | None = None) -> RunResult:
    """Fly ``mission``; returns when it is over and every app has stopped.

    Parameters
    ----------
    mission:
        A validated mission.
    out:
        Run folder (default ``runs/<name>-<time>``); created.
    progress:
        Called with one line of text for each event (``print`` by default).
    port:
        Rendezvous port (default: a free one).
    """
    stamp = time.strftime("%Y%m%d-%H%M%S")
    run_dir = Path(out) if out else Path("runs") / f"{mission.name}-{stamp}"
    run_dir.mkdir(parents=True, exist_ok=True)
    community = f"{mission.name.replace('_', '-')}-{uuid.uuid4().hex[:8]}"
    port = port or free_port()
    res = RunResult(run_dir, community)
    clock = mission.clock
    # Real time: time 0 is set once every app is ready (until then the apps wait, and
    # ``origin`` is provisional; see bus.clock). Lockstep ignores it.
    origin = time.time() + (STARTUP_TIMEOUT_S if clock.mode == "real" else 0.0)
    origin_file = clear_origin(run_dir / "clock" / "origin")
    info = {"name": mission.name, "path": mission.path, "community": community, "port": port,
            "clock": plain(clock), "seed": mission.seed, "time_origin": origin,
            "apps": {a.name: {"kind": a.kind, "config": plain(a.config)} for a in mission.apps}}
    (run_dir / "mission.json").write_text(json.dumps(info, indent=2, default=str))
    secure = _secure_files(mission, run_dir) if mission.security_enabled else {}
    procs: dict[str, _Proc] = {}
    for a in mission.apps:
        cfg = plain(a.config)
        if a.kind == "logger":
            cfg["out_dir"] = str(run_dir)
            cfg["stem"] = mission.name
        cpath = run_dir / f"{a.name}.config.json"
        cpath.write_text(json.dumps(cfg, indent=2))
        argv = [sys.executable, "-m", f"apps.{a.kind}", "--config", str(cpath), "--name", a.name,
                "--community", community, "--port", str(port), "--time-origin", str(origin)]
        if a.name in secure:
            # A star through the launcher's router: every link is opened by an app, so the
            # router authenticates each one (user/password proves the side that connects) and
            # applies the write rules; apps accept no links of their own.
            argv += ["--secure", str(secure[a.name]), "--mode", "client",
                     "--connect", f"tcp/127.0.0.1:{port}"]
        if clock.mode == "lockstep":
            argv += ["--clock", "lockstep", "--tick", str(clock.tick)]
        else:
            argv += ["--clock", "real", "--warp", str(clock.warp), "--origin-file",
                     str(origin_file)]
        procs[a.name] = _Proc(a.name, argv, run_dir / f"{a.name}.log")
    restart = {a.name: a.restart for a in mission.apps}
    stop = threading.Event()
    prev = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    done: list[str] = []
    alive: set[str] = set()
    t_wall0 = time.monotonic()
    try:
        net = (NetConfig(mode="router", listen=(f"tcp/127.0.0.1:{port}",),
                         security=security_from_file(str(secure["launch"]))) if secure else None)
        with Community("launch", community, port=port, retain_received=False, net=net,
                       time_fn=lambda: (time.time() - origin) * clock.warp,
                       relay_ticks=clock.mode != "lockstep") as com:
            com.watch_alive(lambda app, up, _t: alive.add(app) if up else alive.discard(app))
            com.register("MISSION_DONE", callback=lambda m: done.append(str(m.value)))
            master = (LockstepMaster(com.session, community, clock.tick, list(procs), local=com)
                      if clock.mode == "lockstep" else None)
            for p in procs.values():
                p.start()
            _write_pids(run_dir, procs)
            progress(f"launch: {len(procs)} apps started in community {community} on port "
                     f"{port} (run folder {run_dir}: auv scope --run {run_dir})")
            _wait_for("alive", lambda: alive, procs, res, stop, progress)
            if master is None and not res.failures:
                _wait_for("ready", lambda: ready_apps(origin_file), procs, res, stop, progress)
                if not res.failures:
                    origin = time.time() + ORIGIN_MARGIN_S
                    publish_origin(origin_file, origin)
                    info["time_origin"] = origin
                    (run_dir / "mission.json").write_text(json.dumps(info, indent=2, default=str))
            if master is not None and not res.failures:
                missing = master.wait_ready(20.0)
                if missing:
                    res.failures.append(f"not ready: {', '.join(missing)}")
            if not res.failures:
                progress("launch: all apps alive; mission running")
                gc.freeze()  # start-up's objects stay: no full collector passes over them
                t_run, cpu_run = time.monotonic(), _cpu_seconds(procs)
                watch = _Watch(procs, restart, alive, res, progress)
                _run(mission, master, watch, done, res, stop, progress, origin)
                res.run_wall_time = time.monotonic() - t_run
                res.run_cpu = {a: round(v - cpu_run.get(a, 0.0), 4)
                               for a, v in _cpu_seconds(procs).items()}
            if master is not None:
                master.wait_done(2.0)
                master.flush()  # the last tick's posts: the logger waits for them at its stop
                res.sim_time = master.t
                ticks = max(master.k, 1)
                res.tick_ms = {a: round(1000 * v / ticks * master.periods.get(a, 1), 3)
                               for a, v in sorted(master.latency.items())}
                master.close()
            else:
                res.sim_time = (time.time() - origin) * clock.warp
    finally:
        for s, h in prev.items():
            signal.signal(s, h)
        _stop_all(procs, res)
    if clock.mode == "real":
        res.ticks = _tick_timing(procs)
    res.wall_time = time.monotonic() - t_wall0
    res.mission_done = done[-1] if done else ""
    if not res.ended:
        res.ended = "interrupted" if stop.is_set() else (res.mission_done or "stopped")
    return res


def _secure_files(mission: Mission, run_dir: Path) -> dict[str, Path]:
    """Credentials for every app and the launcher, and the write rules (files with mode 600).

    Returns app name -> path of its JSON for ``--secure``.
    """
    from apps.launch.crosscheck import steering_writers

    names = [a.name for a in mission.apps] + ["launch"]
    writers = steering_writers(mission.apps)
    pw = {n: secrets.token_urlsafe(18) for n in names}

    def private(path: Path, text: str) -> Path:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w") as f:
            f.write(text)
        return path

    users = private(run_dir / "users.txt", "".join(f"{n}:{pw[n]}\n" for n in names))
    return {n: private(run_dir / f"{n}.secure.json", json.dumps(
        {"user": n, "password": pw[n], "dictionary_file": str(users),
         "writers": writers, "users": names})) for n in names}


def _cpu_seconds(procs: dict) -> dict[str, float]:
    """User + system CPU seconds used so far by this process (``launch``) and each running app.

    Reads ``/proc/<pid>/stat`` (Linux); an app that has exited, or another system, is left out.
    """
    import resource

    me = resource.getrusage(resource.RUSAGE_SELF)
    out = {"launch": me.ru_utime + me.ru_stime}
    hz = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    for name, p in procs.items():
        if p.popen is None:
            continue
        try:
            with open(f"/proc/{p.popen.pid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            out[name] = (int(fields[11]) + int(fields[12])) / hz
        except (OSError, IndexError, ValueError):
            pass
    return out


def _write_pids(run_dir: Path, procs: dict) -> None:
    (run_dir / "pids.json").write_text(json.dumps(
        {n: p.popen.pid for n, p in procs.items() if p.popen is not None}))


def _wait_for(what, have, procs, res, stop, progress, timeout: float = STARTUP_TIMEOUT_S) -> None:
    """Until every app is in ``have()``; a failure in ``res`` if one exits or time runs out."""
    deadline = time.monotonic() + timeout
    while not stop.is_set() and time.monotonic() < deadline:
        if set(procs) <= set(have()):
            return
        for p in procs.values():
            if p.popen.poll() is not None:
                res.failures.append(f"{p.name} exited with status {p.popen.returncode} at "
                                    f"start-up (see {p.log})")
                progress(f"launch: {res.failures[-1]}")
                return
        time.sleep(0.02)
    if not stop.is_set():
        res.failures.append(f"not {what} after {timeout:g} s: "
                            f"{', '.join(sorted(set(procs) - set(have())))}")


class _Watch:
    """Process and liveliness supervision during the mission (see :func:`launch`)."""

    def __init__(self, procs, restart, alive, res, progress) -> None:
        self.procs, self.restart, self.alive = procs, restart, alive
        self.res, self.progress = res, progress
        self.end_at: float | None = None  # mission time at which to end after a failure

    def check(self, t: float) -> None:
        for p in self.procs.values():
            if self.restart[p.name] == "gone":
                continue
            code = p.popen.poll()
            hung = code is None and p.name not in self.alive and p.popen.pid == p.alive_pid
            if hung:  # gone from the bus: killed and not yet reaped, or really hung
                now = time.monotonic()
                p.lost_since = p.lost_since or now
                hung = now - p.lost_since >= HUNG_AFTER_S
            else:
                p.lost_since = None
            if code is None and not hung:
                if p.name in self.alive:
                    p.alive_pid = p.popen.pid
                continue
            what = (f"{p.name} exited with status {code}" if code is not None
                    else f"{p.name} lost: no liveliness for its lease (hung?)")
            self.progress(f"launch: {what} at t = {t:.1f} s (see {p.log})")
            if self.restart[p.name] == "on-failure" and (code is None or code != 0):
                if code is None:
                    p.popen.kill()
                    p.popen.wait()
                p.start()
                _write_pids(self.res.run_dir, self.procs)
                self.res.restarts[p.name] = self.res.restarts.get(p.name, 0) + 1
                self.res.events.append(f"{what} at t = {t:.1f} s; restarted")
                self.progress(f"launch: restarted {p.name} (restart: on-failure)")
            else:
                self.restart[p.name] = "gone"
                self.res.failures.append(f"{what} at t = {t:.1f} s")
                if self.end_at is None:
                    self.end_at = t + GRACE_S

    def over(self, t: float) -> bool:
        """True once the grace time after a failure has run out."""
        return self.end_at is not None and t >= self.end_at


def _run(mission, master, watch, done, res, stop, progress, origin) -> None:
    last_report = time.monotonic()
    t = 0.0
    if master is not None:
        def on_poll(t: float) -> None:  # the main thread, every 50 ms of wall time
            nonlocal last_report
            watch.check(t)
            if time.monotonic() - last_report > 2.0:
                last_report = time.monotonic()
                progress(f"launch: t = {t:7.1f} s")

        # ticks follow one another on Zenoh's thread; this thread watches the processes
        if not master.run_inline(lambda t: not done and t < mission.timeout_s
                                 and not watch.over(t), stop, on_poll, stall_timeout=10.0):
            res.ended = "lockstep stalled (an app neither finished its tick nor died)"
            progress(f"launch: {res.ended}")
            return
    else:
        while not stop.is_set() and not done:
            t = (time.time() - origin) * mission.clock.warp
            if t >= mission.timeout_s:
                break
            watch.check(t)
            if watch.over(t):
                break
            if t >= 0.0 and time.monotonic() - last_report > 2.0:  # t < 0: apps starting
                last_report = time.monotonic()
                progress(f"launch: t = {t:7.1f} s")
            time.sleep(0.02)
    if watch.end_at is not None and not done:
        res.ended = f"stopped after a failure: {res.failures[0]}"
    elif not done and not stop.is_set():
        res.ended = f"timeout after {mission.timeout_s:g} s of mission time"
        progress(f"launch: {res.ended}")


def _tick_timing(procs: dict) -> dict[str, dict]:
    """Each app's tick timing, from the last line it logged at its stop."""
    out = {}
    for n, p in procs.items():
        try:
            text = p.log.read_text(encoding="utf-8", errors="replace")
        except OSError:
            continue
        timing = TickTiming.from_log(text)
        if timing is not None:
            out[n] = timing.as_dict()
    return out


def _stop_all(procs, res) -> None:
    loggers = [n for n in procs if procs[n].argv[2] == "apps.logger"]
    others = [n for n in procs if n not in loggers]
    for group in (others, loggers):  # the logger last: it records the others' last words
        for n in group:
            p = procs[n].popen
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGCONT)
                p.send_signal(signal.SIGTERM)
        for n in group:
            p = procs[n].popen
            if p is None:
                continue
            try:
                p.wait(5.0)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
                res.failures.append(f"{n} did not stop within 5 s of SIGTERM: killed")
            res.exit_codes[n] = p.returncode
            if p.returncode not in (0, None) and not any(f.startswith(n + " ")
                                                         for f in res.failures):
                res.failures.append(f"{n} exited with status {p.returncode}")
