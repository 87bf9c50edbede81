"""Community and network arguments shared by the human tools (``auv poke``, ``auv scope``).

``--run DIR`` reads the community and its rendezvous port from a run folder's ``mission.json``
(written by ``auv launch`` before any app starts), so that a running mission is reached by the
folder the launcher printed, without copying its random community name and port.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from apps.errors import UsageError
from bus.netconf import DEFAULT_PORT, NetConfig
from bus.process import network_arguments


def add_community_arguments(p: argparse.ArgumentParser) -> None:
    """``--run``, ``--community``, ``--port``, ``--connect``, ``--listen``, ``--zenoh-config``."""
    network_arguments(p)
    p.add_argument("--run", default=None, metavar="DIR",
                   help="a run folder of `auv launch`: its community and port (mission.json)")


def run_community(run_dir: str | Path) -> tuple[str, int]:
    """The community name and rendezvous port of a run folder (from its ``mission.json``).

    Raises
    ------
    UsageError
        No run folder, no readable ``mission.json``, or one without community and port.
    """
    d = Path(run_dir)
    path = d / "mission.json"
    if not d.is_dir():
        raise UsageError(f"--run {d}: no such folder (give the run folder `auv launch` printed)")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UsageError(f"--run {d}: no mission.json there (not a run folder of auv launch?)"
                         ) from None
    except (OSError, ValueError) as exc:
        raise UsageError(f"{path}: cannot read: {exc}") from None
    community, port = doc.get("community"), doc.get("port")
    if not isinstance(community, str) or not isinstance(port, int):
        raise UsageError(f"{path}: expected 'community' (text) and 'port' (a number)")
    if (d / "launch.secure.json").exists():
        raise UsageError(f"--run {d}: a secure run (--secure) admits only its own apps, "
                         "with their credentials")
    return community, port


def resolve_run(args: argparse.Namespace) -> None:
    """Fill ``args.community`` and ``args.port`` from ``--run DIR`` (in place).

    ``--run`` with an explicit ``--community`` or ``--port`` is refused: which one is meant?
    """
    if getattr(args, "run", None) is None:
        return
    if args.community != "default" or args.port != DEFAULT_PORT or args.connect:
        raise UsageError("--run DIR names the community and port: leave out --community, "
                         "--port and --connect")
    args.community, args.port = run_community(args.run)


def where(args: argparse.Namespace) -> str:
    """Where the tool looked, for messages: ``community 'x' on port 9300`` (or the endpoints)."""
    at = (f"via {', '.join(args.connect)}" if args.connect
          else f"on 127.0.0.1 port {args.port}")
    return f"community {args.community!r} {at}"


def net_from_args(args: argparse.Namespace) -> NetConfig:
    """The :class:`NetConfig` the arguments describe."""
    return NetConfig(connect=tuple(args.connect),
                     listen=tuple(args.listen) or ("tcp/127.0.0.1:0",),
                     config_file=args.zenoh_config)
