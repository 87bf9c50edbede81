"""``auv design``: closed-loop analysis, gain tuning and robustness (§8, issue 7).

- ``auv design --vehicle V --set SET --gains GAINS [--json] [--plot DIR]``: per loop the
  closed-loop poles, the dominant (slowest oscillatory) pair with its damping ratio and natural
  frequency, the −3 dB bandwidth, the slowest pole and the gain and phase margins; ``--plot``
  writes one root-locus PNG per loop. Loop structure: :mod:`vehicle.design.analysis`.
- ``auv design --vehicle V --set SET --tune [--name NEW] [--out FILE] [--speeds S1,S2,...]
  [--json] [--plot DIR]``: tune heading PID, pitch PD and depth PI on SET with the goals also
  checked at the speed sets (:mod:`vehicle.design.objective`, :mod:`vehicle.design.search`),
  print the new gain set (default name ``T_<SET>``) and the robustness table of the new gains,
  B and A1; ``--out`` writes a copy of the vehicle file with the new set.
- ``auv design --robustness --gains G1,G2 [--set SET] [--sets S1,S2,...] [--json]``: the
  robustness table alone (:mod:`vehicle.design.robust`), flagging unstable speeds.

Speed-set tokens: a set name of the file, a speed (the nominal set carried there by the T9.3
law) or ``buildup:U`` (the vehicle's own analytic model at U). Progress of ``--tune`` goes
to stderr.
"""

from __future__ import annotations

import argparse
import json

from apps.commands.design.plots import root_locus_pngs
from apps.commands.design.robust import run_robustness
from apps.commands.design.tune import run_tune
from apps.commands.vehicles import DEFAULT_VEHICLE, fmt_root, fmt_roots, pick, resolve_vehicle

