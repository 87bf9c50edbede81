"""Compare the .alogs of two sets of runs, mission by mission: same lines, and how far NAV_* moved.

Usage: ``python tools/compare_alogs.py BASE NEW`` where BASE and NEW hold ``run-<mission>/``
folders (as ``/work/notes/baseline_alogs.sh REPO OUTDIR`` writes them). For each mission it
prints whether the entry lines are identical (header lines, which name the file and the
time, left out; the run folder's path, which the logger posts, read as one name), and over
the NAV_* variables the largest max and RMS difference relative to the variable's own scale
(max |a − b| / max |a|, RMS(a − b) / RMS(a)). Exit 1 when a mission differs by more than
``--rtol`` (1e-9) RMS relative, or its NAV_* samples do not line up.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from bus.logs import load_log


def _entries(path: Path) -> list[str]:
    """Entry lines, the run folder's path (which the logger posts) replaced by ``<run>``."""
    folder = str(path.parent)
    with open(path, encoding="utf-8", errors="replace") as f:
        return [ln.replace(folder, "<run>") for ln in f if not ln.startswith("%%")]


def compare(base: Path, new: Path) -> dict:
    """Figures of one mission's two .alogs (see the module docstring)."""
    a, b = load_log(base), load_log(new)
    out = {"identical": _entries(base) == _entries(new), "max_rel": 0.0, "rms_rel": 0.0,
           "worst": "", "aligned": True}
    for name in a.names():
        if not name.startswith("NAV_"):
            continue
        sa, sb = a[name], b.series.get(name)
        if sb is None or len(sa) != len(sb) or not np.array_equal(sa.times, sb.times):
            out["aligned"] = False
            continue
        x, y = sa.values.astype(float), sb.values.astype(float)
        d = x - y
        scale_max = max(float(np.abs(x).max()), 1e-300)
        scale_rms = max(float(np.sqrt(np.mean(x * x))), 1e-300)
        mx = float(np.abs(d).max()) / scale_max
        rms = float(np.sqrt(np.mean(d * d))) / scale_rms
        if rms > out["rms_rel"]:
            out["worst"] = name
        out["max_rel"] = max(out["max_rel"], mx)
        out["rms_rel"] = max(out["rms_rel"], rms)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--rtol", type=float, default=1e-9)
    args = ap.parse_args(argv)
    bad = 0
    print(f"{'mission':<20} {'lines':<10} {'NAV max rel':>12} {'NAV RMS rel':>12}  worst")
    for run in sorted(args.base.glob("run-*")):
        mission = run.name[4:]
        logs = sorted(run.glob("*.alog"))
        other = sorted((args.new / run.name).glob("*.alog"))
        if not logs or not other:
            print(f"{mission:<20} missing")
            bad += 1
            continue
        r = compare(logs[0], other[0])
        same = "identical" if r["identical"] else ("differ" if r["aligned"] else "unaligned")
        print(f"{mission:<20} {same:<10} {r['max_rel']:12.3g} {r['rms_rel']:12.3g}  "
              f"{r['worst']}")
        bad += (not r["aligned"]) or r["rms_rel"] > args.rtol
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
