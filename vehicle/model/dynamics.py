"""Six-degree-of-freedom nonlinear Caribou model (§6.1, eq. 6.7–6.18): ``derivative(state, ...)``.

State (12,): x, y, z, φ, θ, ψ, u, v, w, p, q, r in the frames of :mod:`vehicle.model.frames`
(body x forward, y port, z up; world ENU). Inputs: thrust fraction in [0, 1] (of n_max), actual
rudder δr and elevator δe duct angles (rad).

Equations
    M ν̇ = τ_hydrostatic + τ_hull + τ_coriolis + τ_duct + τ_thrust, with

    * M = M_RB + M_A constant and symmetric: M_RB with the m·x_CM, m·z_CM (and m·y_CM)
      couplings, M_A = −diag-ish(X_u̇, Y_v̇, Z_ẇ, K_ṗ, M_q̇, N_ṙ) plus Y_ṙ = N_v̇, Z_q̇ = M_ẇ.
      Inverted once when the model is built.
    * τ_hydrostatic: eq. 4.4 with W = m g, B = (m + net buoyancy) g.
    * τ_hull: crossflow drag X_u|u| u|u|, Y_v|v| v|v|, Y_r|r| r|r|, ... and Hoerner body lift
      Y_uv uv, Z_uw uw, M_uw uw, N_uv uv (T4.5); roll damping K_up |u| p + K_p|p| p|p| (K_up
      is the addition to T4.5 of :mod:`vehicle.hull.roll`: skin friction of hull and duct).
    * τ_coriolis = −[ω × P ; ω × H + v × (P − A v)] with [P; H] = M ν (Kirchhoff's equations;
      Fossen's C_RB(ν) + C_A(ν) in this right-handed frame), A = diag(−X_u̇, −Y_v̇, −Z_ẇ).
    * τ_duct, τ_thrust: :mod:`vehicle.model.propulsion` (ring-wing duct lift at its local
      angle of attack, profile and induced drag; vectored propeller thrust).

Duct crossflow drag, counted once
    T4.2–T4.5's crossflow coefficients (Y_v|v|, N_v|v|, Y_r|r|, N_r|r| and their pitch
    mirrors) contain the ring fin's crossflow drag ½ ρ A_eff C_Dc at x_R (the derivation,
    :func:`vehicle.hull.coeffs.crossflow_drag`, needs it to reproduce N_v|v| and Y_r|r|). So the
    duct force here is its lift alone, C_Lα sin α cos α, not the C_Lα + C_Dc |sin α| of a ring
    wing in isolation; ``duct.CDc`` enters only the coefficients. (The crossflow drag of a
    deflected duct in straight flow, C_Dc sin²δ ≈ 4 % of its lift at 15°, is not modelled.)

Added-mass Coriolis decision (caribou.md §3)
    The published cross terms X_wq, X_qq, X_vr, X_rr, Y_wp, Y_pq, Z_vp, Z_rp, M_vp, M_rp, N_wp
    have signs opposite to the §4.3.4 relations (with them a turn costs no speed, contrary to the
    1.5 → 1.3 m/s seen in the field). The model does not use any of the table's added-mass cross
    terms: it builds C_A(ν) from the added-mass matrix, which reproduces the §4.3.4 relations
    (and the table's Y_ur, Z_uq, M_uq, N_ur) except N_pq: C_A gives N_pq = M_q̇ − K_ṗ (= −458,
    the added-inertia form of Euler's (I_x − I_y) p q, as in Prestero 2001), where §4.3.4 and
    the table have K_ṗ − M_q̇ = +458 — a sign slip there, overridden too. C_A is skew-symmetric,
    so without damping,
    lift, restoring forces and thrust ½ νᵀ M ν is conserved. C_A's Munk moment −v × (A v)
    (u·w in M, u·v in N, v·w in K) is left out because the Hoerner body-lift moments M_uw, N_uv
    already contain it; those are used as published.

Kinematics
    Euler z-y-x; |cos θ| is floored at ``vehicle.model.cos_theta_min`` in tan θ and 1/cos θ
    (clip, not a switch to quaternions): near θ = ±90° the split of yaw and roll rates is
    wrong but finite, and no NaN can appear. The Caribou's pitch restoring keeps it far away.

Speed
    The right-hand side is compiled code: :mod:`vehicle.model.kernels` (numba, cached on
    disk) over a flat parameter vector built once per vehicle here; :func:`derivative` is a
    thin wrapper for one state or a batch (N, 12).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from vehicle.model import kernels

__all__ = ["Model", "build_model", "derivative", "mass_matrix", "kinetic_energy",
           "added_mass_matrix"]

_EPS = 1e-12

def added_mass_matrix(vehicle) -> np.ndarray:
    """M_A (6, 6) from the published added masses; requires Y_ṙ = N_v̇ and Z_q̇ = M_ẇ."""
    c = vehicle.coefficients
    if abs(c.Yrdot - c.Nvdot) > 1e-9 or abs(c.Zqdot - c.Mwdot) > 1e-9:
        raise ValueError(f"{vehicle.path}: added-mass matrix must be symmetric: need "
                         f"Yrdot = Nvdot ({c.Yrdot}, {c.Nvdot}) and Zqdot = Mwdot "
                         f"({c.Zqdot}, {c.Mwdot})")
    ma = np.zeros((6, 6))
    ma[np.diag_indices(6)] = [-c.Xudot, -c.Yvdot, -c.Zwdot, -c.Kpdot, -c.Mqdot, -c.Nrdot]
    ma[1, 5] = ma[5, 1] = -c.Yrdot
    ma[2, 4] = ma[4, 2] = -c.Zqdot
    return ma


def mass_matrix(vehicle) -> np.ndarray:
    """M = M_RB + M_A (6, 6), symmetric; M_RB = [[m I, −m S(r_g)], [m S(r_g), I_o]]."""
    mp = vehicle.mass
    m = mp.m
    rg = (mp.x_cm, mp.y_cm, mp.z_cm)
    skew = np.array([[0.0, -rg[2], rg[1]], [rg[2], 0.0, -rg[0]], [-rg[1], rg[0], 0.0]])
    mrb = np.zeros((6, 6))
    mrb[:3, :3] = m * np.eye(3)
    mrb[:3, 3:] = -m * skew
    mrb[3:, :3] = m * skew
    mrb[3:, 3:] = np.diag([mp.Ixx, mp.Iyy, mp.Izz])
    return mrb + added_mass_matrix(vehicle)


@dataclass(frozen=True, eq=False)
class Model:
    """A vehicle prepared for integration (build with :func:`build_model`).

    Attributes
    ----------
    vehicle : Vehicle
    M, Minv : ndarray, shape (6, 6)
        Mass matrix (rigid body + added mass) and its inverse, computed once.
    params : ndarray, shape (kernels.SIZE,)
        The flat parameter vector the compiled kernels read (:func:`vehicle.model.kernels.pack`).
    consts : dict
        The named model constants at the head of ``params`` (for inspection).
    """

    vehicle: Any
    M: np.ndarray
    Minv: np.ndarray
    params: np.ndarray
    consts: dict


def _constants(vehicle) -> dict[str, float]:
    mp, hs, c, d = vehicle.mass, vehicle.hydrostatics, vehicle.coefficients, vehicle.duct
    W, B = vehicle.weight, vehicle.buoyancy
    prop, rho = vehicle.propeller, vehicle.water.rho
    half = 0.5 * rho * d.area_eff
    return {
        "CMIN": vehicle.model.cos_theta_min, "EPS": _EPS,
        "WMB": W - B, "BMW": B - W,
        "HK1": -W * mp.y_cm + B * hs.y_cv, "HK2": W * mp.z_cm - B * hs.z_cv,
        "HM1": W * mp.x_cm - B * hs.x_cv, "HM2": W * mp.z_cm - B * hs.z_cv,
        "HN1": -W * mp.x_cm + B * hs.x_cv, "HN2": -W * mp.y_cm + B * hs.y_cv,
        "XUU": c.Xuu, "YVV": c.Yvv, "YRR": c.Yrr, "YUV": c.Yuv, "ZWW": c.Zww, "ZQQ": c.Zqq,
        "ZUW": c.Zuw, "KPP": c.Kpp, "KUP": c.Kup, "MWW": c.Mww, "MQQ": c.Mqq, "MUW": c.Muw,
        "NVV": c.Nvv, "NRR": c.Nrr, "NUV": c.Nuv,
        "XR": d.x, "XP": vehicle.propeller.x, "KL": half * d.CL_alpha,
        "NKL": -half * d.CL_alpha, "NKD0": -half * d.Cd0,
        "KI": 1.0 / (math.pi * d.e * d.AR * half) if half > 0 else 0.0,
        "NREV": prop.n_max / 60.0, "KT1": rho * prop.D**4 * prop.p1,
        "KT2": rho * prop.D**3 * prop.p2 * (1.0 - prop.wake),
    }


def build_model(vehicle) -> Model:
    """Precompute the constants, M and M⁻¹ of ``vehicle`` into the kernels' parameter vector."""
    M = mass_matrix(vehicle)
    Minv = np.linalg.inv(M)
    consts = _constants(vehicle)
    return Model(vehicle, M, Minv, kernels.pack(consts, M, Minv), consts)


