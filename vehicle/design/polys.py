"""Fast closed-loop figures for gain tuning: loop polynomials, poles, grid
margins. Step, disturbance and trim responses of these loops: :mod:`vehicle.design.responses`.

:mod:`vehicle.design.analysis` analyses one gain set exactly (root finding on a fine grid, Brent
refinement). A search evaluates thousands of candidates, so this module works directly on
coefficient arrays with the same loop structure:

- heading ``L = −C G_r P_ψ``, pitch ``L = −C G_e P_θ`` with ``C = (Kd s² + Kp s + Ki)/s``;
- depth ``L_d = C_d T_θ U/s`` around the closed pitch loop ``T_θ``
  (see :mod:`vehicle.design.analysis`).

Reference paths: ``"error"`` (the whole PID on the error) or ``"measurement"`` (the derivative
on the measured rate, the reference through ``Kp s + Ki``); the depth poles depend on it, the
heading and pitch poles do not. Which path each app flies and why: docs/design.md ("Reference
paths in the tuner's polynomials"). Integral needs and clamped-integral errors:
:mod:`vehicle.design.trim`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit

from vehicle.design.fused import fma

#: Frequency grid for the fast margins, rad/s.
W_GRID = np.logspace(-3, 2, 500)
_S_GRID = 1j * W_GRID
_ORIGIN_RTOL = 1e-13


# ---------------------------------------------------------------------------- polynomials
def poly_mul(a, b) -> np.ndarray:
    """Polynomial product (``np.convolve``: ``np.polymul`` is ~10× slower here)."""
    return np.convolve(np.atleast_1d(np.asarray(a, dtype=float)),
                       np.atleast_1d(np.asarray(b, dtype=float)))


def poly_add(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Polynomial sum (descending powers, aligned at the constant term)."""
    n = max(a.size, b.size)
    out = np.zeros(n)
    out[n - a.size:] += a
    out[n - b.size:] += b
    return out


@dataclass(frozen=True)
class PlantPolys:
    """One plane of one linear set, as coefficient arrays (descending powers of s).

    Attributes
    ----------
    p_num, p_den : numpy.ndarray
        Plane model ψ/δr or θ/δe (rad/rad).
    a_num, a_den : numpy.ndarray
        Actuator channel (unit DC gain).
    g_num, g_den : numpy.ndarray
        Their product, actuator × plane.
    U : float
        Speed of the set, m/s (the depth kinematics ``U/s``).
    """

    p_num: np.ndarray
    p_den: np.ndarray
    a_num: np.ndarray
    a_den: np.ndarray
    g_num: np.ndarray
    g_den: np.ndarray
    U: float

    @classmethod
    def build(cls, plane_tf, actuator_tf, U: float) -> PlantPolys:
        """From :class:`vehicle.linear.tf.TransferFunction` objects of the plane and actuator."""
        g_num = poly_mul(plane_tf.num, actuator_tf.num)
        g_den = poly_mul(plane_tf.den, actuator_tf.den)
        return cls(plane_tf.num, plane_tf.den, actuator_tf.num, actuator_tf.den,
                   g_num, g_den, float(U))


@dataclass(frozen=True)
class LoopPolys:
    """A loop as polynomials: ``L = l_num/l_den``; reference path ``r_num/l_den``; input
    disturbance to output ``d_num/char``; ``char = l_den + l_num`` (structural roots at the
    origin removed in :func:`closed_loop_roots`)."""

    l_num: np.ndarray
    l_den: np.ndarray
    r_num: np.ndarray
    d_num: np.ndarray

    @cached_property
    def char(self) -> np.ndarray:
        """Closed-loop characteristic polynomial (descending powers)."""
        return poly_add(self.l_den, self.l_num)

    @cached_property
    def char_roots(self) -> np.ndarray:
        """``np.roots`` of :attr:`char` without its structural roots at the origin, as
        ``np.roots`` gives them (a real array when every root is real), found once for a
        loop's poles, its step and its trim response (the same polynomial)."""
        p, _ = strip_origin(self.char)
        return np.roots(p) if p.size >= 2 else np.zeros(0)


