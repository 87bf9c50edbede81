"""``auv forward-design``: the whole design loop — steps, fit, tune, compare.

``auv forward-design [--truth VEHICLE_OR_SET] [--out DIR] [--json] [-D [MISSION:]KEY=VALUE …]``

Flies the step missions on the truth, identifies the planes, tunes new gains on the fit and
compares both gain sets on the §11 missions, every mission with the apps in this process.
Modules: :mod:`.missions` (flying, progress, errors), :mod:`.pipeline` (the steps),
:mod:`.report` (the table and ``summary.md``), :mod:`.censored` (ratios of censored figures).
The method step by step, the report folder and the JSON: ``docs/forward_design.md``.
"""

from __future__ import annotations

import argparse
import json
import sys

from apps.commands.forward_design.missions import PipelineError, Say
from apps.errors import UsageError
from apps.jsonutil import jsonable as _jsonable
from bus.argtypes import SEED, number

NAME = "forward-design"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``auv forward-design``."""
    p.add_argument("--truth", default="caribou_extended", metavar="VEHICLE_OR_SET",
                   help="what the simulator flies: a vehicle (name or path; nonlinear model), "
                        "a linear set of the start vehicle (e.g. C1_3) or VEHICLE:SET "
                        "(default caribou_extended)")
    p.add_argument("--start", default="caribou_extended:A", metavar="VEHICLE:SET",
                   help="vehicle file and linear set to start from (default caribou_extended:A)")
    p.add_argument("--gains", default="A1", help="gain set flown first (default A1)")
    p.add_argument("--name", default="new", help="name of the new gain set (default new)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="report folder (default runs/forward_design-<time>)")
    p.add_argument("--json", action="store_true", help="print the final table as JSON")
    p.add_argument("--seed", type=SEED, default=1, help="noise seed of every mission (default 1)")
    p.add_argument("--position-check", action="store_true",
                   help="also the stepper's periodic −10° rudder swing (the other field fault)")
    off = p.add_mutually_exclusive_group()
    off.add_argument("--offset-deg", type=number(-45, 45, units='deg'), default=None,
                     metavar="X",
                     help="rudder zero offset held in the yaw fit (default: fitted, as the "
                          "field found its −6°, §9.2)")
    off.add_argument("--estimate-offset", action="store_true",
                     help="fit the rudder zero offset (the default)")
    p.add_argument("--yaw-window-s", type=float,
                   default=None, metavar="S",
                   help="seconds of each rudder step fitted (default: auv sysid's windows, "
                        "each step and its recovery while the record stays linear)")
    p.add_argument("--yaw-step-deg", type=number(0, 10, units='deg'), default=None,
                   metavar="D",
                   help="fly the rudder steps at ±D about the straight-running rudder "
                        "command (0: the mission's own steps; default 2.5 on a truth whose "
                        "stepper makes the position check, else 0)")
    p.add_argument("--elevator-steps-deg", type=number(0, 15, units='deg'), nargs="+",
                   default=None, metavar="D",
                   help="the sizes the elevator steps are flown at, in turn (deg; 0: the "
                        "mission's own, 3 to 15°). Default 3 5, the thesis's usable steps "
                        "(Fig. 9.5), on a truth flown as the field vehicle (its stepper "
                        "makes the position check), else 0")
    p.add_argument("--pitch-window-s", type=float,
                   default=None, metavar="S",
                   help="seconds of each elevator step fitted (default: auv sysid's windows)")
    p.add_argument("--tune-speeds", type=float,
                   nargs="*", default=[1.0, 2.0], metavar="U",
                   help="speeds (m/s) the design must also hold at, besides the mission and "
                        "fit speeds (default 1.0 2.0)")
    p.add_argument("--no-start-plane", action="store_true",
                   help="tune on the fitted sets only, even when a plane's fit is inadequate "
                        "(default: the start model's plane joins the sets then)")
    p.add_argument("--noise-margin", type=float, default=0.8, metavar="F",
                   help="the new gains may pass at most F times the start gains' sensor-noise "
                        "fin jitter, and drive at most F times their depth wander from it "
                        "(default 0.8)")
    p.add_argument("--desired-rate-tau-s", type=float,
                   default=0.6, metavar="S",
                   help="the new gains fly with the pitch app's low-pass of this time constant "
                        "on the desired-pitch rate (0: none, as A1; default 0.6 = three depth "
                        "ticks, corner 1.7 rad/s: at the pitch loop's bandwidth, above the "
                        "depth loop's); the tuner models it")
    p.add_argument("--goal", action="append", default=[], metavar="KEY=VALUE",
                   help="a tuner goal (vehicle.design.goals.TuneGoals field, value as "
                        "YAML), e.g. --goal 'overshoot={heading: 0.1, depth: 0.1}'")
    p.add_argument("--reuse-steps", metavar="DIR", default=None,
                   help="identify from the step missions of an earlier report folder DIR "
                        "instead of flying them")
    p.add_argument("--tune-maxiter", type=int, default=30, metavar="N",
                   help="generations of the tuner's search per stage (default 30)")
    p.add_argument("--tune-popsize", type=int, default=8, metavar="N",
                   help="population factor of the tuner's search (default 8)")
    p.add_argument("--straight-s", type=number(0, 1e6, above=True, units='s'),
                   default=400.0, metavar="S",
                   help="length of the straight run (default 400; the mission file has 300)")
    p.add_argument("--settle-s", type=float, default=250.0, metavar="S",
                   help="straight run: seconds left out before the figures (default 250)")
    p.add_argument("--trim-s", type=float, default=None, metavar="S",
                   help="the new gains must trim the rudder bias and the depth trim to within "
                        "the sensor noise in S seconds at the mission speed (the tuner's "
                        "trim_s; default 0.8 × --settle-s: trimmed before the straight run's "
                        "figures start, with 20 %% to spare; 0: no requirement)")
    p.add_argument("--leg-s", type=float, default=None, metavar="S",
                   help="length of each leg of the heading and depth changes (default: the "
                        "mission files' 120 s)")
    p.add_argument("-D", dest="defines", action="append", default=[],
                   metavar="[MISSION:]KEY=VALUE",
                   help="mission override for every mission, or only MISSION's")
    p.add_argument("--serial", action="store_true",
                   help=argparse.SUPPRESS)  # no effect: tuning and flying share this process
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def _goals(items: list[str]) -> dict:
    import yaml

    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise UsageError(f"--goal {item!r}: expected KEY=VALUE")
        try:
            out[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise UsageError(f"--goal {item!r}: {exc}") from None
    return out


def _check_args(args) -> None:
    args.goal = _goals(args.goal)
    for name in ("yaw_window_s", "pitch_window_s", "straight_s"):
        if getattr(args, name) is not None and not getattr(args, name) > 0:
            raise UsageError(f"--{name.replace('_', '-')} must be positive")
    if args.leg_s is not None and not args.leg_s > 0:
        raise UsageError("--leg-s must be positive")
    if args.trim_s is not None and not 0.0 <= args.trim_s <= 3600.0:
        raise UsageError(f"--trim-s {args.trim_s:g}: expected seconds in [0, 3600]")
    if not 0 <= args.settle_s < args.straight_s:
        raise UsageError(f"--settle-s {args.settle_s:g} must be in [0, --straight-s "
                         f"{args.straight_s:g})")
    if args.tune_maxiter < 1 or args.tune_popsize < 4:
        raise UsageError("--tune-maxiter must be >= 1 and --tune-popsize >= 4")
    if not args.noise_margin > 0:
        raise UsageError("--noise-margin must be positive")
    if not 0.0 <= args.desired_rate_tau_s <= 10.0:
        raise UsageError("--desired-rate-tau-s must be in [0, 10] s")
    if any(not u > 0 for u in args.tune_speeds):
        raise UsageError("--tune-speeds must be positive speeds (m/s)")


def run(args: argparse.Namespace) -> int:
    """Run the pipeline; print the table (or JSON)."""
    from apps.commands.forward_design.pipeline import pipeline

    _check_args(args)
    say = Say(args.quiet)
    try:
        doc = pipeline(args, say)
    except PipelineError as exc:
        print(f"auv forward-design: {exc}", file=sys.stderr)
        return 1
    if args.json:
        out = {"A1": doc["table"]["A1"], "new": doc["table"]["new"],
               "gains_new": doc["gains_new"], "unsettled": doc["unsettled"],
               "report": doc["report"], "wall_time_s": doc["wall_time_s"]}
        print(json.dumps(out, default=_jsonable))
        return 0
    from apps.commands.forward_design.report import format_table, roots_text

    print(f"forward design on {doc['truth']} (faults {doc['faults']}, noise on): "
          f"{args.gains} vs new gains '{args.name}'")
    from vehicle.design.performance import NoiseFloor

    floors = {m: NoiseFloor(**f) for m, f in doc.get("floors", {}).items()}
    print(format_table(doc["table"], doc["details"], floors))
    from apps.commands.forward_design.censored import worst_text

    print(f"A1's worst figure relative to the goals: {worst_text(doc)}")
    g = doc["gains_new"]
    if doc.get("desired_rate_tau_s"):
        print(f"new gains fly with the pitch app's desired-rate low-pass "
              f"desired_rate_tau_s = {doc['desired_rate_tau_s']:g} s (A1 without)")
    print("new gains: " + "; ".join(
        f"{k} kp {v['kp']:.4g} kd {v['kd']:.4g} ki {v['ki']:.4g} limit {v['ki_limit']:.4g}"
        for k, v in g.items()))
    for plane in ("yaw", "pitch"):
        f = doc["fits"][plane]
        print(f"{plane} fit: U {f['U']:.2f} m/s, RMS {f['rms_before']:.3f} -> "
              f"{f['rms_after']:.3f} deg/s, poles {roots_text(f['key']['poles'])} rad/s")
    print(f"report: {doc['report']} (summary.md); wall time {doc['wall_time_s']:.0f} s")
    return 0


