"""``auv model derive``: a vehicle file for any payload length, from the hull geometry (Ch. 4).

    auv model derive --midbody LENGTH [--mass KG --xcm M --zcm M] [--speed U]
                     [--csf C|schoenherr] [--cross-terms tables|physical]
                     [--template NAME|PATH] [--name NAME] [--out FILE] [--json]

Derives the geometry, mass properties and every coefficient of T4.2–T4.5
(:mod:`vehicle.hull.coeffs`) plus a linear set at ``--speed``, and writes a complete vehicle
file (every derived number with its formula as a comment), loaded back with
:func:`vehicle.model.files.load_vehicle` before success is reported. The options, the JSON
``basis`` and the sign choice of ``--cross-terms``: docs/model.md ("auv model derive").
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
from pathlib import Path

#: Largest mid-body accepted, m.
MAX_MIDBODY = 10.0


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``auv model derive``."""
    p.add_argument("--midbody", type=float, required=True, metavar="LENGTH",
                   help="cylindrical mid-body length, m (0.377 short, 1.427 extended)")
    p.add_argument("--mass", type=float, default=None, metavar="KG",
                   help="vehicle mass, kg (default: displaced mass − 2.2 kg net buoyancy)")
    p.add_argument("--xcm", type=float, default=None, metavar="M",
                   help="centre of mass x, m (default: the centre of volume)")
    p.add_argument("--zcm", type=float, default=None, metavar="M",
                   help="centre of mass z (up), m (default −0.021, T2.2)")
    p.add_argument("--speed", type=float, default=1.5, metavar="U",
                   help="reference speed, m/s: friction Reynolds number and linear set (1.5)")
    p.add_argument("--csf", default=None, metavar="C|schoenherr",
                   help="skin-friction coefficient of the axial drag (default 0.004, the "
                        "thesis's; 'schoenherr': flat plate at U l / nu)")
    p.add_argument("--cross-terms", default="tables", metavar="tables|physical",
                   help="signs of the added-mass first moments (Y_rdot = N_vdot, Z_qdot = "
                        "M_wdot) and cross terms where the thesis's formulas and tables "
                        "disagree: 'tables' (default) as T4.2-T4.5 print them, which the field "
                        "fit supports (build-up N_r -525 at 1.3 m/s, T5.12, vs the day-2 fit's "
                        "-520, T9.3; the formula's sign gives about -670); 'physical' as the "
                        "formulas give them (this hull's added mass lies forward of mid-length, "
                        "so Y_rdot < 0)")
    p.add_argument("--template", default="caribou_extended", metavar="NAME|PATH",
                   help="vehicle file for water, actuator, propeller hardware and gains")
    p.add_argument("--name", default=None, help="vehicle name (default caribou_mid<mm>)")
    p.add_argument("--out", default=None, metavar="FILE", help="write the vehicle file here")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _check(args: argparse.Namespace) -> None:
    from apps.errors import UsageError

    if not (math.isfinite(args.midbody) and 0.0 <= args.midbody <= MAX_MIDBODY):
        raise UsageError(f"--midbody {args.midbody}: expected a length in [0, {MAX_MIDBODY:g}] m")
    if args.mass is not None and not (math.isfinite(args.mass) and args.mass > 0.0):
        raise UsageError(f"--mass {args.mass}: expected a positive mass in kg")
    half_length = 0.5 * (2.134 + args.midbody)
    if args.xcm is not None and not (math.isfinite(args.xcm) and abs(args.xcm) < half_length):
        raise UsageError(f"--xcm {args.xcm}: expected a position inside the hull, "
                         f"|x| < {half_length:.3f} m")
    if args.zcm is not None and not (math.isfinite(args.zcm) and abs(args.zcm) < 0.2665):
        raise UsageError(f"--zcm {args.zcm}: expected a height inside the hull, |z| < 0.2665 m")
    if not (math.isfinite(args.speed) and 0.0 < args.speed <= 10.0):
        raise UsageError(f"--speed {args.speed}: expected a forward speed in (0, 10] m/s")
    _csf(args)
    if args.cross_terms not in ("tables", "physical"):
        raise UsageError(f"--cross-terms {args.cross_terms}: expected 'tables' (T4.2-T4.5's "
                         "signs) or 'physical' (the formulas')")
    if args.name is not None and not (args.name and all(c.isalnum() or c in "_-."
                                                         for c in args.name)):
        raise UsageError(f"--name {args.name!r}: expected letters, digits, '_', '-' or '.'")


def _csf(args: argparse.Namespace):
    """The ``csf`` argument of :func:`vehicle.hull.derive.derive_vehicle` from ``--csf``."""
    from apps.errors import UsageError
    from vehicle.hull.coeffs import CSF_THESIS

    if args.csf is None:
        return CSF_THESIS
    if str(args.csf).strip().lower() == "schoenherr":
        return None
    try:
        val = float(args.csf)
    except ValueError:
        val = math.nan
    if not (math.isfinite(val) and 0.0 < val < 0.05):
        raise UsageError(f"--csf {args.csf}: expected a skin-friction coefficient in (0, 0.05) "
                         "or 'schoenherr'")
    return val


def _command_line(args: argparse.Namespace) -> str:
    parts = ["auv", "model", "derive", "--midbody", f"{args.midbody:g}"]
    for opt in ("mass", "xcm", "zcm"):
        val = getattr(args, opt)
        if val is not None:
            parts += [f"--{opt}", f"{val:g}"]
    if args.speed != 1.5:
        parts += ["--speed", f"{args.speed:g}"]
    if args.csf is not None:
        parts += ["--csf", str(args.csf)]
    if args.cross_terms != "tables":
        parts += ["--cross-terms", args.cross_terms]
    if args.template != "caribou_extended":
        parts += ["--template", args.template]
    if args.name:
        parts += ["--name", args.name]
    return shlex.join(parts)


