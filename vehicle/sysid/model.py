"""Batched linear plane models for identification: matrices, discretisation, simulation.

The equations are those of :mod:`vehicle.linear.plane` (eq. 5.62 and 5.104), written for *batches*
of parameter sets so that a residual vector and its finite-difference Jacobian cost one call,
yaw with states ``[v, r]`` (ψ does not feed back into v or r), pitch with ``[w, q, θ]``.

Discretisation at the sample period h: ``Φ = e^{Ah}`` and first-order-hold input matrices, so
that with the input linear between samples (the duct angle is a continuous signal)::

    x[k+1] = Φ x[k] + Γ0 u[k] + Γ1 (u[k+1] − u[k])

(``Γ0 = ∫₀ʰ e^{As} ds B`` is the zero-order-hold matrix; ``Γ1`` adds the ramp). The matrix
exponentials come from a batched Taylor series with scaling and squaring (h‖A‖ is small), which
is ~50× faster than ``scipy.linalg.expm`` on a stack of 5×5 matrices.

Parameter sets are dicts ``{name: array of shape (P,)}`` with the names of
:class:`vehicle.model.params.YawParams` / :class:`vehicle.model.params.PitchParams`; ``mass`` is a
:class:`vehicle.model.params.LinearMass`-like object (``m, xcm, Yrdot, Nvdot, Zqdot, Mwdot, g``).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "PLANE_PARAMS", "STATES", "RATE_INDEX", "VELOCITY_INDEX", "INERTIA", "ADDED_INERTIA",
    "CONTROL", "plane_matrices", "continuous", "expm_batch", "discretize", "simulate",
    "implied_inertia", "tied_inertia", "force_input",
]

#: Parameters of each plane, in the order of the vehicle file (T9.3).
PLANE_PARAMS = {
    "yaw": ("Yv", "Nv", "Yr", "Nr", "Ydr", "Ndr", "Yvdot", "Izz", "Nrdot"),
    "pitch": ("Zw", "Mw", "Zq", "Mq", "Zde", "Mde", "Zwdot", "zcm", "Iyy", "Mqdot"),
}
#: Model states simulated for each plane.
STATES = {"yaw": ("v", "r"), "pitch": ("w", "q", "theta")}
#: Index of the angular rate (r, q) and of the body velocity (v, w) in the state.
RATE_INDEX = 1
VELOCITY_INDEX = 0
#: Inertia, added inertia and moment control derivative of each plane.
INERTIA = {"yaw": "Izz", "pitch": "Iyy"}
ADDED_INERTIA = {"yaw": "Nrdot", "pitch": "Mqdot"}
CONTROL = {"yaw": "Ndr", "pitch": "Mde"}


def _p(params: dict, name: str) -> np.ndarray:
    return np.atleast_1d(np.asarray(params[name], dtype=float))


def plane_matrices(plane: str, params: dict, U: float, mass
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass matrix M, linear matrix K and input vector b for a batch of parameter sets.

    Parameters
    ----------
    plane : {"yaw", "pitch"}
    params : dict of str to array_like, each of shape (P,) or scalar
        Plane parameters (:data:`PLANE_PARAMS`), SI units.
    U : float
        Forward speed, m/s.
    mass : LinearMass-like
        ``m`` (kg), ``xcm`` (m), cross added masses (kg·m), ``g`` (m/s²).

    Returns
    -------
    M, K : numpy.ndarray, shape (P, n, n)
    b : numpy.ndarray, shape (P, n)
        n = 2 (yaw: v, r) or 3 (pitch: w, q, θ).
    """
    m, xg = float(mass.m), float(mass.xcm)
    if plane == "yaw":
        Yv, Nv, Yr, Nr = (_p(params, k) for k in ("Yv", "Nv", "Yr", "Nr"))
        Ydr, Ndr, Yvdot, Izz, Nrdot = (_p(params, k) for k in ("Ydr", "Ndr", "Yvdot", "Izz",
                                                                  "Nrdot"))
        P = np.broadcast(Yv, Nv, Yr, Nr, Ydr, Ndr, Yvdot, Izz, Nrdot).shape[0]
        M = np.zeros((P, 2, 2))
        K = np.zeros((P, 2, 2))
        M[:, 0, 0] = m - Yvdot
        M[:, 0, 1] = m * xg - mass.Yrdot
        M[:, 1, 0] = m * xg - mass.Nvdot
        M[:, 1, 1] = Izz - Nrdot
        K[:, 0, 0] = -Yv
        K[:, 0, 1] = m * U - Yr
        K[:, 1, 0] = -Nv
        K[:, 1, 1] = m * xg * U - Nr
        b = np.zeros((P, 2))
        b[:, 0] = Ydr
        b[:, 1] = Ndr
        return M, K, b
    if plane == "pitch":
        Zw, Mw, Zq, Mq = (_p(params, k) for k in ("Zw", "Mw", "Zq", "Mq"))
        Zde, Mde, Zwdot, zcm, Iyy, Mqdot = (_p(params, k) for k in (
            "Zde", "Mde", "Zwdot", "zcm", "Iyy", "Mqdot"))
        P = np.broadcast(Zw, Mw, Zq, Mq, Zde, Mde, Zwdot, zcm, Iyy, Mqdot).shape[0]
        W = m * float(mass.g)
        M = np.zeros((P, 3, 3))
        K = np.zeros((P, 3, 3))
        M[:, 0, 0] = m - Zwdot
        M[:, 0, 1] = -(m * xg + mass.Zqdot)
        M[:, 1, 0] = -(m * xg + mass.Mwdot)
        M[:, 1, 1] = Iyy - Mqdot
        M[:, 2, 2] = 1.0
        K[:, 0, 0] = -Zw
        K[:, 0, 1] = -(m * U + Zq)
        K[:, 1, 0] = -Mw
        K[:, 1, 1] = m * xg * U - Mq
        K[:, 1, 2] = -W * zcm
        K[:, 2, 1] = -1.0
        b = np.zeros((P, 3))
        b[:, 0] = Zde
        b[:, 1] = Mde
        return M, K, b
    raise ValueError(f"unknown plane {plane!r}; expected 'yaw' or 'pitch'")


