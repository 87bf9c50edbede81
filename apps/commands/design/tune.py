"""``auv design --tune``: tune heading PID, pitch PD and depth PI on a set, checked at the speed
sets; print the new gain set and its robustness, write it into a copy of the vehicle file."""

from __future__ import annotations

import argparse
import json
import math
import sys

from apps.commands.design.plots import root_locus_pngs
from apps.commands.design.robust import print_robust, resolve_sets_arg, robust
from apps.commands.vehicles import pick, resolve_vehicle

#: Gain sets of the vehicle file shown beside the tuned set.
COMPARE = ("B", "A1")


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


def run_tune(args: argparse.Namespace) -> int:
    from apps.errors import UsageError
    from apps.launch.flights import StepCheck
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
    sets = resolve_sets_arg(veh, args.set, args.speeds)

    def say(line: str) -> None:
        if not args.quiet:
            print(line, file=sys.stderr, flush=True)

    # the overshoot goals checked on the steps flown by the apps in this process
    check = None if args.no_sampled_check else StepCheck(veh, sets, goals)
    try:
        res = tune(sets, veh.linear_mass, veh.actuator, goals, cascade=args.cascade,
                   seed=args.seed, maxiter=args.maxiter, popsize=args.popsize, progress=say,
                   sampled=check)
    finally:
        if check is not None:
            check.close()
    gains = _round(res.gains)
    written = None
    if args.out:
        try:
            with_gain_set(veh.path, name, gains, args.out)
        except (VehicleFileError, OSError) as exc:
            raise UsageError(f"--out {args.out}: {exc}") from None
        written = str(args.out)
    compare = {name: gains, **{g: veh.gain_sets[g] for g in COMPARE if g in veh.gain_sets}}
    report_sets = resolve_sets_arg(veh, args.set, args.sets)
    rows = robust(veh, compare, report_sets, goals)
    plots = []
    if args.plot:
        from vehicle.design.analysis import analyse_loops

        ana = analyse_loops(sets[args.set], veh.linear_mass, gains, veh.actuator, "error")
        plots = root_locus_pngs(ana, args.plot, f"{veh.name} set {args.set}, tuned gains {name}")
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
    print_robust(rows)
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
