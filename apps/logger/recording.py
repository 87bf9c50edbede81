"""The vehicle layout of a run's Rerun recording: the thesis's mission plots and a 3-D view.

On top of the generic ``/vars/<NAME>`` series of :mod:`bus.logs.rrd`, a recording holds

- ``/world``: the world frame, **x east, y north, z up** (right-handed, ENU): a NAV_X/NAV_Y/
  NAV_DEPTH position is drawn at (NAV_X, NAV_Y, −NAV_DEPTH);
- ``/world/vehicle``: a ``Transform3D`` per pose update, with a static hull (an ellipsoid of the
  extended Caribou's length and diameter, caribou.md §2) and a fin on top in the body frame
  **x forward, y port, z up** (caribou.md §1);
- ``/world/track``: the track as line-strip segments, shown up to the time cursor;
- ``/plots/mission/depth_x10``: 10 × NAV_DEPTH, for the thesis's mission plot (thrust %,
  rudder °, elevator °, depth × 10 m on one axis);
- ``/events/SYSID_STEP`` (text) and ``/plots/mission/sysid_step`` (markers): helm steps;
- a blueprint: the 3-D view beside tabs of plots (mission; yaw, pitch, roll; their rates;
  desired against actual; text events), on the ``sim_time`` timeline.

The pose (:mod:`apps.logger.pose`) combines the latest navigation values at every NAV_X or NAV_Y
update; the entity names and the blueprint are in :mod:`apps.logger.layout`.

Live use by the logger: ``rec = open(path, run_id, viewer_url)``, ``rec.log_message(...)`` per
message, ``rec.close()`` (idempotent; call it from the SIGTERM handler for a footer). Bulk use:
:func:`convert` (``send_columns``; the same entities as the live path, sample for sample).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import rerun as rr

from apps.logger.layout import (
    DEPTH_X10,
    HULL_DIAMETER_M,
    HULL_LENGTH_M,
    STEP_EVENTS,
    STEP_MARKS,
    STEP_VAR,
    TRACK,
    VEHICLE,
    blueprint,
)
from apps.logger.pose import POSE_VARS, nav_pose, pose_nav
from bus.logs.rrd.layout import time_column
from bus.logs.rrd.write import RrdWriter
from bus.logs.types import Log


def _as_float(value: object) -> float | None:
    if isinstance(value, (bool, int, float, np.integer, np.floating)):
        return float(value)
    return None


def _step_mark(value: object) -> float:
    num = _as_float(value)
    return 0.0 if num is None or not math.isfinite(num) else num


def _send_derived(
    rec: rr.RecordingStream,
    depth: tuple[list, list],
    pose: tuple[np.ndarray, np.ndarray],
    track_start: np.ndarray | None,
    steps: tuple[list, list, list],
    offset_s: float = 0.0,
) -> np.ndarray | None:
    """Send derived entities in columns; returns the last track point (or ``track_start``).

    Parameters
    ----------
    depth : (times, NAV_DEPTH values)
    pose : (times (n,), nav (n, 6)) with columns in :data:`POSE_VARS` order
    track_start : the previous batch's last point (3,), or None
    steps : (times, texts, marker values) of SYSID_STEP
    offset_s : the recording's time offset (:meth:`RrdWriter.set_time_offset`)
    """
    if depth[0]:
        rr.send_columns(DEPTH_X10, indexes=[time_column(depth[0], offset_s=offset_s)],
                        columns=rr.Scalars.columns(scalars=10.0 * np.asarray(depth[1])),
                        recording=rec)
    t, nav = pose
    if len(t):
        tr, q = nav_pose(*nav.T)
        rr.send_columns(VEHICLE, indexes=[time_column(t, offset_s=offset_s)],
                        columns=rr.Transform3D.columns(translation=tr, quaternion=q),
                        recording=rec)
        pts = tr if track_start is None else np.vstack([track_start, tr])
        if len(pts) > 1:
            strips = np.stack([pts[:-1], pts[1:]], axis=1)
            tail = t[len(t) - len(strips):]
            rr.send_columns(TRACK, indexes=[time_column(tail, offset_s=offset_s)],
                            columns=rr.LineStrips3D.columns(strips=strips), recording=rec)
        track_start = tr[-1]
    if steps[0]:
        rr.send_columns(STEP_EVENTS, indexes=[time_column(steps[0], offset_s=offset_s)],
                        columns=rr.TextLog.columns(text=steps[1], level=["INFO"] * len(steps[1])),
                        recording=rec)
        rr.send_columns(STEP_MARKS, indexes=[time_column(steps[0], offset_s=offset_s)],
                        columns=rr.Scalars.columns(scalars=steps[2]), recording=rec)
    return track_start


class Recording:
    """A run's ``.rrd`` (and/or live viewer) in the vehicle layout, fed message by message.

    Messages are buffered and sent in columns every ``buffer_s`` of wall time (see
    :class:`bus.logs.rrd.write.RrdWriter`); call :meth:`poll` each tick and :meth:`close` at the
    end.

    Parameters
    ----------
    path : str or Path, optional
        The ``.rrd`` file (None: viewer only).
    run_id : str
        Recording id and name.
    viewer_url : str, optional
        A Rerun viewer to stream to, e.g. ``"rerun+http://127.0.0.1:9876/proxy"``.
    application_id : str
        Rerun application id.
    buffer_s : float
        Longest wait (s) before buffered messages are sent.
    """

    def __init__(
        self,
        path: str | Path | None,
        run_id: str,
        viewer_url: str | None = None,
        *,
        application_id: str = "auv",
        buffer_s: float = 0.1,
    ) -> None:
        self.writer = RrdWriter(
            path,
            application_id=application_id,
            recording_id=run_id,
            grpc_url=viewer_url,
            blueprint=blueprint(),
            buffer_s=buffer_s,
        )
        self._nav: dict[str, float] = {}
        self._track_end: np.ndarray | None = None
        self._clear()
        self.writer.add_send_hook(self._send)
        self._log_static()

    def _clear(self) -> None:
        self._depth: tuple[list, list] = ([], [])
        self._pose_t: list[float] = []
        self._pose_nav: list[tuple[float, ...]] = []
        self._steps: tuple[list, list, list] = ([], [], [])

    def _send(self) -> None:
        pose = (np.asarray(self._pose_t), np.asarray(self._pose_nav).reshape(-1, 6))
        depth, steps = self._depth, self._steps
        self._clear()
        self._track_end = _send_derived(self.writer.stream, depth, pose, self._track_end, steps)

    def _log_static(self) -> None:
        rec = self.writer.stream
        rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        half = [HULL_LENGTH_M / 2, HULL_DIAMETER_M / 2, HULL_DIAMETER_M / 2]
        rec.log(f"{VEHICLE}/hull", rr.Ellipsoids3D(half_sizes=[half], colors=[[255, 200, 0]],
                                                   fill_mode="solid"), static=True)
        fin = [0.25, 0.02, 0.2]  # a fin on top near the stern: shows which way is up (roll)
        rec.log(f"{VEHICLE}/fin", rr.Boxes3D(
            half_sizes=[fin], centers=[[-HULL_LENGTH_M * 0.35, 0.0, HULL_DIAMETER_M / 2 + 0.1]],
            colors=[[255, 120, 0]], fill_mode="solid"), static=True)
        rec.log(f"{VEHICLE}/nose", rr.Arrows3D(
            vectors=[[0.6, 0.0, 0.0]], origins=[[HULL_LENGTH_M / 2, 0.0, 0.0]],
            colors=[[255, 0, 0]]), static=True)
        rec.log(TRACK, rr.LineStrips3D.from_fields(colors=[[0, 160, 255]], radii=[0.05]),
                static=True)
        rec.log(DEPTH_X10, rr.SeriesLines(names="depth ×10 (m)"), static=True)
        rec.log(STEP_MARKS, rr.SeriesPoints(names=STEP_VAR, markers="diamond", marker_sizes=6.0),
                static=True)

    def log_message(self, name: str, t: float, value: float | str | bytes, src: str) -> None:
        """Log one bus message (generic series plus the vehicle layout's derived entities).

        Parameters
        ----------
        name : str
            Variable name.
        t : float
            sim_time (s).
        value : float, str or bytes
            The value as posted.
        src : str
            Posting app (``src:aux`` allowed).
        """
        self.writer.log_message(name, t, value, src)
        if name in POSE_VARS or name == STEP_VAR:
            self._derive(name, t, value, src)

    def log_many(self, items) -> None:
        """:meth:`log_message` for each ``(name, t, value, src)`` (one poll at the end)."""
        items = list(items)
        self.writer.log_many(items)
        for name, t, value, src in items:
            if name in POSE_VARS or name == STEP_VAR:
                self._derive(name, t, value, src)

    def _derive(self, name: str, t: float, value: float | str | bytes, src: str) -> None:
        if name in POSE_VARS:
            num = _as_float(value)
            if num is None:
                return
            self._nav[name] = num
            if name == "NAV_DEPTH":
                self._depth[0].append(t)
                self._depth[1].append(num)
            if name in ("NAV_X", "NAV_Y") and "NAV_X" in self._nav and "NAV_Y" in self._nav:
                self._pose_t.append(t)
                self._pose_nav.append(tuple(self._nav.get(v, 0.0) for v in POSE_VARS))
        elif name == STEP_VAR:
            self._steps[0].append(t)
            self._steps[1].append(f"{STEP_VAR} {value} ({src})")
            self._steps[2].append(_step_mark(value))

    def log_log(self, log: Log) -> None:
        """Send a whole log in bulk (``send_columns``): generic series and derived entities."""
        self.writer.log_log(log)
        depth: tuple[list, list] = ([], [])
        if "NAV_DEPTH" in log and log["NAV_DEPTH"].numeric:
            depth = (log["NAV_DEPTH"].times.tolist(), log["NAV_DEPTH"].values.tolist())
        t, nav = pose_nav(log)
        steps: tuple[list, list, list] = ([], [], [])
        if STEP_VAR in log:
            s = log[STEP_VAR]
            vals = s.values.tolist()
            steps = (s.times.tolist(),
                     [f"{STEP_VAR} {v} ({src})" for v, src in zip(vals, s.sources, strict=True)],
                     [_step_mark(v) for v in vals])
        _send_derived(self.writer.stream, depth, (t, nav), None, steps,
                      self.writer.time_offset_s)

    def poll(self) -> None:
        """Send buffered messages if ``buffer_s`` has passed (call it every tick)."""
        self.writer.poll()

    def flush(self) -> None:
        """Send everything logged so far to the file/viewer."""
        self.writer.flush()

    def close(self) -> None:
        """Send the rest and write the footer. Idempotent: safe from a SIGTERM handler and
        ``finally``."""
        self.writer.close()

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self.writer.closed

    def __enter__(self) -> Recording:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open(  # noqa: A001 - the logger calls recording.open(...)
    path: str | Path | None, run_id: str, viewer_url: str | None = None,
    buffer_s: float = 0.1,
) -> Recording:
    """Start a run's recording (file and/or live viewer); see :class:`Recording`."""
    return Recording(path, run_id, viewer_url, buffer_s=buffer_s)


def convert(log: Log, path: str | Path, run_id: str | None = None) -> None:
    """Convert a loaded log (e.g. an ``.alog``) to an ``.rrd`` in the vehicle layout.

    Parameters
    ----------
    log : Log
        The run.
    path : str or Path
        The ``.rrd`` to write.
    run_id : str, optional
        Recording id (default: the log file's stem).
    """
    with Recording(path, run_id or log.path.stem) as rec:
        rec.log_log(log)
