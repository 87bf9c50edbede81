"""Plain-array signals of a log and the bus → model mapping used by the identification.

A log reaches :mod:`vehicle.sysid` as a ``dict`` of variable name → :class:`Signal` (times in
s, values, and optionally the posting app of each sample); nothing here knows about the bus.

Sign mapping (the array versions of :mod:`vehicle.model.frames`, whose table is the reference):

============== ============================== ===========================
bus variable   bus meaning                    model quantity
============== ============================== ===========================
NAV_YAW_RATE   deg/s, positive: heading grows r = −rad(NAV_YAW_RATE)
NAV_PITCH_RATE deg/s, positive: nose pitches up q = −rad(NAV_PITCH_RATE)
NAV_PITCH      deg, nose up                   θ = −rad(NAV_PITCH)
NAV_V, NAV_W   m/s, starboard / down          v = −NAV_V, w = −NAV_W
*_RUDDER       deg                            δr = +rad(…)
*_ELEVATOR     deg                            δe = +rad(…)
============== ============================== ===========================

(:mod:`vehicle.model.frames` has these as scalar functions and as whole-state conversions; the
vectorised forms live here and are tested against :func:`vehicle.model.frames.nav_to_state`.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "Signal", "RATE_VAR", "VELOCITY_VAR", "ANGLE_VAR", "DESIRED_VAR", "ACTUAL_VAR",
    "CONTROL_FLAG", "rate_to_model", "rate_to_bus", "velocity_to_model", "velocity_to_bus",
    "pitch_to_model", "deflection_to_model", "deflection_to_bus", "sample_period",
    "hold_previous", "interp", "HOLD_TOL_S",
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


def rate_to_model(deg_s):
    """Bus yaw or pitch rate (deg/s) → model r or q (rad/s): ``−rad(x)``."""
    return -np.radians(deg_s)


def rate_to_bus(rad_s):
    """Model r or q (rad/s) → bus NAV_YAW_RATE / NAV_PITCH_RATE (deg/s): ``−deg(x)``."""
    return -np.degrees(rad_s)


def velocity_to_model(mps):
    """Bus NAV_V / NAV_W (m/s, starboard / down) → model v / w (port / up): ``−x``."""
    return -np.asarray(mps, dtype=float)


def velocity_to_bus(mps):
    """Model v / w (m/s) → bus NAV_V / NAV_W: ``−x``."""
    return -np.asarray(mps, dtype=float)


def pitch_to_model(deg):
    """Bus NAV_PITCH (deg, nose up) → model θ (rad, nose down): ``−rad(x)``."""
    return -np.radians(deg)


def deflection_to_model(deg):
    """Bus rudder / elevator (deg) → model δr / δe (rad), same sign."""
    return np.radians(deg)


def deflection_to_bus(rad):
    """Model δr / δe (rad) → bus degrees, same sign."""
    return np.degrees(rad)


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
