"""Measure the project's current figures and write them into ``docs/results.md``.

``python tools/results.py [--slow] [--only NAME …] [--out FILE] [--list]``

Each section runs ``auv`` commands in a child process (the commands users run, so the figures
are theirs) and renders what they print as JSON:

- fast (the default): the closed-loop figures of ``straight_run`` with the thesis's gain sets,
  ``auv bench sim``, ``auv bench bus``, ``auv bench mission`` and ``auv bench mission
  --inproc``;
- slow (``--slow`` adds them): ``auv forward-design`` against A1, ``auv bench logs``, ``auv
  bench batch``, ``auv bench moos`` (needs a MOOSDB, see :mod:`apps.moosbridge`) and ``auv
  bench view``.

Every section carries the machine it ran on (CPU model, cores, load average before and after)
and the date, because figures on a shared machine are only comparable within one sitting.
Sections not run this time are kept from the existing file as they were, with their own
stamps, so a fast run never throws away slow figures. A section whose command fails is written
as failed (exit status and the last lines of its stderr) and the tool exits 1.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "docs" / "results.md"
#: Seconds a single command may take before the section is marked failed.
TIMEOUT_S = 3 * 3600

#: straight_run's one 300 s hold as 40 s + 260 s: the summary's second leg is 60–300 s (its
#: first 20 s are left out as settling), the window of the thesis's held bands.
SPLIT_PLAN = ("apps.helm.plan=[{leg: hold, heading_deg: 280, depth_m: 4.0, thrust_pct: 58, "
              "duration_s: 40}, {leg: hold, duration_s: 260}]")
#: T11.1's field figures (held heading ±°, pitch ±°, depth ±m) of the gain sets flown there.
T11_1 = {"A1": (2.5, 10.0, 0.50), "B": (2.0, 2.5, 0.10)}


class Failed(Exception):
    """A command of a section failed; the message says how."""


def auv(*args: str, timeout: float = TIMEOUT_S) -> str:
    """Run ``auv ARGS`` with this interpreter in the repository; its stdout (Failed if not 0)."""
    cmd = [sys.executable, "-m", "apps.cli", *args]
    print(f"results: auv {' '.join(args)}", file=sys.stderr, flush=True)
    try:
        done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise Failed(f"`auv {' '.join(args)}` took more than {timeout:.0f} s") from None
    if done.returncode != 0:
        tail = " / ".join(done.stderr.strip().splitlines()[-3:])
        raise Failed(f"`auv {' '.join(args)}` exited {done.returncode}: {tail}")
    return done.stdout


def auv_json(*args: str) -> dict:
    """``auv ARGS --json``: the last line of its stdout as one JSON object."""
    out = auv(*args, "--json").strip().splitlines()
    if not out:
        raise Failed(f"`auv {' '.join(args)} --json` printed nothing")
    return json.loads(out[-1])


def fmt(v) -> str:
    """A value for a table cell: floats to 4 significant digits, the rest as JSON."""
    if isinstance(v, bool) or v is None:
        return json.dumps(v)
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, int | str):
        return str(v)
    return "`" + json.dumps(v, separators=(",", ":")) + "`"


def flatten(d: dict, prefix: str = "") -> dict:
    """Nested dicts as one level of dotted keys (lists stay values)."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def figure_table(res: dict) -> str:
    """Every figure of a benchmark's JSON as a two-column table."""
    rows = ["| figure | value |", "|---|---|"]
    rows += [f"| `{k}` | {fmt(v)} |" for k, v in flatten(res).items()]
    return "\n".join(rows)


# --- the sections ----------------------------------------------------------------------------

