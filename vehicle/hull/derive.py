"""A complete vehicle description derived from the hull geometry (thesis Ch. 4), and its file.

:func:`derive_vehicle` turns a payload (mid-body) length into a
:class:`vehicle.model.params.Vehicle`:

- geometry, displaced volume, centre of buoyancy and the homogeneous-body inertia from
  :class:`vehicle.hull.geometry.Hull` (eq. 3.20–3.21);
- mass ρ V − 2.2 kg (the 2.2 kg net buoyancy of §2) unless given; with a given mass the hull
  still displaces ρ V, so the net buoyancy becomes ρ V − m; x_CM = x_CV unless given (T2.2 has
  them equal), z_CM = −0.021 m unless given (T2.2; ballast, not a property of the hull shape);
  the inertia is the homogeneous body's about its centre, scaled by m / (ρ V) and moved to the
  origin with the parallel-axis terms of x_CM, z_CM;
- every coefficient of T4.2–T4.5 from :func:`vehicle.hull.coeffs.derive_coefficients`, with
  the tables' signs of the added-mass first moments and cross terms unless
  ``cross_terms="physical"`` (:mod:`vehicle.hull.added_mass`), and the roll damping K_up
  (:mod:`vehicle.hull.roll`, an addition to T4.5);
- the tailcone (:class:`vehicle.hull.tailcone.Tailcone`) placed behind the hull: duct x_R,
  propeller x_p; the ring-wing data of §4.5.1;
- the propeller: the template's hardware (diameter, n_max, wake) with p1, p2 calibrated
  (:func:`vehicle.model.propulsion.calibrate_propeller`) on the *extended* hull derived the same
  way —
  the configuration in which the field speeds were measured — so every payload length uses the
  same propeller, and a lighter, shorter hull goes a little faster at the same thrust;
- one linear parameter set ``derived`` built up at ``speed`` (T5.3/T5.4 method,
  :mod:`vehicle.linear.buildup`) at trim thrust, and the matching ``linear_mass``;
- water, model switches, actuator and gain sets copied from the template file (the gains are
  the thesis's T10.1 sets for the extended vehicle: placeholders until a design for this
  vehicle exists).

:func:`render_vehicle_file` writes it in the schema of
``vehicle/model/vehicles/caribou_extended.yaml``
with the formula and parts of every derived number as a comment; ``load_vehicle`` reads it back.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import yaml

from vehicle.hull.added_mass import (
    CROSS_TERM_CHOICES,
    FIRST_MOMENT_KEYS,
    SIGN_CHOICE_KEYS,
    THESIS_TABLE_FLIPS,
)
from vehicle.hull.coeffs import (
    COEFF_ORDER,
    CSF_THESIS,
    INFERRED_DATA,
    TAIL_CUT,
    HullDerivation,
    derive_coefficients,
    thesis_basis,
)
from vehicle.hull.geometry import EXTENDED_MIDBODY, Hull
from vehicle.hull.tailcone import Tailcone
from vehicle.model.yamlfile import render_entry, to_plain

__all__ = ["DerivedVehicle", "derive_vehicle", "render_vehicle_file", "NET_BUOYANCY_KG",
           "Z_CM_DEFAULT", "LINEAR_SET_NAME"]

#: Net buoyancy (B − W)/g of the Caribou, kg (§2).
NET_BUOYANCY_KG = 2.2
#: Default centre-of-mass height, m (T2.2).
Z_CM_DEFAULT = -0.021
#: Name of the linear set the derivation adds.
LINEAR_SET_NAME = "derived"


@dataclass(frozen=True)
class DerivedVehicle:
    """The derived :class:`vehicle.model.params.Vehicle` and how it was obtained."""

    vehicle: object
    hull: Hull
    tailcone: Tailcone
    derivation: HullDerivation
    geometry: dict
    notes: dict


def _mass_props(hull: Hull, rho: float, mass, x_cm, z_cm):
    from vehicle.model.params import MassProps

    inert = hull.inertia(rho)
    m = inert.mass - NET_BUOYANCY_KG if mass is None else float(mass)
    if not m > 0.0:
        raise ValueError(f"mass must be positive, got {m}")
    xc = hull.x_cv if x_cm is None else float(x_cm)
    zc = Z_CM_DEFAULT if z_cm is None else float(z_cm)
    scale = m / inert.mass
    iyy_c = scale * inert.Iyy_cv
    return MassProps(m=m, x_cm=xc, y_cm=0.0, z_cm=zc, Ixx=scale * inert.Ixx + m * zc * zc,
                     Iyy=iyy_c + m * (xc * xc + zc * zc), Izz=iyy_c + m * xc * xc), inert


def _assemble(template, hull, tailcone, deriv, mass, x_cm, z_cm, name):
    """An in-memory Vehicle from a derivation (propeller not yet calibrated)."""
    from vehicle.model import params as P

    rho = template.water.rho
    mp, inert = _mass_props(hull, rho, mass, x_cm, z_cm)
    net = inert.mass - mp.m
    if abs(net) > 100.0:
        raise ValueError(f"mass {mp.m:.1f} kg: the hull displaces {inert.mass:.1f} kg, so the "
                         f"net buoyancy {net:.1f} kg would exceed ±100 kg")
    geom = P.Geometry(length=tailcone.overall_length(hull), diameter=hull.diameter,
                      volume=hull.volume)
    hyd = P.Hydrostatics(net_buoyancy=net, x_cv=hull.x_cv, y_cv=0.0, z_cv=0.0)
    coeffs = P.Coefficients(**deriv.coefficients)
    duct = dataclasses.replace(template.duct, x=tailcone.x_duct(hull),
                               area_eff=tailcone.duct_area, CL_alpha=tailcone.CL_alpha,
                               Cd0=tailcone.Cd0, e=tailcone.oswald_e,
                               AR=tailcone.duct_aspect_ratio, CDc=tailcone.CDc)
    prop = dataclasses.replace(template.propeller, x=tailcone.x_prop(hull))
    c = deriv.coefficients
    lm = P.LinearMass(m=mp.m, xcm=mp.x_cm, Yrdot=c["Yrdot"], Nvdot=c["Nvdot"],
                      Zqdot=c["Zqdot"], Mwdot=c["Mwdot"], g=template.water.g)
    desc = (f"Caribou with a {hull.midbody:g} m mid-body; coefficients derived from the hull "
            "geometry (thesis Ch. 4)")
    return dataclasses.replace(template, name=name, description=desc, geometry=geom, mass=mp,
                               hydrostatics=hyd, coefficients=coeffs, duct=duct,
                               propeller=prop, linear_mass=lm, path="")


def derive_vehicle(midbody: float, *, mass: float | None = None, x_cm: float | None = None,
                   z_cm: float | None = None, speed: float = 1.5,
                   template: str = "caribou_extended", name: str | None = None,
                   tailcone: Tailcone | None = None, csf: float | None = CSF_THESIS,
                   tail_cut: float = TAIL_CUT, cross_terms: str = "tables") -> DerivedVehicle:
    """Derive a complete vehicle for a mid-body (payload) length.

    Parameters
    ----------
    midbody : float
        Cylindrical mid-body length, m (0.377 short, 1.427 extended).
    mass, x_cm, z_cm : float, optional
        Mass (kg) and centre of mass (m, body axes); defaults above.
    speed : float
        Reference speed (m/s): friction Reynolds number and the linear build-up.
    template : str
        Vehicle file (name or path) for water, actuator, model switches, propeller hardware and
        gain sets.
    name : str, optional
        Vehicle name (default ``caribou_mid<mm>``).
    tailcone : Tailcone, optional
        Tailcone description (default :class:`Tailcone`).
    csf : float or None
        Skin-friction coefficient of the axial drag (default the thesis's 0.0040; ``None``:
        Schoenherr's at the reference speed).
    tail_cut : float
        Aft limit of the strip integrals, m forward of the Gertler tip
        (:data:`vehicle.hull.coeffs.TAIL_CUT`).
    cross_terms : str
        ``"tables"`` (default: the signs T4.2–T4.5 print) or ``"physical"`` (the formulas'
        signs) for the added-mass first moments and cross terms.

    Returns
    -------
    DerivedVehicle
    """
    from vehicle.linear import buildup as lb
    from vehicle.model.files import load_vehicle
    from vehicle.model.propulsion import calibrate_propeller

    if not (math.isfinite(speed) and 0.0 < speed <= 10.0):
        raise ValueError(f"speed must be in (0, 10] m/s, got {speed}")
    tpl = load_vehicle(template)
    tc = tailcone or Tailcone()
    rho, nu = tpl.water.rho, tpl.water.nu
    hull = Hull(midbody)
    name = name or f"caribou_mid{round(midbody * 1000):04d}"
    if cross_terms not in CROSS_TERM_CHOICES:
        raise ValueError(f"cross terms must be one of {', '.join(CROSS_TERM_CHOICES)}, "
                         f"got {cross_terms!r}")
    deriv = derive_coefficients(hull, tc, rho, nu, speed, csf=csf, tail_cut=tail_cut,
                                cross_terms=cross_terms)
    veh = _assemble(tpl, hull, tc, deriv, mass, x_cm, z_cm, name)
    # Propeller calibration on the extended hull (field-test configuration), derived alike.
    ext_hull = Hull(EXTENDED_MIDBODY)
    ext_deriv = derive_coefficients(ext_hull, tc, rho, nu, speed, csf=csf, tail_cut=tail_cut,
                                    cross_terms=cross_terms)
    ext = _assemble(tpl, ext_hull, tc, ext_deriv, None, None, None, "extended")
    p1, p2 = calibrate_propeller(ext)
    veh = dataclasses.replace(veh, propeller=dataclasses.replace(veh.propeller, p1=p1, p2=p2))
    trim_T, trim_pct = lb.trim_thrust(veh, speed)
    if not 0.0 < trim_pct <= 100.0:
        raise ValueError(f"trim thrust at {speed} m/s is {trim_pct:.0f} %: outside (0, 100]")
    b = lb.analytic_buildup(lb.inputs_from_vehicle(veh), speed, trim_T)
    lin = lb.linear_set_from_buildup(b, veh, round(trim_pct, 2))
    veh = dataclasses.replace(veh, linear_sets={LINEAR_SET_NAME: lin})
    geometry = hull.summary(rho)
    geometry.update(overall_length_m=tc.overall_length(hull), x_duct_m=tc.x_duct(hull),
                    x_prop_m=tc.x_prop(hull), duct_diameter_m=tc.duct_diameter,
                    duct_chord_m=tc.duct_chord, duct_added_mass_kg=tc.added_mass(rho))
    notes = {"template": tpl.path, "speed_mps": speed, "trim_thrust_N": trim_T,
             "trim_thrust_pct": trim_pct, "propeller_calibrated_on": "extended hull "
             f"(midbody {EXTENDED_MIDBODY:g} m), 1.5 m/s at 60 %, 10 s rise",
             "buildup_parts": b.parts, "mass_default": mass is None,
             "cross_terms": cross_terms}
    return DerivedVehicle(vehicle=veh, hull=hull, tailcone=tc, derivation=deriv,
                          geometry=geometry, notes=notes)


# ----------------------------------------------------------------------------- file rendering
def _g(v: float) -> str:
    """Shortest round-trip float text (keeps the file loading back to the same numbers)."""
    text = repr(float(v))
    return text if ("." in text or "e" in text) else text + ".0"


def _parts(term) -> str:
    items = [(k, v) for k, v in term.parts.items() if isinstance(v, float)]
    return ", ".join(f"{k} {v:.4g}" for k, v in items)


def render_vehicle_file(dv: DerivedVehicle, command: str = "") -> str:
    """YAML text of ``dv.vehicle`` with a comment tracing every derived number."""
    v, g, d = dv.vehicle, dv.geometry, dv.derivation
    mp, hs = v.mass, v.hydrostatics
    xuu = d.terms["Xuu"].parts
    lines = [
        f"# {v.name}: Caribou (Odyssey III) with a {dv.hull.midbody:g} m cylindrical mid-body,",
        "# DERIVED from the hull geometry by vehicle/hull/derive.py (thesis Ch. 4 / Prestero 2001",
        "# formulas; see vehicle/hull/coeffs.py and vehicle/hull/added_mass.py).",
        *([f"# Command: {command}"] if command else []),
        f"# Hull: Series 58 Gertler 4154, L = {dv.hull.base_length:g} m + mid-body "
        f"{dv.hull.midbody:g} m = {g['length_m']:.4g} m streamlined, D = {g['diameter_m']:g} m,",
        f"#   l/d = {g['length_to_diameter']:.4g}; V = {g['volume_m3']:.5g} m³, wetted area "
        f"{g['wetted_area_m2']:.4g} m² (∫2πR dx: {g['wetted_area_strip_m2']:.4g}),",
        f"#   planform l·d = {g['planform_area_m2']:.4g} m² (projected ∫2R dx: "
        f"{g['projected_planform_area_m2']:.4g}), x_CV = {g['x_cv']:.4g} m.",
        f"# Tailcone: duct d = {g['duct_diameter_m']:.3f} m, chord {g['duct_chord_m']:.3f} m, "
        f"x_R = {g['x_duct_m']:.4f} m, x_p = {g['x_prop_m']:.4f} m.",
        f"# Friction: Re = {xuu['Re']:.3g} at U = {dv.notes['speed_mps']:g} m/s, "
        f"c_sf = {xuu['c_sf']:.4g} (Schoenherr {xuu['c_sf_schoenherr']:.4g}), "
        f"c_d = {xuu['c_d']:.4g};",
        f"#   strip integrals from x_t = {d.info['x_t_m']:.4f} m "
        f"({d.info['tail_cut_m']:g} m forward of the tip) to the nose.",
        "# Data the thesis does not print, inferred from T4.2-T4.5:",
        *[f"#   {k} = {txt}" for k, txt in INFERRED_DATA.items()],
        "# Frame as in caribou_extended.yaml: x forward, y port, z up, origin at the streamlined",
        "# hull's mid-length; SI units, radians.",
        "schema: 1",
        f"name: {v.name}",
        f'description: "{v.description}"',
        "",
        "water:                     # from the template " + str(dv.notes["template"]),
        f"  rho_kgpm3: {_g(v.water.rho)}",
        f"  nu_m2ps: {_g(v.water.nu)}",
        f"  g_mps2: {_g(v.water.g)}",
        "",
        "geometry:",
        f"  length_m: {_g(v.geometry.length)}    # streamlined {g['length_m']:.4g} + ring fin "
        f"{dv.tailcone.overhang:.3g} beyond the hull",
        f"  diameter_m: {_g(v.geometry.diameter)}",
        f"  volume_m3: {_g(v.geometry.volume)}    # ∫ π R² dx of the Gertler profile",
        "",
        "mass:",
        f"  mass_kg: {_g(mp.m)}    # "
        + (f"ρ V − {NET_BUOYANCY_KG} kg net buoyancy (§2)" if dv.notes["mass_default"]
           else "given (--mass)"),
        f"  x_cm_m: {_g(mp.x_cm)}    # = x_CV unless given (T2.2 has them equal)",
        f"  y_cm_m: {_g(mp.y_cm)}",
        f"  z_cm_m: {_g(mp.z_cm)}    # T2.2 unless given (ballast; not a hull property)",
        "  # Homogeneous solid of the hull shape (eq. 3.20-3.21), scaled by m/(ρV), about the",
        f"  # origin; about the centre: Ixx {g['Ixx_kgm2']:.4g}, Iyy = Izz {g['Iyy_cv_kgm2']:.4g} "
        "kg·m² at ρV.",
        f"  Ixx_kgm2: {_g(mp.Ixx)}",
        f"  Iyy_kgm2: {_g(mp.Iyy)}",
        f"  Izz_kgm2: {_g(mp.Izz)}",
        "",
        "hydrostatics:",
        f"  net_buoyancy_kg: {_g(hs.net_buoyancy)}    # ρ V − m",
        f"  x_cv_m: {_g(hs.x_cv)}    # centre of volume of the hull",
        "  y_cv_m: 0.0",
        "  z_cv_m: 0.0",
        "",
        "coefficients:",
        *coefficient_header(d.info["cross_terms"]),
    ]
    for k in COEFF_ORDER:
        t = d.terms[k]
        note = f"{t.formula}" + (f" | {_parts(t)}" if _parts(t) else "")
        basis = thesis_basis(k, d.info["cross_terms"])
        lines.append(f"  {k}: {_g(t.value)}    # [{t.source}; {basis}] {note}")
    lines += ["", "model:                     # from the template",
              f"  roll_compensation: {'true' if v.model.roll_compensation else 'false'}",
              f"  cos_theta_min: {_g(v.model.cos_theta_min)}", "",
              "duct:                      # §4.5.1 ring-wing data; x_m = duct mid-chord (derived)"]
    for key, val in to_plain(v.duct).items():
        lines.append(f"  {key}: {_g(val)}")
    lines += ["", "propeller:                 # template hardware; x_m = x_R + 0.01 m; p1, p2 "
              "calibrated on the derived extended hull"]
    for key, val in to_plain(v.propeller).items():
        lines.append(f"  {key}: {_g(val)}")
    lines += ["", yaml.safe_dump({"actuator": to_plain(v.actuator)}, sort_keys=False,
                                 default_flow_style=None, width=100).rstrip(), ""]
    lines.append(f"linear_sets:                # built up at U = {dv.notes['speed_mps']:g} m/s, "
                 f"trim thrust {dv.notes['trim_thrust_N']:.4g} N (vehicle.linear.buildup)")
    for nm, lin in v.linear_sets.items():
        lines.append("  " + render_entry(nm, to_plain(lin), 2))
    lines.append("")
    lines.append("linear_mass: " + _flow(to_plain(v.linear_mass)) + "    # derived m, x_CM, "
                 "added masses")
    lines += ["", "gain_sets:                  # T10.1 sets of the template: placeholders until "
              "designed for this vehicle"]
    for nm, gs in v.gain_sets.items():
        lines.append("  " + render_entry(nm, to_plain(gs), 2))
    return "\n".join(lines) + "\n"


def coefficient_header(cross_terms: str) -> list[str]:
    """Comment lines opening the coefficient block of a derived vehicle file."""
    lines = [
        "  # Derived (see vehicle/hull/coeffs.py); [source; basis]: 'from formula' reproduces",
        "  # T4.2-T4.5 within 10 %, sign included; 'addition' is not in the tables (Kup: roll",
        "  # damping, vehicle/hull/roll.py). Muw/Nuv include the Munk moment (Hoerner).",
    ]
    keys = ", ".join(SIGN_CHOICE_KEYS)
    if cross_terms == "tables":
        lines += [
            "  # 'table sign' (" + keys + "):",
            "  # the formula's magnitude with the sign T4.2-T4.5 print, where the two disagree:",
            "  # the tables put the added-mass centroid (" + ", ".join(FIRST_MOMENT_KEYS) + ")",
            "  # aft of the origin and print " + ", ".join(THESIS_TABLE_FLIPS),
            "  # against their relations; the field's N_r favours the tables (T5.12 -525 at",
            "  # 1.3 m/s, T9.3 C1_3 fit -520). --cross-terms physical gives the formulas' signs.",
        ]
    else:
        lines += [
            "  # 'formula sign' (" + keys + "):",
            "  # the formulas' signs (--cross-terms physical), opposite to T4.2-T4.5's.",
        ]
    lines += ["  # The model builds the added-mass Coriolis terms from the added-mass matrix",
              "  # (vehicle/model/dynamics.py): it reads none of the cross terms below."]
    return lines


def _flow(plain: dict) -> str:
    return "{" + ", ".join(f"{k}: {_g(x)}" for k, x in plain.items()) + "}"
