"""``auv design --robustness``: the robustness table of gain sets over speed sets, and the
speed-set tokens of every ``design`` mode (a set name, a speed, ``buildup:U``)."""

from __future__ import annotations

import argparse
import json
import math

from apps.commands.vehicles import pick, resolve_vehicle


def resolve_sets_arg(veh, nominal: str, text: str) -> dict:
    from apps.errors import UsageError
    from vehicle.design.robust import resolve_sets

    try:
        return resolve_sets(veh, nominal, text.split(","))
    except ValueError as exc:
        raise UsageError(f"{veh.name}: {exc}") from None


def robust(veh, gains: dict, sets: dict, goals=None):
    from vehicle.design.robust import robustness

    return robustness(veh, gains, sets, goals)


def run_robustness(args: argparse.Namespace) -> int:
    veh = resolve_vehicle(args.vehicle)
    names = [g.strip() for g in args.gains.split(",") if g.strip()]
    gains = {g: pick(veh.gain_sets, g, "gain set", veh) for g in names}
    sets = resolve_sets_arg(veh, args.set, args.sets)
    rows = robust(veh, gains, sets)
    if args.json:
        from vehicle.design.robust import unstable

        print(json.dumps({"vehicle": veh.name, "gains": names, "sets": list(sets),
                          "rows": [r.as_dict() for r in rows],
                          "unstable": [f"{r.gains}/{r.set_name}/{r.loop}"
                                       for r in unstable(rows)]}))
        return 0
    print_robust(rows)
    return 0


def fmt(x, spec: str, none: str = "-") -> str:
    if x is None:
        return none
    if isinstance(x, float) and not math.isfinite(x):
        return ">horizon"
    return format(x, spec)


def print_robust(rows) -> None:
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
              f"{'yes' if r.stable else 'NO':<6} {r.sigma:8.4f} {fmt(a.damping, '5.3f'):>5} "
              f"{fmt(a.natural_frequency, '6.3f'):>6} {fmt(a.bandwidth, '6.3f'):>6} "
              f"{fmt(gm, '6.1f'):>6} {fmt(a.phase_margin, '5.1f'):>5} "
              f"{fmt(None if r.step is None else 100 * r.step.overshoot, '5.1f'):>5} "
              f"{fmt(None if r.step is None else r.step.settling_5pct, '6.1f'):>6} "
              f"{fmt(r.trim_time, '8.1f'):>8} {fmt(r.steady_error, '7.3f'):>7}  "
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


