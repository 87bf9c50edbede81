"""How far to trust a fit: standard errors, sensitivity singular values, undeterminable directions.

Linearised about the fitted unknowns ``x`` (relative parameter changes, :mod:`vehicle.sysid.fit`)
with the sensitivity matrix ``J = ∂(residual, deg/s)/∂x``: the noise estimate, the singular
directions of J, the *structural* directions no record of this kind can reveal and the *data*
directions these data do not pin (docs/sysid.md, "How far to trust a fit");
:func:`tf_stderr` gives the errors of the identifiable combinations and :func:`sensitivity` the
T9.6 ±10 % table.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from vehicle.linear.tf import TransferFunction
from vehicle.sysid import model as pm
from vehicle.sysid.problem import OFFSET, FitSettings, Problem, is_input, is_nuisance

__all__ = ["Trust", "assess", "covariance", "output_tfs", "tf_stderr", "sensitivity",
           "readable_basis", "GENERATORS"]

_STRUCT_RCOND = 1e-6


@dataclass
class Trust:
    """Linearised statistics of a fit.

    Attributes
    ----------
    names : tuple of str
        Free unknowns, in order.
    s : float
        Noise estimate, deg/s (RMS rate-equivalent residual, corrected for P).
    singular_values : numpy.ndarray
        σ_j / √N (deg/s per unit relative change), descending.
    directions : numpy.ndarray, shape (P, P)
        Rows are the right singular vectors v_j (in x units).
    cov : numpy.ndarray, shape (P, P)
        Covariance of x with the undetermined directions left out.
    stderr : dict of str to float or None
        Standard error of each free parameter in its own units (offset: rad); None when it
        leans on an undetermined direction.
    unidentifiable : list of dict
        ``{"kind": "structural"|"data", "direction": {name: coef}, "singular_value": σ,
        "stderr": s/σ (relative), "name": generator name or ""}``.
    structural_rank : int
        Rank of the observable transfer-function coefficients in the free parameters.
    observed : str
        Which transfer functions the data show, e.g. ``"r/δr"``.
    n_coefficients : int
        Number of non-trivial coefficients of those transfer functions.
    """

    names: tuple
    s: float
    singular_values: np.ndarray
    directions: np.ndarray
    cov: np.ndarray
    stderr: dict
    unidentifiable: list
    structural_rank: int
    observed: str
    n_coefficients: int


def _n_data_rows(prob: Problem) -> int:
    """Rows of the least-squares vector that are data: samples, and the measured initial
    velocities (a measurement like any other), but not the prior."""
    return prob.n_data * (2 if prob.use_velocity else 1) + prob.n_tie_rows


def covariance(prob: Problem, x: np.ndarray, rcond: float = 1e-7
               ) -> tuple[np.ndarray, float]:
    """Linearised covariance of the unknowns at ``x`` and the noise estimate s (deg/s).

    ``cov = s² (JᵀJ)⁺`` with J the data rows of the Jacobian (prior rows left out) and the
    directions with σ below ``rcond`` σ_max dropped.
    """
    x = np.asarray(x, dtype=float)
    P = x.size
    nd = _n_data_rows(prob)
    J = prob.jacobian(x)[:nd] * math.sqrt(prob.n_data)
    e = prob.vector(x)[:nd] * math.sqrt(prob.n_data)
    s2 = float(e @ e) / max(prob.n_data - P, 1)
    if P == 0:
        return np.zeros((0, 0)), math.sqrt(s2)
    _, sv, vt = np.linalg.svd(J, full_matrices=False)
    good = sv > rcond * sv[0]
    return (vt[good].T / sv[good] ** 2) @ vt[good] * s2, math.sqrt(s2)


def output_tfs(plane: str, params: dict, U: float, mass, velocity: bool = False
               ) -> list[TransferFunction]:
    """Transfer functions from the deflection (rad) to the rate r or q (rad/s) and, with
    ``velocity``, to v or w (m/s)."""
    A, B = pm.continuous(plane, {k: np.atleast_1d(v) for k, v in params.items()}, U, mass)
    tfs = []
    for i in (pm.RATE_INDEX, pm.VELOCITY_INDEX)[:1 + velocity]:
        C = np.zeros(A.shape[1])
        C[i] = 1.0
        tfs.append(TransferFunction.from_state_space(A[0], B[0], C))
    return tfs


def _tf_coefficients(prob: Problem, x: np.ndarray) -> np.ndarray:
    params, _ = prob.params(x)
    n = len(pm.STATES[prob.plane])
    parts = []
    tfs = output_tfs(prob.plane, params, prob.U, prob.mass, prob.use_velocity)
    for tf in tfs:
        num = np.zeros(n)
        num[n - len(tf.num):] = tf.num
        parts.append(num)
    den = np.zeros(n)
    den[n - (len(tfs[0].den) - 1):] = tfs[0].den[1:]
    parts.append(den)
    return np.concatenate(parts)


#: Named exact invariances: (name, plane, {param: d p as a function of (params, U, mass)}).
GENERATORS = {
    "yaw": (
        ("moment equation scaled (N_v, N_r − m x_CM U, N_δr, Izz − N_ṙ together)", {
            "Nv": lambda p, U, ms: p["Nv"], "Nr": lambda p, U, ms: p["Nr"] - ms.m * ms.xcm * U,
            "Ndr": lambda p, U, ms: p["Ndr"], "Izz": lambda p, U, ms: p["Izz"] - p["Nrdot"]}),
        ("sway equation scaled (Y_v, m U − Y_r, Y_δr, m − Y_v̇ together)", {
            "Yv": lambda p, U, ms: p["Yv"], "Yr": lambda p, U, ms: p["Yr"] - ms.m * U,
            "Ydr": lambda p, U, ms: p["Ydr"], "Yvdot": lambda p, U, ms: p["Yvdot"] - ms.m}),
    ),
    "pitch": (
        ("moment equation scaled (M_w, M_q − m x_CM U, M_δe, W z_CM, Iyy − M_q̇ together)", {
            "Mw": lambda p, U, ms: p["Mw"], "Mq": lambda p, U, ms: p["Mq"] - ms.m * ms.xcm * U,
            "Mde": lambda p, U, ms: p["Mde"], "zcm": lambda p, U, ms: p["zcm"],
            "Iyy": lambda p, U, ms: p["Iyy"] - p["Mqdot"]}),
        ("heave equation scaled (Z_w, m U + Z_q, Z_δe, m − Z_ẇ together)", {
            "Zw": lambda p, U, ms: p["Zw"], "Zq": lambda p, U, ms: p["Zq"] + ms.m * U,
            "Zde": lambda p, U, ms: p["Zde"], "Zwdot": lambda p, U, ms: p["Zwdot"] - ms.m}),
    ),
}


def readable_basis(null: np.ndarray) -> np.ndarray:
    """Rows spanning the same space as the rows of ``null`` in reduced row echelon form.

    Each row has a 1 on its own pivot parameter and 0 on the other pivots, so a direction reads
    "change this parameter by 1 (relative) together with these others".
    """
    R = np.array(null, dtype=float)
    rows, cols = R.shape
    piv_row = 0
    for c in range(cols):
        if piv_row >= rows:
            break
        k = piv_row + int(np.argmax(np.abs(R[piv_row:, c])))
        if abs(R[k, c]) < 1e-9:
            continue
        R[[piv_row, k]] = R[[k, piv_row]]
        R[piv_row] /= R[piv_row, c]
        for i in range(rows):
            if i != piv_row:
                R[i] -= R[i, c] * R[piv_row]
        piv_row += 1
    R[np.abs(R) < 1e-9] = 0.0
    return R


def _direction_dict(names, v: np.ndarray, tol: float = 0.02) -> dict:
    phys = np.array([0.0 if is_nuisance(n) else c for n, c in zip(names, v, strict=True)])
    scale = float(np.max(np.abs(phys))) or 1.0
    return {n: round(float(c / scale), 4) for n, c in zip(names, phys, strict=True)
            if not is_nuisance(n) and abs(c) >= tol * scale}


def _generator_vector(prob: Problem, params: dict, gen: dict) -> np.ndarray | None:
    """Generator in x units restricted to the free parameters, or None if it needs a fixed one."""
    g = np.zeros(len(prob.free))
    inertia = pm.INERTIA[prob.plane]
    for name, fn in gen.items():
        dp = fn(params, prob.U, prob.mass)
        if name in prob.free:
            g[prob.free.index(name)] = dp / prob.scale[prob.free.index(name)]
        elif name == inertia and prob.tie_alpha is not None:
            continue  # follows N_δ automatically
        elif abs(dp) > 1e-12:
            return None
    return g if np.any(g) else None


def assess(prob: Problem, x: np.ndarray, weak_stderr: float = 0.25,
           rcond: float = 1e-7) -> Trust:
    """Statistics of the fit at ``x`` (see the module docstring)."""
    x = np.asarray(x, dtype=float)
    names = prob.free
    P = len(names)
    nd = _n_data_rows(prob)
    J = prob.jacobian(x)[:nd] * math.sqrt(prob.n_data)
    e = prob.vector(x)[:nd] * math.sqrt(prob.n_data)
    s2 = float(e @ e) / max(prob.n_data - P, 1)
    s = math.sqrt(s2)
    if P == 0:
        return Trust(names, s, np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0)), {}, [], 0,
                     "", 0)
    _, sv_full, vt_full = np.linalg.svd(J, full_matrices=False)
    # Structural analysis on the transfer-function coefficients (the offset, a DC input seen
    # through the steady response, is left out of it).
    cols = [j for j, n in enumerate(names) if not is_input(n) and not is_nuisance(n)]
    c0 = _tf_coefficients(prob, x)
    G = np.empty((c0.size, len(cols)))
    for k, j in enumerate(cols):
        xx = x.copy()
        xx[j] += 1e-6
        G[:, k] = (_tf_coefficients(prob, xx) - c0) / 1e-6
    live = np.abs(c0) > 1e-12
    Gs = G[live] / np.abs(c0[live])[:, None]
    if Gs.size:
        _, gsv, gvt = np.linalg.svd(Gs, full_matrices=True)
        rank = int(np.sum(gsv > _STRUCT_RCOND * gsv[0]))
    else:
        gvt, rank = np.eye(len(cols)), 0
    null = np.zeros((len(cols) - rank, P))
    null[:, cols] = gvt[rank:]
    observed = {"yaw": "r/δr", "pitch": "q/δe"}[prob.plane]
    if prob.use_velocity:
        observed += " and " + {"yaw": "v/δr", "pitch": "w/δe"}[prob.plane]
    unid = []
    params, _ = prob.params(x)
    named_space = np.zeros((0, P))
    for label, gen in GENERATORS[prob.plane]:
        g = _generator_vector(prob, params, gen)
        if g is None or null.shape[0] == 0:
            continue
        resid = g - null.T @ (null @ g)
        if np.linalg.norm(resid) < 1e-3 * np.linalg.norm(g):
            gn = g / np.linalg.norm(g)
            named_space = np.vstack([named_space, gn])
            unid.append(_entry("structural", label, names, gn, J, s, prob.n_data))
    # Remaining structural directions: the null space minus the named ones, readable.
    if null.shape[0] > named_space.shape[0]:
        if named_space.shape[0]:
            q, _ = np.linalg.qr(named_space.T)
            rest = null - (null @ q) @ q.T
            _, _, vt_r = np.linalg.svd(rest, full_matrices=False)
            rest = vt_r[:null.shape[0] - named_space.shape[0]]
        else:
            rest = null
        for row in readable_basis(rest):
            if np.any(row):
                unid.append(_entry("structural", "", names, row, J, s, prob.n_data))
    # Data-limited directions: weak singular directions outside the structural null space.
    struct = np.vstack([null]) if null.size else np.zeros((0, P))
    for j in range(P):
        v = vt_full[j]
        sig = sv_full[j]
        se = s / sig if sig > rcond * sv_full[0] else math.inf
        if struct.shape[0] and np.linalg.norm(struct @ v) > 0.7:
            continue
        phys = np.array([not is_nuisance(n) for n in names])
        if np.linalg.norm(v[phys]) < 0.3:
            continue  # a window's initial velocity, not a coefficient
        if se > weak_stderr:
            unid.append({"kind": "data", "name": "", "direction": _direction_dict(names, v),
                         "singular_value": sig / math.sqrt(prob.n_data), "stderr": se})
    # Covariance without the undetermined directions.
    good = (sv_full > rcond * sv_full[0])
    cov = (vt_full[good].T / sv_full[good] ** 2) @ vt_full[good] * s2
    bad_dirs = vt_full[~good]
    stderr = {}
    for j, n in enumerate(names):
        ej = np.zeros(P)
        ej[j] = 1.0
        lean = float(np.linalg.norm(bad_dirs @ ej)) if bad_dirs.size else 0.0
        if lean > 1e-3:
            stderr[n] = None
        else:
            se = math.sqrt(max(cov[j, j], 0.0)) * abs(prob.scale[j])
            stderr[n] = math.radians(se) if n == OFFSET else se
    return Trust(names, s, sv_full / math.sqrt(prob.n_data), vt_full, cov, stderr, unid, rank,
                 observed, int(np.sum(live)))


def _entry(kind: str, label: str, names, v: np.ndarray, J: np.ndarray, s: float,
           n_data: int) -> dict:
    v = v / np.linalg.norm(v)
    sig = float(np.linalg.norm(J @ v))
    return {"kind": kind, "name": label, "direction": _direction_dict(names, v),
            "singular_value": sig / math.sqrt(n_data),
            "stderr": (s / sig) if sig > 0 else math.inf}


def tf_stderr(prob: Problem, x: np.ndarray, trust: Trust, tf_of,
              alpha_stderr: float | None = None) -> np.ndarray:
    """Standard errors of ``tf_of(params) -> array`` (e.g. poles) from the fit's covariance.

    With the inertia tied to a measured α (``prob.tie_alpha``) and its standard error
    ``alpha_stderr`` given, α's own uncertainty is added: the fit moves with α
    (``dx/dα = −J⁺ ∂r/∂α``), and so does the tied inertia, ``df/dα = ∂f/∂α + G dx/dα``.
    """
    x = np.asarray(x, dtype=float)
    f0 = np.asarray(tf_of(prob.params(x)[0]), dtype=float)
    G = np.empty((f0.size, x.size))
    for j in range(x.size):
        xx = x.copy()
        xx[j] += 1e-6
        G[:, j] = (np.asarray(tf_of(prob.params(xx)[0]), dtype=float) - f0) / 1e-6
    var = np.maximum(np.einsum("ij,jk,ik->i", G, trust.cov, G), 0.0)
    if prob.tie_alpha is not None and alpha_stderr is not None and math.isfinite(alpha_stderr):
        eps = 1e-6 * abs(prob.tie_alpha)
        moved = copy.copy(prob)
        moved.tie_alpha = prob.tie_alpha + eps
        dr = (moved.vector(x) - prob.vector(x)) / eps
        dx = -np.linalg.lstsq(prob.jacobian(x), dr, rcond=1e-10)[0]
        df = (np.asarray(tf_of(moved.params(x)[0]), dtype=float) - f0) / eps + G @ dx
        var = var + (df * alpha_stderr) ** 2
    return np.sqrt(var)


def sensitivity(prob: Problem, params: dict, offset: float, names=None,
                change: float = 0.10, x0: np.ndarray | None = None,
                delay: float = 0.0, force: float = 0.0) -> list[dict]:
    """T9.6: change of the mean squared rate error for each parameter moved ±``change``.

    Parameters
    ----------
    prob : Problem
        Supplies the data and settings (its free list and tie are not used).
    params : dict
        The fitted plane parameters.
    offset : float
        The fitted offset, rad.
    names : sequence of str, optional
        Parameters to vary (default: all of the plane's).
    change : float
        Relative change (0.10 = ±10 %).
    x0 : numpy.ndarray, optional
        Initial states of the windows (W, n) to use (default: the measured ones).
    delay : float
        The fitted input latency, s.
    force : float
        The fitted constant heave force Z0, N.

    Returns
    -------
    list of dict
        ``{"name", "mse", "mse_plus", "mse_minus", "d_plus", "d_minus"}`` in (deg/s)²,
        ``d_*`` relative to ``mse``.
    """
    names = tuple(pm.PLANE_PARAMS[prob.plane] if names is None else names)
    data = prob.data if x0 is None else dataclasses.replace(prob.data, x0=np.asarray(x0))
    p = Problem(prob.plane, data, params, names, prob.U, prob.mass,
                FitSettings(offset=offset, delay=delay, force=force))
    n = len(names)
    X = np.zeros((2 * n + 1, n))
    for j in range(n):
        X[1 + 2 * j, j] = change
        X[2 + 2 * j, j] = -change
    er, _ = p.errors(X)
    mse = (er ** 2).reshape(2 * n + 1, -1).sum(axis=1) / p.n_data
    out = []
    for j, name in enumerate(names):
        m0, mp, mm = float(mse[0]), float(mse[1 + 2 * j]), float(mse[2 + 2 * j])
        out.append({"name": name, "mse": m0, "mse_plus": mp, "mse_minus": mm,
                    "d_plus": (mp - m0) / m0 if m0 > 0 else math.inf,
                    "d_minus": (mm - m0) / m0 if m0 > 0 else math.inf})
    return out