PATHS = ("measurement", "error")


def pid_num(kp: float, kd: float, ki: float) -> np.ndarray:
    """Numerator ``[Kd, Kp, Ki]`` of ``C = (Kd s² + Kp s + Ki)/s``."""
    return np.array([kd, kp, ki], dtype=float)


def _ref_num(kp: float, kd: float, ki: float, path: str) -> np.ndarray:
    if path == "measurement":
        return np.array([kp, ki], dtype=float)
    if path == "error":
        return pid_num(kp, kd, ki)
    raise ValueError(f"reference path {path!r}: expected one of {', '.join(PATHS)}")


def inner_loop(plant: PlantPolys, kp: float, kd: float, ki: float,
               path: str = "measurement") -> LoopPolys:
    """Heading or pitch loop ``L = −C G`` (the field controllers' ``δ = −PID(e)``).

    ``path="measurement"``: the reference enters through ``Kp s + Ki`` (derivative on the
    measured rate, as :mod:`vehicle.control` flies); ``"error"``: through the whole PID (the
    thesis's analysis). The input disturbance path is ``P/(1 + L)`` with the disturbance after
    the actuator. The feedback (and so the poles) is the whole PID either way.
    """
    l_num = -poly_mul(pid_num(kp, kd, ki), plant.g_num)
    l_den = poly_mul([1.0, 0.0], plant.g_den)
    r_num = -poly_mul(_ref_num(kp, kd, ki, path), plant.g_num)
    # P/(1+L) = p_num (s a_den) / char, since l_den = s a_den p_den
    d_num = poly_mul(plant.p_num, poly_mul([1.0, 0.0], plant.a_den))
    return LoopPolys(l_num, l_den, r_num, d_num)


def depth_loop(plant: PlantPolys, pitch: tuple[float, float], kp: float, ki: float,
               kd: float = 0.0, path: str = "error", ref_path: str | None = None,
               delay: tuple[np.ndarray, np.ndarray] | None = None,
               rate_tau: float = 0.0) -> LoopPolys:
    """Depth loop ``L_d = C_d T_θ U/s`` around the closed pitch loop ``T_θ`` (θ_d → θ).

    Parameters
    ----------
    plant : PlantPolys
        The pitch plane (θ/δe) and elevator.
    pitch : (kp, kd)
        Pitch PD gains (no integral).
    kp, ki, kd : float
        Depth gains (rad of pitch per m, per m·s, per m/s); the thesis has ``kd = 0``.
    path : {"error", "measurement"}
        How the pitch PD sees the desired pitch that the depth PI feeds back (:func:`inner_loop`).
        It changes ``T_θ`` and so, unlike the heading and pitch loops, the depth loop's
        *poles*: ``"error"`` (derivative of θ_d − θ, apps/pitch) reproduces the thesis's
        published A1 depth poles (``vehicle.design.analysis.depth_loop(..., reference_path=path)``).
    ref_path : {"error", "measurement"}, optional
        The same for the depth *reference*; default ``path``. ``"measurement"`` with
        ``path="error"`` is the flown depth step: the stepped θ_d = Kp_d·Δd would need an
        elevator impulse through the PD's derivative, which the ±15° limit removes, so the
        reference reaches the elevator through Kp_θ only while the feedback keeps the whole PD.
    delay : (num, den), optional
        Extra delay of the desired pitch at the pitch app as a rational approximation
        (:func:`vehicle.design.sampled.pade`), in the outer loop only.
    rate_tau : float
        Time constant (s) of the pitch app's low-pass on the desired-pitch rate
        (``desired_rate_tau_s``; ``path="error"`` only): the desired pitch reaches the PD
        through ``Kp + Kd s/(1 + τs)``.

    Notes
    -----
    Disturbance: an elevator bias d gives depth ``(U/s) P_θ/(1 + L_θ) · d`` before the depth
    loop closes, i.e. ``depth/d = U p_num s a_den · s / char_d``.
    """
    pk, pd = pitch
    ref_path = path if ref_path is None else ref_path
    th = inner_loop(plant, pk, pd, 0.0, path)
    f, r_fb = np.array([1.0]), th.r_num
    if rate_tau > 0.0 and path == "error":   # T_θ = r_fb / (char_θ (1 + τs))
        f = np.array([rate_tau, 1.0])
        r_fb = -poly_mul([pd + pk * rate_tau, pk, 0.0], plant.g_num)
    th_ref = r_fb if ref_path == path else \
        poly_mul(inner_loop(plant, pk, pd, 0.0, ref_path).r_num, f)
    U = plant.U
    dn, dd = (np.array([1.0]), np.array([1.0])) if delay is None else delay
    l_num = U * poly_mul(poly_mul(pid_num(kp, kd, ki), r_fb), dn)
    l_den = poly_mul(poly_mul(poly_mul([1.0, 0.0, 0.0], th.char), f), dd)
    r_num = U * poly_mul(poly_mul(_ref_num(kp, kd, ki, ref_path), th_ref), dn)
    d_num = U * poly_mul(poly_mul(poly_mul(th.d_num, [1.0, 0.0]), f), dd)
    return LoopPolys(l_num, l_den, r_num, d_num)


