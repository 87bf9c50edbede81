"""Nonlinear hydrodynamic coefficients of a Caribou hull from its geometry (thesis §4, Prestero).

Body axes x forward, y port, z up (q positive nose down, r positive nose to port). SI units.
Every coefficient comes with a :class:`Term`: the formula, its source and its parts, so that a
derived vehicle file can say where each number comes from.

Formulas
--------
- **Axial drag** (eq. 4.6–4.8): X_u|u| = −½ ρ c_d A_f with Hoerner's form factor,
  c_d = c_sf (π A_p / A_f)(1 + 60 (d/l)³ + 0.0025 (l/d)), A_p = l·d (π A_p approximates the
  wetted area). This is the form the thesis's −13.8 / −15.0 kg/m imply: their ratio 1.087 is
  the ratio of this c_d at constant c_sf (1.089), not that of the true wetted area (1.16) or of
  Hoerner's frontal-area formula (1.30). Both need c_sf = 0.0040 (:data:`CSF_THESIS`), a fixed
  datum: Schoenherr's flat-plate value at Re = U l / ν is 0.0036 / 0.0034 at 1.5 m/s (X_u|u|
  0.88 / 0.83 of the tables) and reaches 0.0040 only at Re ≈ 1.6e6. ``csf=None`` uses Schoenherr.
- **Crossflow drag** (eq. 4.9–4.12): strip integral of ½ ρ c_dc 2R(x) (c_dc = 1.1, Hoerner's
  circular cylinder) with local crossflow v + x r and w − x q over the hull from its aft end x_t
  to the nose x_n, plus the ring fin at its station (½ ρ A_eff C_Dc at x_R):
  Y_v|v| = Z_w|w| = −½ρ c_dc ∫2R − D, N_v|v| = −M_w|w| = −½ρ c_dc ∫2R x − D x_R,
  Y_r|r| = −Z_q|q| = −½ρ c_dc ∫2R x|x| − D x_R|x_R|, N_r|r| = M_q|q| = −½ρ c_dc ∫2R x²|x| − D |x_R|³
  (D = ½ ρ A_eff C_Dc). The x²|x| weight keeps the rate damping dissipative fore and aft.
  x_t is :data:`TAIL_CUT` forward of the Gertler profile's tip. N_v|v| and Y_r|r| are
  differences of a forward-heavy hull part and the aft ring fin's part (each 2–5 × the total),
  so they hinge on x_t: with the strips run to the very tip they come out −6.6 / −16.4 and
  +3.0 / −9.1 (T4.2/T4.4: −16 / −33 and −8 / −34).
- **Added mass**: :mod:`vehicle.hull.added_mass`.
- **Body lift** (eq. 4.29–4.32, Hoerner): Y_uv = Z_uw = −½ ρ A_f c_ydβ with
  c_ydβ = 0.003 (l/d) per degree (Hoerner's coefficient is on the frontal area π d²/4).
- **Body moment** (eq. 4.33–4.37; "includes the Munk moment"): the thesis reads a Hoerner moment
  coefficient against d/l; that chart is not available here. Instead the same physics is taken
  from slender-body theory with a viscous cut-off (Munk–Jones, as in USAF DATCOM §4.2.1.1):
  potential flow carries a normal force ρ U² α (k2 − k1) dS/dx per unit length from the nose
  back to the station x0 where the flow separates, and nothing aft of it; x0 lies 0.378 l +
  0.527 x1 from the nose, with x1 the station of steepest area decrease. About the origin,
  M_uw = −N_uv = ρ (k2 − k1) [V(x > x0) + S(x0) x0] (x0 < 0 in body axes), where k2 − k1 is
  Lamb's Munk factor of the spheroid of the same l/d. This is the full Munk moment
  ρ (k2 − k1) V minus the moment of the aft potential loads the separation removes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from scipy.optimize import brentq

from vehicle.hull.added_mass import (
    CROSS_TERM_RELATIONS,
    cross_terms,
    lamb_coefficients,
    spheroid_axial_added_mass,
    strip_added_mass,
)
from vehicle.model.params import COEFFICIENT_NAMES

__all__ = ["Term", "HullDerivation", "schoenherr_cf", "axial_drag", "crossflow_drag",
           "body_lift", "body_moment", "derive_coefficients", "CDC_CYLINDER",
           "HOERNER_CYDB_PER_DEG", "COEFF_ORDER", "CSF_THESIS", "TAIL_CUT",
           "THESIS_GIVES_AS_DATA", "INFERRED_DATA", "thesis_basis"]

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
#: Hoerner's body-lift slope per degree, per unit l/d, on the frontal area (eq. 4.30).
HOERNER_CYDB_PER_DEG = 0.003
#: DATCOM §4.2.1.1 separation station: x0 = X0_A l + X0_B x1 (from the nose).
X0_A, X0_B = 0.378, 0.527
#: Coefficients in vehicle-file order (the vehicle file's own list).
COEFF_ORDER = COEFFICIENT_NAMES

#: Coefficients whose T4.2–T4.5 value the thesis takes from data rather than from a formula it
#: states, with the reason; every other coefficient is "from formula" (reproduced within 10 %
#: on both hulls, tests/test_hull_coeffs.py).
THESIS_GIVES_AS_DATA = {
    "Muw": "Hoerner's body-moment coefficient read off a chart against d/l (eq. 4.33-4.37); "
           "the chart is not available, the value here is Munk-Jones with a viscous cut-off "
           "(extended -4 %, short +14 % against T4.4/T4.2)",
    "Nuv": "= -M_uw: Hoerner chart (see Muw)",
}
#: Data the formulas need that the thesis does not print, inferred from its tables.
INFERRED_DATA = {
    "c_sf": f"{CSF_THESIS:g}: skin friction of eq. 4.8, one value for both hulls (T4.2/T4.4)",
    "tail_cut_m": f"{TAIL_CUT:g}: aft limit x_t of the strip integrals forward of the Gertler tip "
                  "(T4.2-T4.5: N_v|v|, Y_r|r| and the first-moment added masses)",
}


def thesis_basis(key: str) -> str:
    """``"from formula"`` or ``"thesis gives as data"`` for a coefficient key."""
    if key not in COEFF_ORDER:
        raise KeyError(f"unknown coefficient {key!r}")
    return "thesis gives as data" if key in THESIS_GIVES_AS_DATA else "from formula"


@dataclass(frozen=True)
class Term:
    """One derived coefficient: value (SI), formula, kind and parts.

    ``source`` is ``"formula"`` (computed from the geometry), ``"relation"`` (an added-mass
    cross term, §4.3.4) or ``"zero"`` (identically zero for a body of revolution).
    """

    value: float
    formula: str
    source: str = "formula"
    parts: dict = field(default_factory=dict)


@dataclass(frozen=True)
class HullDerivation:
    """All coefficients of one hull: ``terms[key]`` (:class:`Term`) and helpers."""

    terms: dict
    info: dict

    @property
    def coefficients(self) -> dict:
        """``{key: value}`` in :data:`COEFF_ORDER`."""
        return {k: self.terms[k].value for k in COEFF_ORDER}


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


def body_lift(hull, rho: float) -> Term:
    """Y_uv = Z_uw (kg/m), Hoerner: −½ ρ A_f c_ydβ, c_ydβ = 0.003 (l/d) per degree."""
    cydb = HOERNER_CYDB_PER_DEG * (hull.length / hull.diameter) * 180.0 / math.pi
    val = -0.5 * rho * hull.frontal_area * cydb
    return Term(val, "-1/2 rho (pi d^2/4) c_ydb, c_ydb = 0.003 (l/d) /deg (Hoerner)",
                parts={"c_ydb_per_rad": cydb})


def body_moment(hull, rho: float) -> Term:
    """M_uw (kg), body moment including the Munk moment (Munk–Jones with viscous cut-off)."""
    k1, k2, _ = lamb_coefficients(hull.length / hull.diameter)
    x1 = hull.steepest_tail_station()
    s0 = X0_A * hull.length + X0_B * (hull.x_nose - x1)
    x0 = hull.x_nose - s0
    area0 = float(hull.section_area(x0))
    vol0 = hull.integrate(lambda x: float(hull.section_area(x)), lo=x0)
    val = rho * (k2 - k1) * (vol0 + area0 * x0)
    munk_full = rho * (k2 - k1) * hull.volume
    return Term(val, "rho (k2 - k1) [V(x > x0) + S(x0) x0], x0 = 0.378 l + 0.527 x1 from the "
                     "nose (Munk-Jones / DATCOM 4.2.1.1)",
                parts={"k2_minus_k1": k2 - k1, "x1": x1, "x0": x0, "S0": area0, "V0": vol0,
                       "munk_full": munk_full, "viscous_cutoff": val - munk_full,
                       "potential_force": -rho * (k2 - k1) * area0})


def derive_coefficients(hull, tailcone, rho: float, nu: float, speed: float = 1.5,
                        cdc: float = CDC_CYLINDER, csf: float | None = CSF_THESIS,
                        tail_cut: float = TAIL_CUT,
                        duct_added_mass: bool = False) -> HullDerivation:
    """Every coefficient of T4.2–T4.5 for ``hull`` with ``tailcone`` (``None``: bare hull).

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

    Returns
    -------
    HullDerivation
    """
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
    t["Kpp"] = Term(0.0, "0 (no fins: no roll drag modelled; thesis 0)", "zero")
    lift = body_lift(hull, rho)
    t["Yuv"] = lift
    t["Zuw"] = Term(lift.value, "= Y_uv (axisymmetric)", parts=dict(lift.parts))
    mom = body_moment(hull, rho)
    t["Muw"] = mom
    t["Nuv"] = Term(-mom.value, "= -M_uw (axisymmetric)",
                    parts={k: -mom.parts[k] for k in ("munk_full", "viscous_cutoff")})
    base = {k: t[k].value for k in ("Xudot", "Yvdot", "Zwdot", "Kpdot", "Mqdot", "Nrdot",
                                    "Yrdot", "Zqdot")}
    for key, val in cross_terms(base).items():
        t[key] = Term(val, CROSS_TERM_RELATIONS[key].replace("_", ""), "relation")
    info = {"speed_mps": speed, "cdc": cdc, "rho": rho, "nu": nu, "csf": csf,
            "tail_cut_m": tail_cut, "x_t_m": x_t, "duct_added_mass": duct_added_mass,
            "x_duct_m": tailcone.x_duct(hull) if tailcone is not None else None,
            "x_prop_m": tailcone.x_prop(hull) if tailcone is not None else None}
    return HullDerivation(terms={k: t[k] for k in COEFF_ORDER}, info=info)
