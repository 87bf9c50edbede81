"""Step windows of a recorded identification mission, and the screens that reject bad ones.

Where the steps are is :mod:`vehicle.sysid.steps`; ``--window T0:T1`` gives windows by hand
instead (``hand``). A window is a step and, unless told otherwise, its closed-loop recovery
while the record stays linear (:func:`vehicle.sysid.extent.linear_until`); each says why it
ends where it does (``note``). The screens reject, with the reason, windows too short, without
data, with a command not held, disturbed in the other plane, or rolled too much; a large speed
change is a warning (:func:`warnings`). How long a window is and why the recovery matters:
docs/sysid.md ("Step windows"). Input is plain data: ``signals`` maps variable names to
:class:`vehicle.sysid.signals.Signal`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from vehicle.sysid.extent import (
    AUTO_AFTER_S,
    MIN_STEP_S,
    LinearRange,
    ScreenLimits,
    linear_until,
)
from vehicle.sysid.signals import ACTUAL_VAR, DESIRED_VAR, RATE_VAR, Signal
from vehicle.sysid.steps import HELD_S, OTHER_PLANE, find_steps

__all__ = ["Window", "find_windows", "screen_windows", "warnings"]

#: Seconds after a step's start before its command must be held (posting order slack).
HELD_GRACE_S = 0.5
#: Seconds at the start of a record left out of the other plane's background (the loops
#: take up their trims then).
STARTUP_S = 30.0
_PLANE_WORD = {"yaw": "rudder", "pitch": "elevator"}


@dataclass(frozen=True)
class Window:
    """One step window.

    Attributes
    ----------
    plane : str
        ``"yaw"`` or ``"pitch"``.
    index : int
        Step index (the marker's, else counted from 1 in the log).
    t0, t1 : float
        Start and end of the step part (s, log time); ``t1 ≤ t0 + window_s``.
    deflection_deg : float or None
        Held deflection (deg, bus sign) as the marker states it, or the median command.
    duration_s : float or None
        Step duration the marker announced.
    origin : str
        The rule that found it: ``"marker"``, ``"flag"``, ``"source"``, ``"signal"`` (see
        :mod:`vehicle.sysid.steps`) or ``"hand"`` (``--window``).
    log : str
        Label of the log it came from.
    rejected : str
        Why the screens rejected it ('' = accepted).
    t_end : float or None
        End of the data used (s): past ``t1`` when the window goes on into the recovery after
        the step; None: ``t1``.
    note : str
        Why the window ends where it does (the default windows), e.g. ``"recovery to the
        next step"`` or ``"no recovery: speed 1.21 m/s, 15 % off …"``.
    left_linear_s : float or None
        Seconds into the step at which the record left the linear range while the step was
        still held (:func:`vehicle.sysid.extent.linear_until`; the default windows), None if it
        did not: what :mod:`vehicle.sysid.advice` sizes a usable step from.
    """

    plane: str
    index: int
    t0: float
    t1: float
    deflection_deg: float | None = None
    duration_s: float | None = None
    origin: str = "marker"
    log: str = ""
    rejected: str = ""
    t_end: float | None = None
    note: str = ""
    left_linear_s: float | None = None

    @property
    def end(self) -> float:
        """End of the data used (s): ``t_end`` or, without a recovery part, ``t1``."""
        return self.t1 if self.t_end is None else self.t_end

    @property
    def label(self) -> str:
        """Short name, e.g. ``run1.alog yaw #2 (-10°)``."""
        d = "" if self.deflection_deg is None else f" ({self.deflection_deg:+g}°)"
        head = f"{self.log} " if self.log else ""
        return f"{head}{self.plane} #{self.index}{d}"

    @property
    def accepted(self) -> bool:
        """True when no screen rejected the window."""
        return not self.rejected

    def as_dict(self) -> dict:
        """JSON-ready fields (``accepted`` included)."""
        out = dataclasses.asdict(self)
        out["accepted"] = self.accepted
        return out


def find_windows(signals: dict[str, Signal], plane: str, window_s: float | None = 10.0,
                 log: str = "", after_s: float | None = 0.0, hand=(),
                 linear: LinearRange | None = None) -> list[Window]:
    """Step windows of ``plane`` in one log (not yet screened).

    Parameters
    ----------
    signals : dict of str to Signal
        The log's variables.
    plane : {"yaw", "pitch"}
    window_s : float or None
        Length of each window from the step's start, s; None: the whole step, beyond its first
        :data:`~vehicle.sysid.extent.MIN_STEP_S` s only while the record stays linear.
    log : str
        Label stored in each window.
    after_s : float or None
        Seconds of the recovery after the step's end to add (``t_end``), when the window
        reaches the step's end; stopped short of the next step of either plane (by
        :data:`HELD_GRACE_S`) and at the end of the plane's rate record. None: up to
        :data:`~vehicle.sysid.extent.AUTO_AFTER_S` s while the record stays in the linear
        range, after a step that stayed in it.
    hand : sequence of (float, float)
        Windows ``(t0, t1)`` given by hand (s): these replace the rules. The held part runs
        from ``t0`` while the command stays at its value; the rest, to ``t1``, is recovery.
    linear : LinearRange, optional
        Limits of the linear range (``window_s`` or ``after_s`` None); default
        ``LinearRange()``.

    Returns
    -------
    list of Window
        In time order; empty when the log shows no step of that plane.
    """
    if plane not in RATE_VAR:
        raise ValueError(f"unknown plane {plane!r}; expected 'yaw' or 'pitch'")
    if window_s is not None and not window_s > 0.0:
        raise ValueError(f"window length must be positive, got {window_s}")
    if after_s is not None and not after_s >= 0.0:
        raise ValueError(f"recovery length must be zero or positive, got {after_s}")
    linear = LinearRange() if linear is None else linear
    rate = signals.get(RATE_VAR[plane])
    last = float(rate.times[-1]) if rate is not None and len(rate) else math.inf
    if hand:
        return [_hand_window(signals, plane, k + 1, a, b, log) for k, (a, b) in
                enumerate(sorted(hand))]
    steps = find_steps(signals, plane)
    cmd = signals.get(DESIRED_VAR[plane])
    starts = sorted(float(s["start"]) for s in steps)
    if after_s is None or after_s > 0.0:
        # the other plane's steps stop a recovery too; not a loop flag's blink (the
        # helm's start and end of the mission) shorter than a step
        starts = sorted(starts + [
            float(s["start"]) for s in find_steps(signals, OTHER_PLANE[plane])
            if (s["end"] if s["end"] is not None else last) - s["start"] >= HELD_S])
    out = []
    for s in sorted(steps, key=lambda d: d["start"]):
        t0 = float(s["start"])
        end = None if s["end"] is None else float(s["end"])
        nxt = [u - HELD_GRACE_S for u in starts if u > t0 + 1e-9]
        t1, t_end, note, left = _extent(signals, plane, t0, end, window_s, after_s, last, nxt,
                                  linear)
        defl = s["deflection_deg"]
        if defl is None and cmd is not None:
            sel = (cmd.times >= t0) & (cmd.times <= t1)
            if sel.any():
                defl = float(np.median(cmd.values[sel].astype(float)))
        out.append(Window(plane, int(s["index"]), t0, t1, defl, s["duration_s"],
                          s["origin"], log, t_end=t_end, note=note, left_linear_s=left))
    return out


def _extent(signals, plane, t0, end, window_s, after_s, last, nxt, lin):
    """``(t1, t_end, note, left_linear_s)`` of a step starting at ``t0`` (see
    :func:`find_windows`)."""
    t1, t_end, note, stop, why = _extent_parts(signals, plane, t0, end, window_s, after_s,
                                               last, nxt, lin)
    step_end = end if end is not None else last
    left = stop - t0 if why and stop < step_end - 1e-9 else None
    return t1, t_end, note, left


def _extent_parts(signals, plane, t0, end, window_s, after_s, last, nxt, lin):
    """:func:`_extent`'s ``(t1, t_end, note)`` and the in-step linear check's ``(stop, why)``."""
    step_end = max(t0, min(end if end is not None else last, last))
    if window_s is None:
        stop, why = linear_until(signals, plane, t0, t0, step_end, lin, saturation=False)
        t1 = step_end if not why else min(step_end, max(t0 + MIN_STEP_S, stop))
    else:
        t1 = t0 + window_s if end is None else min(t0 + window_s, end)
        stop, why = (linear_until(signals, plane, t0, t0, t1, lin, saturation=False)
                     if after_s is None else (t1, ""))
    first = (stop, why)
    if end is None or t1 < end - 1e-9:
        note = "the log ends inside the step" if end is None else \
            (f"step only to {t1:.1f} s: {why} at {stop:.1f} s" if why else "")
        return (t1, None, note, *first)
    if after_s is not None:
        if after_s <= 0.0:
            return (t1, None, "", *first)
        stop = min([end + after_s, last] + nxt)
        return (t1, (stop if stop > t1 + 1e-9 else None), "", *first)
    if why:  # the step itself left the linear range: the step alone
        return (t1, None, f"no recovery: {why} at {stop:.1f} s, inside the step", *first)
    limits = [(end + AUTO_AFTER_S, f"{AUTO_AFTER_S:g} s of recovery"),
              (last, "recovery to the end of the record")]
    limits += [(u, "recovery to the next step") for u in nxt]
    cap, cap_why = min(limits, key=lambda c: c[0])
    stop, why = linear_until(signals, plane, t0, end, cap, lin)
    if stop <= t1 + 1e-9:
        return (t1, None, f"no recovery: {why}" if why else f"no recovery ({cap_why})", *first)
    return (t1, stop, f"recovery cut at {stop:.1f} s: {why}" if why else cap_why, *first)


def _hand_window(signals, plane, index, a, b, log) -> Window:
    if not b > a:
        raise ValueError(f"window {a:g}:{b:g}: the end must come after the start")
    cmd = signals.get(DESIRED_VAR[plane]) or signals.get(ACTUAL_VAR[plane])
    t1, defl = b, None
    if cmd is not None and len(cmd):
        sel = (cmd.times >= a + HELD_GRACE_S) & (cmd.times <= b)
        vals = cmd.values[sel].astype(float)
        if vals.size:
            moved = np.abs(vals - vals[0]) > 0.01
            t_change = float(cmd.times[sel][np.argmax(moved)]) if moved.any() else b
            if t_change - a >= 1.0:
                t1, defl = t_change, float(vals[0])
    return Window(plane, index, float(a), float(t1), defl, None, "hand", log,
                  t_end=float(b) if b > t1 + 1e-9 else None, note="given by --window")


def _inside(sig: Signal | None, t0: float, t1: float) -> np.ndarray | None:
    if sig is None:
        return None
    sel = (sig.times >= t0) & (sig.times <= t1)
    return sig.values[sel].astype(float) if sel.any() else None


def _moving_mean(sig: Signal | None, t0: float, t1: float,
                 width_s: float = 1.0) -> np.ndarray | None:
    """The samples of ``sig`` in ``[t0, t1]`` after a ``width_s`` moving mean (s).

    The other plane is screened for the motion it makes and the deflection its fin holds
    (over seconds), not for the tick-to-tick jitter sensor noise puts on them: with rates
    differenced from attitude (the 2003 MOOS sensors, §12) A1's elevator jitters over 15°
    peak to peak while the vehicle flies level (docs/sysid.md, "Step windows").
    """
    if sig is None:
        return None
    sel = (sig.times >= t0) & (sig.times <= t1)
    if not sel.any():
        return None
    t, v = sig.times[sel].astype(float), sig.values[sel].astype(float)
    if v.size < 3:
        return v
    dt = float(np.median(np.diff(t)))
    k = min(v.size, max(1, int(round(width_s / dt)))) if dt > 0.0 else 1
    box = np.ones(k)
    return np.convolve(v, box, mode="valid") / k


def screen_windows(signals: dict[str, Signal], windows: list[Window],
                   window_s: float | None = 10.0,
                   limits: ScreenLimits | None = None) -> list[Window]:
    """Mark windows that are unfit for identification; return all, with ``rejected`` set.

    Parameters
    ----------
    signals : dict of str to Signal
        The log the windows came from.
    windows : list of Window
    window_s : float or None
        The requested window length (for the length screen), s; None (the whole step): at
        least :data:`vehicle.sysid.steps.HELD_S`.
    limits : vehicle.sysid.extent.ScreenLimits, optional
        Default ``ScreenLimits()``.

    Returns
    -------
    list of Window
        Same order; ``rejected`` holds the first reason found ('' if accepted).
    """
    limits = ScreenLimits() if limits is None else limits
    background = {name: _quiet_spread(signals, name, windows)
                  for name in {DESIRED_VAR[OTHER_PLANE[w.plane]] for w in windows}}
    out = []
    for w in windows:
        out.append(dataclasses.replace(w, rejected=_reason(signals, w, window_s, limits,
                                                           background)))
    return out


def _quiet_spread(signals: dict[str, Signal], name: str, windows: list[Window]) -> float:
    """How far ``name`` (the other plane's command, 1 s mean) moves outside the windows.

    The central 95 % range (deg) of its 1 s mean over the record outside every window and
    after the first :data:`STARTUP_S` s (the loops taking up their trims), 0 when there is
    no such stretch: the background against which a window's own span is judged. A loop
    working against sensor noise or a fault that is always there (the stepper's swings,
    §11.1) moves its fin as much between the steps as inside them; only what a window adds
    to that disturbs it.
    """
    sig = signals.get(name)
    if sig is None or len(sig) < 3:
        return 0.0
    edges = sorted((w.t0, w.end) for w in windows)
    start, parts = float(sig.times[0]) + STARTUP_S, []
    for a, b in [*edges, (math.inf, math.inf)]:
        if a - start >= 1.0:
            m = _moving_mean(sig, start, min(a, float(sig.times[-1])))
            if m is not None and m.size >= 3:
                parts.append(m)
        start = max(start, b)
    if not parts:
        return 0.0
    lo, hi = np.percentile(np.concatenate(parts), [2.5, 97.5])
    return float(hi - lo)


def _reason(signals: dict[str, Signal], w: Window, window_s: float | None,
            lim: ScreenLimits, background: dict[str, float]) -> str:
    plane, other = w.plane, OTHER_PLANE[w.plane]
    rate = _inside(signals.get(RATE_VAR[plane]), w.t0, w.end)
    if rate is None or rate.size < 5:
        return f"too few {RATE_VAR[plane]} samples in the window"
    length = w.t1 - w.t0
    need = HELD_S if window_s is None else lim.min_length_fraction * window_s
    if w.origin != "hand" and length < need - 1e-9:
        return f"only {length:.1f} s before the step ended (needs at least {need:.1f} s)"
    # The command may reach the log a moment after the marker: grace of HELD_GRACE_S.
    cmd = _inside(signals.get(DESIRED_VAR[plane]), w.t0 + HELD_GRACE_S, w.t1 - 1e-6)
    if cmd is None and _inside(signals.get(ACTUAL_VAR[plane]), w.t0, w.end) is None:
        return f"no {DESIRED_VAR[plane]} or {ACTUAL_VAR[plane]} in the window"
    if w.origin == "hand":
        return ""  # given by hand: only missing data rejects it
    # without a command, the signal rule has checked the measured deflection's hold
    span = float(np.ptp(cmd)) if cmd is not None else 0.0
    if span > lim.held_tolerance_deg:
        return (f"{_PLANE_WORD[plane]} command not held: it moved {span:.2f}° "
                f"(limit {lim.held_tolerance_deg:g}°)")
    end = w.end  # the other plane and the roll are screened over the recovery too
    cross = _moving_mean(signals.get(RATE_VAR[other]), w.t0, end)
    if cross is not None and cross.size > 1:
        rms = float(np.sqrt(np.mean((cross - cross.mean()) ** 2)))
        if rms > lim.max_cross_rate_dps:
            return (f"disturbed in the {other} plane: {RATE_VAR[other]} RMS {rms:.2f} deg/s "
                    f"about its mean (limit {lim.max_cross_rate_dps:g})")
    cross_cmd = _moving_mean(signals.get(DESIRED_VAR[other]), w.t0, end)
    if cross_cmd is not None and cross_cmd.size > 1:
        span = float(np.ptp(cross_cmd))
        quiet = background.get(DESIRED_VAR[other], 0.0)
        if span - quiet > lim.max_cross_deflection_deg:
            return (f"disturbed in the {other} plane: {DESIRED_VAR[other]} moved {span:.1f}° "
                    f"({span - quiet:.1f}° more than the {quiet:.1f}° it moves outside the "
                    f"windows; limit {lim.max_cross_deflection_deg:g}°)")
    roll = _inside(signals.get("NAV_ROLL"), w.t0, end)
    if roll is not None and float(np.max(np.abs(roll))) > lim.max_roll_deg:
        return f"rolled {float(np.max(np.abs(roll))):.1f}° (limit {lim.max_roll_deg:g}°)"
    return ""


def warnings(signals: dict[str, Signal], w: Window,
             limits: ScreenLimits | None = None) -> list[str]:
    """Things about an accepted window worth telling (not reasons to drop it); ``limits``
    default to ``ScreenLimits()``."""
    limits = ScreenLimits() if limits is None else limits
    out = []
    speed = _inside(signals.get("NAV_U", signals.get("NAV_SPEED")), w.t0, w.end)
    if speed is not None and speed.size > 1 and float(np.ptp(speed)) > limits.max_speed_change_mps:
        out.append(f"speed changed by {float(np.ptp(speed)):.2f} m/s ({speed[0]:.2f} → "
                   f"{speed[-1]:.2f}); the model holds U at the mean of all windows")
    return out