def straight_run() -> str:
    """straight_run in one process, seed 1, with A1, A2, B and the position-check swing."""
    cases = [("A1", False), ("A2", False), ("B", False), ("A1", True), ("B", True)]
    rows = ["| faults | gains | heading ± (RMS) | pitch ± | depth ± (RMS) | T11.1 field ± |",
            "|---|---|---|---|---|---|"]
    with tempfile.TemporaryDirectory(prefix="results-straight-") as tmp:
        for gains, swing in cases:
            out = Path(tmp) / f"{gains}-{int(swing)}"
            auv("launch", "straight_run", "--inproc", "--seed", "1", "--no-rrd", "--out",
                str(out), "-D", f"gains={gains}", "-D",
                f"apps.sim.position_check={'true' if swing else 'false'}", "-D", SPLIT_PLAN)
            leg = json.loads((out / "summary.json").read_text())["legs"][1]
            h, p, d = leg["heading_deg"], leg["pitch_deg"], leg["depth_m"]
            field = T11_1.get(gains) if not swing else None
            ref = f"±{field[0]}° / ±{field[1]}° / ±{field[2]} m" if field else ""
            rows.append(f"| {'offset + swing' if swing else '−6° rudder offset'} | {gains} | "
                        f"±{h['band'] / 2:.2f}° ({h['rms']:.2f}°) | ±{p['band'] / 2:.2f}° | "
                        f"±{d['band'] / 2:.3f} m ({d['rms']:.3f} m) | {ref} |")
    return ("`auv launch straight_run --inproc --seed 1 -D gains=G` (300 s at 4 m, 280°, 58 % "
            "thrust, nonlinear Caribou with the −6° rudder offset, noise on; `-D "
            "apps.sim.position_check=true` adds the stepper's periodic −10° swing). The plan is "
            "split at 40 s so that the launch summary's second leg gives the figures over "
            "60–300 s, after the start's transient: ± is half the peak-to-peak of the error "
            "(T11.1's ± figures), RMS about the goal (a steady offset counts).\n\n"
            + "\n".join(rows))


def bench(what: str, *extra: str, about: str) -> Callable[[], str]:
    """A section that runs ``auv bench WHAT EXTRA --json`` and lists its figures."""
    def run() -> str:
        res = auv_json("bench", what, *extra)
        cmd = " ".join(("auv bench", what, *extra))
        return f"`{cmd}`: {about}\n\n" + figure_table(res)
    return run


def forward_design() -> str:
    """``auv forward-design`` with its defaults, A1 against the new gains."""
    with tempfile.TemporaryDirectory(prefix="results-fd-") as tmp:
        res = auv_json("forward-design", "--quiet", "--out", str(Path(tmp) / "fd"))
    unsettled = res.get("unsettled") or {}

    def cell(gains: str, mission: str, metric: str) -> str:
        v = res.get(gains, {}).get(mission, {}).get(metric)
        censored = metric.startswith("settling") and mission in unsettled.get(gains, ())
        return (">" if censored else "") + fmt(v)

    rows = ["| mission | figure | A1 | new |", "|---|---|---|---|"]
    for mission, figs in res.get("A1", {}).items():
        rows += [f"| {mission} | {metric} | {cell('A1', mission, metric)} | "
                 f"{cell('new', mission, metric)} |" for metric in figs]
    gains = figure_table(res.get("gains_new", {}))
    return ("`auv forward-design` with no options (the nonlinear Caribou with the −6° offset, "
            f"noise on, seed 1); {fmt(res.get('wall_time_s'))} s of wall time. Every figure: "
            "smaller is better; bands are half the peak-to-peak; `>` marks a settling time "
            "censored at the leg's end (the run had not settled).\n\n" + "\n".join(rows)
            + "\n\nThe new gains:\n\n" + gains)


@dataclass(frozen=True)
class Section:
    """One measured part of the results page."""

    name: str
    title: str
    slow: bool
    run: Callable[[], str]


SECTIONS = (
    Section("straight_run", "Closed loop: straight_run with the thesis's gains", False,
            straight_run),
    Section("sim", "Simulator speed", False,
            bench("sim", about="simulated seconds per wall second of the nonlinear model "
                               "(RK4, 100 Hz).")),
    Section("bus", "Bus latency", False,
            bench("bus", about="one-way latency between two processes over Zenoh, "
                               "throughput and a 100,000-message burst, beside the same "
                               "ping-pong between two C++ libMOOS clients through a MOOSDB "
                               "(`moos_*`; built on first use).")),
    Section("mission", "Missions as processes", False,
            bench("mission", about="rudder_steps in lockstep, every app its own process: "
                                   "real-time factor of the whole run and of its running "
                                   "part, CPU per 0.1 s tick.")),
    Section("inproc", "Missions in one process", False,
            bench("mission", "--inproc", "--reps", "3",
                  about="rudder_steps in the in-process runner (whole run, running part, "
                        "without the .rrd, without the logger; medians of 3) beside the "
                        "simulator alone and the multi-process run of the same sitting.")),
    Section("forward_design", "Forward design against A1", True, forward_design),
    Section("logs", "Reading and converting logs", True,
            bench("logs", about="a 100 MB .alog made from the shared real log: MB/s of "
                                "reading it, converting it to .rrd and reading the .rrd, "
                                "beside the floors (bytes and lines; Rerun's own reader).")),
    Section("batch", "Monte Carlo batch", True,
            bench("batch", "--fresh", "--out", "runs/results_batch",
                  about="200 straight runs with two coefficients drawn, on 2 workers.")),
    Section("moos", "MOOS bridge", True,
            bench("moos", about="MOOS client → MOOSDB → bridge → Zenoh app beside MOOS "
                                "client → MOOSDB → MOOS client, at 1 kHz and in a burst.")),
    Section("view", "Live viewer", True,
            bench("view", about="rudder_steps in lockstep: wall time without a viewer, with "
                                "a live one, one never there and one killed mid-mission.")),
)


