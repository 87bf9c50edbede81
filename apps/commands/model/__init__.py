"""``auv model``: linear plane models of a vehicle file.

- ``auv model tf --vehicle V --set SET --plane yaw|pitch|depth [--json]``: transfer function
  (ψ/δr, θ/δe in rad/rad, depth/δe in m/rad), poles, zeros, steady-state gain, yaw stability
  factor.
- ``auv model linearize --vehicle V --speed U [--thrust PCT] [--numeric] [--json]``: the linear
  coefficients at speed U, built up analytically from the nonlinear coefficients (T5.3/T5.4) or,
  with ``--numeric``, by finite differences of the nonlinear model.

- ``auv model derive``: a vehicle file from the hull geometry (:mod:`apps.commands.model.derive`).

More subcommands plug in as modules of this package listed in :data:`EXTRA_SUBCOMMANDS`, each
with ``add_arguments(parser)`` and ``run(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import textwrap

from apps.commands.vehicles import pick, resolve_vehicle, vehicle_arg
from vehicle.linear.tf import format_poly, format_roots

NAME = "model"
#: (subcommand, module, help) registered only when the module exists.
EXTRA_SUBCOMMANDS = [
    ("derive", "apps.commands.model.derive", "derive coefficients from the hull geometry"),
]

#: How the model's signs (caribou.md §1) read on the bus (MOOS conventions), per plane: the
#: one place where a transfer function and the bus variables meet.
SIGN_NOTES = {
    "yaw": ("signs: model frame, ψ and r positive to port (ψ = −heading); δr is DESIRED_RUDDER "
            "with the same sign, so the negative gain means a positive rudder turns the nose to "
            "starboard: NAV_HEADING increases (the bus's 'positive: heading increases')"),
    "pitch": ("signs: model frame, θ positive nose down (θ = −NAV_PITCH); δe is "
              "DESIRED_ELEVATOR with the same sign, so the negative gain means a positive "
              "elevator pitches the nose up: NAV_PITCH increases"),
    "depth": ("signs: depth positive down as NAV_DEPTH; δe is DESIRED_ELEVATOR with the same "
              "sign, so the negative gain means a positive elevator makes the vehicle rise"),
}

_PLANE_IO = {
    "yaw": ("psi/delta_r", "rad/rad", "ψ/δr"),
    "pitch": ("theta/delta_e", "rad/rad", "θ/δe"),
    "depth": ("depth/delta_e", "m/rad", "depth/δe"),
}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the ``tf`` and ``linearize`` subcommands (and any present extra ones)."""
    sub = p.add_subparsers(dest="what", metavar="WHAT", required=True)
    t = sub.add_parser("tf", help="plane transfer function, poles, zeros, steady state")
    vehicle_arg(t)
    t.add_argument("--set", default="A", help="linear parameter set (T9.3), default A")
    t.add_argument("--plane", choices=("yaw", "pitch", "depth"), default="yaw")
    t.add_argument("--heave", action="store_true",
                   help="depth plane: include −w in the depth rate (thesis: Uθ only)")
    t.add_argument("--json", action="store_true", help="print one JSON object")
    t.set_defaults(_model_run=_run_tf)
    lz = sub.add_parser("linearize", help="linear coefficients at a speed (build-up or numeric)")
    vehicle_arg(lz)
    lz.add_argument("--speed", type=float, required=True, help="forward speed U, m/s")
    lz.add_argument("--thrust", type=float, default=None, metavar="PCT",
                    help="thrust %% for the control derivatives (default: trim, thrust = drag)")
    lz.add_argument("--numeric", action="store_true",
                    help="finite differences of the nonlinear model instead of the build-up")
    lz.add_argument("--json", action="store_true", help="print one JSON object")
    lz.set_defaults(_model_run=_run_linearize)
    for name, module, help_ in EXTRA_SUBCOMMANDS:
        if importlib.util.find_spec(module) is not None:
            mod = importlib.import_module(module)
            e = sub.add_parser(name, help=help_, description=help_)
            mod.add_arguments(e)
            e.set_defaults(_model_run=mod.run)


def run(args: argparse.Namespace) -> int:
    """Dispatch to the chosen subcommand."""
    return int(args._model_run(args) or 0)


