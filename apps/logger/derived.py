"""The entities a recording derives from bus variables, fed one message at a time.

The live logger feeds each message as it comes; a whole log is fed in message order
(:meth:`Derived.feed_log`): the same code, so both give the same samples. What is derived
(entity names in :mod:`apps.logger.layout`):

- **pose and track** at every NAV_X/NAV_Y update once both are known (:mod:`apps.logger.pose`),
  from the first fix that has a depth: no point is drawn at the surface before the first
  NAV_DEPTH. A vehicle that posts no NAV_DEPTH by its :data:`SURFACE_FIXES`-th fix is taken to
  be on the surface (depth 0).
- **depth × 10** (m) for the thesis's mission plot.
- **heading as a continuous angle** (deg): NAV_HEADING unwrapped (steps between successive
  values taken as the shorter way round), DESIRED_HEADING as the value nearest to it; the plots
  then show no jump at 0/360°.
- **events**: each text variable's changes (not its repeats), ``NAME = value (source)``, at
  level WARN for an all-stop, a fail-safe or an aborted mission; ``APPCAST`` is left out; bytes
  that are not UTF-8 are shown as ``\xff``.
- **step markers**: SYSID_STEP as points on the mission plot.
"""

from __future__ import annotations

import math
import operator

import numpy as np
import rerun as rr

from apps.logger.layout import (
    DEPTH_X10,
    EVENTS,
    HEADING,
    HEADING_GOAL,
    STEP_MARKS,
    STEP_VAR,
    TRACK,
    VEHICLE,
)
from apps.logger.pose import POSE_VARS, nav_pose
from bus.logs.rrd.layout import time_column
from bus.logs.types import Log
from vehicle.model.frames import angle180

#: Position fixes without any NAV_DEPTH after which the vehicle is taken to be on the surface.
SURFACE_FIXES = 10
#: Text variables left out of the events (status reports, large and every second).
QUIET = ("APPCAST",)
#: Longest event text (characters); longer values are cut with "…".
EVENT_CHARS = 160


