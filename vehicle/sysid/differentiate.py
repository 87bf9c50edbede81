"""Rates differentiated from logged angles, for logs without a rate variable.

MOOS-IvP communities log ``NAV_HEADING`` and ``NAV_PITCH`` but seldom a body rate (the thesis's
MOOS computed its rates from positions, §12). :func:`with_derived_rates` adds
``NAV_YAW_RATE`` (from the unwrapped heading) and ``NAV_PITCH_RATE`` when the log lacks them,
or when the logged rate is only the backward difference of the logged angle (the 2003 MOOS
community's rates, §12: no more information than the angle, √2/Δt times its noise and half a
sample late; :func:`is_backward_difference`), as a centred least-squares slope over ``±m``
samples (Savitzky–Golay, zero phase, m from :data:`DEFAULT_HALF_WIDTH_S`).
:attr:`Derivation.kernel` is the smoothing that slope makes of the true rate; the fit passes
the model's rate through the same kernel, so it costs no bias.
The weights, the kernel and the noise figures: docs/sysid.md ("Rates from angles").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vehicle.sysid.signals import ANGLE_VAR, RATE_VAR, Signal

__all__ = ["Derivation", "DEFAULT_HALF_WIDTH_S", "derivative", "rate_kernel",
           "with_derived_rates", "half_width", "is_backward_difference"]

#: Half-width of the derivative (s): m = this over the sample period, at least 1.
DEFAULT_HALF_WIDTH_S = 0.3


@dataclass(frozen=True)
class Derivation:
    """A rate differentiated from an angle.

    Attributes
    ----------
    rate_var, angle_var : str
        The bus variable made and the one it came from.
    half_width : int
        m, samples each side.
    kernel : numpy.ndarray, shape (2m + 1,)
        The smoothing of the true rate the derivative equals (on evenly spaced samples).
    noise : float
        Rate noise of the derivative (deg/s) from the angle's white noise.
    angle_noise : float
        That white noise (deg), estimated from the angle's samples.
    """

    rate_var: str
    angle_var: str
    half_width: int
    kernel: np.ndarray
    noise: float
    angle_noise: float
    replaced: bool = False

    def describe(self) -> str:
        """One line for the report."""
        why = (f" (the logged {self.rate_var} is the backward difference of "
               f"{self.angle_var})" if self.replaced else "")
        return (f"{self.rate_var}{why} differentiated from {self.angle_var} (centred "
                f"least-squares "
                f"slope over ±{self.half_width} samples, zero phase; the model's rate is "
                f"smoothed alike): noise {self.noise:.3g} deg/s from {self.angle_noise:.3g}° "
                f"on the angle")


def rate_kernel(m: int) -> np.ndarray:
    """Taps ``c_i`` (i = −m … m) with ``Σ_j w_j ψ_{k+j} = Σ_i c_i r_{k+i}`` (trapezoids)."""
    if m < 1:
        raise ValueError(f"half-width must be at least 1 sample, got {m}")
    s = 2.0 * sum(j * j for j in range(1, m + 1))
    c = np.zeros(2 * m + 1)
    for j in range(1, m + 1):
        # ∫ r over [−j h, j h] ≈ h (r_{−j}/2 + r_{−j+1} + … + r_{j−1} + r_{j}/2)
        part = np.zeros(2 * m + 1)
        part[m - j:m + j + 1] = 1.0
        part[m - j] = part[m + j] = 0.5
        c += (j / s) * part
    return c


def half_width(h: float, half_width_s: float = DEFAULT_HALF_WIDTH_S) -> int:
    """Samples m each side for a sample period ``h`` (s)."""
    return max(1, int(round(half_width_s / h))) if h > 0 else 1


def derivative(times: np.ndarray, values: np.ndarray, m: int = 3) -> np.ndarray:
    """Centred least-squares slope of ``values`` over ±``m`` samples at each sample (per s).

    Uses the samples' own times (a jittered log is fine); near the ends the window shrinks to
    the samples there are.
    """
    t = np.asarray(times, dtype=float)
    y = np.asarray(values, dtype=float)
    n = t.size
    if n < 2:
        raise ValueError("need at least two samples to differentiate")
    out = np.empty(n)
    for k in range(n):
        lo, hi = max(0, k - m), min(n, k + m + 1)
        tt = t[lo:hi] - t[lo:hi].mean()
        den = float(tt @ tt)
        out[k] = float(tt @ (y[lo:hi] - y[lo:hi].mean())) / den if den > 0 else 0.0
    return out


def _white_noise(values: np.ndarray) -> float:
    d3 = np.diff(np.asarray(values, dtype=float), 3)
    if d3.size < 3:
        return float("nan")
    return float(1.4826 * np.median(np.abs(d3 - np.median(d3))) / math.sqrt(20.0))


def is_backward_difference(rate: Signal, angle: Signal, plane: str,
                           tol_dps: float = 2e-3, share: float = 0.95) -> bool:
    """Whether the logged ``rate`` is ``(angle_k − angle_{k−1}) / Δt`` of the logged
    ``angle`` (heading differences wrapped to ±180°) at ``share`` of the angle's samples,
    within ``tol_dps`` deg/s plus the log's rounding of the angle (1e-4° over Δt)."""
    if len(rate) < 8 or len(angle) < 8:
        return False
    t = angle.times.astype(float)
    keep = np.concatenate([[True], np.diff(t) > 0])
    t, a = t[keep], angle.values.astype(float)[keep]
    d = np.diff(a)
    if plane == "yaw":
        d = (d + 180.0) % 360.0 - 180.0
    dt = np.diff(t)
    back = d / dt
    rt, rv = rate.times.astype(float), rate.values.astype(float)
    k = np.searchsorted(rt, t[1:])
    ok = (k < rt.size) & (np.abs(rt[np.minimum(k, rt.size - 1)] - t[1:]) < 1e-6)
    if ok.sum() < share * back.size:
        return False
    err = np.abs(rv[k[ok]] - back[ok])
    return bool(np.mean(err <= tol_dps + 2e-4 / dt[ok]) >= share)


