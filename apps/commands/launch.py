"""``auv launch MISSION``: fly a mission with every app its own process (pAntler).

``--lockstep`` / ``--warp N`` choose the clock (overriding the mission's); ``--inproc`` runs
the same apps in lockstep in this one process on an in-memory bus (no Zenoh: the same
``.alog`` for the same seed, many times faster than the processes); ``--seed`` the
simulator's noise, ``--out DIR`` the run folder, ``--port P`` the community's rendezvous port
(default: a free one), ``-D key.path=value`` overrides any mission value. The first progress
line names the community, its port and the run folder: ``auv scope --run DIR`` and
``auv poke --run DIR`` reach the running mission through the folder. A bad mission exits with
status 2 before anything starts; a failed app or an unfinished mission exits with status 1.
"""

from __future__ import annotations

import argparse
import json
import sys

from apps.errors import UsageError
from bus.argtypes import PORT, SEED, number

NAME = "launch"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``auv launch``."""
    p.add_argument("mission", help="mission file, or a name in missions/ (rudder_steps)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--lockstep", action="store_true", help="deterministic, as fast as possible")
    g.add_argument("--warp", type=number(0.01, 1000.0), default=None, help="real time × N")
    g.add_argument("--inproc", action="store_true",
                   help="every app in this process on an in-memory bus, lockstep (the same "
                        "logs as --lockstep, no Zenoh)")
    p.add_argument("--no-rrd", action="store_true",
                   help="the logger writes the .alog only (no Rerun recording)")
    p.add_argument("--tick", type=number(0.001, 10.0, units='s'),
                   default=None, help="lockstep tick (s)")
    p.add_argument("--seed", type=SEED, default=None, help="simulator noise seed")
    p.add_argument("--out", default=None, help="run folder (default runs/<mission>-<time>)")
    p.add_argument("-D", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a mission value, e.g. -D apps.sim.model=linear")
    p.add_argument("--port", type=PORT, default=None,
                   help="rendezvous port on 127.0.0.1 (default: a free one; see mission.json)")
    p.add_argument("--timeout", type=number(1.0, 1e7, units='s'),
                   default=None, help="mission time limit (s)")
    p.add_argument("--secure", action="store_true",
                   help="Zenoh authentication and write access control (mission security:)")
    v = p.add_mutually_exclusive_group()
    v.add_argument("--view", nargs="?", const="auto", choices=("auto", "web", "native"),
                   help="watch the mission live in Rerun: web (a viewer on 127.0.0.1, its URL "
                        "printed first) or native (a window; needs a display); bare --view: "
                        "native where there is a display, else web. The viewer stays open "
                        "after the mission until Ctrl-C (web) or its window closes (native)")
    v.add_argument("--view-url", metavar="URL", default=None,
                   help="stream live to a Rerun viewer already running, e.g. "
                        "rerun+http://127.0.0.1:9876/proxy")
    p.add_argument("--check", action="store_true",
                   help="validate the mission (file, -D overrides, every app's settings, the "
                        "vehicle) and exit: 0 when it can be flown, 2 naming file, line and key")
    p.add_argument("--quiet", action="store_true", help="only the summary")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def check_port(port: int) -> None:
    """Refuse a ``--port`` out of range or already taken on 127.0.0.1 (another run?)."""
    import socket

    if not 1 <= port <= 65535:
        raise UsageError(f"--port {port}: expected a TCP port in [1, 65535]")
    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError as exc:
            raise UsageError(f"--port {port}: cannot listen on 127.0.0.1 ({exc.strerror}; "
                             "another run?)") from None


def outcome(res) -> str:
    """How the run ended, in words: ``finished``, ``aborted (reason)``, ``stopped (why)``."""
    if res.ended == "true":
        return "finished" if not res.failures else "finished, with failures"
    if res.ended.startswith("aborted: "):
        return f"aborted ({res.ended[len('aborted: '):]})"
    if res.ended.startswith(("stopped", "interrupted")):
        return res.ended
    return f"stopped ({res.ended})"


def run(args: argparse.Namespace) -> int:
    """Validate, fly, summarise."""
    from apps.launch.mission import MissionError, load_mission

    ov = list(args.overrides)
    if args.lockstep:
        ov.append("clock.mode=lockstep")
    if args.warp is not None:
        ov += ["clock.mode=real", f"clock.warp={args.warp}"]
    if args.tick is not None:
        ov.append(f"clock.tick={args.tick}")
    if args.seed is not None:
        ov.append(f"seed={args.seed}")
    if args.timeout is not None:
        ov.append(f"timeout_s={args.timeout}")
    if args.secure:
        if args.inproc:
            raise UsageError("--secure protects the Zenoh links between processes; an --inproc "
                             "run has none (drop one of the two)")
        ov.append("security.enabled=true")
    if args.inproc:
        ov.append("clock.mode=lockstep")

    try:
        mission = load_mission(args.mission, ov)
    except MissionError as exc:
        raise UsageError(str(exc)) from None
    if args.port is not None:
        check_port(args.port)
    if args.check:
        apps = ", ".join(a.name for a in mission.apps)
        print(f"{mission.path}: mission {mission.name!r} can be flown ({apps})")
        return 0

    def say(text: str) -> None:
        if not args.quiet:
            print(text, file=sys.stderr, flush=True)

    if args.no_rrd:
        mission = with_logger(mission, rrd=False)
    if args.inproc:
        if args.port is not None:
            raise UsageError("--port: an --inproc run has no Zenoh community to reach")
        if mission.security_enabled:
            raise UsageError(f"{mission.path}: security: enabled protects the Zenoh links "
                             "between processes; an --inproc run has none")
    from apps.commands.viewer import keep_open, open_view

    viewer, url = open_view(args.view, args.view_url, say, url_out=sys.stderr if args.json
                            else sys.stdout)
    if url is not None:
        mission = with_logger(mission, viewer_url=url)
    try:
        res = _fly(args, mission, say)
        rc = _report(args, mission, res)
    except BaseException:
        if viewer is not None:
            viewer.stop()
        raise
    return keep_open(viewer, rc, say, interrupted=res.ended == "interrupted")


def with_logger(mission, **changes):
    """The mission with its logger's configuration changed (``rrd=False``, ``viewer_url=…``)."""
    import dataclasses

    if not any(a.kind == "logger" for a in mission.apps):
        raise UsageError(f"{mission.path}: the mission has no logger app")
    return dataclasses.replace(mission, apps=tuple(
        dataclasses.replace(a, config=dataclasses.replace(a.config, **changes))
        if a.kind == "logger" else a for a in mission.apps))


