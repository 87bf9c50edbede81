"""Fast closed-loop figures for gain tuning (issue 7 item 2): loop polynomials, poles, grid
margins, step and disturbance responses, and the integral terms a trim needs.

:mod:`vehicle.design.analysis` analyses one gain set exactly (root finding on a fine grid, Brent
refinement). A search evaluates thousands of candidates, so this module works directly on
coefficient arrays with the same loop structure:

- heading ``L = −C G_r P_ψ``, pitch ``L = −C G_e P_θ`` with ``C = (Kd s² + Kp s + Ki)/s``;
- depth ``L_d = C_d T_θ U/s`` around the closed pitch loop ``T_θ``
  (see :mod:`vehicle.design.analysis`).

Reference paths (``"error"``: the whole PID acts on the error; ``"measurement"``: the
derivative acts on the measured rate only, the reference enters through ``Kp s + Ki``):

- heading and pitch poles do not depend on the path; the depth poles do, through the pitch
  PD inside the depth loop — apps/pitch differentiates the pitch *error* (the desired pitch's
  rate included), the thesis's structure that reproduces its A1 depth poles;
- a *reference step* reaches the deflection through ``Kp s + Ki``: apps/heading
  differentiates only the measured yaw rate, and in the depth loop the stepped desired pitch
  would need an elevator impulse through the PD's derivative, which the ±15° limit removes
  (``depth_loop(path="error", ref_path="measurement")``). The PI zero ``−Ki/Kp`` of that path
  is what makes set-point overshoot in flight. Without sensor noise the apps flying the
  linear set A reproduce these step figures (1.6 % vs 1.9 % overshoot on a 0.2 m step).

Disturbances (for the trim figures): a constant rudder bias enters after the rudder actuator
(the stepper's zero offset, :mod:`vehicle.sim.actuator`), ``ψ = P_ψ/(1 + L) · d``; the depth trim
is modelled as a constant elevator bias ``d`` after the elevator actuator, depth
``= (U/s) P_θ/(1 + L_θ) / (1 + L_d) · d``.

Integral needs (the integral term a trim must hold) and the steady error left when it is
clamped: :mod:`vehicle.design.trim` (re-exported here).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm
from scipy.signal import tf2ss

from vehicle.design.trim import (  # noqa: F401  (re-exported)
    depth_integral_need,
    heading_integral_need,
    steady_error,
)

#: Frequency grid for the fast margins, rad/s.
W_GRID = np.logspace(-3, 2, 500)
_ORIGIN_RTOL = 1e-13


# ---------------------------------------------------------------------------- polynomials
def _mul(a, b) -> np.ndarray:
    """Polynomial product (``np.convolve``: ``np.polymul`` is ~10× slower here)."""
    return np.convolve(np.atleast_1d(np.asarray(a, dtype=float)),
                       np.atleast_1d(np.asarray(b, dtype=float)))


def _add(a: np.ndarray, b: np.ndarray) -> np.ndarray:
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
        g_num = _mul(plane_tf.num, actuator_tf.num)
        g_den = _mul(plane_tf.den, actuator_tf.den)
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

    @property
    def char(self) -> np.ndarray:
        """Closed-loop characteristic polynomial (descending powers)."""
        return _add(self.l_den, self.l_num)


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
    l_num = -_mul(pid_num(kp, kd, ki), plant.g_num)
    l_den = _mul([1.0, 0.0], plant.g_den)
    r_num = -_mul(_ref_num(kp, kd, ki, path), plant.g_num)
    # P/(1+L) = p_num (s a_den) / char, since l_den = s a_den p_den
    d_num = _mul(plant.p_num, _mul([1.0, 0.0], plant.a_den))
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
        r_fb = -_mul([pd + pk * rate_tau, pk, 0.0], plant.g_num)
    th_ref = r_fb if ref_path == path else \
        _mul(inner_loop(plant, pk, pd, 0.0, ref_path).r_num, f)
    U = plant.U
    dn, dd = (np.array([1.0]), np.array([1.0])) if delay is None else delay
    l_num = U * _mul(_mul(pid_num(kp, kd, ki), r_fb), dn)
    l_den = _mul(_mul(_mul([1.0, 0.0, 0.0], th.char), f), dd)
    r_num = U * _mul(_mul(_ref_num(kp, kd, ki, ref_path), th_ref), dn)
    d_num = U * _mul(_mul(_mul(th.d_num, [1.0, 0.0]), f), dd)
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
    p, _ = strip_origin(loop.char)
    if p.size < 2:
        return np.zeros(0, dtype=complex)
    return np.roots(p).astype(complex)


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
    s = 1j * w
    L = np.polyval(l_num, s) / np.polyval(l_den, s)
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


# ---------------------------------------------------------------------------- time domain
def step_response(num: np.ndarray, den: np.ndarray, t_end: float, n: int = 1024
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Unit-step response of the strictly proper ``num/den`` at ``n`` times in ``[0, t_end]``.

    By partial fractions when the poles are distinct and nonzero,
    ``y(t) = Σ r_i (e^{p_i t} − 1)/p_i`` with ``r_i = num(p_i)/den'(p_i)``; when that is
    ill-conditioned (clustered poles: large residues that cancel) it falls back to
    :func:`step_response_expm`, which is exact at the samples for any poles.

    Returns
    -------
    t, y : numpy.ndarray, shape (n,)
    """
    num = np.trim_zeros(np.asarray(num, dtype=float), "f")
    den = np.trim_zeros(np.asarray(den, dtype=float), "f")
    t = np.linspace(0.0, t_end, n)
    if num.size == 0:
        return t, np.zeros(n)
    p = np.roots(den)
    with np.errstate(divide="ignore", invalid="ignore"):  # repeated poles: fallback below
        r = np.polyval(num, p) / np.polyval(np.polyder(den), p)
    scale = float(np.max(np.abs(num))) / abs(den[0]) + 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        big = float(np.max(np.abs(r / p))) if p.size else 0.0
    if p.size == 0 or np.min(np.abs(p)) < 1e-9 or not np.isfinite(big) or big > 1e6 * scale:
        return step_response_expm(num, den, t_end, n)
    pt = np.outer(t, p)
    y = (np.expm1(pt) * (r / p)).sum(axis=1)
    if np.max(np.abs(y.imag)) > 1e-8 * max(1.0, float(np.max(np.abs(y.real)))):
        return step_response_expm(num, den, t_end, n)
    return t, y.real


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
class StepFigures:
    """Reference-step figures of the flown loop: overshoot (fraction of the final value) and
    2 % / 5 % settling times (s, ``inf`` beyond the horizon)."""

    overshoot: float
    settling_2pct: float
    settling_5pct: float