def strip_origin(p: np.ndarray) -> tuple[np.ndarray, int]:
    """Remove trailing (near-)zero coefficients: ``(p / s^k, k)``.

    The pitch loop (``Ki = 0`` in PID form) and the depth loop around it have an exact root at
    the origin shared by numerator and denominator (design.py); it is not a closed-loop mode.
    """
    p = np.trim_zeros(np.asarray(p, dtype=float), "f")
    scale = float(np.max(np.abs(p))) if p.size else 0.0
    k = 0
    while p.size - k > 1 and abs(p[p.size - 1 - k]) <= _ORIGIN_RTOL * scale:
        k += 1
    return (p[: p.size - k] if k else p), k


def closed_loop_roots(loop: LoopPolys) -> np.ndarray:
    """Closed-loop poles without the structural roots at the origin (complex array)."""
    return loop.char_roots.astype(complex)


# ---------------------------------------------------------------------------- pole figures
@dataclass(frozen=True)
class PoleFigures:
    """Pole-based figures of one loop.

    Attributes
    ----------
    sigma : float
        Decay rate of the slowest mode ``−max Re p`` (rad/s; ≤ 0 means not stable).
    zeta_slow : float
        Smallest damping ratio of the oscillatory poles with ``|p| < slow_band`` (1 if none).
    zeta_all : float
        Smallest damping ratio of all oscillatory poles (1 if none).
    """

    sigma: float
    zeta_slow: float
    zeta_all: float


def pole_figures(roots: np.ndarray, slow_band: float) -> PoleFigures:
    """:class:`PoleFigures` of closed-loop roots (rad/s)."""
    if roots.size == 0:
        return PoleFigures(np.inf, 1.0, 1.0)
    sigma = float(-np.max(roots.real))
    mag = np.abs(roots)
    osc = np.abs(roots.imag) > 1e-9 * np.maximum(1.0, mag)
    zeta = -roots.real[osc] / mag[osc]
    slow = mag[osc] < slow_band
    zs = float(zeta[slow].min()) if np.any(slow) else 1.0
    za = float(zeta.min()) if zeta.size else 1.0
    return PoleFigures(sigma, zs, za)


