"""``auv poke NAME=VALUE …``: post variables to a running community (MOOS uPokeDB).

``NAME=VALUE`` posts a double if VALUE parses as a number, else a string; ``NAME:=VALUE``
always posts a string. A variable the apps declare (``auv interface``) is posted as its
declared type: ``HELM_UPDATE=320`` is text, and ``DESIRED_HEADING=abc`` is refused before
anything is sent (the first value of a variable fixes its type for the whole community).

``--run DIR`` takes the community and port from a run folder. Before posting, poke waits (at
most ``--wait`` s) until some member of the community is alive; if none is, it posts nothing
and exits 1 with one line saying where it looked. The post carries the community's current
time, taken from the newest value already on the bus (so it fits a lockstep or warped run), or
``--time``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from apps.commands.netargs import add_community_arguments, net_from_args, resolve_run, where
from apps.errors import UsageError
from bus.argtypes import number

NAME = "poke"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``auv poke``."""
    add_community_arguments(p)
    p.add_argument("assignments", nargs="+", metavar="NAME=VALUE",
                   help="NAME=12.5 (double), NAME=text or NAME:=12.5 (string)")
    p.add_argument("--time", type=number(), default=None, help="community time to stamp (s)")
    p.add_argument("--source", default="poke", help="source name on the bus")
    p.add_argument("--wait", type=number(0, 3600, units='s'), default=10.0,
                   help="seconds to wait for a member of the community (default 10)")


def parse_assignment(text: str) -> tuple[str, float | str]:
    """Split ``NAME=VALUE`` / ``NAME:=VALUE`` into (name, value)."""
    from bus import wire

    if ":=" in text and text.index(":=") < text.index("=") + 1:
        name, value = text.split(":=", 1)
        return wire.check_name(name.strip()), value
    if "=" not in text:
        raise UsageError(f"{text!r}: expected NAME=VALUE or NAME:=VALUE")
    name, value = text.split("=", 1)
    name = name.strip()
    try:
        wire.check_name(name)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    try:
        num = float(value)
    except ValueError:
        return name, value
    if not math.isfinite(num):
        return name, value
    return name, num


def declared_types() -> dict[str, tuple[str, str, str]]:
    """Variable -> (type, units, app) as the apps' interfaces declare them (``*`` left out)."""
    from apps.launch.mission import APP_KINDS, app_class

    out: dict[str, tuple[str, str, str]] = {}
    for kind in APP_KINDS:
        iface = app_class(kind).INTERFACE
        for v in (*iface.subscribes, *iface.publishes):
            if "*" not in v.name and v.type in ("double", "string"):
                out.setdefault(v.name, (v.type, v.units, kind))
    return out


def typed_assignment(text: str, types: dict[str, tuple[str, str, str]]) -> tuple[str, float | str]:
    """:func:`parse_assignment` in the declared type of the variable (unknown names as parsed).

    A declared string gets the text as typed (``HELM_UPDATE=320`` posts "320").

    Raises
    ------
    UsageError
        Text for a declared double.
    """
    name, value = parse_assignment(text)
    kind, units, app = types.get(name, ("", "", ""))
    forced = ":=" in text and text.index(":=") + 1 == text.index("=")
    if kind == "string":
        return name, text.split(":=" if forced else "=", 1)[1]
    if kind == "double" and isinstance(value, str):
        why = "a string was forced with :=" if forced else f"{value!r} is not a number"
        raise UsageError(f"{name} is a double ({units or 'no units'}) in {app}'s interface; "
                         f"{why}")
    return name, value


def _wait_for_members(c, own: str, timeout: float) -> list[str]:
    deadline = time.monotonic() + timeout
    while True:
        others = [a for a in c.alive(timeout=min(1.0, max(0.2, timeout))) if a != own]
        if others or time.monotonic() >= deadline:
            return others
        time.sleep(0.1)


def run(args: argparse.Namespace) -> int:
    """Wait for a member, post the assignments and print what was posted."""
    from bus.community import Community

    resolve_run(args)
    types = declared_types()
    pairs = [typed_assignment(text, types) for text in args.assignments]
    with Community(args.source, args.community, net=net_from_args(args), port=args.port,
                   retain_received=False) as c:
        members = _wait_for_members(c, args.source, args.wait)
        if not members:
            print(f"auv poke: no member of {where(args)} is alive (waited {args.wait:g} s); "
                  "nothing posted", file=sys.stderr)
            return 1
        t = args.time
        if t is None:
            newest: list[float] = []
            c.register("*", callback=lambda m: newest.append(m.time))
            time.sleep(0.3)
            t = max(newest, default=0.0)
        for name, value in pairs:
            if not c.notify(name, value, t):
                raise UsageError(f"{name}: {c.warnings[-1]}")
            kind = "double" if isinstance(value, float) else "string"
            print(f"{name} = {value!r} ({kind}) at t={t:.3f}")
        time.sleep(0.3)  # let late queries for history reach us before we leave
    return 0