def _validate(text: str, args: argparse.Namespace) -> None:
    """Check the rendered file against the vehicle-file schema before anything is written."""
    import yaml

    from apps.errors import UsageError
    from vehicle.model.params import Vehicle, VehicleFileError
    from vehicle.model.yamlfile import Context, build

    try:
        build(Vehicle, Context(f"derived vehicle (--midbody {args.midbody:g})"),
              yaml.compose(text, Loader=yaml.SafeLoader), "")
    except VehicleFileError as exc:
        raise UsageError(f"{exc} (outside what a vehicle file accepts)") from None


def summary(dv) -> dict:
    """The JSON object of ``--json`` for a :class:`vehicle.hull.derive.DerivedVehicle`."""
    from vehicle.hull.added_mass import SIGN_CHOICE_KEYS, with_cross_term_choice
    from vehicle.hull.coeffs import INFERRED_DATA, thesis_basis
    from vehicle.hull.derive import LINEAR_SET_NAME
    from vehicle.model.yamlfile import to_plain

    v, d = dv.vehicle, dv.derivation
    coeffs = d.coefficients
    lin = v.linear_sets[LINEAR_SET_NAME]
    choice = d.info["cross_terms"]
    other = "physical" if choice == "tables" else "tables"
    other_values = with_cross_term_choice(coeffs, other, given=choice)
    return {
        "vehicle": v.name,
        "midbody_m": dv.hull.midbody,
        "coefficients": coeffs,
        "geometry": dv.geometry,
        "mass": to_plain(v.mass),
        "hydrostatics": to_plain(v.hydrostatics),
        "duct": to_plain(v.duct),
        "propeller": to_plain(v.propeller),
        "sources": {k: t.source for k, t in d.terms.items()},
        "cross_terms": choice,
        "basis": {k: thesis_basis(k, choice) for k in d.terms},
        "inferred_data": {**INFERRED_DATA, "used": {
            "c_sf": d.terms["Xuu"].parts["c_sf"], "tail_cut_m": d.info["tail_cut_m"],
            "x_t_m": d.info["x_t_m"]}},
        "formulas": {k: t.formula for k, t in d.terms.items()},
        "parts": {k: {p: x for p, x in t.parts.items() if isinstance(x, float)}
                  for k, t in d.terms.items() if t.parts},
        "other_cross_terms": {"choice": other, **{k: other_values[k]
                                                  for k in SIGN_CHOICE_KEYS}},
        "linear": {"set": LINEAR_SET_NAME, **to_plain(lin),
                   "parts": dv.notes["buildup_parts"],
                   "trim_thrust_N": dv.notes["trim_thrust_N"]},
        "notes": {k: x for k, x in dv.notes.items() if k != "buildup_parts"},
    }


def run(args: argparse.Namespace) -> int:
    """Derive, write (or print) and verify the vehicle file."""
    from apps.errors import UsageError
    from vehicle.hull.derive import derive_vehicle, render_vehicle_file
    from vehicle.model.files import load_vehicle
    from vehicle.model.params import VehicleFileError

    _check(args)
    try:
        dv = derive_vehicle(args.midbody, mass=args.mass, x_cm=args.xcm, z_cm=args.zcm,
                            speed=args.speed, template=args.template, name=args.name,
                            csf=_csf(args), cross_terms=args.cross_terms)
    except VehicleFileError as exc:
        raise UsageError(str(exc)) from None
    except ValueError as exc:
        raise UsageError(f"cannot derive this vehicle: {exc}") from None
    text = render_vehicle_file(dv, _command_line(args))
    _validate(text, args)
    out_path = None
    if args.out:
        out_path = Path(args.out)
        if out_path.is_dir():
            raise UsageError(f"--out {args.out}: is a directory")
        try:
            out_path.write_text(text, encoding="utf-8")
        except OSError as exc:
            raise UsageError(f"--out {args.out}: cannot write ({exc.strerror})") from None
        load_vehicle(out_path)  # validated above: a failure here would be a bug
    if args.json:
        out = summary(dv)
        out["out"] = str(out_path) if out_path else None
        print(json.dumps(out))
        return 0
    if out_path is None:
        print(text, end="")
        return 0
    g, v = dv.geometry, dv.vehicle
    print(f"{out_path}: {v.name}, mid-body {args.midbody:g} m, streamlined length "
          f"{g['length_m']:.4g} m ({g['overall_length_m']:.4g} m with ring fin)")
    print(f"  volume {g['volume_m3']:.4g} m³, mass {v.mass.m:.4g} kg, x_CV {g['x_cv']:.4g} m, "
          f"Iyy {v.mass.Iyy:.4g} kg·m²")
    c = dv.derivation.coefficients
    print(f"  X_u|u| {c['Xuu']:.4g}  Y_v|v| {c['Yvv']:.4g}  N_r|r| {c['Nrr']:.4g}  "
          f"Y_vdot {c['Yvdot']:.4g}  N_rdot {c['Nrdot']:.4g}  Y_uv {c['Yuv']:.4g}  "
          f"N_uv {c['Nuv']:.4g}")
    print(f"  Y_rdot {c['Yrdot']:.4g}  M_wdot {c['Mwdot']:.4g}: "
          + ("the signs of T4.2-T4.5 (--cross-terms physical: the formulas')"
             if args.cross_terms == "tables" else "the formulas' signs (--cross-terms physical)")
          + f"; roll damping K_up {c['Kup']:.3g} kg·m (added to T4.5)")
    lin = v.linear_sets["derived"]
    print(f"  linear set 'derived' at {lin.U:g} m/s, {lin.thrust_pct:.4g} % thrust (trim)")
    return 0
