#!/usr/bin/env python3
"""Run the test suite while N CPU-bound processes run beside it; report each test that failed.

The suite must hold on a busy machine: a test that races the clock fails here first. Usage::

    .venv/bin/python tools/loadcheck.py                 # the whole suite beside 1 busy process
    .venv/bin/python tools/loadcheck.py -n 2 -m process # the process tests beside 2
    .venv/bin/python tools/loadcheck.py --rounds 2      # twice in a row

pytest runs as the README's test command runs it (its options are read from ``.ci/run``: on
parallel workers); everything after ``--`` goes to pytest as is (``-- -n 0``: one process). The
busy processes spin in pure Python (one core each) and are ended, by PID, when the run ends.
The exit status is pytest's of the last failing round (0 when every round passed); a line per
round gives its time, its counts and the failures.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _spin() -> None:  # pragma: no cover - runs in the busy processes
    x = 0
    while True:
        x = (x * 1103515245 + 12345) & 0x7FFFFFFF


def ci_pytest_args(ci: Path = ROOT / ".ci" / "run") -> list[str]:
    """The options the README's test command (= ``.ci/run``) gives ``python -m pytest``."""
    for line in ci.read_text().splitlines():
        words = shlex.split(line, comments=True)
        for k in range(len(words) - 1):
            if words[k:k + 2] == ["-m", "pytest"]:
                rest = words[k + 2:]
                return rest[:rest.index("&&")] if "&&" in rest else rest
    raise ValueError(f"{ci}: no 'python -m pytest' command")


def _round(pytest_args: list[str]) -> tuple[int, float, str, list[str]]:
    t0 = time.monotonic()
    cmd = [sys.executable, "-m", "pytest", *ci_pytest_args(), "-rf", *pytest_args]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.monotonic() - t0
    lines = proc.stdout.splitlines()
    failed = [ln.split(" ", 1)[1].split(" - ")[0] for ln in lines
              if ln.startswith(("FAILED ", "ERROR "))]
    counts = next((re.sub(r" in [\d.]+s.*$", "", ln.strip("= ")) for ln in reversed(lines)
                   if re.search(r"\d+ (passed|failed)", ln)), "no summary")
    return proc.returncode, wall, counts, failed


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("-n", "--busy", type=int, default=1, help="CPU-bound processes (default 1)")
    p.add_argument("-m", dest="marker", default=None, help="pytest -m expression")
    p.add_argument("--rounds", type=int, default=1, help="runs in a row (default 1)")
    args, rest = p.parse_known_args(argv)
    rest = [a for a in rest if a != "--"]
    if args.busy < 0 or args.rounds < 1:
        p.error("-n must be >= 0 and --rounds >= 1")
    pytest_args = (["-m", args.marker] if args.marker else []) + rest
    busy = [mp.Process(target=_spin, daemon=True) for _ in range(args.busy)]
    for b in busy:
        b.start()
    print(f"loadcheck: {args.busy} busy process(es) (pids {[b.pid for b in busy]}) on "
          f"{os.cpu_count()} cores; pytest {' '.join(pytest_args) or '(whole suite)'}",
          flush=True)
    rc = 0
    try:
        for r in range(1, args.rounds + 1):
            code, wall, counts, failed = _round(pytest_args)
            load = os.getloadavg()[0]
            print(f"round {r}: {counts} in {wall / 60:.1f} min (load {load:.1f})", flush=True)
            for name in failed:
                print(f"  failed: {name}", flush=True)
            if code != 0:
                rc = code
    finally:
        for b in busy:
            b.terminate()
            b.join(5)
    return rc


if __name__ == "__main__":
    raise SystemExit(main())
