"""Writing ``.rrd`` recordings of bus variables, live or from a whole
:class:`~bus.logs.types.Log`."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr

from bus.logs.rrd.layout import (
    ESCAPED,
    LIMIT_NS,
    LOGSTART,
    PAYLOAD,
    PROPS,
    SEQ,
    SOURCE,
    TIME_OFFSET,
    TIME_S,
    TIMELINE,
    entity_path,
    escape,
    escape_token,
    inexact,
    needs_escape,
    time_offset,
    to_nanos,
)
from bus.logs.types import Log, Series


class _Buffer:
    """Messages of one variable (one value kind) waiting for the next ``send_columns``."""

    __slots__ = ("times", "values", "sources", "seqs")

    def __init__(self) -> None:
        self.times: list[float] = []
        self.values: list = []
        self.sources: list[str] = []
        self.seqs: list[int] = []


def _value_columns(kind: str, values: list) -> list:
    """The value columns of one variable's rows: scalars; text (escaped where it is not UTF-8,
    with an ``escaped`` flag column); binary as a size text and the ``payload`` bytes."""
    if kind == "double":
        return list(rr.Scalars.columns(scalars=np.asarray(values, dtype=np.float64)))
    if kind == "string":
        texts = [v if type(v) is str else str(v) for v in values]
        if "".join(texts).isascii():
            return list(rr.TextLog.columns(text=texts))
        flags = [needs_escape(v) for v in texts]
        if not any(flags):
            return list(rr.TextLog.columns(text=texts))
        texts = [escape(v) if f else v for v, f in zip(texts, flags, strict=True)]
        return [*rr.TextLog.columns(text=texts),
                *rr.AnyValues.columns(**{ESCAPED: pa.array(flags, pa.bool_())})]
    sizes = [f"<binary {0 if v is None else len(v)} bytes>" for v in values]
    payload = pa.array([None if v is None else bytes(v) for v in values], pa.binary())
    return [*rr.TextLog.columns(text=sizes), *rr.AnyValues.columns(**{PAYLOAD: payload})]


def _tokens(texts: list) -> list[str]:
    """Names or sources as stored (:func:`escape_token`), fast when none needs it."""
    try:
        joined = "".join(texts)
    except TypeError:  # not all str
        texts = [str(t) for t in texts]
        joined = "".join(texts)
    if joined.isascii() and "\\" not in joined:
        return texts
    return [escape_token(t) for t in texts]


def _index_columns(times, offset_s: float, exact: bool) -> tuple[rr.TimeColumn, list]:
    """The ``sim_time`` column and, where it cannot hold a time exactly (beyond ±146 years
    after the offset, or with ``exact`` any time the ns rounding changes), ``time_s``."""
    t = np.asarray(times, dtype=np.float64)
    ns = to_nanos(t, offset_s)
    index = rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))
    beyond = len(ns) and np.abs(ns).max() >= LIMIT_NS
    if beyond or (exact and inexact(t, ns, offset_s)) or (offset_s and len(t)):
        return index, list(rr.AnyValues.columns(**{TIME_S: pa.array(t, pa.float64())}))
    return index, []


def _extra_columns(sources: list[str], seqs) -> list:
    """``source`` and ``seq`` beside the value (as Arrow arrays: Rerun converts lists and
    numpy arrays element by element, ten times slower)."""
    return list(rr.AnyValues.columns(**{
        SOURCE: pa.array(_tokens(sources), pa.string()),
        SEQ: pa.array(np.asarray(seqs, dtype=np.int64), pa.int64())}))


class RrdWriter:
    """Write bus variables to an ``.rrd`` file and/or a live viewer, message by message.

    Messages are buffered per variable and sent with ``send_columns`` every ``buffer_s``
    seconds of wall time (≈5 µs per message instead of ≈130 µs for one ``rr.log`` each); call
    :meth:`poll` now and then (e.g. every tick) so that a quiet bus still reaches a live viewer,
    and :meth:`close` at the end (also from a SIGTERM handler) to send the rest and the footer.
    A SIGKILL loses the buffer (≤ ``buffer_s``) besides Rerun's own ≈0.2 s.

    Parameters
    ----------
    path : str or Path, optional
        The ``.rrd`` to write (None: no file).
    application_id : str
        Rerun application id (recordings of one id share blueprints in the viewer).
    recording_id : str, optional
        Rerun recording id, e.g. the run id; also sent as the recording's name.
    grpc_url : str, optional
        A viewer to stream to as well, e.g. ``"rerun+http://127.0.0.1:9876/proxy"``.
    blueprint : rerun.blueprint.Blueprint, optional
        Layout stored with the recording.
    buffer_s : float
        Longest wait (s, wall time) before buffered messages are sent; 0 sends each at once.
    max_rows : int
        Send as soon as this many messages are buffered.
    flush_timeout_s : float, optional
        Longest wait (s) of a flush (and of :meth:`close`) for the sinks; None waits as long as
        it takes (a file). A flush that times out sets :attr:`flush_error` instead of raising.
    """

    def __init__(
        self,
        path: str | Path | None = None,
        *,
        application_id: str = "auv",
        recording_id: str | None = None,
        grpc_url: str | None = None,
        blueprint: object | None = None,
        buffer_s: float = 0.1,
        max_rows: int = 20_000,
        flush_timeout_s: float | None = None,
    ) -> None:
        if path is None and grpc_url is None:
            raise ValueError("RrdWriter needs a file path, a viewer URL or both")
        self.path = None if path is None else Path(path)
        self.buffer_s = float(buffer_s)
        self.max_rows = int(max_rows)
        self.flush_timeout_s = flush_timeout_s
        #: Why the last flush did not complete (a viewer that does not answer), or None.
        self.flush_error: str | None = None
        self._rec: rr.RecordingStream | None = rr.RecordingStream(
            application_id, recording_id=recording_id
        )
        rec = self._rec
        rec.set_log_time_enabled(False)
        rec.set_log_tick_enabled(False)
        sinks: list = []
        if self.path is not None:
            sinks.append(rr.FileSink(str(self.path)))
        if grpc_url is not None:
            sinks.append(rr.GrpcSink(grpc_url))
        rec.set_sinks(*sinks)
        if recording_id is not None:
            rec.send_recording_name(str(recording_id))
        if blueprint is not None:
            rec.send_blueprint(blueprint)
        self.seq = 0
        self.time_offset_s = 0.0
        self._buf: dict[tuple[str, str], _Buffer] = {}
        #: name -> its ``(name, "double")`` buffer (the common message's, without a key tuple)
        self._doubles: dict[str, _Buffer] = {}
        self._pending = 0
        self._last_send = time.monotonic()
        self._hooks: list[Callable[[], None]] = []

    @property
    def stream(self) -> rr.RecordingStream:
        """The Rerun recording stream, for entities of the caller's own (e.g. a 3-D pose)."""
        if self._rec is None:
            raise ValueError("RrdWriter is closed")
        return self._rec

    def add_send_hook(self, hook: Callable[[], None]) -> None:
        """Call ``hook()`` whenever buffers are sent (for a caller's own buffered entities)."""
        self._hooks.append(hook)

    def log_message(self, name: str, t: float, value: float | str | bytes, src: str) -> None:
        """Log one message at ``/vars/NAME``, ``sim_time = t`` (s).

        Numbers (``float``, ``int``, ``bool``, numpy scalars) become a scalar, ``str`` a text
        log entry, ``bytes`` a text entry giving its size.
        """
        self.log_many(((name, t, value, src),))

    def log_many(self, items) -> None:
        """:meth:`log_message` for each ``(name, t, value, src)``, then one :meth:`poll`."""
        if self._rec is None:
            raise ValueError("RrdWriter is closed")
        buf, doubles = self._buf, self._doubles
        seq = self.seq
        n = 0
        try:
            for name, t, value, src in items:
                if type(value) is float and type(t) is float and type(src) is str:
                    b = doubles.get(name)  # the common message, as it comes
                    if b is None:
                        b = buf.get((name, "double"))
                        if b is None:
                            b = buf[(name, "double")] = _Buffer()
                        doubles[name] = b
                    b.times.append(t)
                    b.values.append(value)
                    b.sources.append(src)
                    b.seqs.append(seq + n)
                    n += 1
                    continue
                if type(value) is float:
                    kind = "double"
                elif isinstance(value, (bytes, bytearray, memoryview)):
                    kind, value = "binary", bytes(value)
                elif isinstance(value, str):
                    kind = "string"
                else:
                    kind, value = "double", float(value)  # raises before anything is added
                tf = float(t)
                b = buf.get((name, kind))
                if b is None:
                    b = buf[(name, kind)] = _Buffer()
                b.times.append(tf)
                b.values.append(value)
                b.sources.append(str(src))
                b.seqs.append(self.seq + n)
                n += 1
        finally:  # what was added before a bad item stays, numbered
            self.seq += n
            self._pending += n
        self.poll()

    def poll(self) -> None:
        """Send the buffers if ``buffer_s`` has passed (or ``max_rows`` are waiting)."""
        if self._pending and (
            self._pending >= self.max_rows
            or time.monotonic() - self._last_send >= self.buffer_s
        ):
            self.send_buffers()

    def send_buffers(self) -> None:
        """Send every buffered message now (one ``send_columns`` per variable), then the hooks."""
        rec = self.stream
        buf, self._buf, self._pending = self._buf, {}, 0
        self._doubles = {}
        for (name, kind), b in buf.items():
            extra = _extra_columns(b.sources, b.seqs)
            index, exact = _index_columns(b.times, self.time_offset_s, False)
            rr.send_columns(entity_path(name), indexes=[index],
                            columns=[*_value_columns(kind, b.values), *extra, *exact],
                            recording=rec)
        for hook in self._hooks:
            hook()
        self._last_send = time.monotonic()

    def log_series(self, series: Series, seq: np.ndarray | None = None) -> None:
        """Send a whole variable in one ``send_columns`` call (bulk conversion).

        Parameters
        ----------
        series : Series
            The variable.
        seq : numpy.ndarray, shape (n,), int64, optional
            Message positions to store (default ``series.seq``).
        """
        n = len(series)
        if n == 0:
            return
        seq = series.seq if seq is None else np.asarray(seq, dtype=np.int64)
        extra = _extra_columns(series.sources.tolist(), seq)
        index, exact = _index_columns(series.times, self.time_offset_s, True)
        rr.send_columns(
            entity_path(series.name),
            indexes=[index],
            columns=[*_value_columns(series.kind, list(series.values)), *extra, *exact],
            recording=self.stream,
        )
        self.seq = max(self.seq, int(np.max(seq)) + 1)

    def set_time_offset(self, offset_s: float, logstart: float | None = None) -> None:
        """Put ``sim_time`` = time − ``offset_s`` on the timeline (for times beyond ±146 years,
        see :func:`bus.logs.rrd.layout.time_offset`), and store the offset and LOGSTART as
        properties of ``/vars`` so that a reader gives the times back. Call before logging."""
        self.time_offset_s = float(offset_s)
        props = {}
        if self.time_offset_s:
            props[TIME_OFFSET] = self.time_offset_s
        if logstart is not None:
            props[LOGSTART] = float(logstart)
        if props:
            self.stream.log(PROPS, rr.AnyValues(**props), static=True)

    def log_log(self, log: Log) -> None:
        """Send every variable of a log (bulk), with the offset its times need."""
        if not self.seq:
            self.set_time_offset(
                time_offset(np.concatenate([s.times for s in log.series.values()] or [[]])),
                log.logstart)
        for s in log.series.values():
            self.log_series(s)

    def flush(self) -> None:
        """Send the buffers and hand everything to the sinks (blocks until written)."""
        if self._rec is not None:
            self.send_buffers()
            self._flush(self._rec)

    def _flush(self, rec: rr.RecordingStream) -> None:
        if self.flush_timeout_s is None:
            rec.flush()
            return
        try:
            rec.flush(timeout_sec=self.flush_timeout_s)
        except RuntimeError as exc:  # the gRPC sink gave up (its viewer is gone)
            self.flush_error = str(exc)

    def close(self) -> None:
        """Send the buffers, write the footer, close the sinks. Idempotent (signal handler and
        ``finally`` may both call it)."""
        if self._rec is None:
            return
        try:
            self.send_buffers()
        finally:
            rec, self._rec = self._rec, None
            self._flush(rec)
            rec.disconnect()

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._rec is None

    def __enter__(self) -> RrdWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def write_rrd(
    log: Log,
    path: str | Path,
    *,
    application_id: str = "auv",
    recording_id: str | None = None,
    blueprint: object | None = None,
) -> None:
    """Convert a whole :class:`Log` to an ``.rrd`` with ``send_columns`` (generic layout only)."""
    with RrdWriter(
        path, application_id=application_id, recording_id=recording_id, blueprint=blueprint
    ) as w:
        w.log_log(log)


