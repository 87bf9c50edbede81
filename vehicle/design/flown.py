"""Figures of a flown mission from its arrays: legs, error statistics, goal changes, steps.

The pure half of the mission figures that ``auv launch``'s summary, ``auv batch`` and ``auv
forward-design`` report (the log half, which cuts the arrays out of a log at the helm's
``HELM_LEG`` markers, is :mod:`apps.launch.summary`):

- :class:`Leg`: one leg of the plan, ``[t0, t1)`` s, and its marker's fields (text);
- :func:`number`: a marker field as a finite float, or None;
- :func:`switched_on`: whether an on/off variable (``HEADING_CONTROL`` …) was ``true`` in a leg;
- :func:`error_stats`: RMS, largest magnitude, band (max − min) and mean of an error;
- :func:`goal_changes`: every change of a leg's heading or depth goal;
- :func:`change_figures`: overshoot past the new goal and settling time into the band
  (:func:`vehicle.design.performance.step_figures`) of one such change.

The settling bands are the §8 holding goals: heading within :data:`HEADING_BAND_DEG`, depth within
:data:`DEPTH_BAND_M`. Units: degrees for heading, metres for depth, seconds for times.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from vehicle.design.performance import StepFigures, angle_error_deg, step_figures

__all__ = ["HEADING_BAND_DEG", "DEPTH_BAND_M", "BANDS", "GOALS", "Leg", "number",
           "switched_on", "error_stats", "GoalChange", "goal_changes", "change_figures"]

#: Settling bands (§8 design goals: hold heading within 2°, depth within 10 cm).
HEADING_BAND_DEG = 2.0
DEPTH_BAND_M = 0.1
#: Loop -> its settling band (deg or m).
BANDS = {"heading": HEADING_BAND_DEG, "depth": DEPTH_BAND_M}
#: Loop -> (marker field of its goal, the measured variable, the loop's on/off variable, unit).
GOALS = {"heading": ("heading_deg", "NAV_HEADING", "HEADING_CONTROL", "deg"),
         "depth": ("depth_m", "NAV_DEPTH", "DEPTH_CONTROL", "m")}


class Leg(NamedTuple):
    """One leg of the plan: from ``t0`` to ``t1`` (s), its marker's ``fields`` as text."""

    t0: float
    t1: float
    fields: Mapping[str, str]


def number(text) -> float | None:
    """``text`` as a finite float; None if it is missing, not a number, NaN or infinite."""
    try:
        x = float(text)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def switched_on(times, values, t0: float, t1: float) -> bool:
    """Whether the on/off variable with samples ``(times, values)`` read ``true`` at the
    middle of ``[t0, t1)`` (its last value posted before then); False before its first post.

    Parameters
    ----------
    times : array_like, shape (n,)
        Post times, s, increasing.
    values : sequence, shape (n,)
        The posted values (``"true"`` / ``"false"``).
    """
    i = int(np.searchsorted(times, 0.5 * (t0 + t1)))
    return i > 0 and str(values[i - 1]) == "true"


def error_stats(err) -> dict[str, float] | None:
    """``{"rms", "max", "band", "mean"}`` of an error (its units): RMS about zero, largest
    magnitude, max − min (the thesis's ± figures of T11.1 are half of it) and mean; None for
    no samples."""
    err = np.asarray(err, dtype=float)
    if err.size == 0:
        return None
    return {"rms": float(np.sqrt(np.mean(err ** 2))), "max": float(np.max(np.abs(err))),
            "band": float(np.max(err) - np.min(err)), "mean": float(np.mean(err))}


@dataclass(frozen=True)
class GoalChange:
    """A goal change: at the start of leg ``leg`` (its position in the plan), ``old`` → ``new``
    (deg or m), flown from ``t0`` to that leg's end ``t1`` (s)."""

    leg: int
    t0: float
    t1: float
    old: float
    new: float


def goal_changes(legs: list[Leg], loop: str) -> list[GoalChange]:
    """Every leg whose ``loop`` goal (``heading_deg`` or ``depth_m``) differs from the last
    goal given before it (legs without one keep the previous goal)."""
    key = GOALS[loop][0]
    out, old = [], None
    for i, lg in enumerate(legs):
        new = number(lg.fields.get(key))
        if new is None:
            continue
        if old is not None and new != old:
            out.append(GoalChange(i, lg.t0, lg.t1, old, new))
        old = new
    return out


def change_figures(t, y, change: GoalChange, loop: str) -> StepFigures:
    """Overshoot and settling of one goal change of ``loop`` from the measured ``y`` (deg of
    heading or m of depth) at times ``t`` (s), into :data:`BANDS` ``[loop]``.

    Raises
    ------
    ValueError
        No sample in the change's leg, or a leg of no length.
    """
    y = np.asarray(y, dtype=float)
    if loop == "heading":
        err = angle_error_deg(y, change.new)
        d = float(angle_error_deg(change.new, change.old))
    else:
        err, d = y - change.new, change.new - change.old
    return step_figures(t, err, d, change.t0, change.t1, BANDS[loop])
