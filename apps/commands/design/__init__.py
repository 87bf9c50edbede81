"""``auv design``: closed-loop analysis, gain tuning and robustness (§8).

Three modes: analysis of one gain set on one linear set (``--plot``: root loci), ``--tune``
(heading PID, pitch PD, depth PI, :mod:`vehicle.design.search`) and ``--robustness``
(:mod:`vehicle.design.robust`). The options, the speed-set tokens and the output of each:
docs/design.md ("auv design").
"""

from __future__ import annotations

import argparse
import json
import textwrap

from apps.commands.design.plots import root_locus_pngs
from apps.commands.design.robust import run_robustness
from apps.commands.design.tune import run_tune
from apps.commands.vehicles import DEFAULT_VEHICLE, pick, resolve_vehicle
from bus.argtypes import SEED, number
from vehicle.linear.tf import format_root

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
    p.add_argument("--rudder-bias-deg", type=number(-45, 45, units='deg'), default=None,
                   help="--tune: rudder bias the heading integral must trim (default 8)")
    p.add_argument("--elevator-trim-deg", type=number(-45, 45, units='deg'), default=None,
                   help="--tune: trim elevator at 1.5 m/s the depth integral must hold "
                        "(default 0.9)")
    p.add_argument("--no-sampled-check", action="store_true",
                   help="--tune: skip the check of the overshoot goals on the §9 steps flown "
                        "by the apps in this process (0.1 s ticks, ±15° clip, 15°/s rate "
                        "limit)")
    p.add_argument("--seed", type=SEED, default=0, help="--tune: search seed (default 0)")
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
def _pole_text(p: complex, kind: str) -> str:
    from vehicle.design import modes

    text = format_root(p)
    if modes.at_origin(p):
        text = "0"
    return text + {modes.CANCELLED: " (cancelled)", modes.REFERENCE_ZERO: " (cancelled in T)",
                   modes.INTEGRATOR: " (integrator)"}.get(kind, "")


def pole_lines(a) -> list[str]:
    """The poles of one loop with what each is (:mod:`vehicle.design.modes`), as report lines."""
    from vehicle.design import modes

    kinds = modes.pole_kinds(a.loop, a.poles)
    shown = [(p, k) for p, k in zip(a.poles, kinds, strict=True) if p.imag >= -1e-12]
    lines = [f"  closed-loop poles [rad/s]: {', '.join(_pole_text(p, k) for p, k in shown)}"]
    for p, k in shown:
        where = "at 0" if modes.at_origin(p) else f"at {_pole_text(p, '')}"
        if k == modes.CANCELLED and modes.at_origin(p):
            lines.append(f"  the pole {where} is cancelled by a zero there: the PD written as "
                         "(Kd s² + Kp s + Ki)/s with Ki = 0 (as §8 counts its poles); no input "
                         "excites it and no output sees it — not a mode of the flown loop")
        elif k == modes.CANCELLED:
            lines.append(f"  the pole {where} is cancelled by a zero of the open loop: feedback "
                         "cannot move it")
        elif k == modes.REFERENCE_ZERO:
            lines.append(f"  the pole {where} is cancelled by a zero of the reference path: the "
                         "reference does not excite it, a disturbance does")
        elif k == modes.INTEGRATOR:
            lines.append(f"  the pole {where} is an integrator: marginally stable (a constant "
                         "disturbance there drifts without bound)")
    for p, z in modes.dipoles(a.loop, a.poles, kinds):
        lines.append(f"  the pole at {_pole_text(p, '')} is nearly cancelled by the reference "
                     f"path's zero at {_pole_text(z, '')}: small in a reference step, but a "
                     "disturbance (such as a rudder offset) is trimmed out at this rate")
    return lines[:1] + [textwrap.fill(line, 100, subsequent_indent="    ") for line in lines[1:]]


def _report(args, veh, lin, res, plots) -> None:
    from vehicle.design import modes

    if args.json:
        out = {"vehicle": veh.name, "set": args.set, "gains": args.gains, "U": lin.U,
               "reference_path": args.reference_path}
        for name, a in res.items():
            kinds = modes.pole_kinds(a.loop, a.poles)
            out[name] = {**a.as_dict(), "pole_kinds": kinds,
                         "slowest_mode": modes.slowest_mode(a.poles, kinds),
                         "stability": modes.verdict(a.poles, kinds)}
        if plots:
            out["plots"] = [str(p) for p in plots]
        print(json.dumps(out))
        return
    print(f"{veh.name}: set {args.set} (U = {lin.U:g} m/s) with gains {args.gains}, "
          f"reference path: {args.reference_path}")
    for name, a in res.items():
        kinds = modes.pole_kinds(a.loop, a.poles)
        print(f"{name}:")
        for line in pole_lines(a):
            print(line)
        if a.dominant is not None:
            print(f"  dominant pair {format_root(a.dominant)}: "
                  f"damping {a.damping:.3f}, natural frequency {a.natural_frequency:.4g} rad/s")
        else:
            print("  dominant pair: none (no oscillatory poles)")
        bw = "n/a" if a.bandwidth is None else f"{a.bandwidth:.4g} rad/s"
        slow = modes.slowest_mode(a.poles, kinds)
        slow_text = "none" if slow is None else f"{slow:.4g} rad/s"
        if any(k == modes.CANCELLED for k in kinds):
            slow_text += " (cancelled poles aside)"
        print(f"  bandwidth (-3 dB): {bw}; slowest pole {slow_text}")
        gm = ("none" if a.gain_margin is None else
              f"{a.gain_margin:.3g} ({a.gain_margin_db:.1f} dB) at {a.phase_crossover:.3g} rad/s")
        pm = ("none" if a.phase_margin is None else
              f"{a.phase_margin:.1f} deg at {a.gain_crossover:.3g} rad/s")
        print(f"  gain margin {gm}; phase margin {pm}")
        stab = modes.verdict(a.poles, kinds)
        print("  stable: " + {"yes": "yes, every mode decays", "NO": "NO",
                              "marginal": "marginally (a mode on the imaginary axis)"}[stab])
    for p in plots:
        print(f"wrote {p}")