def grid_margins(l_num: np.ndarray, l_den: np.ndarray, w: np.ndarray = W_GRID
                 ) -> tuple[float, float]:
    """Gain margin (ratio) and phase margin (deg) of ``L`` on a grid, linear interpolation.

    The crossing nearest to instability is taken (as :func:`vehicle.design.analysis.margins`);
    ``inf`` / ``180`` when there is no phase / gain crossover. Accurate to the grid (500
    points per 5 decades: ~1 % in gain, ~1° in phase) — good enough for a search; reports use
    :func:`vehicle.design.analysis.margins`.
    """
    s = _S_GRID if w is W_GRID else 1j * np.asarray(w, dtype=float)
    L = frequency_response(l_num, l_den, s)
    im = L.imag
    idx = np.nonzero(np.signbit(im[:-1]) != np.signbit(im[1:]))[0]
    gm = np.inf
    if idx.size:
        t = im[idx] / (im[idx] - im[idx + 1])
        re = L.real[idx] + t * (L.real[idx + 1] - L.real[idx])
        neg = re < 0.0
        if np.any(neg):
            g = -1.0 / re[neg]
            gm = float(g[np.argmin(np.abs(np.log(g)))])
    lm = np.log(np.abs(L))
    idx = np.nonzero(np.signbit(lm[:-1]) != np.signbit(lm[1:]))[0]
    pm = 180.0
    if idx.size:
        t = lm[idx] / (lm[idx] - lm[idx + 1])
        z = L[idx] + t * (L[idx + 1] - L[idx])
        p = np.degrees(np.angle(-z))
        pm = float(p[np.argmin(np.abs(p))])
    return gm, pm


def frequency_response(num, den, s: np.ndarray) -> np.ndarray:
    """``num(s)/den(s)`` at the points ``s``, compiled: to the bit what numpy's
    ``np.polyval(num, s) / np.polyval(den, s)`` gives (Horner's rule with numpy's fused
    complex product, its complex division; pinned by tests/test_design_polys.py), without
    numpy's call per coefficient.

    Returns
    -------
    numpy.ndarray, shape of ``s``
        Complex (real for real ``s``, as numpy's).
    """
    num, den = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    s = np.asarray(s)
    if not np.iscomplexobj(s):   # numpy's real polyval and division then
        x = np.ascontiguousarray(s, dtype=float)
        out = np.empty(x.shape)
        _ratio_real(num, den, x.ravel(), out.ravel())
        return out
    s = np.ascontiguousarray(s, dtype=complex)
    out = np.empty(s.shape, dtype=complex)
    _ratio(num, den, s.ravel(), out.ravel())
    return out


@njit(cache=True)
def _horner(c, xr, xi):  # pragma: no cover - compiled
    """numpy's ``polyval`` at one complex point: ``y = y·x + c_j`` from ``y = 0``."""
    yr, yi = 0.0, 0.0
    for j in range(c.size):
        tr = fma(yr, xr, -(yi * xi))
        ti = fma(yr, xi, yi * xr)
        yr, yi = tr + c[j], ti + 0.0
    return yr, yi


@njit(cache=True, error_model="numpy")
def _ratio_real(num, den, x, out):  # pragma: no cover - compiled
    """``out_k = num(x_k)/den(x_k)`` for real ``x``: numpy's real Horner (a product, then
    a sum: two roundings) and division."""
    for k in range(x.size):
        a, b = 0.0, 0.0
        for j in range(num.size):
            a = a * x[k] + num[j]
        for j in range(den.size):
            b = b * x[k] + den[j]
        out[k] = a / b


@njit(cache=True, error_model="numpy")
def _ratio(num, den, s, out):  # pragma: no cover - compiled
    """``out_k = num(s_k)/den(s_k)`` by :func:`_horner` and numpy's complex division
    (Smith's: scaled by the larger of the divisor's parts)."""
    for k in range(s.size):
        xr, xi = s[k].real, s[k].imag
        ar, ai = _horner(num, xr, xi)
        br, bi = _horner(den, xr, xi)
        if abs(br) >= abs(bi):
            if br == 0.0 and bi == 0.0:
                qr, qi = ar / abs(br), ai / abs(br)
            else:
                rat = bi / br
                scl = 1.0 / (br + bi * rat)
                qr, qi = (ar + ai * rat) * scl, (ai - ar * rat) * scl
        else:
            rat = br / bi
            scl = 1.0 / (bi + br * rat)
            qr, qi = (ar * rat + ai) * scl, (ai * rat - ar) * scl
        out[k] = complex(qr, qi)