def continuous(plane: str, params: dict, U: float, mass) -> tuple[np.ndarray, np.ndarray]:
    """``A = −M⁻¹K`` (P, n, n) and ``B = M⁻¹b`` (P, n) of a batch of parameter sets.

    A singular mass matrix (a parameter set with no inertia) gives NaN entries for that set.
    """
    M, K, b = plane_matrices(plane, params, U, mass)
    rhs = np.concatenate([-K, b[:, :, None]], axis=2)
    det = np.linalg.det(M)
    bad = ~(np.abs(det) > 1e-12 * np.abs(M).max(axis=(1, 2)) ** M.shape[1])
    if bad.any():
        M = M.copy()
        M[bad] = np.eye(M.shape[1])
    sol = np.linalg.solve(M, rhs)
    if bad.any():
        sol[bad] = np.nan
    return sol[:, :, :-1], sol[:, :, -1]


def force_input(plane: str, params: dict, U: float, mass) -> np.ndarray:
    """``M⁻¹ e`` (P, n): the state derivative per newton of a constant force along the plane's
    body velocity (sway Y for yaw, heave Z for pitch), e.g. the net buoyancy's ``(W − B)``.

    The plane models of eq. 5.62/5.104 are linear about v = w = θ = δ = 0 with no constant
    force; with one, ``M ẋ + K x = b δ + e F0`` (``e`` the unit vector of the velocity row),
    so that a trim at an angle of attack is a rest point of the model.
    """
    M, _, _ = plane_matrices(plane, params, U, mass)
    e = np.zeros(M.shape[:2])
    e[:, VELOCITY_INDEX] = 1.0
    det = np.linalg.det(M)
    bad = ~(np.abs(det) > 1e-12 * np.abs(M).max(axis=(1, 2)) ** M.shape[1])
    if bad.any():
        M = M.copy()
        M[bad] = np.eye(M.shape[1])
    out = np.linalg.solve(M, e[:, :, None])[:, :, 0]
    if bad.any():
        out[bad] = np.nan
    return out


