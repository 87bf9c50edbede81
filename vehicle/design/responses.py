"""Step, disturbance and trim responses of the tuner's loop polynomials (:mod:`.polys`).

Disturbances (for the trim figures): a constant rudder bias enters after the rudder actuator
(the stepper's zero offset, :mod:`vehicle.sim.actuator`), ``ψ = P_ψ/(1 + L) · d``; the depth trim
is modelled as a constant elevator bias ``d`` after the elevator actuator, depth
``= (U/s) P_θ/(1 + L_θ) / (1 + L_d) · d``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit
from scipy.linalg import expm, solve_continuous_lyapunov
from scipy.signal import tf2ss

from vehicle.design.fused import fma as _fma
from vehicle.design.polys import LoopPolys, frequency_response, poly_mul, strip_origin


# ---------------------------------------------------------------------------- time domain
def step_response(num: np.ndarray, den: np.ndarray, t_end: float, n: int = 1024,
                  roots: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Unit-step response of the strictly proper ``num/den`` at ``n`` times in ``[0, t_end]``.

    By partial fractions when the poles are distinct and nonzero,
    ``y(t) = Σ r_i (e^{p_i t} − 1)/p_i`` with ``r_i = num(p_i)/den'(p_i)``; when that is
    ill-conditioned (clustered poles: large residues that cancel) it falls back to
    :func:`step_response_expm`, which is exact at the samples for any poles.

    ``roots``, when given, is ``np.roots(den)`` found before (e.g.
    :attr:`vehicle.design.polys.LoopPolys.char_roots`): it is not found again.

    Returns
    -------
    t, y : numpy.ndarray, shape (n,)
    """
    num = np.trim_zeros(np.asarray(num, dtype=float), "f")
    den = np.trim_zeros(np.asarray(den, dtype=float), "f")
    t = _times(float(t_end), int(n)).copy()
    if num.size == 0:
        return t, np.zeros(n)
    p = np.roots(den) if roots is None else roots
    with np.errstate(divide="ignore", invalid="ignore"):  # repeated poles: fallback below
        r = frequency_response(num, np.polyder(den), p)   # numpy's polyval ratio
    scale = float(np.max(np.abs(num))) / abs(den[0]) + 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        big = float(np.max(np.abs(r / p))) if p.size else 0.0
    if p.size == 0 or np.min(np.abs(p)) < 1e-9 or not np.isfinite(big) or big > 1e6 * scale:
        return step_response_expm(num, den, t_end, n)
    if p.size > _MAX_TERMS:
        return step_response_expm(num, den, t_end, n)
    q = r / p
    yr, yi = np.empty(n), np.empty(n)
    # np.roots gives a real array when every root is real: numpy's real sum then
    _modal_sum(t, p.real.copy(), p.imag.copy(), q.real.copy(), q.imag.copy(),
               not np.iscomplexobj(p), yr, yi)
    if np.max(np.abs(yi)) > 1e-8 * max(1.0, float(np.max(np.abs(yr)))):
        return step_response_expm(num, den, t_end, n)
    return t, yr


@lru_cache(maxsize=16)
def _times(t_end: float, n: int) -> np.ndarray:
    """``np.linspace(0, t_end, n)``, made once per horizon (the tuner asks for a few)."""
    t = np.linspace(0.0, t_end, n)
    t.setflags(write=False)
    return t


@njit(cache=True)
def _real_sum(a, m):  # pragma: no cover - compiled
    """numpy's pairwise sum of ``a[:m]`` (m ≤ 128): sequential below eight terms."""
    if m < 8:
        s = -0.0
        for i in range(m):
            s += a[i]
        return s
    r0, r1, r2, r3, r4, r5, r6, r7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    i = 8
    while i < m - m % 8:
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    s = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < m:
        s += a[i]
        i += 1
    return s


#: Most poles :func:`_modal_sum` sums in one block (numpy's pairwise block: 128 doubles).
_MAX_TERMS = 64


