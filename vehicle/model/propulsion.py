"""Propeller and vectored duct of the Caribou tailcone (§3.5, §4.5), and the propeller calibration.

Propeller (§4.5.2)
    T = K_T ρ n² D⁴ with K_T = p1 − p2 J, J = u (1 − w) / (n D), n = n_max · thrust fraction
    (rev/s). Expanded, T = ρ D⁴ p1 n² − ρ D³ p2 (1 − w) n u = a_T − b_T u: no division by n,
    so n = 0 is regular. Thrust fraction is clipped to [0, 1]: reverse thrust is not modelled.

Calibration (:func:`calibrate_propeller`)
    The thesis's p1, p2 = 0.035, 0.3 give K_T = 0.035 − 0.3 · 0.72 < 0 at the steady advance
    ratio J = 0.72 of 1.5 m/s at 60 % thrust, i.e. no thrust; they cannot be reconciled with the
    drag of T4.5. So p1, p2 are *calibrated* to the two statements the thesis makes about them,
    against this model's own straight-line surge equation

        (m − X_u̇) u̇ = a_T − b_T u − c u²,   c = −X_u|u| + ½ ρ A_duct C_d0,

    namely (i) steady 1.5 m/s at 60 % thrust and (ii) a 10–90 % rise time of 10 s from rest at
    60 %. Both are solved in closed form (the Riccati equation above has an explicit solution;
    only a 1-D root find for the rise time remains). For caribou_extended this gives
    p1 = 0.3856, p2 = 0.4414 (caribou_short: 0.2393, 0.2457); the reasoning of the targets:

    * With purely quadratic drag, T(n, u) and c u² are both homogeneous of degree 2 in (n, u),
      so the steady speed is exactly proportional to n: 40 % → 1.0 m/s and 80 % → 2.0 m/s follow
      from 60 % → 1.5 m/s for *any* p1, p2. The T9.3 field speeds (1.0 / 1.5 / 2.0 at 40 / 58 /
      80 %) are consistent with that (58 % → 1.45 m/s, −3 %). A linear drag term would break the
      proportionality; there is none in the tables.
    * Without the −p2 J term (p2 = 0) the rise time would be 1.37 (m − X_u̇)/(c U) ≈ 39 s; a
      10 s rise needs the propeller's own speed-dependence to act as extra damping:
      b_T ≈ 107 kg/s at 60 %, i.e. a K_T slope p2 ≈ 0.44 — a typical open-water value, close
      to the thesis's p2 = 0.3 (its p1 looks like a misprint of ≈ 0.35).

Duct (§4.5)
    Gimbal geometry: thrust direction e = [cosδr cosδe, sinδr, −cosδr sinδe] (eq. 3.28), applied
    at the propeller (x_p, 0, 0). The duct is a ring wing at x_R with in-plane angles of attack
    α_r = β_r − atan2(v + x_R r, u) and α_e = β_e + atan2(w − x_R q, u), β the duct axis's angle
    in the yaw / pitch plane (β_e = δe, β_r = atan(tanδr / cosδe)). Normal force coefficient
    C(α) = C_Lα sinα cosα (lift slope at small α; bounded for any flow), on the in-plane
    dynamic pressure ½ρA(u² + v_R²) (yaw) or ½ρA(u² + w_R²) (pitch). The ring's crossflow drag
    C_Dc sinα |sinα| is *not* added here: T4.2–T4.5's Y_v|v|, N_r|r| ... carry it (the ring fin's
    ½ρA C_Dc at x_R, see :mod:`vehicle.model.dynamics`), so it is counted once. Yaw force along
    +y, pitch force along −z (these reproduce the tailcone parts of T5.3/T5.4); profile drag
    ½ρA C_d0 U² and induced drag C_L²/(π e AR) along −x (small-angle approximation). Roll
    moment of the duct: none (its force acts on the axis; a roll rate moves the ring along its
    own surface, giving it no angle of attack, see :mod:`vehicle.hull.roll`); propeller torque:
    none.
"""

from __future__ import annotations

import math

__all__ = [
    "thrust_terms", "propeller_thrust", "duct_direction", "roll_compensate",
    "surge_drag_coefficient", "steady_speed", "thrust_for_speed", "calibrate_propeller",
]


def thrust_terms(thrust: float, vehicle) -> tuple[float, float]:
    """Coefficients of T = a_T − b_T u for a thrust fraction.

    Parameters
    ----------
    thrust : float
        Thrust fraction of n_max (clipped to [0, 1]).
    vehicle : vehicle.model.params.Vehicle

    Returns
    -------
    a_T : float
        Thrust at zero speed (N).
    b_T : float
        Loss of thrust per m/s of forward speed (kg/s).
    """
    prop, rho = vehicle.propeller, vehicle.water.rho
    n = prop.n_max / 60.0 * min(max(thrust, 0.0), 1.0)
    return (rho * prop.D**4 * prop.p1 * n * n,
            rho * prop.D**3 * prop.p2 * (1.0 - prop.wake) * n)


