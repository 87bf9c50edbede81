"""Physics written out independently of the model's generated code (Euler rates, duct forces, the
surge rise), as references the tests check the model against."""

from __future__ import annotations

import math

import numpy as np

from vehicle.model import frames as F
from vehicle.model import propulsion as P


def euler_rates(phi: float, theta: float, p: float, q: float, r: float,
                c_min: float = 0.01) -> tuple[float, float, float]:
    """Euler angle rates (φ̇, θ̇, ψ̇) in rad/s from body rates, z-y-x convention.

    φ̇ = p + (q sinφ + r cosφ) tanθ, θ̇ = q cosφ − r sinφ, ψ̇ = (q sinφ + r cosφ)/cosθ,
    with cosθ passed through :func:`vehicle.model.frames.guard_cos` (finite at θ = ±90°).
    """
    sf, cf = math.sin(phi), math.cos(phi)
    ct = F.guard_cos(math.cos(theta), c_min)
    a = q * sf + r * cf
    return p + a * math.sin(theta) / ct, q * cf - r * sf, a / ct


def duct_forces(nu, rudder: float, elevator: float, vehicle) -> np.ndarray:
    """Duct (ring wing) force and moment, written out on its own from the module docstring of
    :mod:`vehicle.model.propulsion` (the model's generated right-hand side is checked against it).

    Parameters
    ----------
    nu : array_like, shape (6,)
        Body velocities u, v, w (m/s), p, q, r (rad/s).
    rudder, elevator : float
        Actual duct angles (rad).
    vehicle : vehicle.model.params.Vehicle

    Returns
    -------
    ndarray, shape (6,)
        X, Y, Z (N), K, M, N (N·m) in body axes.
    """
    u, v, w, _, q, r = (float(a) for a in nu)
    d, rho = vehicle.duct, vehicle.water.rho
    ex, ey, ez = P.duct_direction(rudder, elevator)
    beta_r, beta_e = math.atan2(ey, ex), math.atan2(-ez, ex)
    vr, wr = v + d.x * r, w - d.x * q
    half = 0.5 * rho * d.area_eff
    a_r = beta_r - math.atan2(vr, u) if (u or vr) else beta_r
    a_e = beta_e + math.atan2(wr, u) if (u or wr) else beta_e
    c_r = d.CL_alpha * math.sin(a_r) * math.cos(a_r)  # lift only: C_Dc is in Y_v|v| ...
    c_e = d.CL_alpha * math.sin(a_e) * math.cos(a_e)
    fy = half * (u * u + vr * vr) * c_r
    fz = -half * (u * u + wr * wr) * c_e
    speed2 = u * u + vr * vr + wr * wr
    speed = math.sqrt(speed2)
    if speed > 0.0:
        induced = (fy * fy + fz * fz) / (math.pi * d.e * d.AR * half * speed2)
        fx = -(half * d.Cd0 * speed2 + induced) * u / speed
    else:
        fx = 0.0
    return np.array([fx, fy, fz, 0.0, -d.x * fz, d.x * fy])


def surge_rise_time(thrust: float, vehicle, h: float = 0.001, t_end: float = 40.0) -> float:
    """10–90 % rise time (s) from rest of the straight-line surge equation
    ``M u̇ = a_T − b_T u − c u²``, integrated with RK4 (not the closed form the calibration uses).
    """
    a, b = P.thrust_terms(thrust, vehicle)
    c = P.surge_drag_coefficient(vehicle)
    mass = vehicle.mass.m - vehicle.coefficients.Xudot

    def f(x):
        return (a - b * x - c * x * x) / mass

    u, t, out = 0.0, 0.0, []
    while t < t_end:
        k1 = f(u)
        k2 = f(u + 0.5 * h * k1)
        k3 = f(u + 0.5 * h * k2)
        k4 = f(u + h * k3)
        u += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += h
        out.append((t, u))
    ts, us = np.array(out).T
    U = P.steady_speed(thrust, vehicle)
    return float(np.interp(0.9 * U, us, ts) - np.interp(0.1 * U, us, ts))
