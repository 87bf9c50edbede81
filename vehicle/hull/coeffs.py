"""Nonlinear hydrodynamic coefficients of a Caribou hull from its geometry (thesis §4, Prestero).

Body axes x forward, y port, z up (q positive nose down, r positive nose to port). SI units.
Every coefficient comes with a :class:`Term`: the formula, its source and its parts, so that a
derived vehicle file can say where each number comes from.

Formulas: axial drag eq. 4.6–4.8 (Hoerner's form factor, c_sf = :data:`CSF_THESIS` or
Schoenherr's with ``csf=None``); crossflow drag eq. 4.9–4.12 by strips from x_t (:data:`TAIL_CUT`)
to the nose plus the ring fin at x_R; added mass :mod:`vehicle.hull.added_mass`; body lift and
moment eq. 4.29–4.37 (:mod:`vehicle.hull.body`); roll damping :mod:`vehicle.hull.roll`. Why these
forms reproduce T4.2–T4.5, and how N_v|v| and Y_r|r| hinge on x_t: docs/model.md ("Hull
coefficients from the geometry").
"""

from __future__ import annotations

import math

from scipy.optimize import brentq

from vehicle.hull.added_mass import (
    CROSS_TERM_CHOICES,
    CROSS_TERM_RELATIONS,
    FIRST_MOMENT_KEYS,
    SIGN_CHOICE_KEYS,
    THESIS_TABLE_FLIPS,
    lamb_coefficients,
    spheroid_axial_added_mass,
    strip_added_mass,
    with_cross_term_choice,
)
from vehicle.hull.added_mass import cross_terms as relation_terms
from vehicle.hull.body import body_lift, body_moment
from vehicle.hull.roll import KPP_FORMULA, KUP_FORMULA, roll_damping
from vehicle.hull.terms import HullDerivation, Term
from vehicle.model.params import COEFFICIENT_NAMES

__all__ = ["Term", "HullDerivation", "schoenherr_cf", "axial_drag", "crossflow_drag",
           "derive_coefficients", "CDC_CYLINDER", "COEFF_ORDER", "CSF_THESIS", "TAIL_CUT",
           "ADDITIONS", "INFERRED_DATA", "thesis_basis", "BASES"]

#: Hoerner's crossflow drag coefficient of a circular cylinder (Prestero eq. 4.10).
CDC_CYLINDER = 1.1
#: Skin-friction coefficient of the thesis's axial drag (eq. 4.8). T4.2 and T4.4 (−13.8, −15.0
#: kg/m) both need c_sf = 0.0040 in eq. 4.6–4.8: one Reynolds-independent value, not
#: Schoenherr's at U l / ν (0.0036 / 0.0034 at 1.5 m/s; 0.0040 only at Re ≈ 1.6e6).
CSF_THESIS = 0.0040
#: Aft limit of the strip integrals (eq. 4.9–4.12, 4.18–4.19): x_t lies this far forward of the
#: tip of the Gertler profile, m (ξ ≈ 0.936 of the base body, hull radius 0.091 m there). The
#: thesis does not print x_t; it is inferred from T4.2–T4.5, where it is the one geometric datum
#: that N_v|v| and Y_r|r| are sensitive to (each a difference of a forward hull part and the aft
#: ring fin's part, so a 1 cm change of the hull's aft end changes them by 5–10 %); the value
#: reproduces all seven strip-integral families of both hulls (see the tests). The thin tail
#: aft of x_t carries the ducted thruster and lies inside/ahead of the duct, whose own crossflow
#: drag is added at x_R.
TAIL_CUT = 0.1375
#: Coefficients in vehicle-file order (the vehicle file's own list).
COEFF_ORDER = COEFFICIENT_NAMES

#: Coefficients that T4.2–T4.5 do not have, with where they come from.
ADDITIONS = {
    "Kup": "roll damping K = K_up |u| p from the skin friction of hull and duct "
           "(vehicle/hull/roll.py); T4.5's roll row is zero",
}
#: What :func:`thesis_basis` can say of a coefficient.
BASES = ("from formula", "table sign", "formula sign", "addition")
#: Data the formulas need that the thesis does not print, inferred from its tables.
INFERRED_DATA = {
    "c_sf": f"{CSF_THESIS:g}: skin friction of eq. 4.8, one value for both hulls (T4.2/T4.4)",
    "tail_cut_m": f"{TAIL_CUT:g}: aft limit x_t of the strip integrals forward of the Gertler tip "
                  "(T4.2-T4.5: N_v|v|, Y_r|r| and the first-moment added masses)",
}