@njit(cache=True)
def _modal_sum(t, pr, pi, qr, qi, real, yr, yi):  # pragma: no cover - compiled
    """``y_k = Σ_i expm1(t_k p_i) q_i`` (out in ``yr``, ``yi``) for up to :data:`_MAX_TERMS`
    terms, compiled, without the ``(n, m)`` arrays: to the bit what numpy's
    ``(np.expm1(np.outer(t, p)) * q).sum(axis=1)`` gives — its complex ``expm1`` formula, its
    complex product (a fused multiply-add, as numpy's SIMD loop on a CPU with FMA) and its
    pairwise sum over the last axis (four accumulators from four terms on); ``real``: ``p``
    and ``q`` were real arrays (``np.roots`` when every root is real) and the sum is numpy's
    real one (:func:`_real_sum`). Pinned by tests/test_design_polys.py."""
    m = pr.size
    tr = np.empty(m)
    ti = np.empty(m)
    # a term whose pole and factor are the exact conjugates of an earlier one's is that
    # term's conjugate (sin is odd, cos even, the fused products sign-symmetric): not
    # evaluated again
    mirror = np.full(m, -1)
    for i in range(m):
        for j in range(i):
            if (pi[i] != 0.0 and mirror[j] < 0 and pr[j] == pr[i] and pi[j] == -pi[i]
                    and qr[j] == qr[i] and qi[j] == -qi[i]):
                mirror[i] = j
                break
    for k in range(t.size):
        tk = t[k]
        for i in range(m):
            j = mirror[i]
            if j >= 0:
                tr[i] = tr[j]
                ti[i] = -ti[j]
                continue
            x = tk * pr[i] - 0.0 * pi[i]   # (t + 0j)(p): numpy's complex product
            w = tk * pi[i] + 0.0 * pr[i]
            if w == 0.0 and x <= 0.0:      # a real pole: sin(±0) = ±0, cos 0 = 1, 0 ≤ eˣ ≤ 1
                er = math.expm1(x) - 0.0
                ei = w
            else:
                a = math.sin(w / 2.0)
                er = math.expm1(x) * math.cos(w) - 2.0 * a * a
                ei = math.exp(x) * math.sin(w)
            tr[i] = _fma(er, qr[i], -(ei * qi[i]))   # numpy's complex product (FMA)
            ti[i] = _fma(er, qi[i], ei * qr[i])
        if real:  # numpy's real pairwise sum: eight accumulators from eight terms on
            yr[k] = _real_sum(tr, m)
            yi[k] = 0.0
            continue
        if m < 4:
            sr, si = -0.0, -0.0
            for i in range(m):
                sr += tr[i]
                si += ti[i]
        else:
            r0, r1, r2, r3 = tr[0], tr[1], tr[2], tr[3]
            j0, j1, j2, j3 = ti[0], ti[1], ti[2], ti[3]
            i = 4
            while i < m - m % 4:
                r0 += tr[i]
                r1 += tr[i + 1]
                r2 += tr[i + 2]
                r3 += tr[i + 3]
                j0 += ti[i]
                j1 += ti[i + 1]
                j2 += ti[i + 2]
                j3 += ti[i + 3]
                i += 4
            sr = (r0 + r1) + (r2 + r3)
            si = (j0 + j1) + (j2 + j3)
            while i < m:
                sr += tr[i]
                si += ti[i]
                i += 1
        yr[k] = sr
        yi[k] = si


def step_response_expm(num: np.ndarray, den: np.ndarray, t_end: float, n: int = 1024
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Unit-step response, exact at the samples: the state-space model augmented with the
    constant input is discretised once by the matrix exponential, and the sample states
    ``z_k = E^k z_0`` are filled by doubling (``log2 n`` matrix products).

    Returns
    -------
    t, y : numpy.ndarray, shape (n,)
    """
    A, B, C, D = tf2ss(num, den)
    m = A.shape[0]
    h = t_end / (n - 1)
    M = np.zeros((m + 1, m + 1))
    M[:m, :m] = A * h
    M[:m, m] = B[:, 0] * h
    P = expm(M).T
    Z = np.zeros((n, m + 1))
    Z[0, m] = 1.0
    filled = 1
    while filled < n:
        k = min(filled, n - filled)
        Z[filled:filled + k] = Z[:k] @ P
        filled += k
        if filled < n:
            P = P @ P
    y = Z[:, :m] @ C[0] + D[0, 0]
    return np.linspace(0.0, t_end, n), y


def settling_time(t: np.ndarray, y: np.ndarray, final: float, band: float) -> float:
    """Last time ``|y − final| > band·|final|`` (s); ``inf`` if still outside at the end."""
    out = np.nonzero(np.abs(y - final) > band * abs(final))[0]
    if out.size == 0:
        return 0.0
    if out[-1] == t.size - 1:
        return float("inf")
    return float(t[out[-1] + 1])


@dataclass(frozen=True)
class LoopStepFigures:
    """Reference-step figures of the designed loop's polynomials (not of a flown record, which is
    :class:`vehicle.design.performance.StepFigures`): overshoot (fraction of the final value) and
    2 % / 5 % settling times (s, ``inf`` beyond the horizon)."""

    overshoot: float
    settling_2pct: float
    settling_5pct: float


def cancel_origin(num: np.ndarray, den: np.ndarray, path: str) -> tuple[np.ndarray, np.ndarray]:
    """num/den with the loop's structural roots at s = 0 cancelled (``path`` names num)."""
    char, k = strip_origin(den)
    num, kn = strip_origin(num)
    if kn < k:
        raise ValueError(f"{path} path lacks the loop's structural root at the origin")
    return (poly_mul(num, np.r_[1.0, np.zeros(kn - k)]) if kn > k else num), char


