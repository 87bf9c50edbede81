"""``auv scope [PATTERN]``: a live table of variables, value, source, time and age (MOOS uXMS).

The source reads ``src:aux`` when the post has an auxiliary source (as pLogger writes it): a
value relayed by the MOOS bridge shows the bridge and the MOOS client it came from.

Age is the community time of the newest message seen minus the variable's time, so it reads
the same in a lockstep, warped or real-time run. ``--once`` prints one table and exits.

``--run DIR`` takes the community and port from a run folder. The heading names the members
alive (liveliness), or says that there is none (``--once``: on stderr, and it then exits 1).
"""

from __future__ import annotations

import argparse
import sys
import threading
import time

from apps.commands.netargs import add_community_arguments, net_from_args, resolve_run, where
from bus.argtypes import number

NAME = "scope"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``auv scope``."""
    add_community_arguments(p)
    p.add_argument("pattern", nargs="*", default=["*"], help="names or patterns (NAV_*)")
    p.add_argument("--once", action="store_true", help="print one table after --wait s and exit")
    p.add_argument("--wait", type=number(0, 3600, units='s'),
                   default=1.0, help="seconds to gather before --once")
    p.add_argument("--interval", type=number(0, 3600, above=True, units='s'),
                   default=1.0, help="refresh period (s)")
    p.add_argument("--width", type=number(1, 1000, integer=True),
                   default=40, help="longest value shown (characters)")


def format_table(latest: dict, counts: dict, width: int = 40) -> str:
    """The scope table as text (pure: testable)."""
    now = max((m.time for m in latest.values()), default=0.0)
    rows = [f"{'VARIABLE':<22} {'VALUE':<{width}} {'SOURCE':<14} {'TIME':>10} {'AGE':>7} {'N':>6}"]
    for name in sorted(latest):
        m = latest[name]
        src = f"{m.source}:{m.aux}" if m.aux else m.source  # MOOS's src:aux (a bridge's origin)
        v = f"{m.value:.6g}" if m.kind == "D" else (
            f"<{len(m.value)} bytes>" if m.kind == "B" else m.value)
        v = v if len(v) <= width else v[: width - 3] + "..."
        rows.append(f"{name:<22} {v:<{width}} {src:<14} {m.time:>10.2f} "
                    f"{now - m.time:>7.2f} {counts.get(name, 0):>6}")
    return "\n".join(rows)


def members_line(args: argparse.Namespace, members: set[str]) -> str:
    """The heading: who is alive in the community, or that nobody is."""
    if not members:
        return (f"{where(args)}: no member alive (is the run going? `auv scope --run DIR` "
                "takes community and port from the run folder)")
    return f"{where(args)}: {len(members)} alive ({', '.join(sorted(members))})"


def run(args: argparse.Namespace) -> int:
    """Show the table until Ctrl-C (or once)."""
    from bus.community import Community

    resolve_run(args)
    me = f"scope{int(time.time() * 1000) % 100000}"
    members: set[str] = set()

    def on_alive(app: str, up: bool, _t: float) -> None:
        with lock:
            (members.add if up else members.discard)(app)

    latest: dict = {}
    counts: dict = {}
    lock = threading.Lock()

    def on_msg(m) -> None:
        with lock:
            latest[m.name] = m
            counts[m.name] = counts.get(m.name, 0) + 1

    with Community(me, args.community, net=net_from_args(args), port=args.port,
                   retain_received=False) as c:
        c.watch_alive(on_alive)
        for pat in args.pattern:
            c.register(pat, callback=on_msg)
        if args.once:
            time.sleep(args.wait)
            with lock:
                others = members - {me}
                print(members_line(args, others), file=sys.stderr)
                print(format_table(dict(latest), dict(counts), args.width))
            return 0 if others else 1
        try:
            while True:
                with lock:
                    head = members_line(args, members - {me})
                    table = format_table(dict(latest), dict(counts), args.width)
                sys.stdout.write("\x1b[H\x1b[2J" + head + "\n" + table + "\n")
                sys.stdout.flush()
                time.sleep(args.interval)
        except KeyboardInterrupt:
            return 0