NAME = "design"
#: Speed sets the tuner checks its goals at, besides the nominal one.
DEFAULT_SPEEDS = "C1_0,C1_5,C2_0,1.0,2.0"
#: Sets of the robustness report (1.0–2.0 m/s, the thesis's and the vehicle's own models).
DEFAULT_REPORT_SETS = "C1_0,C1_3,C1_5,C2_0,1.0,2.0,buildup:1.0,buildup:1.5,buildup:2.0"
#: Gain sets compared with the tuned one (those present in the file).


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``auv design``."""
    p.add_argument("--vehicle", default=DEFAULT_VEHICLE, metavar="NAME|PATH",
                   help=f"packaged vehicle name or YAML path (default {DEFAULT_VEHICLE})")
    p.add_argument("--set", default="A", help="linear parameter set (T9.3), default A")
    p.add_argument("--gains", default="A1",
                   help="gain set (T10.1), default A1; with --robustness a comma list")
    p.add_argument("--reference-path", choices=("error", "measurement", "integral"),
                   default="error",
                   help="analysis: what the reference drives: whole PID on the error (thesis), "
                        "P+I only (derivative on the measured rate), or I only")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--tune", action="store_true",
                      help="search new gains on --set (goals also at --speeds)")
    mode.add_argument("--robustness", action="store_true",
                      help="robustness table of --gains over --sets")
    p.add_argument("--name", default=None, help="--tune: name of the new gain set (T_<set>)")
    p.add_argument("--out", default=None, metavar="FILE",
                   help="--tune: write a copy of the vehicle file with the new gain set")
    p.add_argument("--speeds", default=DEFAULT_SPEEDS, metavar="S1,S2,...",
                   help=f"--tune: speed sets for the goals (default {DEFAULT_SPEEDS})")
    p.add_argument("--sets", default=DEFAULT_REPORT_SETS, metavar="S1,S2,...",
                   help=f"robustness table sets after --set (default {DEFAULT_REPORT_SETS})")
    p.add_argument("--objective", choices=("integral", "sigma"), default="integral",
                   help="--tune: heading/depth maximise the integral action (default) or the "
                        "slowest pole's decay rate")
    p.add_argument("--cascade", choices=("joint", "sequential"), default="joint",
                   help="--tune: pitch and depth together (default) or pitch first")
    p.add_argument("--overshoot-heading", type=float, default=None, metavar="FRAC",
                   help="--tune: max heading step overshoot (default 0.07)")
    p.add_argument("--overshoot-depth", type=float, default=None, metavar="FRAC",
                   help="--tune: max depth step overshoot (default 0.05)")
    p.add_argument("--rudder-bias-deg", type=float, default=None,
                   help="--tune: rudder bias the heading integral must trim (default 8)")
    p.add_argument("--elevator-trim-deg", type=float, default=None,
                   help="--tune: trim elevator at 1.5 m/s the depth integral must hold "
                        "(default 0.9)")
    p.add_argument("--no-sampled-check", action="store_true",
                   help="--tune: skip the check of the overshoot goals on the §9 steps flown "
                        "by the apps in this process (0.1 s ticks, ±15° clip, 15°/s rate "
                        "limit)")
    p.add_argument("--seed", type=int, default=0, help="--tune: search seed (default 0)")
    p.add_argument("--maxiter", type=int, default=30,
                   help="--tune: generations per stage (default 30)")
    p.add_argument("--popsize", type=int, default=8,
                   help="--tune: population per parameter (default 8)")
    p.add_argument("--quiet", action="store_true", help="--tune: no progress lines")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="DIR", default=None,
                   help="write root-locus PNGs (rootlocus_<loop>.png) into DIR")


def _load(args: argparse.Namespace):
    veh = resolve_vehicle(args.vehicle)
    lin = pick(veh.linear_sets, args.set, "linear set", veh)
    gains = pick(veh.gain_sets, args.gains, "gain set", veh)
    return veh, lin, gains


def run(args: argparse.Namespace) -> int:
    """Analyse, tune or report robustness."""
    if args.tune:
        return run_tune(args)
    if args.robustness:
        return run_robustness(args)
    from vehicle.design.analysis import analyse_loops

    veh, lin, gains = _load(args)
    res = analyse_loops(lin, veh.linear_mass, gains, veh.actuator, args.reference_path)
    plots = root_locus_pngs(res, args.plot, f"{veh.name} set {args.set}, gains {args.gains}") \
        if args.plot else []
    _report(args, veh, lin, res, plots)
    return 0


# ---------------------------------------------------------------------------- analysis
def _report(args, veh, lin, res, plots) -> None:
    if args.json:
        out = {"vehicle": veh.name, "set": args.set, "gains": args.gains, "U": lin.U,
               "reference_path": args.reference_path,
               **{name: a.as_dict() for name, a in res.items()}}
        if plots:
            out["plots"] = [str(p) for p in plots]
        print(json.dumps(out))
        return
    print(f"{veh.name}: set {args.set} (U = {lin.U:g} m/s) with gains {args.gains}, "
          f"reference path: {args.reference_path}")
    for name, a in res.items():
        print(f"{name}:")
        print(f"  closed-loop poles [rad/s]: {fmt_roots(a.poles)}")
        if a.dominant is not None:
            print(f"  dominant pair {fmt_root(a.dominant).replace(' + ', ' ± ')}: "
                  f"damping {a.damping:.3f}, natural frequency {a.natural_frequency:.4g} rad/s")
        else:
            print("  dominant pair: none (no oscillatory poles)")
        bw = "n/a" if a.bandwidth is None else f"{a.bandwidth:.4g} rad/s"
        print(f"  bandwidth (-3 dB): {bw}; slowest pole {a.slowest_pole:.4g} rad/s")
        gm = ("none" if a.gain_margin is None else
              f"{a.gain_margin:.3g} ({a.gain_margin_db:.1f} dB) at {a.phase_crossover:.3g} rad/s")
        pm = ("none" if a.phase_margin is None else
              f"{a.phase_margin:.1f} deg at {a.gain_crossover:.3g} rad/s")
        print(f"  gain margin {gm}; phase margin {pm}")
        print(f"  stable: {'yes' if a.stable else 'NO'}")
    for p in plots:
        print(f"wrote {p}")