def thesis_basis(key: str, cross_terms: str = "tables") -> str:
    """How a coefficient relates to T4.2–T4.5 (one of :data:`BASES`).

    ``"from formula"``: the formula gives the table's value and sign (within 10 %, both
    hulls, tests/test_hull_coeffs.py); ``"table sign"``: the formula's magnitude with the sign
    the table prints, where the two disagree (``cross_terms="tables"``); ``"formula sign"``:
    the same coefficients with the formula's sign (``cross_terms="physical"``); ``"addition"``:
    not in the tables (:data:`ADDITIONS`).
    """
    if key not in COEFF_ORDER:
        raise KeyError(f"unknown coefficient {key!r}")
    if key in ADDITIONS:
        return "addition"
    if key in SIGN_CHOICE_KEYS:
        return "table sign" if cross_terms == "tables" else "formula sign"
    return "from formula"


def schoenherr_cf(reynolds: float) -> float:
    """Schoenherr's turbulent flat-plate friction: 0.242 / √C_f = log10(Re C_f)."""
    if not reynolds > 1e4:
        raise ValueError(f"Reynolds number must be > 1e4, got {reynolds}")
    return float(brentq(lambda c: 0.242 / math.sqrt(c) - math.log10(reynolds * c), 1e-4, 0.05,
                        xtol=1e-14))


def axial_drag(hull, rho: float, nu: float, speed: float,
               csf: float | None = CSF_THESIS) -> Term:
    """X_u|u| (kg/m), eq. 4.6–4.8.

    Parameters
    ----------
    hull : vehicle.hull.geometry.Hull
    rho, nu : float
        Water density (kg/m³) and kinematic viscosity (m²/s).
    speed : float
        Speed of the friction Reynolds number Re = U l / ν, m/s.
    csf : float or None
        Skin-friction coefficient; ``None`` takes Schoenherr's at Re (default
        :data:`CSF_THESIS`, the thesis's datum).
    """
    length, d = hull.length, hull.diameter
    re = speed * length / nu
    schoenherr = schoenherr_cf(re)
    c = schoenherr if csf is None else float(csf)
    if not 0.0 < c < 0.05:
        raise ValueError(f"skin-friction coefficient must be in (0, 0.05), got {c}")
    form = 1.0 + 60.0 * (d / length) ** 3 + 0.0025 * (length / d)
    cd = c * math.pi * hull.planform_area / hull.frontal_area * form
    val = -0.5 * rho * cd * hull.frontal_area
    which = (f"Schoenherr(Re = U l / nu = {re:.3g} at U = {speed:g} m/s)" if csf is None
             else f"{c:g} (thesis datum; Schoenherr at U = {speed:g} m/s: {schoenherr:.4g})")
    return Term(val, "-1/2 rho c_d A_f; c_d = c_sf (pi l d / A_f)(1 + 60 (d/l)^3 + 0.0025 l/d), "
                     f"c_sf = {which}",
                parts={"c_sf": c, "c_d": cd, "Re": re, "form_factor": form,
                       "c_sf_schoenherr": schoenherr})