def _fly(args: argparse.Namespace, mission, say):
    from pathlib import Path

    from apps.launch.launcher import launch

    if args.inproc:
        from apps.launch.inproc import launch_inproc

        return launch_inproc(mission, Path(args.out) if args.out else None, progress=say)
    return launch(mission, Path(args.out) if args.out else None, progress=say, port=args.port)


def _report(args: argparse.Namespace, mission, res) -> int:
    """summary.json, the result line and the per-leg table; the exit status."""
    from apps.launch.summary import format_summary, leg_summary
    from bus.logs import load_log

    alog = res.run_dir / f"{mission.name}.alog"
    rows = []
    if alog.exists():
        rows = leg_summary(load_log(alog))
    summary = {"mission": mission.name, "run_dir": str(res.run_dir), "ended": res.ended,
               "ok": res.ok, "sim_time_s": round(res.sim_time, 3),
               "wall_time_s": round(res.wall_time, 3),
               "realtime_factor": round(res.sim_time / res.wall_time, 1) if res.wall_time else 0,
               "run_wall_time_s": round(res.run_wall_time, 3),
               "run_realtime_factor": (round(res.sim_time / res.run_wall_time, 1)
                                       if res.run_wall_time else 0),
               "tick_ms": res.tick_ms, "failures": res.failures, "restarts": res.restarts,
               "events": res.events,
               "exit_codes": res.exit_codes,
               **({"ticks": res.ticks} if res.ticks else {}),
               "legs": rows}
    (res.run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    late = {a: t for a, t in res.ticks.items() if t["late"] or t["skipped"]}
    if late:
        print("launch: warning: late ticks (the machine could not keep the rate): " + ", ".join(
            f"{a} {t['late']} late, {t['skipped']} skipped, worst {t['worst_late_s']:g} s of "
            f"{t['period_s']:g} s" for a, t in late.items()), file=sys.stderr)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"mission {mission.name} {outcome(res)}: {res.sim_time:.1f} s of mission time "
              f"in {res.wall_time:.1f} s of wall time ({summary['realtime_factor']}x); logs in "
              f"{res.run_dir}")
        if rows:
            print(format_summary(rows))
        for f in res.failures:
            print(f"FAILED: {f}")
    return 0 if res.ok else 1