# --- the machine and the page ----------------------------------------------------------------

def machine() -> str:
    """CPU model and cores of this machine."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}"


def commit() -> str:
    """The checked-out commit, with ``+changes`` when the tree differs from it."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, text=True,
                              capture_output=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                                ".", ":!docs/results.md"],
                               cwd=ROOT, text=True, capture_output=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + (" +changes" if dirty else "")


def load() -> str:
    """The 1-minute load average."""
    return f"{os.getloadavg()[0]:.1f}"


def measure(section: Section) -> tuple[str, bool]:
    """Run one section; its Markdown block (between markers) and whether it succeeded."""
    t0, load0, when, at = time.monotonic(), load(), datetime.now(UTC), commit()
    try:
        body, ok = section.run(), True
    except (Failed, json.JSONDecodeError, KeyError, OSError) as exc:
        body, ok = f"**Failed**: {exc}", False
    stamp = (f"*Measured {when:%Y-%m-%d %H:%M} UTC on {machine()}; load average {load0} → "
             f"{load()}; commit {at}; {time.monotonic() - t0:.0f} s.*")
    block = (f"<!-- section:{section.name} -->\n## {section.title}\n\n{stamp}\n\n{body}\n"
             f"<!-- /section:{section.name} -->")
    return block, ok


def existing(path: Path) -> dict[str, str]:
    """The section blocks of an existing results page, by name."""
    if not path.exists():
        return {}
    text = path.read_text()
    pat = r"(<!-- section:(\w+) -->.*?<!-- /section:\2 -->)"
    return {m.group(2): m.group(1) for m in re.finditer(pat, text, re.S)
            if "Not measured yet" not in m.group(1)}


def page(blocks: dict[str, str]) -> str:
    """The whole page: the header, then every section in SECTIONS order."""
    head = ("# Results\n\nThe current measured figures, written by `python tools/results.py` "
            "(fast sections) and `python tools/results.py --slow` (all). Each section says "
            "when and on what machine it was measured: on a shared machine compare figures "
            "only within a section, where each benchmark prints its baseline beside it. What "
            "each benchmark measures: [benchmarks.md](benchmarks.md).")
    parts = [head]
    for s in SECTIONS:
        parts.append(blocks.get(s.name) or
                     f"<!-- section:{s.name} -->\n## {s.title}\n\nNot measured yet: "
                     f"`python tools/results.py --only {s.name}`"
                     f"{' (a slow section)' if s.slow else ''}.\n<!-- /section:{s.name} -->")
    return "\n\n".join(parts) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Parse the options, run the chosen sections, write the page."""
    p = argparse.ArgumentParser(prog="tools/results.py", description=__doc__.split("\n")[0])
    p.add_argument("--slow", action="store_true", help="also the slow sections")
    p.add_argument("--only", nargs="+", metavar="NAME", choices=[s.name for s in SECTIONS],
                   help="only these sections")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help="the page (docs/results.md)")
    p.add_argument("--list", action="store_true", help="list the sections and exit")
    args = p.parse_args(argv)
    if args.list:
        for s in SECTIONS:
            print(f"{s.name:16s} {'slow' if s.slow else 'fast'}  {s.title}")
        return 0
    chosen = [s for s in SECTIONS if (s.name in args.only if args.only else args.slow or
                                      not s.slow)]
    blocks, failed = existing(args.out), []
    for s in chosen:
        blocks[s.name], ok = measure(s)
        if not ok:
            failed.append(s.name)
        args.out.write_text(page(blocks))  # after each section: nothing measured is lost
        print(f"results: {s.name} {'done' if ok else 'FAILED'}", file=sys.stderr, flush=True)
    print(f"results: wrote {args.out}" + (f"; failed: {', '.join(failed)}" if failed else ""),
          file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
