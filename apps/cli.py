"""The ``auv`` command line: one subcommand per module in :mod:`apps.commands`.

Each subcommand module is imported only when it is run (``auv --help`` stays fast and does not
import zenoh, rerun or scipy). Bad input exits with status 2 and one clear message. A reader
that closes the pipe early (``auv interface | head``) ends the command quietly with status 141
(128 + SIGPIPE, as a C tool killed by the signal), for every subcommand.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import sys

from apps.errors import UsageError

__all__ = ["COMMANDS", "UsageError", "main"]

#: (subcommand, module, one-line help). Add a line here for a new subcommand.
COMMANDS: list[tuple[str, str, str]] = [
    ("launch", "apps.commands.launch", "run a mission: every app its own process (pAntler)"),
    ("poke", "apps.commands.poke", "post variables to a community (uPokeDB)"),
    ("scope", "apps.commands.scope", "live table of variables, value, source, age (uXMS)"),
    ("bench", "apps.commands.bench", "benchmarks: bus latency/throughput, simulator speed"),
    ("model", "apps.commands.model", "vehicle models: transfer functions, linearisation"),
    ("log", "apps.commands.log", "inspect and convert logs (.alog, .rrd)"),
    ("replay", "apps.commands.replay", "open a run in the Rerun viewer"),
    ("sysid", "apps.commands.sysid", "fit plane models to recorded step missions"),
    ("design", "apps.commands.design", "closed-loop analysis and gain tuning"),
    ("interface", "apps.commands.interface", "the apps' bus variables (type, units, example)"),
    ("bridge", "apps.commands.bridge", "bridges to other buses: `auv bridge moos` (a MOOSDB)"),
    ("forward-design", "apps.commands.forward_design", "the whole design loop: steps, fit, tune, compare"),  # noqa: E501
    ("batch", "apps.commands.batch", "Monte Carlo batches of in-process missions on Dask"),
    ("reproduce", "apps.commands.reproduce", "the thesis's field comparison (T11.1) on the field twin"),  # noqa: E501
]


def _available() -> list[tuple[str, str, str]]:
    out = []
    for name, module, help_ in COMMANDS:
        if importlib.util.find_spec(module) is not None:
            out.append((name, module, help_))
    return out


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``auv``; returns the process exit status."""
    try:
        rc = _main(argv)
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
        return rc
    except BrokenPipeError:
        return _closed_pipe()


def _main(argv: list[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(
        prog="auv",
        description="Caribou AUV autopilot, simulator and identification toolkit.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands = _available()
    # Only the chosen subcommand's module is imported.
    chosen = next((c for c in commands if argv and argv[0] == c[0]), None)
    for name, module, help_ in commands:
        p = sub.add_parser(name, help=help_, description=help_)
        if chosen is not None and chosen[0] == name:
            mod = importlib.import_module(module)
            mod.add_arguments(p)
            p.set_defaults(_run=mod.run)
    args = parser.parse_args(argv)
    if getattr(args, "_run", None) is None:
        parser.print_help()
        return 0 if not argv else 2
    try:
        return int(args._run(args) or 0)
    except UsageError as exc:
        print(f"auv {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


#: Exit status after the reader of stdout went away (128 + SIGPIPE).
CLOSED_PIPE_STATUS = 141


def _closed_pipe() -> int:
    """stdout's reader is gone: point stdout at /dev/null so that the interpreter's last
    flush does not raise again (the recipe of Python's ``signal`` documentation)."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)
    return CLOSED_PIPE_STATUS


if __name__ == "__main__":
    raise SystemExit(main())
