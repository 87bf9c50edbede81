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
import math
import sys
from pathlib import Path

from apps.commands.vehicles import DEFAULT_VEHICLE, fmt_root, fmt_roots, pick, resolve_vehicle

NAME = "design"
#: Speed sets the tuner checks its goals at, besides the nominal one.
DEFAULT_SPEEDS = "C1_0,C1_5,C2_0,1.0,2.0"
#: Sets of the robustness report (1.0–2.0 m/s, the thesis's and the vehicle's own models).
DEFAULT_REPORT_SETS = "C1_0,C1_3,C1_5,C2_0,1.0,2.0,buildup:1.0,buildup:1.5,buildup:2.0"
#: Gain sets compared with the tuned one (those present in the file).
COMPARE = ("B", "A1")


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
                   help="--tune: skip the check of the overshoot goals on the emulated sampled "
                        "loop the apps fly (0.1 s ticks, ±15° clip, 15°/s rate limit)")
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
        return _run_tune(args)
    if args.robustness:
        return _run_robustness(args)
    from vehicle.design.analysis import analyse_loops

    veh, lin, gains = _load(args)
    res = analyse_loops(lin, veh.linear_mass, gains, veh.actuator, args.reference_path)
    plots = _plot(res, args.plot, f"{veh.name} set {args.set}, gains {args.gains}") \
        if args.plot else []
    _report(args, veh, lin, res, plots)
    return 0


# ---------------------------------------------------------------------------- tune
def _goals(args):
    from apps.errors import UsageError
    from vehicle.design.goals import DEFAULT_OVERSHOOT, TuneGoals

    kw = {}
    os_ = dict(DEFAULT_OVERSHOOT)
    for loop, val in (("heading", args.overshoot_heading), ("depth", args.overshoot_depth)):
        if val is not None:
            os_[loop] = val
    kw["overshoot"] = os_
    if args.rudder_bias_deg is not None:
        kw["rudder_bias_deg"] = args.rudder_bias_deg
    if args.elevator_trim_deg is not None:
        kw["elevator_trim_deg"] = args.elevator_trim_deg
    kw["objective"] = {"heading": args.objective, "pitch": "sigma", "depth": args.objective}
    try:
        return TuneGoals(**kw)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def _sets(veh, nominal: str, text: str) -> dict:
    from apps.errors import UsageError
    from vehicle.design.robust import resolve_sets

    try:
        return resolve_sets(veh, nominal, text.split(","))
    except ValueError as exc:
        raise UsageError(f"{veh.name}: {exc}") from None


def _round(gains):
    """Gains to 4 significant figures (what is written is what is reported)."""
    import dataclasses

    def r(x: float) -> float:
        return float(f"{x:.4g}")

    return dataclasses.replace(
        gains, **{loop: dataclasses.replace(getattr(gains, loop),
                                            **{k: r(v) for k, v in
                                               vars(getattr(gains, loop)).items()})
                  for loop in ("heading", "pitch", "depth")})


