"""``auv bridge moos``: run the MOOS bridge app against a MOOSDB (the same app as in missions).

::

    auv bridge moos --server HOST:PORT --community NAME [--port ZPORT]
                    [--to-moos PATTERN…] [--from-moos PATTERN…] [--moos-name N] [--warp W]

The bridge flags become the app's configuration (over ``--config FILE`` if given); every
other app flag (``--community``, ``--port``, ``--connect``, ``--warp``, ``--name`` …) is the
app's own. Started alone, the bridge is the first member of its community, so
``auv scope --community NAME --port ZPORT`` and ``auv poke`` reach it.
"""

from __future__ import annotations

import argparse
import json

from apps.errors import UsageError
from bus.argtypes import number

NAME = "bridge"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``auv bridge moos`` and its flags."""
    from bus.process import common_arguments

    sub = p.add_subparsers(dest="kind", metavar="KIND", required=True)
    m = sub.add_parser("moos", help="relay variables between this community and a MOOSDB",
                       description=__doc__.split("\n\n")[0])
    before = set(map(id, m._actions))
    common_arguments(m)
    m.set_defaults(_app_actions=[a for a in m._actions if id(a) not in before])
    m.add_argument("--server", default=None, metavar="HOST:PORT",
                   help="the MOOSDB (default 127.0.0.1:9000)")
    m.add_argument("--to-moos", nargs="+", action="extend", default=None, metavar="PATTERN",
                   help="bus -> MOOSDB: PATTERN[->NAME] (default NAV_*)")
    m.add_argument("--from-moos", nargs="+", action="extend", default=None, metavar="PATTERN",
                   help="MOOSDB -> bus: PATTERN[->NAME][@PERIOD_S] (default "
                        "DESIRED_HEADING DESIRED_DEPTH DESIRED_THRUST)")
    m.add_argument("--moos-name", default=None, help="client name at the MOOSDB")
    m.add_argument("--moos-warp", type=number(0, 1000, above=True), default=None,
                   help="the MOOS community's time warp (default: read off the MOOSDB)")


def app_argv(args: argparse.Namespace) -> list[str]:
    """The bridge app's command line for these arguments (the config as ``--config-json``)."""
    mapping: dict = {}
    if args.config_json is not None or args.config is not None:
        try:
            if args.config_json is not None:
                mapping = json.loads(args.config_json)
            else:
                import yaml

                with open(args.config, encoding="utf-8") as f:
                    mapping = yaml.safe_load(f) or {}
        except (OSError, ValueError) as exc:
            raise UsageError(f"bridge configuration: {exc}") from None
        if not isinstance(mapping, dict):
            raise UsageError("bridge configuration: expected a mapping of keys")
    for key in ("server", "to_moos", "from_moos", "moos_name", "moos_warp"):
        v = getattr(args, key)
        if v is not None:
            mapping[key] = v
    out: list[str] = []
    for a in args._app_actions:
        if a.dest in ("config", "config_json", "help") or not a.option_strings:
            continue
        v = getattr(args, a.dest)
        if v == a.default:
            continue
        flag = a.option_strings[-1]
        if a.nargs == 0:
            out.append(flag)
        elif isinstance(v, list):
            for x in v:
                out += [flag, str(x)]
        else:
            out += [flag, str(v)]
    return [*out, "--config-json", json.dumps(mapping)]


def run(args: argparse.Namespace) -> int:
    """Run the bridge until SIGINT/SIGTERM."""
    from apps.moosbridge.app import MoosBridgeApp
    from bus.process import run_app

    return run_app(MoosBridgeApp, app_argv(args))
