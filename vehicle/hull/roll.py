"""Roll damping of the Caribou: the addition to T4.5, whose roll row is zero.

T4.2–T4.5 give K_p|p| = K_ṗ = 0: nothing damps roll in the thesis's model, and an hour of
bang-bang deflections then pumps the roll up to ≈ 20 rad/s. The vehicle has no fins, so its roll
damping is small, but it is not zero. Three candidates, per unit forward speed U:

**Hull skin friction.** A rolling hull's wall moves at p R(x) across the axial flow U. The wall
shear of the turbulent boundary layer, ½ ρ C_f |V| V with V the slip between wall and outer
flow, then has a circumferential part ½ ρ C_f U (p R) for p R ≪ U (the shear turns with the
slip; the spin-damping estimate of projectile aerodynamics). On the area 2π R dx with the arm
R, the roll moment is

    K = −∫ ½ ρ C_f U p R · R · 2π R dx = −π ρ C_f U p ∫ R³ dx,   K_up,hull = −π ρ C_f ∫ R³ dx,

with C_f the thesis's skin friction of the axial drag (c_sf = 0.004, eq. 4.8):
−0.39 kg·m short, −0.65 kg·m extended (∫R³ dx = 0.030, 0.050 m⁴).

**Duct skin friction.** The ring's profile drag ½ ρ A_eff C_d0 U² is friction on its wetted
area; the same turning of the shear by the slip p a at the ring radius a = d_duct/2 gives
K_up,duct = −½ ρ A_eff C_d0 a² = −0.011 kg·m (both hulls).

**The duct ring as a lifting surface: zero.** A fin's span is radial, so p r is normal to it
and makes an angle of attack p r / U (the fins' roll damping of a finned AUV). The duct's
span is its circumference: an element at azimuth φ has its normal along the radius
(0, cos φ, sin φ), while the roll velocity there is p a (0, −sin φ, cos φ) — tangential, in the
ring's own surface. Its normal component, and so its angle of attack, is zero for every
element: an axisymmetric ring wing has no lift damping in roll (the spanwise flow of a yawed
wing, not incidence). With the duct deflected by δ, p sin δ is a rotation of the ring about its
own transverse axis through its centre, whose velocity p a sin δ sin φ is chordwise: zero
incidence again. The ring's lift acts on the axis and rolls nothing.

Together K = K_up |u| p, K_up = −π ρ C_f ∫ R³ dx − ½ ρ A_eff C_d0 a² (|u|: friction damps at
either sign of u). At 1.5 m/s that is −1.0 N·m·s on the extended vehicle: with its keel
W |z_G| = 130 N·m/rad and I_xx = 19 kg·m², a roll damping ratio ζ = K_up U / (2 √(W|z_G| I_xx))
≈ 0.01 (a free roll decays by e in ≈ 40 s).

**Quadratic term (K_p|p|).** When p R ≫ U the slip is the wall speed itself and the same
friction gives K = −π ρ C_f p|p| ∫ R⁴ dx, i.e. K_p|p| = −π ρ C_f ∫ R⁴ dx ≈ −0.17 kg·m²
(extended). It is *not* added: the combined form p ∫ R³ √(U² + p²R²) dx exceeds the linear one
by 6 % at 2 rad/s and 1.5 m/s and by 21 % at 5.3 rad/s and 2 m/s (the fastest roll of the
bang-bang hour, tests/test_sim_abuse.py, whose bound has more margin than that), and only a
vehicle at rest, where nothing drives roll, needs it. T4.5's K_p|p| = 0 stands; the estimate
is reported as a part.

**Not included**: the propeller's torque derivative (the motor holds the shaft speed relative
to the hull, so the water sees n ± p/2π; ∂Q/∂ω ≈ K_Q ρ n D⁵/π ≈ 0.15–0.3 N·m·s at 60 %),
because the thesis gives no torque coefficient K_Q and models no propeller torque; it would
roughly double K_p at speed.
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
    """The roll damping of the module notes and its parts (SI).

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