# ---------------------------------------------------------------------------- tf
def _run_tf(args: argparse.Namespace) -> int:
    from vehicle.linear.plane import plane_summary

    veh = resolve_vehicle(args.vehicle)
    lin = pick(veh.linear_sets, args.set, "linear set", veh)
    s = plane_summary(lin, veh.linear_mass, args.plane, heave=args.heave)
    name, units, pretty = _PLANE_IO[args.plane]
    tf = s.tf
    if args.json:
        out = {"vehicle": veh.name, "set": args.set, "plane": args.plane, "U": lin.U,
               "transfer_function": name, "units": units, **tf.as_dict(),
               "steady_state": s.steady_state, "steady_state_name": s.steady_state_name,
               "steady_state_units": s.steady_state_units, "signs": SIGN_NOTES[args.plane]}
        if s.stability_factor is not None:
            out["stability_factor"] = s.stability_factor
        print(json.dumps(out))
        return 0
    print(f"{veh.name}, set {args.set} (U = {lin.U:g} m/s, {lin.thrust_pct:g} % thrust), "
          f"{args.plane} plane")
    print(f"  {pretty} [{units}] = ({format_poly(tf.num)}) / ({format_poly(tf.den)})")
    print(f"  poles [rad/s]: {format_roots(tf.poles())}")
    print(f"  zeros [rad/s]: {format_roots(tf.zeros())}")
    label = {"yaw": "steady turn rate r/δr", "pitch": "steady pitch θ/δe",
             "depth": "steady depth rate ḋ/δe"}[args.plane]
    print(f"  {label}: {s.steady_state:.4g} {s.steady_state_units}")
    if s.stability_factor is not None:
        verdict = "open-loop stable" if s.stability_factor > 0 else "open-loop UNSTABLE"
        print(f"  stability factor C = {s.stability_factor:.4g} kg²·m²/s² ({verdict})")
    print(textwrap.fill(SIGN_NOTES[args.plane], 100, initial_indent="  ",
                        subsequent_indent="    "))
    return 0


# ---------------------------------------------------------------------------- linearize
_UNITS = {"Yv": "kg/s", "Nv": "kg·m/s", "Yr": "kg·m/s", "Nr": "kg·m²/s", "Ydr": "N/rad",
          "Ndr": "N·m/rad", "Zw": "kg/s", "Mw": "kg·m/s", "Zq": "kg·m/s", "Mq": "kg·m²/s",
          "Zde": "N/rad", "Mde": "N·m/rad"}


def _run_linearize(args: argparse.Namespace) -> int:
    from apps.errors import UsageError
    from vehicle.linear import buildup as lb

    veh = resolve_vehicle(args.vehicle)
    U = args.speed
    if not 0.0 < U <= 10.0:
        raise UsageError(f"--speed {U}: expected a forward speed in (0, 10] m/s")
    if args.thrust is not None and not 0.0 < args.thrust <= 100.0:
        raise UsageError(f"--thrust {args.thrust}: expected a percentage in (0, 100]")
    trim_T, trim_pct = lb.trim_thrust(veh, U)
    if args.thrust is None:
        T, pct, source = trim_T, trim_pct, "trim (thrust = surge drag at U)"
    else:
        T, pct, source = lb.propeller_thrust(veh, args.thrust, U), args.thrust, "--thrust"
    if args.numeric:
        try:
            from vehicle.linear.numeric import numeric_coefficients
        except ImportError as exc:
            raise UsageError(f"--numeric needs the nonlinear model ({exc})") from None
        coeffs = numeric_coefficients(veh, U, pct)
        parts = None
        note = ("finite differences of vehicle.model.dynamics about straight and level flight: "
                "quadratic crossflow drag has no slope at v = w = q = r = 0, so these omit the "
                "tables' crossflow parts (linearised there at c_v = 0.12 m/s, c_r = 0.06 rad/s)")
        method = "numeric"
    else:
        b = lb.analytic_buildup(lb.inputs_from_vehicle(veh), U, T)
        coeffs, parts = b.totals(), b.parts
        note = (f"analytic build-up (T5.3/T5.4); crossflow drag linearised at "
                f"c_v = {b.c_v} m/s, c_r = {b.c_r} rad/s (it has no slope at zero sway)")
        method = "analytic"
    if args.json:
        out = {"vehicle": veh.name, "U": U, "method": method, "thrust": T,
               "thrust_pct": pct, "thrust_source": source, "trim_thrust": trim_T,
               "trim_thrust_pct": trim_pct, **coeffs, "note": note}
        if parts is not None:
            out["parts"] = parts
        print(json.dumps(out))
        return 0
    print(f"{veh.name} at U = {U:g} m/s, {method}")
    print(f"  thrust T_p = {T:.4g} N at {pct:.4g} % ({source}); "
          f"trim: {trim_T:.4g} N at {trim_pct:.4g} %")
    for k, v in coeffs.items():
        line = f"  {k:>4s} = {v:10.4g} {_UNITS[k]:<8s}"
        if parts is not None:
            line += "  = " + " + ".join(f"{p} {x:.4g}" for p, x in parts[k].items())
        print(line.rstrip())
    print(f"  note: {note}")
    return 0
