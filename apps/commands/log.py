"""``auv log``: inspect and export logs (``.alog`` or ``.rrd``).

- ``auv log info LOG [--json]``: variables with type, count, first and last time, sources;
  the file's time span, LOGSTART and entry count; continuation lines joined to multi-line
  values, entries dropped (a garbage value in a numeric variable, an unusable time), and the
  warnings: each a kind, a count and the line of the first case (``--json``: ``warnings`` is a
  list of ``{kind, count, line, variable, message}``).
- ``auv log csv LOG VAR... [--wide] > out.csv``: the variables' samples as CSV. Long form (one row
  per message: ``time,variable,value,source``, in time order) or ``--wide`` (one row per message
  of any chosen variable: ``time`` and the latest value of every chosen variable, empty before
  its first sample). Times are seconds since the log's start; doubles are written to full
  precision, binary values as ``base64:…``.
"""

from __future__ import annotations

import argparse
import base64
import contextlib
import csv
import difflib
import json
import os
import sys
import time
from pathlib import Path

from apps.errors import UsageError
from bus.logs import load_log
from bus.logs.types import Log, LogError, LogWarning

NAME = "log"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the ``info`` and ``csv`` subcommands."""
    sub = p.add_subparsers(dest="what", metavar="WHAT", required=True)
    i = sub.add_parser("info", help="variables, counts, time span, sources")
    i.add_argument("log", metavar="LOG", help=".alog or .rrd file")
    i.add_argument("--json", action="store_true", help="print one JSON object")
    c = sub.add_parser("csv", help="samples of some variables as CSV on stdout")
    c.add_argument("log", metavar="LOG", help=".alog or .rrd file")
    c.add_argument("variables", metavar="VAR", nargs="+", help="variable names")
    c.add_argument("--wide", action="store_true", help="one column per variable (latest values)")


def open_log(path: str | Path) -> Log:
    """Load a log for a command; bad input becomes a :class:`apps.cli.UsageError`."""
    try:
        return load_log(path)
    except LogError as exc:
        raise UsageError(str(exc)) from None


def info(log: Log) -> dict:
    """Summary of a log as a JSON-ready mapping.

    Returns
    -------
    dict
        ``file``, ``format``, ``logstart`` (unix s or None), ``lines`` (entries read),
        ``start``/``end`` (s since the log's start, None if empty), ``continuation_lines``,
        ``dropped`` (entries left out), ``warnings`` (``kind``, ``count``, ``line`` of the
        first, ``variable``, ``message``) and ``variables``: per name ``type``, ``count``,
        ``first``, ``last`` (s), ``sources`` (in order of first appearance) and ``dropped``.
    """
    span = log.span
    return {
        "file": str(log.path),
        "format": log.format,
        "logstart": log.logstart,
        "lines": log.lines,
        "start": None if span is None else span[0],
        "end": None if span is None else span[1],
        "continuation_lines": log.continuation_lines,
        "dropped": sum(log.dropped.values()),
        "warnings": [_warning(w) for w in log.warnings],
        "variables": {
            n: {
                "type": s.kind,
                "count": len(s),
                "first": float(s.times[0]),
                "last": float(s.times[-1]),
                "sources": s.unique_sources(),
                "dropped": log.dropped.get(n, 0),
            }
            for n, s in log.series.items()
        },
    }


def _warning(w: str) -> dict:
    if isinstance(w, LogWarning):
        return w.as_dict()
    return {"kind": "note", "count": 1, "line": None, "variable": None, "message": str(w)}


def _print_info(d: dict) -> None:
    out = sys.stdout
    out.write(f"file       {d['file']} ({d['format']})\n")
    if d["logstart"] is not None:
        utc = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(d["logstart"]))
        out.write(f"logstart   {d['logstart']:.2f} ({utc})\n")
    out.write(f"lines      {d['lines']}\n")
    if d["start"] is not None:
        dur = d["end"] - d["start"]
        out.write(f"span       {_t(d['start'])} .. {_t(d['end'])} s ({_t(dur)} s)\n")
    out.write(f"variables  {len(d['variables'])}\n")
    if d["continuation_lines"]:
        out.write(f"continued  {d['continuation_lines']} continuation lines joined to "
                  "multi-line values\n")
    if d["dropped"]:
        out.write(f"dropped    {d['dropped']} entries (see the warnings)\n")
    for w in d["warnings"]:
        out.write(f"warning    {w['message']}\n")
    if not d["variables"]:
        return
    width = max(20, *(len(n) for n in d["variables"]))
    out.write(f"\n{'VARIABLE':<{width}} {'TYPE':<6} {'COUNT':>7} {'FIRST':>10} {'LAST':>10}  "
              "SOURCES\n")
    for n, v in sorted(d["variables"].items()):
        out.write(f"{n:<{width}} {v['type']:<6} {v['count']:>7} {_t(v['first']):>10} "
                  f"{_t(v['last']):>10}  {','.join(v['sources'])}\n")


def _t(x: float) -> str:
    """A time (s) for a table: ms, or 7 significant digits when it is huge or tiny."""
    return f"{x:.3f}" if abs(x) < 1e7 else f"{x:.7g}"


def _cell(value: object) -> str:
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, bytes):
        return "base64:" + base64.b64encode(value).decode("ascii")
    return "" if value is None else str(value)


def check_variables(log: Log, names: list[str]) -> None:
    """Raise :class:`apps.cli.UsageError` naming the first variable the log does not have."""
    for n in names:
        if n not in log:
            close = difflib.get_close_matches(n, log.names(), n=3)
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            raise UsageError(f"{log.path}: no variable {n!r}{hint}; `auv log info` lists them")


def write_csv(log: Log, names: list[str], out, *, wide: bool = False) -> int:
    """Write the chosen variables of a log as CSV; returns the number of data rows.

    Parameters
    ----------
    log : Log
        The log.
    names : list of str
        Variables (must exist; see :func:`check_variables`).
    out : file-like
        Text stream.
    wide : bool
        One column per variable with latest values, instead of one row per message.
    """
    check_variables(log, names)
    chosen = list(dict.fromkeys(names))
    rows = sorted(
        ((int(k), float(s.times[i]), n, s.values[i], s.sources[i])
         for n in chosen for s in (log[n],) for i, k in enumerate(s.seq)),
    )
    w = csv.writer(out, lineterminator="\n")
    if not wide:
        w.writerow(["time", "variable", "value", "source"])
        for _, t, n, v, src in rows:
            w.writerow([repr(t), n, _cell(float(v) if log[n].numeric else v), src])
        return len(rows)
    w.writerow(["time", *chosen])
    latest = dict.fromkeys(chosen, "")
    for _, t, n, v, _src in rows:
        latest[n] = _cell(float(v) if log[n].numeric else v)
        w.writerow([repr(t), *(latest[c] for c in chosen)])
    return len(rows)


def run(args: argparse.Namespace) -> int:
    """Run ``auv log info`` or ``auv log csv``.

    Names and values that held bytes which are not UTF-8 are written back as those bytes
    (``surrogateescape``), whatever the terminal's encoding settings.
    """
    with contextlib.suppress(AttributeError, ValueError):
        sys.stdout.reconfigure(errors="surrogateescape")
    log = open_log(args.log)
    try:
        if args.what == "info":
            d = info(log)
            if args.json:
                sys.stdout.write(json.dumps(d) + "\n")
            else:
                _print_info(d)
        else:
            check_variables(log, args.variables)
            write_csv(log, args.variables, sys.stdout, wide=args.wide)
        sys.stdout.flush()
    except BrokenPipeError:  # `auv log csv ... | head`: stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    return 0