def _run_tune(args: argparse.Namespace) -> int:
    from apps.errors import UsageError
    from vehicle.design.search import tune
    from vehicle.model.files import with_gain_set
    from vehicle.model.params import VehicleFileError

    veh = resolve_vehicle(args.vehicle)
    pick(veh.linear_sets, args.set, "linear set", veh)
    name = args.name or f"T_{args.set}"
    if not all(ch.isalnum() or ch == "_" for ch in name):
        raise UsageError(f"--name {name!r}: expected letters, digits and underscores")
    for opt, val, lo in (("--maxiter", args.maxiter, 1), ("--popsize", args.popsize, 4)):
        if val < lo:
            raise UsageError(f"{opt} {val}: expected at least {lo}")
    goals = _goals(args)
    sets = _sets(veh, args.set, args.speeds)

    def say(line: str) -> None:
        if not args.quiet:
            print(line, file=sys.stderr, flush=True)

    res = tune(sets, veh.linear_mass, veh.actuator, goals, cascade=args.cascade,
               seed=args.seed, maxiter=args.maxiter, popsize=args.popsize, progress=say,
               sampled=None if args.no_sampled_check else veh)
    gains = _round(res.gains)
    written = None
    if args.out:
        try:
            with_gain_set(veh.path, name, gains, args.out)
        except (VehicleFileError, OSError) as exc:
            raise UsageError(f"--out {args.out}: {exc}") from None
        written = str(args.out)
    compare = {name: gains, **{g: veh.gain_sets[g] for g in COMPARE if g in veh.gain_sets}}
    report_sets = _sets(veh, args.set, args.sets)
    rows = _robust(veh, compare, report_sets, goals)
    plots = []
    if args.plot:
        from vehicle.design.analysis import analyse_loops

        ana = analyse_loops(sets[args.set], veh.linear_mass, gains, veh.actuator, "error")
        plots = _plot(ana, args.plot, f"{veh.name} set {args.set}, tuned gains {name}")
    if args.json:
        out = {"vehicle": veh.name, "set": args.set, "name": name, "gains": _plain(gains),
               "feasible": res.feasible, "seconds": res.seconds, "cascade": res.cascade,
               "tuning_sets": list(res.set_names), "goals": _goals_doc(goals),
               "stages": [_stage_doc(st) for st in res.stages],
               "sampled_check": list(res.calibration),
               "scores": {n: _score_doc(res.score(n)) for n in ("heading", "pitch", "depth")},
               "robustness": [r.as_dict() for r in rows], "written": written,
               "plots": [str(p) for p in plots]}
        print(json.dumps(out))
        return 0
    print(f"{veh.name}: tuned on set {args.set} (U = {sets[args.set].U:g} m/s), goals checked "
          f"at {', '.join(res.set_names)}; {res.seconds:.1f} s")
    for n in ("heading", "pitch", "depth"):
        sc = res.score(n)
        state = "all goals met" if sc.feasible else f"goals NOT met ({', '.join(sc.broken)})"
        print(f"  {n}: sigma {sc.sigma:.4g} rad/s (slowest over the sets "
              f"{sc.min_sigma:.4g}), slow-pole damping >= {sc.min_zeta_slow:.3f}; {state}")
    print(f"gain set {name}:")
    print("  " + _yaml_line(name, gains))
    if written:
        print(f"wrote {written} (gain set {name})")
    _print_robust(rows)
    for p in plots:
        print(f"wrote {p}")
    return 0


def _plain(g) -> dict:
    return {loop: dict(vars(getattr(g, loop))) for loop in ("heading", "pitch", "depth")}


def _yaml_line(name: str, g) -> str:
    def one(p) -> str:
        return (f"{{kp: {p.kp:.4g}, kd: {p.kd:.4g}, ki: {p.ki:.4g}, "
                f"ki_limit: {p.ki_limit:.4g}}}")

    return (f"{name}: {{heading: {one(g.heading)}, pitch: {one(g.pitch)}, "
            f"depth: {one(g.depth)}}}")


def _goals_doc(goals) -> dict:
    return dict(vars(goals))


def _score_doc(sc) -> dict:
    return {"sigma": sc.sigma, "min_sigma": sc.min_sigma, "min_zeta_slow": sc.min_zeta_slow,
            "penalty": sc.penalty, "merit": _fin(sc.merit), "feasible": sc.feasible,
            "broken": list(sc.broken)}


def _stage_doc(st) -> dict:
    return {"loops": list(st.loops), "values": st.values, "nfev": st.nfev,
            "seconds": st.seconds, "feasible": st.feasible}


def _fin(x):
    return x if x is not None and math.isfinite(x) else None


# ---------------------------------------------------------------------------- robustness
def _robust(veh, gains: dict, sets: dict, goals=None):
    from vehicle.design.robust import robustness

    return robustness(veh, gains, sets, goals)


def _run_robustness(args: argparse.Namespace) -> int:
    veh = resolve_vehicle(args.vehicle)
    names = [g.strip() for g in args.gains.split(",") if g.strip()]
    gains = {g: pick(veh.gain_sets, g, "gain set", veh) for g in names}
    sets = _sets(veh, args.set, args.sets)
    rows = _robust(veh, gains, sets)
    if args.json:
        from vehicle.design.robust import unstable

        print(json.dumps({"vehicle": veh.name, "gains": names, "sets": list(sets),
                          "rows": [r.as_dict() for r in rows],
                          "unstable": [f"{r.gains}/{r.set_name}/{r.loop}"
                                       for r in unstable(rows)]}))
        return 0
    _print_robust(rows)
    return 0


def _fmt(x, spec: str, none: str = "-") -> str:
    if x is None:
        return none
    if isinstance(x, float) and not math.isfinite(x):
        return ">horizon"
    return format(x, spec)


