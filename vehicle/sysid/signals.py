"""Plain-array signals of a log, the bus variables of each plane, holding and interpolation.

A log reaches :mod:`vehicle.sysid` as a ``dict`` of variable name → :class:`Signal` (times in
s, values, and optionally the posting app of each sample); nothing here knows about the bus.

The bus → model signs of these signals (rates, velocities, pitch, deflections) are those of
:mod:`vehicle.model.frames`, whose functions take these arrays as they are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "Signal", "RATE_VAR", "VELOCITY_VAR", "ANGLE_VAR", "DESIRED_VAR", "ACTUAL_VAR",
    "CONTROL_FLAG", "sample_period", "hold_previous", "interp", "HOLD_TOL_S",
]

#: Bus variables of each plane.
RATE_VAR = {"yaw": "NAV_YAW_RATE", "pitch": "NAV_PITCH_RATE"}
VELOCITY_VAR = {"yaw": "NAV_V", "pitch": "NAV_W"}
ANGLE_VAR = {"yaw": "NAV_HEADING", "pitch": "NAV_PITCH"}
DESIRED_VAR = {"yaw": "DESIRED_RUDDER", "pitch": "DESIRED_ELEVATOR"}
ACTUAL_VAR = {"yaw": "ACTUAL_RUDDER", "pitch": "ACTUAL_ELEVATOR"}
#: Control flags whose "false" means the loop of the plane is open (pitch: either flag).
CONTROL_FLAG = {"yaw": ("HEADING_CONTROL",), "pitch": ("PITCH_CONTROL", "DEPTH_CONTROL")}


@dataclass(frozen=True)
class Signal:
    """Samples of one variable.

    Attributes
    ----------
    times : numpy.ndarray, shape (n,)
        s, non-decreasing.
    values : numpy.ndarray, shape (n,)
        float64 for numbers, object (str) for strings.
    sources : numpy.ndarray or None, shape (n,)
        Posting app of each sample, when known.
    """

    times: np.ndarray
    values: np.ndarray
    sources: np.ndarray | None = None

    def __post_init__(self) -> None:
        if len(self.times) != len(self.values):
            raise ValueError("signal times and values differ in length")
        if self.sources is not None and len(self.sources) != len(self.times):
            raise ValueError("signal times and sources differ in length")

    def __len__(self) -> int:
        return len(self.times)


def sample_period(times: np.ndarray) -> float:
    """Median spacing of distinct sample times (s); raises ``ValueError`` with < 2 samples."""
    t = np.unique(np.asarray(times, dtype=float))
    if t.size < 2:
        raise ValueError("need at least two samples to find a sample period")
    return float(np.median(np.diff(t)))


#: Times closer than this (s) count as equal in :func:`hold_previous` (rounding of summed steps).
HOLD_TOL_S = 1e-6


def hold_previous(times: np.ndarray, values: np.ndarray, at: np.ndarray,
                  before: float | None = None, tol: float = HOLD_TOL_S) -> np.ndarray:
    """Zero-order hold: the last value posted at or before each time in ``at``.

    Times before the first sample take ``before`` (default: the first value). A command is
    held until the next one arrives, so this is how a posted deflection command looks.
    A sample counts from ``tol`` seconds before its time stamp: a query grid built by adding
    steps (``t0 + k h``) lands a rounding error short of a post at 20.3 s as often as on it,
    and without the tolerance the command would then start one grid step late (seen: 0.15°
    of modelled rudder during a 15 °/s ramp, a 0.03 deg/s rate error).
    """
    t = np.asarray(times, dtype=float)
    v = np.asarray(values, dtype=float)
    idx = np.searchsorted(t, np.asarray(at, dtype=float) + tol, side="right") - 1
    out = v[np.clip(idx, 0, len(v) - 1)]
    if before is not None:
        out = np.where(idx < 0, before, out)
    return out


def interp(times: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Linear interpolation of a measured signal (end values held outside its span)."""
    return np.interp(np.asarray(at, dtype=float), np.asarray(times, dtype=float),
                     np.asarray(values, dtype=float))