def propeller_thrust(u: float, thrust: float, vehicle) -> float:
    """Propeller thrust T (N) at forward speed ``u`` (m/s) and thrust fraction ``thrust``."""
    a, b = thrust_terms(thrust, vehicle)
    return a - b * u


def duct_direction(rudder: float, elevator: float) -> tuple[float, float, float]:
    """Unit thrust direction in body axes for actual duct angles (rad), eq. 3.28."""
    cr = math.cos(rudder)
    return (cr * math.cos(elevator), math.sin(rudder), -cr * math.sin(elevator))


def roll_compensate(elevator_des: float, rudder_des: float, phi: float) -> tuple[float, float]:
    """Gimbal commands that give level-frame deflections at roll ``phi`` (eq. 3.40).

    Parameters
    ----------
    elevator_des, rudder_des : float
        Desired deflections in the rolled-back (level) frame (rad).
    phi : float
        Roll angle (rad).

    Returns
    -------
    (elevator, rudder) : tuple of float
        δe = atan(cosφ tanδe_des + sinφ tanδr_des),
        δr = atan(cosδe (−sinφ tanδe_des + cosφ tanδr_des)), rad.
    """
    te, tr = math.tan(elevator_des), math.tan(rudder_des)
    cp, sp = math.cos(phi), math.sin(phi)
    de = math.atan(cp * te + sp * tr)
    dr = math.atan(math.cos(de) * (-sp * te + cp * tr))
    return de, dr


def surge_drag_coefficient(vehicle) -> float:
    """c in the straight-line drag c u² (kg/m): hull X_u|u| plus the duct's profile drag."""
    d = vehicle.duct
    return -vehicle.coefficients.Xuu + 0.5 * vehicle.water.rho * d.area_eff * d.Cd0


def steady_speed(thrust: float, vehicle) -> float:
    """Steady straight-line speed (m/s) at a thrust fraction: root of a_T − b_T U − c U² = 0."""
    a, b = thrust_terms(thrust, vehicle)
    c = surge_drag_coefficient(vehicle)
    return (-b + math.sqrt(b * b + 4.0 * a * c)) / (2.0 * c)


def thrust_for_speed(speed: float, vehicle) -> float:
    """Thrust fraction whose steady straight-line speed is ``speed`` (m/s): the inverse of
    :func:`steady_speed`.

    With a_T = k₁ f², b_T = k₂ f (f the thrust fraction, :func:`thrust_terms`), the steady
    balance k₁ f² − k₂ f U − c U² = 0 has the root f = U (k₂ + √(k₂² + 4 k₁ c)) / (2 k₁):
    proportional to U. Not clipped (a speed beyond full thrust gives a fraction above 1);
    ``speed`` ≤ 0 gives 0.
    """
    if speed <= 0.0:
        return 0.0
    k1, k2 = thrust_terms(1.0, vehicle)
    c = surge_drag_coefficient(vehicle)
    return speed * (k2 + math.sqrt(k2 * k2 + 4.0 * k1 * c)) / (2.0 * k1)


def _rise(U: float, U2: float, c: float, mass: float, lo: float = 0.1, hi: float = 0.9) -> float:
    # u' = (c/M)(U − u)(u + U2): t(f) = M/(c(U+U2)) ln((f U + U2)/(U2 (1 − f)))
    k = mass / (c * (U + U2))
    return k * math.log((hi * U + U2) * (1.0 - lo) / ((lo * U + U2) * (1.0 - hi)))


def calibrate_propeller(vehicle, speed: float = 1.5, thrust: float = 0.6,
                        rise: float = 10.0) -> tuple[float, float]:
    """p1, p2 giving steady ``speed`` (m/s) at ``thrust`` and a 10–90 % ``rise`` (s) from rest.

    Raises
    ------
    ValueError
        If the rise time is longer than pure quadratic drag allows (p2 would be negative).
    """
    c = surge_drag_coefficient(vehicle)
    mass = vehicle.mass.m - vehicle.coefficients.Xudot
    slowest = _rise(speed, speed, c, mass)
    if not 0.0 < rise < slowest:
        raise ValueError(f"rise time {rise} s not reachable: must be in (0, {slowest:.1f}) s")
    from scipy.optimize import brentq  # here: scipy.optimize costs ~0.7 s to import

    U2 = brentq(lambda x: _rise(speed, x, c, mass) - rise, speed, 1e6 * speed, xtol=1e-12)
    a, b = c * speed * U2, c * (U2 - speed)  # roots U and −U2 of c u² + b u − a
    prop, rho = vehicle.propeller, vehicle.water.rho
    n = prop.n_max / 60.0 * thrust
    return a / (rho * prop.D**4 * n * n), b / (rho * prop.D**3 * (1.0 - prop.wake) * n)