def _rows(a, n: int) -> np.ndarray:
    """``a`` (scalar or (N,)) as a contiguous float array (N,)."""
    return np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=float), (n,)))


def derivative(state, inputs, model: Model) -> np.ndarray:
    """Time derivative of the state (:func:`vehicle.model.kernels.rhs`).

    Parameters
    ----------
    state : array_like, shape (12,) or (N, 12)
        x, y, z (m), φ, θ, ψ (rad), u, v, w (m/s), p, q, r (rad/s).
    inputs : tuple (thrust, rudder, elevator)
        Thrust fraction in [0, 1]; actual duct angles δr, δe (rad). Scalars or (N,) arrays.
    model : Model

    Returns
    -------
    ndarray, same shape as ``state``
    """
    s = np.asarray(state, dtype=float)
    thrust, rudder, elevator = inputs
    p = model.params
    if s.ndim == 1:
        ip = kernels.prepare(p, float(thrust), float(rudder), float(elevator))
        return np.array(kernels.rhs(p, tuple(s.tolist()), ip))
    s = np.ascontiguousarray(s)
    n = s.shape[0]
    out = np.empty_like(s)
    kernels.derivative_rows(p, s, _rows(thrust, n), _rows(rudder, n), _rows(elevator, n), out)
    return out


def kinetic_energy(state, model: Model) -> float:
    """½ νᵀ M ν (J) of a state (12,), rigid body plus added mass."""
    nu = np.asarray(state, dtype=float)[6:12]
    return 0.5 * float(nu @ model.M @ nu)