def crossflow_drag(hull, tailcone, rho: float, cdc: float = CDC_CYLINDER,
                   x_t: float | None = None) -> dict:
    """Y_v|v|, Z_w|w|, N_v|v|, M_w|w|, Y_r|r|, Z_q|q|, N_r|r|, M_q|q| (eq. 4.9–4.12) as Terms.

    The hull strips run from ``x_t`` (body x, m; default the hull's tip) to the nose; the
    ring fin's crossflow drag acts at x_R.
    """
    q = 0.5 * rho * cdc
    lo = hull.x_tail if x_t is None else x_t

    def width(f):
        return hull.integrate(lambda x: 2.0 * float(hull.radius(x)) * f(x), lo=lo)

    i0 = width(lambda x: 1.0)
    i1 = width(lambda x: x)
    i_abs = width(lambda x: x * abs(x))
    i_cube = width(lambda x: x * x * abs(x))
    dd = tailcone.crossflow_drag(rho) if tailcone is not None else 0.0
    xr = tailcone.x_duct(hull) if tailcone is not None else 0.0

    def term(hull_part, duct_part, text):
        return Term(hull_part + duct_part, text, parts={"hull": hull_part, "duct": duct_part})

    yvv = term(-q * i0, -dd, "-1/2 rho c_dc int_xt^xn 2R dx - 1/2 rho A_eff C_Dc")
    nvv = term(-q * i1, -dd * xr, "-1/2 rho c_dc int_xt^xn 2R x dx - 1/2 rho A_eff C_Dc x_R")
    yrr = term(-q * i_abs, -dd * xr * abs(xr),
               "-1/2 rho c_dc int_xt^xn 2R x|x| dx - 1/2 rho A_eff C_Dc x_R|x_R|")
    nrr = term(-q * i_cube, -dd * xr * xr * abs(xr),
               "-1/2 rho c_dc int_xt^xn 2R x^2|x| dx - 1/2 rho A_eff C_Dc |x_R|^3")

    def mirror(t, sign, text):
        return Term(sign * t.value, text, parts={k: sign * v for k, v in t.parts.items()})

    return {"Yvv": yvv, "Zww": mirror(yvv, 1.0, "= Y_v|v| (axisymmetric)"),
            "Nvv": nvv, "Mww": mirror(nvv, -1.0, "= -N_v|v| (axisymmetric)"),
            "Yrr": yrr, "Zqq": mirror(yrr, -1.0, "= -Y_r|r| (axisymmetric)"),
            "Nrr": nrr, "Mqq": mirror(nrr, 1.0, "= N_r|r| (axisymmetric)")}