def loop_step_figures(loop: LoopPolys, t_end: float = 200.0, n: int = 1024) -> LoopStepFigures:
    """Reference step through the flown path (``Kp s + Ki``, see the module docstring)."""
    r, char = cancel_origin(loop.r_num, loop.char, "reference")
    t, y = step_response(r, char, t_end, n, loop.char_roots)
    final = float(np.polyval(r, 0.0) / np.polyval(char, 0.0))
    os = max(0.0, float((np.max(y) - final) / abs(final))) if final != 0.0 else np.inf
    return LoopStepFigures(os, settling_time(t, y, final, 0.02), settling_time(t, y, final, 0.05))


@dataclass(frozen=True)
class TrimFigures:
    """Response of the loop to a constant input disturbance ``d`` switched on at t = 0.

    Attributes
    ----------
    peak : float
        Largest output error per unit disturbance (rad of heading per rad of rudder bias, m of
        depth per rad of elevator bias).
    trim_time : float
        Time (s) after which the error stays within ``band`` (output units) for the given
        disturbance size; ``inf`` if not within the horizon.
    final : float
        Steady error per unit disturbance (0 with an unclamped integral).
    """

    peak: float
    trim_time: float
    final: float


def trim_figures(loop: LoopPolys, d: float, band: float, t_end: float = 400.0,
                 n: int = 2048) -> TrimFigures:
    """:class:`TrimFigures` for a disturbance of size ``d`` and an error band (output units)."""
    num, char = cancel_origin(loop.d_num, loop.char, "disturbance")
    t, y = step_response(num, char, t_end, n, loop.char_roots)
    final = float(np.polyval(num, 0.0) / np.polyval(char, 0.0))
    outside = np.nonzero(np.abs(d * y) > band)[0]
    if outside.size == 0:
        tt = 0.0
    elif outside[-1] == t.size - 1:
        tt = float("inf")
    else:
        tt = float(t[outside[-1] + 1])
    return TrimFigures(float(np.max(np.abs(y))), tt, final)


def h2_norm(num: np.ndarray, den: np.ndarray) -> float:
    """H2 norm ``√(∫|H(jω)|² dω/2π)`` of the strictly proper, stable ``num/den``.

    White noise of two-sided spectral density ``S`` through ``H`` has the output variance
    ``S·‖H‖²`` (sampled white noise of variance ``σ²`` held for ``T`` s: ``S = σ² T``).
    By the controllability Gramian ``A W + W Aᵀ + B Bᵀ = 0``, ``‖H‖² = C W Cᵀ``.

    Returns
    -------
    float
        Output units per input unit per √Hz; ``inf`` when a pole is not in the open left
        half-plane or ``num/den`` is not strictly proper.
    """
    num = np.trim_zeros(np.asarray(num, dtype=float), "f")
    den = np.trim_zeros(np.asarray(den, dtype=float), "f")
    if num.size == 0:
        return 0.0
    if num.size >= den.size:
        return float("inf")
    A, B, C, _D = tf2ss(num, den)
    if not np.all(np.linalg.eigvals(A).real < 0.0):
        return float("inf")
    W = solve_continuous_lyapunov(A, -B @ B.T)
    return float(np.sqrt(max(float((C @ W @ C.T)[0, 0]), 0.0)))