def expm_batch(X: np.ndarray, order: int = 12) -> np.ndarray:
    """Matrix exponential of a stack of square matrices, shape (..., n, n).

    Taylor series of degree ``order`` after scaling by ``2^-s`` so that the largest row sum is
    below 0.5, then ``s`` squarings: relative error ~1e-15 for the small ``A h`` of a plane
    model at its sample period (tested against ``scipy.linalg.expm``).
    """
    X = np.asarray(X, dtype=float)
    norm = np.abs(X).sum(axis=-1).max() if X.size else 0.0
    s = 0 if not np.isfinite(norm) or norm <= 0.5 else int(np.ceil(np.log2(norm / 0.5)))
    Y = X / (2.0 ** s)
    eye = np.broadcast_to(np.eye(X.shape[-1]), X.shape)
    out = eye.copy()
    term = eye.copy()
    for k in range(1, order + 1):
        term = term @ Y / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def discretize(A: np.ndarray, B: np.ndarray, h: float, constant: np.ndarray | None = None
               ) -> tuple[np.ndarray, ...]:
    """First-order-hold discretisation of ``ẋ = A x + B u`` at step h (s).

    Parameters
    ----------
    A : numpy.ndarray, shape (P, n, n)
    B : numpy.ndarray, shape (P, n)
    h : float
        Sample period, s.
    constant : numpy.ndarray, shape (P, n), optional
        Input vector of a constant input (e.g. :func:`force_input`), discretised in the same
        matrix exponential.

    Returns
    -------
    Phi : numpy.ndarray, shape (P, n, n)
        ``e^{Ah}``.
    G0 : numpy.ndarray, shape (P, n)
        ``∫₀ʰ e^{As} ds B`` (the zero-order-hold input matrix).
    G1 : numpy.ndarray, shape (P, n)
        ``∫₀ʰ e^{A(h−τ)} (τ/h) dτ B`` (multiplies the input's change over the step).
    Gc : numpy.ndarray, shape (P, n)
        Only with ``constant``: ``∫₀ʰ e^{As} ds constant``.
    """
    P, n, _ = A.shape
    m = n + 2 + (constant is not None)
    aug = np.zeros((P, m, m))
    aug[:, :n, :n] = A * h
    aug[:, :n, n] = B * h
    aug[:, n, n + 1] = 1.0
    if constant is not None:
        aug[:, :n, n + 2] = constant * h
    bad = ~np.isfinite(aug).all(axis=(1, 2))
    if bad.any():
        aug[bad] = 0.0
    E = expm_batch(aug)
    out = [E[:, :n, :n], E[:, :n, n], E[:, :n, n + 1]]
    if constant is not None:
        out.append(E[:, :n, n + 2])
    if bad.any():
        out = [o.copy() for o in out]
        for o in out:
            o[bad] = np.nan
    return tuple(out)


def simulate(Phi: np.ndarray, G0: np.ndarray, G1: np.ndarray, x0: np.ndarray,
             u: np.ndarray, bias: np.ndarray | None = None) -> np.ndarray:
    """States of P models over W windows of N samples.

    Parameters
    ----------
    Phi, G0, G1 : numpy.ndarray
        From :func:`discretize`, shapes (P, n, n), (P, n), (P, n).
    x0 : numpy.ndarray, shape (W, n) or (P, W, n)
        Initial state of each window (model units).
    u : numpy.ndarray, shape (W, N) or (P, W, N)
        Input (rad) at the samples.
    bias : numpy.ndarray, shape (P, n), optional
        Constant forcing added to every step, ``∫₀ʰ e^{As} ds M⁻¹ e F0`` (the zero-order-hold
        matrix of :func:`force_input` times the force).

    Returns
    -------
    numpy.ndarray, shape (P, W, N, n)
        ``x[k]`` for k = 0 … N−1 (``x[0] = x0``).
    """
    P, n, _ = Phi.shape
    u = np.asarray(u, dtype=float)
    if u.ndim == 2:
        u = np.broadcast_to(u, (P,) + u.shape)
    W, N = u.shape[1], u.shape[2]
    # g[k] is what enters at step k: x0 at k = 0, the forcing of step k-1 afterwards, so that
    # x[k] = sum_{j<=k} Phi^(k-j) g[j] -- an inclusive scan, done by doubling (Hillis-Steele):
    # log2(N) batched products instead of N small ones.
    g = np.empty((P, W, N, n))
    g[:, :, 0] = np.broadcast_to(np.asarray(x0, dtype=float), (P, W, n))
    forcing = u[:, :, :-1, None] * (G0 - G1)[:, None, None, :]
    if bias is not None:
        forcing += np.asarray(bias, dtype=float)[:, None, None, :]
    g[:, :, 1:] = forcing + u[:, :, 1:, None] * G1[:, None, None, :]
    MT = np.swapaxes(Phi, 1, 2)[:, None]  # (P, 1, n, n): right-multiplies row vectors
    d = 1
    while d < N:
        g[:, :, d:] += g[:, :, :-d] @ MT
        d *= 2
        if d < N:
            MT = MT @ MT
    return g


