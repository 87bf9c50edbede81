"""The sampled loop the apps fly: the tick delays the tuner models in its polynomials.

Heading and pitch see a transport delay of one tick plus the hold, on average ``1.5 T``
(T = 0.1 s); depth (period P = 0.2 s) adds ``(P + T)/2`` (:func:`loop_delays`). The tuner models
these with a first-order Padé approximation (:func:`pade`); the tick timeline they come from and
what is checked by flying the apps instead: docs/design.md ("The sampled loop the apps fly").
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["pade", "loop_delays"]


def pade(tau: float) -> tuple[np.ndarray, np.ndarray]:
    """First-order Padé approximation of ``e^{−sτ}``: ``(1 − sτ/2)/(1 + sτ/2)``.

    Parameters
    ----------
    tau : float
        Delay, s (≥ 0; 0 gives ``1/1``).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Numerator and denominator, descending powers of s.
    """
    if not (tau >= 0.0 and math.isfinite(tau)):
        raise ValueError(f"delay must be a finite number >= 0 s, got {tau}")
    if tau == 0.0:
        return np.array([1.0]), np.array([1.0])
    return np.array([-0.5 * tau, 1.0]), np.array([0.5 * tau, 1.0])


def loop_delays(tick: float, depth_tick: float) -> tuple[float, float]:
    """Average delays (s) of the flown loops (module docstring).

    Returns
    -------
    (float, float)
        ``1.5 T`` from a measurement to the deflection it causes (heading, pitch), and
        ``(P + T)/2``, the depth loop's extra delay of the desired pitch at the pitch app.
    """
    if not (tick > 0.0 and depth_tick >= tick):
        raise ValueError(f"tick {tick} s must be positive and the depth tick {depth_tick} s "
                         "at least one tick")
    return 1.5 * tick, 0.5 * (depth_tick + tick)