def derive_coefficients(hull, tailcone, rho: float, nu: float, speed: float = 1.5,
                        cdc: float = CDC_CYLINDER, csf: float | None = CSF_THESIS,
                        tail_cut: float = TAIL_CUT, duct_added_mass: bool = False,
                        cross_terms: str = "tables") -> HullDerivation:
    """Every coefficient of T4.2–T4.5 (and K_up) for ``hull`` with ``tailcone`` (``None``: bare).

    Parameters
    ----------
    hull : vehicle.hull.geometry.Hull
    tailcone : vehicle.hull.tailcone.Tailcone or None
    rho, nu : float
        Water density (kg/m³) and kinematic viscosity (m²/s).
    speed : float
        Reference speed for the friction Reynolds number, m/s (default 1.5, the field speed).
    cdc : float
        Hull crossflow drag coefficient.
    csf : float or None
        Skin-friction coefficient of the axial drag; ``None``: Schoenherr's at U l / ν.
    tail_cut : float
        Aft limit x_t of the strip integrals, m forward of the Gertler tip (:data:`TAIL_CUT`).
    duct_added_mass : bool
        Add the ring fin's own added mass to the strip integrals (not in the thesis).
    cross_terms : str
        Signs of the added-mass first moments and cross terms: ``"tables"`` (T4.2–T4.5, the
        default) or ``"physical"`` (the formulas'); see :mod:`vehicle.hull.added_mass`.

    Returns
    -------
    HullDerivation
    """
    if cross_terms not in CROSS_TERM_CHOICES:
        raise ValueError(f"cross terms must be one of {', '.join(CROSS_TERM_CHOICES)}, "
                         f"got {cross_terms!r}")
    if not speed > 0.0:
        raise ValueError(f"reference speed must be positive, got {speed}")
    aft, _ = hull.x_midbody
    if not (math.isfinite(tail_cut) and 0.0 <= tail_cut < aft - hull.x_tail):
        raise ValueError(f"tail cut must be in [0, {aft - hull.x_tail:.3f}) m (the tail piece), "
                         f"got {tail_cut}")
    x_t = hull.x_tail + tail_cut
    t: dict[str, Term] = {}
    t["Xuu"] = axial_drag(hull, rho, nu, speed, csf)
    base_l = hull.base_length
    xud = -spheroid_axial_added_mass(base_l, hull.diameter, rho)
    t["Xudot"] = Term(xud, "-k1(L/d) rho (4/3) pi (L/2)(d/2)^2, L = hull without mid-body "
                           "(Blevins alpha = Lamb k1)",
                      parts={"k1": lamb_coefficients(base_l / hull.diameter)[0],
                             "full_length_spheroid": -spheroid_axial_added_mass(
                                 hull.length, hull.diameter, rho)})
    t.update(crossflow_drag(hull, tailcone, rho, cdc, x_t))
    am = strip_added_mass(hull, tailcone, rho, x_t, duct_added_mass)
    hull_m, duct_m = am["parts"]["hull"], am["parts"]["duct"]
    strip_text = {
        "Yvdot": ("-int m_a dx", 0, -1.0), "Zwdot": ("-int m_a dx", 0, -1.0),
        "Yrdot": ("-int x m_a dx", 1, -1.0), "Nvdot": ("-int x m_a dx", 1, -1.0),
        "Zqdot": ("+int x m_a dx", 1, 1.0), "Mwdot": ("+int x m_a dx", 1, 1.0),
        "Nrdot": ("-int x^2 m_a dx", 2, -1.0), "Mqdot": ("-int x^2 m_a dx", 2, -1.0),
    }
    for key, (text, k, sign) in strip_text.items():
        t[key] = Term(am[key], text + ", x_t..x_n, m_a = pi rho R^2"
                      + (" + ring fin" if duct_added_mass else " (ring fin not added)"),
                      parts={"hull": sign * hull_m[k],
                             ("duct" if duct_added_mass else "ring_fin_not_added"):
                                 sign * duct_m[k]})
    t["Kpdot"] = Term(0.0, "0 (body of revolution with a ring: no roll added mass)", "zero")
    roll = roll_damping(hull, tailcone, rho, t["Xuu"].parts["c_sf"])
    t["Kup"] = Term(roll["Kup"], KUP_FORMULA, parts={
        k: roll[k] for k in ("hull", "duct_friction", "duct_lift", "C_f", "int_R3")})
    t["Kpp"] = Term(0.0, KPP_FORMULA, "zero",
                    parts={"still_water_estimate": roll["Kpp_still_water"]})
    lift = body_lift(hull, rho)
    t["Yuv"] = lift
    t["Zuw"] = Term(lift.value, "= Y_uv (axisymmetric)", parts=dict(lift.parts))
    mom = body_moment(hull, rho)
    t["Muw"] = mom
    t["Nuv"] = Term(-mom.value, "= -M_uw (axisymmetric)",
                    parts={k: -mom.parts[k] for k in ("slender_body", "munk_full")})
    base = {k: t[k].value for k in ("Xudot", "Yvdot", "Zwdot", "Kpdot", "Mqdot", "Nrdot",
                                    "Yrdot", "Zqdot")}
    for key, val in relation_terms(base).items():
        t[key] = Term(val, CROSS_TERM_RELATIONS[key].replace("_", ""), "relation")
    if cross_terms == "tables":
        _table_signs(t)
    info = {"speed_mps": speed, "cdc": cdc, "rho": rho, "nu": nu, "csf": csf,
            "tail_cut_m": tail_cut, "x_t_m": x_t, "duct_added_mass": duct_added_mass,
            "cross_terms": cross_terms,
            "x_duct_m": tailcone.x_duct(hull) if tailcone is not None else None,
            "x_prop_m": tailcone.x_prop(hull) if tailcone is not None else None}
    return HullDerivation(terms={k: t[k] for k in COEFF_ORDER}, info=info)


def _table_signs(t: dict) -> None:
    """Turn the formula-signed Terms of :data:`SIGN_CHOICE_KEYS` into the tables' (in place)."""
    physical = {k: term.value for k, term in t.items()}
    tables = with_cross_term_choice(physical, "tables")
    for key in SIGN_CHOICE_KEYS:
        old = t[key]
        if key in FIRST_MOMENT_KEYS:
            why = "sign of T4.2-T4.5 (an added-mass centroid aft of the origin)"
        elif key in THESIS_TABLE_FLIPS:
            why = "sign of T4.2-T4.5, opposite to the relation; not used by the model"
        else:
            why = "from the table-signed first moment"
        t[key] = Term(tables[key], f"{old.formula}; {why}; formula: {physical[key]:.4g}",
                      old.source, parts={k: -v if key in FIRST_MOMENT_KEYS else v
                                         for k, v in old.parts.items()})
    for key, rel in CROSS_TERM_RELATIONS.items():
        if key not in SIGN_CHOICE_KEYS and ("Y_rdot" in rel or "Z_qdot" in rel):
            t[key] = Term(t[key].value, t[key].formula + " with the formula-signed first moment "
                          "(= T4.2-T4.5: their relation of the table-signed one, reversed)",
                          t[key].source, parts=dict(t[key].parts))
