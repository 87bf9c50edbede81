"""Body lift and moment of the hull (thesis §4.4, Hoerner), with slender-body theory beside them.

**Body lift** (eq. 4.29–4.32, Hoerner, as §4.4.1 evaluates it): Y_uv = Z_uw = −½ ρ A_p C_L
with the rectangular planform A_p = l·d (l the streamlined length, without the ring fin) and
C_L = 0.0023 per degree (0.131 /rad); body moment (eq. 4.33–4.37, "includes the Munk moment",
§4.4.2) M_uw = −N_uv = ½ ρ A_p l C_M with Hoerner's C_M interpolated linearly in d/l between
0.0022/deg at 0.25 and 0.0020/deg at 0.10 (extrapolated outside, flagged as a part); slender-body
theory with a viscous cut-off (Munk–Jones, DATCOM) is reported beside it (``slender_body``). The
values against T4.2–T4.5 and which inputs matter: docs/model.md ("Body lift and moment").
"""

from __future__ import annotations

import math

from vehicle.hull.added_mass import lamb_coefficients
from vehicle.hull.terms import Term

__all__ = ["body_lift", "body_moment", "hoerner_cm", "slender_body_moment",
           "HOERNER_CL_PER_DEG", "HOERNER_CM_PER_DEG"]

#: Hoerner's body-lift slope on the planform l·d, per degree, for d/l 0.25 … 0.10 (§4.4.1).
HOERNER_CL_PER_DEG = 0.0023
#: Hoerner's body-moment coefficient per degree at d/l = 0.10 and 0.25 (§4.4.2).
HOERNER_CM_PER_DEG = ((0.10, 0.0020), (0.25, 0.0022))
#: Prestero's body-lift slope per degree, per unit l/d, on the frontal area (a cross-check).
PRESTERO_CYDB_PER_DEG = 0.003
#: DATCOM §4.2.1.1 separation station: x0 = X0_A l + X0_B x1 (from the nose).
X0_A, X0_B = 0.378, 0.527


def body_lift(hull, rho: float) -> Term:
    """Y_uv = Z_uw (kg/m), Hoerner as §4.4.1: −½ ρ A_p C_L, A_p = l·d, C_L = 0.0023 /deg."""
    cl = HOERNER_CL_PER_DEG * 180.0 / math.pi
    val = -0.5 * rho * hull.planform_area * cl
    prestero = (-0.5 * rho * hull.frontal_area * PRESTERO_CYDB_PER_DEG
                * (hull.length / hull.diameter) * 180.0 / math.pi)
    return Term(val, "-1/2 rho A_p C_L, A_p = l d, C_L = 0.0023 /deg (Hoerner, d/l 0.25-0.10)",
                parts={"C_L_per_rad": cl, "A_p": hull.planform_area,
                       "prestero_form": prestero})


def hoerner_cm(d_over_l: float) -> tuple[float, bool]:
    """Hoerner's body-moment coefficient (per rad) at d/l, and whether it is extrapolated.

    Linear in d/l through 0.0020 /deg at 0.10 and 0.0022 /deg at 0.25 (§4.4.2).
    """
    (x0, c0), (x1, c1) = HOERNER_CM_PER_DEG
    per_deg = c0 + (c1 - c0) * (d_over_l - x0) / (x1 - x0)
    return per_deg * 180.0 / math.pi, not (x0 <= d_over_l <= x1)


def slender_body_moment(hull, rho: float) -> dict:
    """M_uw by slender-body theory with a viscous cut-off (Munk–Jones, DATCOM 4.2.1.1), kg.

    Potential flow carries a normal force ρ U² α (k2 − k1) dS/dx per unit length from the nose
    back to the station x0 where the flow separates, x0 = 0.378 l + 0.527 x1 from the nose (x1
    the steepest area decrease), and nothing aft of it:
    M_uw = ρ (k2 − k1) [V(x > x0) + S(x0) x0]. A physical cross-check of Hoerner's chart.
    """
    k1, k2, _ = lamb_coefficients(hull.length / hull.diameter)
    x1 = hull.steepest_tail_station()
    s0 = X0_A * hull.length + X0_B * (hull.x_nose - x1)
    x0 = hull.x_nose - s0
    area0 = float(hull.section_area(x0))
    vol0 = hull.integrate(lambda x: float(hull.section_area(x)), lo=x0)
    val = rho * (k2 - k1) * (vol0 + area0 * x0)
    return {"value": val, "k2_minus_k1": k2 - k1, "x1": x1, "x0": x0,
            "munk_full": rho * (k2 - k1) * hull.volume}


def body_moment(hull, rho: float) -> Term:
    """M_uw (kg), body moment including the Munk moment: ½ ρ A_p l C_M(d/l) (Hoerner, §4.4.2)."""
    d_over_l = hull.diameter / hull.length
    cm, outside = hoerner_cm(d_over_l)
    val = 0.5 * rho * hull.planform_area * hull.length * cm
    sb = slender_body_moment(hull, rho)
    return Term(val, "1/2 rho A_p l C_M, A_p = l d, C_M linear in d/l through 0.0020 /deg "
                     "(d/l 0.10) and 0.0022 /deg (0.25) (Hoerner; includes the Munk moment)"
                + (" EXTRAPOLATED beyond d/l 0.10-0.25" if outside else ""),
                parts={"d_over_l": d_over_l, "C_M_per_rad": cm,
                       "outside_chart": 1.0 if outside else 0.0,
                       "slender_body": sb["value"], "munk_full": sb["munk_full"]})
