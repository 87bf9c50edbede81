"""The vehicle layout of a run's Rerun recording: the thesis's mission plots and a 3-D view.

On top of the generic ``/vars/<NAME>`` series of :mod:`bus.logs.rrd`: ``/world`` (ENU, a
position drawn at (NAV_X, NAV_Y, −NAV_DEPTH)), ``/world/vehicle`` (the hull at true scale in the
body frame x forward, y port, z up, caribou.md §1), ``/world/track``, ``/plots/...`` for the
thesis's mission plot and the headings, ``/events/log``, and a blueprint
(:func:`apps.logger.layout.blueprint`). Every entity: docs/logs.md ("The vehicle layout of a
recording"); what is derived, and how: :mod:`apps.logger.derived`; names and blueprint:
:mod:`apps.logger.layout`.

Live use by the logger: ``rec = open(path, run_id, viewer_url)``, ``rec.log_message(...)`` per
message, ``rec.close()`` (idempotent; call it from the SIGTERM handler for a footer). Bulk use:
:func:`convert` (``send_columns``; the same entities as the live path, sample for sample).
"""

from __future__ import annotations

from pathlib import Path

import rerun as rr

from apps.logger.derived import Derived
from apps.logger.hull import hull_mesh
from apps.logger.layout import (
    HULL_DIAMETER_M,
    HULL_LENGTH_M,
    TRACK,
    TRACK_COLOUR,
    VEHICLE,
    blueprint,
)
from bus.logs.rrd.write import RrdWriter
from bus.logs.types import Log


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
    flush_timeout_s : float, optional
        Longest wait (s) of the final flush for a viewer (None: as long as it takes).
    """

    def __init__(
        self,
        path: str | Path | None,
        run_id: str,
        viewer_url: str | None = None,
        *,
        application_id: str = "auv",
        buffer_s: float = 0.1,
        flush_timeout_s: float | None = None,
    ) -> None:
        self.writer = RrdWriter(
            path,
            application_id=application_id,
            recording_id=run_id,
            grpc_url=viewer_url,
            blueprint=blueprint(),
            buffer_s=buffer_s,
            flush_timeout_s=flush_timeout_s,
        )
        self.derived = Derived()
        self.writer.add_send_hook(
            lambda: self.derived.send(self.writer.stream, self.writer.time_offset_s))
        self._log_static()

    def _log_static(self) -> None:
        rec = self.writer.stream
        rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        vertices, triangles, normals = hull_mesh()
        rec.log(f"{VEHICLE}/hull", rr.Mesh3D(vertex_positions=vertices, triangle_indices=triangles,
                                             vertex_normals=normals,
                                             albedo_factor=[255, 200, 0]), static=True)
        fin = [0.25, 0.02, 0.2]  # a fin on top near the stern: shows which way is up (roll)
        rec.log(f"{VEHICLE}/fin", rr.Boxes3D(
            half_sizes=[fin], centers=[[-HULL_LENGTH_M * 0.35, 0.0, HULL_DIAMETER_M / 2 + 0.1]],
            colors=[[255, 120, 0]], fill_mode="solid"), static=True)
        rec.log(f"{VEHICLE}/nose", rr.Arrows3D(
            vectors=[[0.6, 0.0, 0.0]], origins=[[HULL_LENGTH_M / 2, 0.0, 0.0]],
            colors=[[255, 0, 0]]), static=True)
        rec.log(TRACK, rr.LineStrips3D.from_fields(colors=[TRACK_COLOUR],
                                                   radii=[rr.Radius.ui_points(1.5)]),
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
        self.derived.feed(name, t, value, src)

    def log_many(self, items) -> None:
        """:meth:`log_message` for each ``(name, t, value, src)`` (one poll at the end)."""
        items = items if type(items) is list else list(items)
        self.derived.feed_many(items)
        self.writer.log_many(items)

    def log_log(self, log: Log) -> None:
        """Send a whole log in bulk (``send_columns``): generic series and derived entities."""
        self.derived.feed_log(log)
        self.writer.log_log(log)
        self.derived.send(self.writer.stream, self.writer.time_offset_s)

    def poll(self) -> None:
        """Send buffered messages if ``buffer_s`` has passed (call it every tick)."""
        self.writer.poll()

    def flush(self) -> None:
        """Send everything logged so far to the file/viewer."""
        self.writer.flush()

    def close(self) -> None:
        """Send the rest, the blueprint framed on the track, and write the footer. Idempotent:
        safe from a SIGTERM handler and ``finally``."""
        if self.writer.closed:
            return
        try:
            self.writer.send_buffers()
            d = self.derived
            self.writer.stream.send_blueprint(blueprint(d.track_bounds, d.names, d.last_position))
        finally:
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
    buffer_s: float = 0.1, flush_timeout_s: float | None = None,
) -> Recording:
    """Start a run's recording (file and/or live viewer); see :class:`Recording`."""
    return Recording(path, run_id, viewer_url, buffer_s=buffer_s,
                     flush_timeout_s=flush_timeout_s)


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