def _cancel_origin(num: np.ndarray, den: np.ndarray, path: str) -> tuple[np.ndarray, np.ndarray]:
    """num/den with the loop's structural roots at s = 0 cancelled (``path`` names num)."""
    char, k = strip_origin(den)
    num, kn = strip_origin(num)
    if kn < k:
        raise ValueError(f"{path} path lacks the loop's structural root at the origin")
    return (_mul(num, np.r_[1.0, np.zeros(kn - k)]) if kn > k else num), char


def step_figures(loop: LoopPolys, t_end: float = 200.0, n: int = 1024) -> StepFigures:
    """Reference step through the flown path (``Kp s + Ki``, see the module docstring)."""
    r, char = _cancel_origin(loop.r_num, loop.char, "reference")
    t, y = step_response(r, char, t_end, n)
    final = float(np.polyval(r, 0.0) / np.polyval(char, 0.0))
    os = max(0.0, float((np.max(y) - final) / abs(final))) if final != 0.0 else np.inf
    return StepFigures(os, settling_time(t, y, final, 0.02), settling_time(t, y, final, 0.05))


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
    num, char = _cancel_origin(loop.d_num, loop.char, "disturbance")
    t, y = step_response(num, char, t_end, n)
    final = float(np.polyval(num, 0.0) / np.polyval(char, 0.0))
    outside = np.nonzero(np.abs(d * y) > band)[0]
    if outside.size == 0:
        tt = 0.0
    elif outside[-1] == t.size - 1:
        tt = float("inf")
    else:
        tt = float(t[outside[-1] + 1])
    return TrimFigures(float(np.max(np.abs(y))), tt, final)
