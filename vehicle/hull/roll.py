"""Roll damping of the Caribou: the addition to T4.5, whose roll row is zero.

K = K_up |u| p, K_up = −π ρ C_f ∫ R³ dx − ½ ρ A_eff C_d0 a² (hull and duct skin friction, C_f of
eq. 4.8, a = d_duct/2), kg·m; the ring duct gives no lift damping in roll, and K_p|p| (T4.5: 0)
stays 0. The derivation and what is left out are in docs/model.md ("Roll damping").
"""

from __future__ import annotations

import math

__all__ = ["roll_damping", "hull_roll_integrals", "KUP_FORMULA", "KPP_FORMULA"]

#: The formula of K_up as a vehicle file's comment gives it.
KUP_FORMULA = ("-pi rho C_f int R^3 dx (hull skin friction) - 1/2 rho A_eff C_d0 a^2 (duct "
               "friction, a = d_duct/2); duct lift 0 (roll is tangential to the ring); "
               "K = K_up |u| p; addition to T4.5")
#: The formula of K_p|p| (kept at T4.5's 0).
KPP_FORMULA = ("0 as T4.5: the friction's quadratic form (rate >> speed) is not needed at the "
               "speeds flown (vehicle/hull/roll.py)")


def hull_roll_integrals(hull) -> tuple[float, float]:
    """(∫ R³ dx, ∫ R⁴ dx) over the hull, m⁴ and m⁵."""
    r3 = hull.integrate(lambda x: float(hull.radius(x)) ** 3)
    r4 = hull.integrate(lambda x: float(hull.radius_squared(x)) ** 2)
    return float(r3), float(r4)


def roll_damping(hull, tailcone, rho: float, csf: float) -> dict:
    """K_up of the module docstring and its parts (SI; the derivation: docs/model.md).

    Parameters
    ----------
    hull : vehicle.hull.geometry.Hull
    tailcone : vehicle.hull.tailcone.Tailcone or None
    rho : float
        Water density, kg/m³.
    csf : float
        Skin-friction coefficient of the hull (the c_sf of the axial drag).

    Returns
    -------
    dict
        ``Kup`` (kg·m), its parts ``hull``, ``duct_friction``, ``duct_lift`` (= 0), the data
        ``C_f``, ``int_R3`` (m⁴), ``a_duct`` (m); ``Kpp_still_water`` (kg·m², the quadratic
        estimate that is not added) and ``int_R4`` (m⁵).
    """
    if not 0.0 < csf < 0.05:
        raise ValueError(f"skin-friction coefficient must be in (0, 0.05), got {csf}")
    r3, r4 = hull_roll_integrals(hull)
    hull_part = -math.pi * rho * csf * r3
    if tailcone is not None:
        a = 0.5 * tailcone.duct_diameter
        duct_part = -0.5 * rho * tailcone.duct_area * tailcone.Cd0 * a * a
    else:
        a, duct_part = 0.0, 0.0
    return {"Kup": hull_part + duct_part, "hull": hull_part, "duct_friction": duct_part,
            "duct_lift": 0.0, "C_f": float(csf), "int_R3": r3, "a_duct": float(a),
            "Kpp_still_water": -math.pi * rho * csf * r4, "int_R4": r4}