def _as_float(value: object) -> float | None:
    if type(value) is float:  # the common case, without the isinstance chain
        return value if math.isfinite(value) else None
    if isinstance(value, (bool, int, float, np.integer, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    return None


def _printable(text: str) -> str:
    """``text`` as valid UTF-8: bytes that were not (kept by the readers as surrogate escapes)
    shown as ``\\xff``."""
    try:
        text.encode("utf-8")
        return text
    except UnicodeEncodeError:
        return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")


def _level(name: str, value: str) -> str:
    v = value.strip().lower()
    if (name in ("HELM_ALLSTOP", "SIM_FAILSAFE") and v != "cleared") or \
            (name == "MISSION_DONE" and v.startswith("aborted")):
        return "WARN"
    return "INFO"


_NAME = operator.itemgetter(0)
#: The numeric variables the derived entities read.
_USED = frozenset((*POSE_VARS, "NAV_HEADING", "DESIRED_HEADING", STEP_VAR))
_ZEROS = (0.0,) * len(POSE_VARS)  # a pose's value of a variable not posted yet


class Derived:
    """The derived entities of one recording, buffered until :meth:`send`."""

    def __init__(self) -> None:
        self.nav: dict[str, float] = {}
        self.fixes_without_depth = 0
        self._raw_heading: float | None = None
        self._heading: float | None = None  # continuous NAV_HEADING (deg)
        self._texts: dict[str, str] = {}
        self.names: set[str] = set()
        self.lo: np.ndarray | None = None
        self.hi: np.ndarray | None = None
        self._track_end: np.ndarray | None = None
        #: The newest pose's position (world m), or None.
        self.last_position: np.ndarray | None = None
        self._clear()

    def _clear(self) -> None:
        self._depth: tuple[list, list] = ([], [])
        self._pose: tuple[list, list] = ([], [])
        self._hdg: tuple[list, list] = ([], [])
        self._goal: tuple[list, list] = ([], [])
        self._steps: tuple[list, list] = ([], [])
        self._events: tuple[list, list, list] = ([], [], [])

    @property
    def track_bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The bounding box of the track so far (world m), or None before the first pose."""
        return None if self.lo is None else (self.lo.copy(), self.hi.copy())

    # ---------------------------------------------------------------------------- feeding
    def feed(self, name: str, t: float, value: object, src: str) -> None:
        """Take one bus message (any variable; those not used here are only noted)."""
        self.names.add(name)
        if type(value) is float and name not in _USED:
            return  # a number no derived entity uses (most of the bus)
        self._take(name, t, value, src)

    def feed_many(self, items: list) -> None:
        """:meth:`feed` of each ``(name, t, value, src)``, in order; the names are noted in
        bulk, and only the messages a derived entity reads are looked at one by one."""
        self.names.update(map(_NAME, items))
        take = self._take
        for name, t, value, src in items:
            if name in _USED or type(value) is not float:
                take(name, t, value, src)

    def _take(self, name: str, t: float, value: object, src: str) -> None:
        """:meth:`feed` of a message that may be used (its name noted already)."""
        if isinstance(value, str):
            if name not in QUIET and self._texts.get(name) != value:
                self._texts[name] = value
                text = _printable(f"{name} = {value} ({src})")
                if len(text) > EVENT_CHARS:
                    text = text[:EVENT_CHARS - 1] + "…"
                self._events[0].append(t)
                self._events[1].append(text)
                self._events[2].append(_level(name, value))
            if name == STEP_VAR:
                self._steps[0].append(t)
                self._steps[1].append(0.0)
            return
        if type(value) is float:  # the common number, without the call
            if not math.isfinite(value):
                return
            num = value
        else:
            num = _as_float(value)
            if num is None:
                return
        if name == "NAV_HEADING":
            self._feed_heading(t, num)
        elif name == "DESIRED_HEADING":
            goal = num if self._heading is None else \
                num + 360.0 * round((self._heading - num) / 360.0)
            self._goal[0].append(t)
            self._goal[1].append(goal)
        elif name == STEP_VAR:
            self._steps[0].append(t)
            self._steps[1].append(num)
        if name not in POSE_VARS:
            return
        self.nav[name] = num
        if name == "NAV_DEPTH":
            self._depth[0].append(t)
            self._depth[1].append(10.0 * num)
        if name in ("NAV_X", "NAV_Y") and "NAV_X" in self.nav and "NAV_Y" in self.nav:
            if "NAV_DEPTH" not in self.nav and self.fixes_without_depth < SURFACE_FIXES - 1:
                self.fixes_without_depth += 1  # wait for the first depth
                return
            self._pose[0].append(t)
            self._pose[1].append(tuple(map(self.nav.get, POSE_VARS, _ZEROS)))

    def _feed_heading(self, t: float, h: float) -> None:
        if self._heading is None:
            self._heading = h
        else:
            self._heading += angle180(h - self._raw_heading)
        self._raw_heading = h
        self._hdg[0].append(t)
        self._hdg[1].append(self._heading)

    def feed_log(self, log: Log) -> None:
        """Feed every message of a whole log, in message order, that this module uses."""
        used = [s for s in log.series.values()
                if s.kind == "string" or s.name in POSE_VARS
                or s.name in ("NAV_HEADING", "DESIRED_HEADING", STEP_VAR)]
        self.names.update(log.series)
        if not used:
            return
        order = np.argsort(np.concatenate([s.seq for s in used]), kind="stable")
        names = np.concatenate([np.full(len(s), s.name, dtype=object) for s in used])[order]
        times = np.concatenate([s.times for s in used])[order].tolist()
        values = np.concatenate([np.asarray(s.values, dtype=object) for s in used])[order]
        sources = np.concatenate([np.asarray(s.sources, dtype=object) for s in used])[order]
        feed = self.feed
        for name, t, value, src in zip(names.tolist(), times, values.tolist(),
                                       sources.tolist(), strict=True):
            feed(name, t, value, str(src))

    # ---------------------------------------------------------------------------- sending
    def send(self, rec: rr.RecordingStream, offset_s: float = 0.0) -> None:
        """Send what was derived since the last call (columns, one call per entity), at
        ``sim_time`` = time − ``offset_s`` (the recording's time offset,
        :meth:`bus.logs.rrd.write.RrdWriter.set_time_offset`)."""
        def column(times) -> rr.TimeColumn:
            return time_column(times, offset_s=offset_s)

        def scalars(path: str, cols: tuple[list, list]) -> None:
            if cols[0]:
                rr.send_columns(path, indexes=[column(cols[0])],
                                columns=rr.Scalars.columns(scalars=np.asarray(cols[1])),
                                recording=rec)

        scalars(DEPTH_X10, self._depth)
        scalars(HEADING, self._hdg)
        scalars(HEADING_GOAL, self._goal)
        scalars(STEP_MARKS, self._steps)
        if self._events[0]:
            rr.send_columns(EVENTS, indexes=[column(self._events[0])],
                            columns=rr.TextLog.columns(text=self._events[1],
                                                       level=self._events[2]), recording=rec)
        t = np.asarray(self._pose[0])
        if len(t):
            tr, q = nav_pose(*np.asarray(self._pose[1]).reshape(-1, 6).T)
            rr.send_columns(VEHICLE, indexes=[column(t)],
                            columns=rr.Transform3D.columns(translation=tr, quaternion=q),
                            recording=rec)
            pts = tr if self._track_end is None else np.vstack([self._track_end, tr])
            if len(pts) > 1:
                strips = np.stack([pts[:-1], pts[1:]], axis=1)
                rr.send_columns(TRACK, indexes=[column(t[len(t) - len(strips):])],
                                columns=rr.LineStrips3D.columns(strips=strips), recording=rec)
            self._track_end = self.last_position = tr[-1]
            lo, hi = tr.min(axis=0), tr.max(axis=0)
            self.lo = lo if self.lo is None else np.minimum(self.lo, lo)
            self.hi = hi if self.hi is None else np.maximum(self.hi, hi)
        self._clear()