def with_derived_rates(signals: dict[str, Signal], half_width_s: float = DEFAULT_HALF_WIDTH_S
                       ) -> tuple[dict[str, Signal], dict[str, Derivation]]:
    """``signals`` with each missing plane rate, or one that is only the backward difference
    of its angle (:func:`is_backward_difference`), differentiated from its angle (over
    ±``half_width_s`` seconds).

    Returns the new mapping (the input is not changed) and, per plane that needed it, the
    :class:`Derivation`.
    """
    out, made = dict(signals), {}
    for plane, rate_var in RATE_VAR.items():
        angle_var = ANGLE_VAR[plane]
        have = signals.get(rate_var)
        angle = signals.get(angle_var)
        if angle is None or len(angle) < 8:
            continue
        replaced = have is not None and len(have) >= 2
        if replaced and not is_backward_difference(have, angle, plane):
            continue
        t = angle.times.astype(float)
        keep = np.concatenate([[True], np.diff(t) > 0])  # one sample per time stamp
        t, a = t[keep], angle.values.astype(float)[keep]
        h = float(np.median(np.diff(t)))
        m = half_width(h, half_width_s)
        if plane == "yaw":  # compass degrees: unwrap
            a = np.degrees(np.unwrap(np.radians(a)))
        rate = derivative(t, a, m)
        s = 2.0 * sum(j * j for j in range(1, m + 1))
        sigma = _white_noise(a)
        noise = sigma * math.sqrt(sum((j / (h * s)) ** 2 for j in range(-m, m + 1)))
        out[rate_var] = Signal(t, rate)
        made[plane] = Derivation(rate_var, angle_var, m, rate_kernel(m), noise, sigma,
                                 replaced)
    return out, made
