"""Numerical linearisation of the nonlinear model (:mod:`vehicle.model.dynamics`) about straight and
level flight at speed U, in the form of the linear plane models (eq. 5.62, 5.104).

With ``F(ν, δ) = M ν̇`` the generalised force of the nonlinear model (M its constant mass
matrix), the rows of the linear models are ``M δν̇ = ∂F/∂ν δν + ∂F/∂δ δ``. The published
coefficients keep the rigid-body Coriolis terms apart (``m U − Y_r``, ``m x_CM U − N_r``,
``−(m U + Z_q)``, ``m x_CM U − M_q``), so

    Y_v = ∂F_y/∂v,   Y_r = ∂F_y/∂r + m U,        Y_δr = ∂F_y/∂δr,
    N_v = ∂F_n/∂v,   N_r = ∂F_n/∂r + m x_CM U,   N_δr = ∂F_n/∂δr,
    Z_w = ∂F_z/∂w,   Z_q = ∂F_z/∂q − m U,        Z_δe = ∂F_z/∂δe,
    M_w = ∂F_m/∂w,   M_q = ∂F_m/∂q + m x_CM U,   M_δe = ∂F_m/∂δe,

by central differences about ``u = U``, every other velocity and angle zero, zero deflection
and the trim thrust (thrust = surge drag at U) or a given thrust fraction.

Quadratic crossflow drag (``Y_v|v| v|v|`` ...) has zero slope at v = 0: these coefficients hold
no crossflow part, unlike T5.3/T5.4, which linearise it at c_v ≈ 0.12 m/s, c_r ≈ 0.06 rad/s.
Compare with :meth:`vehicle.linear.buildup.Buildup.total` ``(crossflow=False)``.
"""

from __future__ import annotations

import numpy as np

from vehicle.linear.buildup import KEYS, trim_thrust

#: Central-difference steps: velocities (m/s), rates (rad/s), deflections (rad).
STEP_V = 1e-4
STEP_RATE = 1e-4
STEP_DEFL = 1e-4
_IU, _IV, _IW, _IQ, _IR = 6, 7, 8, 10, 11


def trim_state(U: float) -> np.ndarray:
    """State (12,) of straight and level flight at U (m/s): only ``u = U`` non-zero."""
    s = np.zeros(12)
    s[_IU] = U
    return s


def generalised_force(model, state, thrust: float, rudder: float, elevator: float) -> np.ndarray:
    """``F = M ν̇`` (6,): X, Y, Z (N), K, M, N (N·m) of the nonlinear model."""
    from vehicle.model.dynamics import derivative

    nu_dot = derivative(state, (thrust, rudder, elevator), model)[6:12]
    return model.M @ nu_dot


def force_jacobian(model, U: float, thrust: float) -> tuple[np.ndarray, np.ndarray]:
    """∂F/∂ν (6×6) and ∂F/∂[δr, δe] (6×2) at straight and level trim, central differences.

    Parameters
    ----------
    model : vehicle.model.dynamics.Model
    U : float
        Forward speed, m/s.
    thrust : float
        Thrust fraction of n_max in [0, 1].
    """
    s0 = trim_state(U)
    steps = [STEP_V] * 3 + [STEP_RATE] * 3
    J = np.zeros((6, 6))
    for j, h in enumerate(steps):
        sp, sm = s0.copy(), s0.copy()
        sp[6 + j] += h
        sm[6 + j] -= h
        J[:, j] = (generalised_force(model, sp, thrust, 0.0, 0.0)
                   - generalised_force(model, sm, thrust, 0.0, 0.0)) / (2 * h)
    Jd = np.zeros((6, 2))
    h = STEP_DEFL
    for k in range(2):
        dp = [0.0, 0.0]
        dm = [0.0, 0.0]
        dp[k], dm[k] = h, -h
        Jd[:, k] = (generalised_force(model, s0, thrust, *dp)
                    - generalised_force(model, s0, thrust, *dm)) / (2 * h)
    return J, Jd


def numeric_coefficients(veh, U: float, thrust_pct: float | None = None,
                         model=None) -> dict[str, float]:
    """Linear yaw and pitch coefficients of the nonlinear model at speed U.

    Parameters
    ----------
    veh : vehicle.model.params.Vehicle
    U : float
        Forward speed, m/s (> 0).
    thrust_pct : float, optional
        Thrust % of n_max; default: the trim thrust at U (thrust = surge drag).
    model : vehicle.model.dynamics.Model, optional
        A prebuilt model of ``veh`` (built here otherwise).

    Returns
    -------
    dict
        ``{"Yv": ..., "Mde": ...}`` (keys :data:`vehicle.linear.buildup.KEYS`), SI units.
    """
    from vehicle.model.dynamics import build_model

    if not U > 0.0:
        raise ValueError(f"speed U must be positive, got {U}")
    if thrust_pct is None:
        thrust_pct = trim_thrust(veh, U)[1]
    model = build_model(veh) if model is None else model
    J, Jd = force_jacobian(model, U, thrust_pct / 100.0)
    m, xg = veh.mass.m, veh.mass.x_cm
    # rows X, Y, Z, K, M, N = 0..5; columns u, v, w, p, q, r = 0..5; δr, δe = 0, 1
    out = {
        "Yv": J[1, 1], "Nv": J[5, 1], "Yr": J[1, 5] + m * U, "Nr": J[5, 5] + m * xg * U,
        "Ydr": Jd[1, 0], "Ndr": Jd[5, 0],
        "Zw": J[2, 2], "Mw": J[4, 2], "Zq": J[2, 4] - m * U, "Mq": J[4, 4] + m * xg * U,
        "Zde": Jd[2, 1], "Mde": Jd[4, 1],
    }
    return {k: float(out[k]) for k in KEYS}
