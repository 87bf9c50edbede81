"""The sampled loop the apps fly: the tick delays the tuner models in its polynomials.

What runs (``clock: lockstep``, :mod:`bus.clock`; apps/control_base.py, apps/heading, apps/pitch,
apps/depth; :mod:`vehicle.sim.plant`): at tick ``k`` (``t_k = k T``, ``T`` = 0.1 s) every app sees
only the mail posted at ``t_{k−1}`` or before, runs, and posts at ``t_k``; the simulator holds
the commands it received over ``[t_k, t_{k+1}]`` (its physics steps inside the tick, actuator
clip, rate limit and duct dynamics included). So

- heading and pitch: the deflection applied over ``[t_k, t_{k+1}]`` was computed from the state
  at ``t_{k−1}`` — a transport delay of one tick plus the zero-order hold, on average
  ``1.5 T`` (:func:`loop_delays`);
- depth (every ``P`` = 0.2 s): the desired pitch the pitch app uses at ``t_j`` comes from the
  depth sampled ``2T … (P/T + 1)T`` earlier, on average ``(P + T)/2`` more than the pitch app's
  own measurements; the pitch app differentiates successive desired pitches over ``P``.

The tuner models these delays with a first-order Padé approximation (:func:`pade`) in the loop
polynomials. What the polynomials leave out (the ±15° clip, the 15°/s rate limit, the pitch
app's finite difference of the desired pitch) is checked by flying the steps with the apps
themselves in one process (:mod:`apps.launch.flights`, handed to
:func:`vehicle.design.search.tune` as its ``sampled`` check): there is no second copy of the
community here.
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
