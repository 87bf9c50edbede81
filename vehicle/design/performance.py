"""Closed-loop performance figures from recorded arrays (``auv forward-design``).

Pure functions of time and error arrays; every figure is "smaller is better", in degrees
(heading, pitch), metres (depth) and seconds, reported at the bus edge like T11.1. Straight
run: band (half the peak-to-peak, T11.1's ±) and RMS; set-point step: overshoot and settling
time (censored when the leg ends outside the band). The definitions are written out in
docs/design.md ("Performance figures", "Ties at the sensor-noise floor").
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from vehicle.model.frames import angle180

__all__ = ["half_band", "rms", "rms_about_mean", "window", "angle_error_deg",
           "StraightRunFigures", "straight_run_figures", "StepFigures", "step_figures",
           "worst_step", "improvement", "NoiseFloor", "noise_floor_band", "verdict",
           "VERDICTS"]


def _arr(x, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float).ravel()
    if a.size == 0:
        raise ValueError(f"{name}: no samples")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: non-finite samples")
    return a


def half_band(x) -> float:
    """Half the peak-to-peak of ``x``: ``(max − min)/2`` (T11.1's ± figure), same units.

    Parameters
    ----------
    x : array_like, shape (n,), n ≥ 1

    Raises
    ------
    ValueError
        Empty or non-finite input.
    """
    a = _arr(x, "half_band")
    return float(0.5 * (a.max() - a.min()))


def rms(x) -> float:
    """Root mean square of ``x`` (about zero), same units."""
    a = _arr(x, "rms")
    return float(math.sqrt(np.mean(a * a)))


def rms_about_mean(x) -> float:
    """RMS of ``x − mean(x)`` (the population standard deviation), same units."""
    a = _arr(x, "rms_about_mean")
    return float(math.sqrt(np.mean((a - a.mean()) ** 2)))


def window(t, x, t_from: float, t_to: float = math.inf) -> tuple[np.ndarray, np.ndarray]:
    """Samples with ``t_from ≤ t < t_to``.

    Parameters
    ----------
    t, x : array_like, shape (n,)
        Times (s) and values.
    t_from, t_to : float
        Window, s.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The times and values inside.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.shape != x.shape:
        raise ValueError(f"window: times {t.shape} and values {x.shape} differ in shape")
    m = (t >= t_from) & (t < t_to)
    return t[m], x[m]


def angle_error_deg(measured_deg, goal_deg):
    """Wrapped angle error ``measured − goal`` in [−180, 180) degrees (array or scalar),
    :func:`vehicle.model.frames.angle180`."""
    return angle180(np.asarray(measured_deg, dtype=float) - np.asarray(goal_deg, dtype=float))


@dataclass(frozen=True)
class StraightRunFigures:
    """T11.1-style figures of a straight run (deg and m; smaller is better).

    Attributes
    ----------
    heading_band_deg, pitch_band_deg, depth_band_m : float
        Half peak-to-peak of the heading error, pitch and depth error.
    heading_rms_deg, depth_rms_m : float
        RMS of the heading and depth error about the goal.
    pitch_rms_deg : float
        RMS of the pitch about its mean.
    """

    heading_band_deg: float
    heading_rms_deg: float
    pitch_band_deg: float
    pitch_rms_deg: float
    depth_band_m: float
    depth_rms_m: float

    def as_dict(self) -> dict[str, float]:
        """The figures by name."""
        return asdict(self)


def straight_run_figures(heading, pitch, depth, t_from: float,
                         t_to: float = math.inf) -> StraightRunFigures:
    """Straight-run figures over ``[t_from, t_to)``.

    Parameters
    ----------
    heading : (array_like, array_like)
        Times (s) and heading error (deg, already wrapped, e.g. :func:`angle_error_deg`).
    pitch : (array_like, array_like)
        Times (s) and pitch (deg).
    depth : (array_like, array_like)
        Times (s) and depth error (m).
    t_from, t_to : float
        The settled part of the run, s.

    Raises
    ------
    ValueError
        A signal has no sample in the window.
    """
    _, h = window(*heading, t_from, t_to)
    _, p = window(*pitch, t_from, t_to)
    _, d = window(*depth, t_from, t_to)
    for name, a in (("heading", h), ("pitch", p), ("depth", d)):
        if a.size == 0:
            raise ValueError(f"straight run: no {name} samples in [{t_from:g}, {t_to:g}) s")
    return StraightRunFigures(
        heading_band_deg=half_band(h), heading_rms_deg=rms(h),
        pitch_band_deg=half_band(p), pitch_rms_deg=rms_about_mean(p),
        depth_band_m=half_band(d), depth_rms_m=rms(d))


@dataclass(frozen=True)
class StepFigures:
    """Response to one set-point step.

    Attributes
    ----------
    overshoot : float
        Largest excursion past the new goal, ≥ 0 (deg or m).
    settling_s : float
        Time to stay within the band (s); the leg's length if not settled.
    settled : bool
        False when the response was still outside the band at the leg's end (settling_s is
        then a lower bound).
    band : float
        The settling band used (deg or m).
    final_error : float
        Mean error over the last 10 % of the leg (deg or m), for the record.
    """

    overshoot: float
    settling_s: float
    settled: bool
    band: float
    final_error: float


def step_figures(t, err, direction: float, t_step: float, t_end: float,
                 band: float) -> StepFigures:
    """Overshoot and settling time of one step (see the module docstring).

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, s.
    err : array_like, shape (n,)
        Error ``y − new goal`` (deg, wrapped, or m).
    direction : float
        Sign of ``new goal − old goal`` (only its sign is used; must not be 0).
    t_step, t_end : float
        The goal change and the end of its leg, s (``t_end > t_step``).
    band : float
        Settling band (> 0), same units as ``err``.

    Raises
    ------
    ValueError
        Bad arguments, or no sample in ``[t_step, t_end)``.
    """
    if direction == 0 or not math.isfinite(direction):
        raise ValueError("step_figures: direction must be a non-zero number")
    if not (band > 0 and math.isfinite(band)):
        raise ValueError(f"step_figures: band must be positive, got {band}")
    if not t_end > t_step:
        raise ValueError(f"step_figures: t_end {t_end} must be after t_step {t_step}")
    tt, e = window(t, err, t_step, t_end)
    if e.size == 0:
        raise ValueError(f"step_figures: no samples in [{t_step:g}, {t_end:g}) s")
    s = math.copysign(1.0, direction)
    overshoot = max(0.0, float(np.max(s * e)))
    outside = np.flatnonzero(np.abs(e) > band)
    length = t_end - t_step
    if outside.size == 0:
        settling, settled = float(tt[0] - t_step), True
    elif outside[-1] == e.size - 1:
        settling, settled = length, False
    else:
        settling, settled = float(tt[outside[-1] + 1] - t_step), True
    tail = e[tt >= t_end - 0.1 * length]
    final = float(np.mean(tail)) if tail.size else float(e[-1])
    return StepFigures(overshoot, settling, settled, float(band), final)


def worst_step(steps: list[StepFigures]) -> StepFigures:
    """The worse of several steps: largest overshoot, longest settling (unsettled if any is).

    The ``final_error`` kept is the one of largest magnitude.
    """
    if not steps:
        raise ValueError("worst_step: no steps")
    slow = max(steps, key=lambda f: (not f.settled, f.settling_s))
    return StepFigures(overshoot=max(f.overshoot for f in steps), settling_s=slow.settling_s,
                       settled=all(f.settled for f in steps), band=steps[0].band,
                       final_error=max((f.final_error for f in steps), key=abs))


def improvement(before: float, after: float) -> float:
    """``before / after`` (how many times smaller ``after`` is); inf if ``after`` is 0 and
    ``before`` is not, 1 if both are 0. Both must be ≥ 0."""
    if before < 0 or after < 0:
        raise ValueError("improvement: figures must be >= 0")
    if after == 0:
        return 1.0 if before == 0 else math.inf
    return before / after


@dataclass(frozen=True)
class NoiseFloor:
    """The half band of white sensor noise alone over ``n`` samples (same units as ``sigma``).

    Attributes
    ----------
    sigma : float
        Noise standard deviation.
    n : int
        Samples in the window.
    mean, sd : float
        Mean and standard deviation of the half band over noise seeds.
    """

    sigma: float
    n: int
    mean: float
    sd: float

    def tolerance(self, k: float = 2.0) -> float:
        """``k`` standard deviations: differences below it are ties at the floor."""
        return k * self.sd


def noise_floor_band(sigma: float, n: int, trials: int = 2000, seed: int = 0) -> NoiseFloor:
    """Mean and spread of :func:`half_band` of ``n`` white Gaussian samples of s.d. ``sigma``.

    Monte Carlo with a seeded generator (``trials`` windows; the mean is accurate to
    ``sd/√trials``). ``sigma = 0`` gives a zero floor.

    Raises
    ------
    ValueError
        ``sigma < 0``, ``n < 2`` or ``trials < 2``.
    """
    if not sigma >= 0.0 or n < 2 or trials < 2:
        raise ValueError(f"noise_floor_band: need sigma >= 0, n >= 2, trials >= 2 (got "
                         f"{sigma}, {n}, {trials})")
    if sigma == 0.0:
        return NoiseFloor(0.0, int(n), 0.0, 0.0)
    rng = np.random.default_rng(seed)
    hb = np.empty(trials)
    chunk = max(1, 2_000_000 // n)
    for i in range(0, trials, chunk):
        z = rng.standard_normal((min(chunk, trials - i), n))
        hb[i:i + z.shape[0]] = 0.5 * (z.max(axis=1) - z.min(axis=1))
    return NoiseFloor(float(sigma), int(n), float(sigma * hb.mean()), float(sigma * hb.std()))


#: The outcomes of :func:`verdict`.
VERDICTS = ("yes", "tie", "no")


def verdict(before: float, after: float, floor: NoiseFloor | None = None, k: float = 2.0,
            at_floor: float = 1.5) -> str:
    """Is ``after`` no worse than ``before``? ``"yes"``, ``"tie"`` or ``"no"``.

    ``"yes"`` when ``after ≤ before``; ``"tie"`` when it is larger but both are at the noise
    floor (≤ ``at_floor`` × ``floor.mean``) and within ``floor.tolerance(k)`` of each other
    (module docstring); ``"no"`` otherwise. Without a floor only ``"yes"``/``"no"``.
    """
    if after <= before:
        return "yes"
    if floor is not None and floor.mean > 0.0:
        top = at_floor * floor.mean
        if before <= top and after <= top and after - before <= floor.tolerance(k):
            return "tie"
    return "no"