def implied_inertia(control: np.ndarray | float, accel_per_rad: float,
                    added_inertia: np.ndarray | float) -> np.ndarray | float:
    """Inertia from the initial angular acceleration per deflection (§9.3, T9.1/T9.2).

    ``(I − N_ṙ) = N_δr / (ṙ/δ)₀``, likewise ``(I_yy − M_q̇) = M_δe / (q̇/δ)₀``: at the instant
    of a step the velocities are still zero, so the moment equation reads
    ``(I − N_ṙ) ṙ = N_δr δ`` (the cross added masses m x_CM − N_v̇ ≈ 0.2 kg·m are negligible).

    Parameters
    ----------
    control : float or numpy.ndarray
        N_δr or M_δe, N·m/rad.
    accel_per_rad : float
        (ṙ/δ)₀ or (q̇/δ)₀, rad/s² per rad (= deg/s² per deg), model signs.
    added_inertia : float or numpy.ndarray
        N_ṙ or M_q̇, kg·m².

    Returns
    -------
    float or numpy.ndarray
        Izz or Iyy, kg·m².
    """
    return added_inertia + control / accel_per_rad


def tied_inertia(plane: str, params: dict, accel_per_rad: float, mass) -> np.ndarray:
    """Inertia that makes the model's initial acceleration ``(M⁻¹ b)_rate`` equal α exactly.

    With the mass matrix ``[[a, c], [d, I − I_added]]`` of the (v, r) or (w, q) rows and the
    input ``[Y_δ, N_δ]``: ``α = (a N_δ − d Y_δ) / (a (I − I_added) − c d)``, so
    ``I = I_added + ((a N_δ − d Y_δ)/α + c d)/a``. With the cross added masses zero (here
    m x_CM − N_v̇ ≈ −0.2 kg·m against a ≈ 1250 kg) this is :func:`implied_inertia`, the
    thesis's form; the two differ by ~1e-4 relative for the Caribou.

    Parameters
    ----------
    plane : {"yaw", "pitch"}
    params : dict of str to numpy.ndarray, each (P,)
    accel_per_rad : float
        α, rad/s² per rad (model signs).
    mass : LinearMass-like

    Returns
    -------
    numpy.ndarray, shape (P,)
    """
    m, xg = float(mass.m), float(mass.xcm)
    if plane == "yaw":
        a = m - _p(params, "Yvdot")
        c, d = m * xg - mass.Yrdot, m * xg - mass.Nvdot
        force, moment, added = _p(params, "Ydr"), _p(params, "Ndr"), _p(params, "Nrdot")
    elif plane == "pitch":
        a = m - _p(params, "Zwdot")
        c, d = -(m * xg + mass.Zqdot), -(m * xg + mass.Mwdot)
        force, moment, added = _p(params, "Zde"), _p(params, "Mde"), _p(params, "Mqdot")
    else:
        raise ValueError(f"unknown plane {plane!r}; expected 'yaw' or 'pitch'")
    return added + ((a * moment - d * force) / accel_per_rad + c * d) / a