def _print_robust(rows) -> None:
    from vehicle.design.robust import unstable

    print("robustness (linear models; zeta/wn: dominant pair; os/ts5: reference step as flown; "
          "trim: time to take up an 8 deg rudder bias / the elevator trim into 2 deg / 0.1 m; "
          "steady: error left by a clamped integral, deg / m):")
    head = (f"  {'gains':<8} {'set':<12} {'U':>4} {'loop':<7} {'stable':<6} {'sigma':>8} "
            f"{'zeta':>5} {'wn':>6} {'bw':>6} {'GM dB':>6} {'PM':>5} {'os %':>5} {'ts5 s':>6} "
            f"{'trim s':>8} {'steady':>7}  goals missed")
    print(head)
    for r in rows:
        a = r.analysis
        gm = a.gain_margin_db
        print(f"  {r.gains:<8} {r.set_name:<12} {r.U:4.2f} {r.loop:<7} "
              f"{'yes' if r.stable else 'NO':<6} {r.sigma:8.4f} {_fmt(a.damping, '5.3f'):>5} "
              f"{_fmt(a.natural_frequency, '6.3f'):>6} {_fmt(a.bandwidth, '6.3f'):>6} "
              f"{_fmt(gm, '6.1f'):>6} {_fmt(a.phase_margin, '5.1f'):>5} "
              f"{_fmt(None if r.step is None else 100 * r.step.overshoot, '5.1f'):>5} "
              f"{_fmt(None if r.step is None else r.step.settling_5pct, '6.1f'):>6} "
              f"{_fmt(r.trim_time, '8.1f'):>8} {_fmt(r.steady_error, '7.3f'):>7}  "
              f"{' '.join(r.broken) or '-'}")
    bad = unstable(rows)
    for g in dict.fromkeys(r.gains for r in rows):
        mine = [r for r in bad if r.gains == g]
        sets = dict.fromkeys(r.set_name for r in rows if r.gains == g)
        if mine:
            where = ", ".join(f"{r.set_name} ({r.loop})" for r in mine)
            print(f"  {g}: UNSTABLE at {where}")
        else:
            print(f"  {g}: stable at every set ({', '.join(sets)})")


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


def _plot(res, outdir: str, title: str) -> list[Path]:
    from apps.errors import UsageError

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise UsageError("--plot needs matplotlib (pip install 'caribou-autopilot[plot]')"
                         ) from None
    import numpy as np

    from vehicle.design.analysis import root_locus

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, a in res.items():
        L = a.loop.open_loop
        _, roots = root_locus(L, np.logspace(-3, 2, 1500))
        fig, axes = plt.subplots(1, 2, figsize=(11, 5))
        slow = [p for p in a.poles if abs(p) > 1e-12]
        zoom = 2.5 * max(min(abs(p) for p in slow) if slow else 0.1, 0.2)
        zoom = max(zoom, 1.5 * max(abs(a.dominant), 0.1)) if a.dominant is not None else zoom
        for ax, lim in ((axes[0], None), (axes[1], zoom)):
            r = roots[np.isfinite(roots)]
            ax.plot(r.real, r.imag, ".", ms=1.2, color="0.55", label="locus (gain × 1e-3…1e2)")
            ax.plot(L.poles().real, L.poles().imag, "x", color="k", ms=8, label="open-loop poles")
            z = L.zeros()
            ax.plot(z.real, z.imag, "o", mfc="none", color="k", ms=7, label="open-loop zeros")
            ax.plot(a.poles.real, a.poles.imag, "s", color="tab:red", ms=6,
                    label="closed loop, chosen gains")
            ax.axhline(0, color="0.8", lw=0.8)
            ax.axvline(0, color="0.8", lw=0.8)
            if lim is None:
                span = max(12.0, 1.2 * float(np.max(np.abs(a.poles))))
                right = max(0.25 * span, 1.0 + float(np.max(z.real, initial=0.0)))
                ax.set_xlim(-span, right)
                ax.set_ylim(-0.75 * span, 0.75 * span)
                ax.set_title(f"{name} loop: root locus")
            else:
                ax.set_xlim(-lim, 0.3 * lim)
                ax.set_ylim(-lim * 0.8, lim * 0.8)
                ax.set_title("zoom on the slow poles")
            ax.set_xlabel("Re s [rad/s]")
            ax.set_ylabel("Im s [rad/s]")
            ax.grid(True, alpha=0.3)
        axes[0].legend(loc="upper left", fontsize=8)
        fig.suptitle(f"{title}: {name}")
        fig.tight_layout()
        p = out / f"rootlocus_{name}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths
