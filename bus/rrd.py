"""Rerun ``.rrd`` recordings of bus variables: a generic writer and a reader back into a Log.

Layout (knows nothing of vehicles; apps add their own entities through :attr:`RrdWriter.stream`):

- one entity per variable, ``/vars/<NAME>`` (the name escaped as one path part);
- numbers as ``rr.Scalars`` (one scalar per row), strings as ``rr.TextLog``, binary values as a
  ``TextLog`` ``"<binary N bytes>"`` (the payload stays in the ``.alog``/``.blog``);
- beside the value, on the same row, two untyped components: ``source`` (the posting app,
  ``src:aux`` when aux) and ``seq`` (int64, the message's position in the log), so that a log
  read back from the ``.rrd`` has the same sources and the same order of simultaneous messages;
- one timeline, ``sim_time`` (a duration: seconds since the run's time zero, rounded to ns).
  Rerun's automatic ``log_time``/``log_tick`` timelines are switched off, so a live recording
  and one converted from an ``.alog`` have the same shape.

Live messages are buffered per variable and sent in columns every ``buffer_s`` (0.1 s) of wall
time. Rerun writes a file in batches (flush tick ≈ 0.2 s) and a footer (a chunk manifest) on a
clean close: a writer killed with SIGKILL loses its last ≈ 0.3 s and the footer, but the file
still reads, and ``rerun rrd optimize`` rewrites it whole. A process writing an ``.rrd`` should
close it from a SIGTERM handler (:meth:`RrdWriter.close` is idempotent) and keep the ``.alog``
as the lossless record.
"""

from __future__ import annotations

import os
import shutil
import time
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr

from bus.logs import Log, LogError, Series, series_from_lists

#: First part of every variable's entity path.
VARS = "vars"
#: The main timeline.
TIMELINE = "sim_time"
_SCALARS = "Scalars:scalars"
_TEXT = "TextLog:text"
_SOURCE = "source"
_SEQ = "seq"
_ROW_ID = "rerun.controls.RowId"
#: The last 12 bytes of an ``.rrd`` with a footer start with this (Rerun 0.41 file format).
FOOTER_MAGIC = b"RRF2FOOT"


def entity_path(name: str) -> str:
    """Entity path of a variable: ``/vars/NAV_DEPTH``."""
    return f"/{VARS}/{rr.escape_entity_path_part(name)}"


def variable_name(path: str) -> str | None:
    """Inverse of :func:`entity_path`; None for an entity outside ``/vars``."""
    prefix = f"/{VARS}/"
    if not path.startswith(prefix):
        return None
    part = path[len(prefix) :]
    out, i = [], 0
    while i < len(part):
        c = part[i]
        if c == "/":
            return None  # a deeper entity, not a variable
        if c == "\\" and i + 1 < len(part):
            i += 1
            c = part[i]
        out.append(c)
        i += 1
    return "".join(out) or None


def to_nanos(times: Iterable[float] | np.ndarray) -> np.ndarray:
    """Seconds to int64 nanoseconds, rounded (not truncated: 0.3 s → 300000000 ns).

    Parameters
    ----------
    times : array_like, shape (n,)
        Seconds.

    Returns
    -------
    numpy.ndarray, shape (n,), int64
    """
    return np.round(np.asarray(times, dtype=np.float64) * 1e9).astype(np.int64)


def time_column(times: Iterable[float] | np.ndarray, timeline: str = TIMELINE) -> rr.TimeColumn:
    """A ``sim_time`` duration column for :func:`rerun.send_columns` (seconds in, rounded ns)."""
    return rr.TimeColumn(timeline, duration=to_nanos(times).astype("timedelta64[ns]"))


def rerun_binary() -> str:
    """Path of the ``rerun`` executable itself (not its Python wrapper script).

    ``$RERUN_CLI_PATH`` wins, as in the wrapper; then the binary shipped in ``rerun_cli``; then
    ``rerun`` on ``$PATH``. Signals sent to this binary reach the viewer (the wrapper does not
    forward them).
    """
    env = os.environ.get("RERUN_CLI_PATH")
    if env:
        return env
    try:
        import rerun_cli

        p = Path(rerun_cli.__file__).parent / "rerun"
        if p.exists():
            return str(p)
    except ImportError:  # pragma: no cover - rerun-sdk always ships it
        pass
    found = shutil.which("rerun")
    if found is None:
        raise FileNotFoundError("the rerun executable was not found (is rerun-sdk installed?)")
    return found


def has_footer(path: str | Path) -> bool:
    """True when the ``.rrd`` ends with Rerun's footer (written only by a clean close)."""
    with open(path, "rb") as f:
        f.seek(0, os.SEEK_END)
        size = f.tell()
        if size < 12:
            return False
        f.seek(size - 12)
        return f.read(12)[:8] == FOOTER_MAGIC


class _Buffer:
    """Messages of one variable (one value kind) waiting for the next ``send_columns``."""

    __slots__ = ("times", "values", "sources", "seqs")

    def __init__(self) -> None:
        self.times: list[float] = []
        self.values: list = []
        self.sources: list[str] = []
        self.seqs: list[int] = []


def _value_columns(kind: str, values: list) -> list:
    if kind == "double":
        return list(rr.Scalars.columns(scalars=np.asarray(values, dtype=np.float64)))
    if kind == "string":
        return list(rr.TextLog.columns(text=[str(v) for v in values]))
    return list(rr.TextLog.columns(
        text=[f"<binary {0 if v is None else len(v)} bytes>" for v in values]))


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
    ) -> None:
        if path is None and grpc_url is None:
            raise ValueError("RrdWriter needs a file path, a viewer URL or both")
        self.path = None if path is None else Path(path)
        self.buffer_s = float(buffer_s)
        self.max_rows = int(max_rows)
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
        self._buf: dict[tuple[str, str], _Buffer] = {}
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
        buf = self._buf
        n = 0
        try:
            for name, t, value, src in items:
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
        for (name, kind), b in buf.items():
            extra = rr.AnyValues.columns(
                **{_SOURCE: b.sources, _SEQ: np.asarray(b.seqs, dtype=np.int64)})
            rr.send_columns(entity_path(name), indexes=[time_column(b.times)],
                            columns=[*_value_columns(kind, b.values), *extra], recording=rec)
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
        extra = rr.AnyValues.columns(
            **{_SOURCE: [str(s) for s in series.sources], _SEQ: np.asarray(seq, dtype=np.int64)}
        )
        rr.send_columns(
            entity_path(series.name),
            indexes=[time_column(series.times)],
            columns=[*_value_columns(series.kind, list(series.values)), *extra],
            recording=self.stream,
        )
        self.seq = max(self.seq, int(np.max(seq)) + 1)

    def log_log(self, log: Log) -> None:
        """Send every variable of a log (bulk)."""
        for s in log.series.values():
            self.log_series(s)

    def flush(self) -> None:
        """Send the buffers and hand everything to the sinks (blocks until written)."""
        if self._rec is not None:
            self.send_buffers()
            self._rec.flush()

    def close(self) -> None:
        """Send the buffers, write the footer, close the sinks. Idempotent (signal handler and
        ``finally`` may both call it)."""
        if self._rec is None:
            return
        try:
            self.send_buffers()
        finally:
            rec, self._rec = self._rec, None
            rec.flush()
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


def _list_column(batch: pa.RecordBatch, name: str) -> list | None:
    """First element of each row of a list column (None where null/empty), or None if absent."""
    if name not in batch.schema.names:
        return None
    col = batch.column(name)
    if col.null_count == 0:
        lengths = col.value_lengths().to_numpy(zero_copy_only=False)
        if np.all(lengths == 1):
            return col.flatten().to_pylist()
    return [None if not v else v[0] for v in col.to_pylist()]


def _row_keys(batch: pa.RecordBatch) -> tuple[np.ndarray, np.ndarray]:
    ids = batch.column(_ROW_ID)
    raw = np.frombuffer(ids.buffers()[1], dtype=np.uint8)
    raw = raw[ids.offset * 16 : (ids.offset + len(ids)) * 16].reshape(-1, 16)
    hi = raw[:, :8].copy().view(">u8").ravel().astype(np.uint64)
    lo = raw[:, 8:].copy().view(">u8").ravel().astype(np.uint64)
    return hi, lo


def read_rrd(path: str | Path) -> Log:
    """Read the ``/vars/*`` variables of an ``.rrd`` back into a :class:`Log`.

    Works on files without a footer (a killed writer). Other entities are ignored.

    Raises
    ------
    LogError
        Missing or unreadable file.
    """
    p = Path(path)
    if not p.exists():
        raise LogError(p, "no such file")
    names: list[str] = []
    t_ns: list[np.ndarray] = []
    values: list = []
    sources: list = []
    seqs: list[np.ndarray] = []
    keys_hi: list[np.ndarray] = []
    keys_lo: list[np.ndarray] = []
    kinds: dict[str, str] = {}
    notes: list[str] = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            chunks = list(rr.chunk.RrdReader(str(p)).stream())
    except Exception as exc:  # rerun raises its own error types
        raise LogError(p, f"not a readable .rrd: {exc}") from None
    if not has_footer(p):
        notes.append(f"{p}: no footer (the writer did not close cleanly; "
                     "`rerun rrd optimize` rewrites it whole)")
    notes += [str(w.message) for w in caught if "footer" not in str(w.message)]
    for ch in chunks:
        name = variable_name(str(ch.entity_path))
        if name is None or TIMELINE not in ch.timeline_names:
            continue
        b = ch.to_record_batch()
        scal, text = _list_column(b, _SCALARS), _list_column(b, _TEXT)
        if scal is None and text is None:
            continue
        n = b.num_rows
        times = b.column(TIMELINE).cast(pa.int64()).to_numpy(zero_copy_only=False)
        src = _list_column(b, _SOURCE) or [None] * n
        sq = _list_column(b, _SEQ)
        hi, lo = _row_keys(b)
        keep = []
        for i in range(n):
            if scal is not None and scal[i] is not None:
                v = float(scal[i])
                kinds[name] = "double" if kinds.get(name, "double") == "double" else "string"
            elif text is not None and text[i] is not None:
                v = str(text[i])
                kinds[name] = "string"
            else:
                continue
            keep.append(i)
            values.append(v)
            sources.append("" if src[i] is None else str(src[i]))
            names.append(name)
        idx = np.asarray(keep, dtype=np.int64)
        t_ns.append(times[idx])
        seqs.append(np.asarray([-1 if sq is None or sq[i] is None else sq[i] for i in keep]))
        keys_hi.append(hi[idx])
        keys_lo.append(lo[idx])
    if not names:
        return Log(p, "rrd", {}, None, 0, warnings=notes)
    tn = np.concatenate(t_ns).astype(np.int64)
    sq_all = np.concatenate(seqs).astype(np.int64)
    order = np.lexsort((np.concatenate(keys_lo), np.concatenate(keys_hi), sq_all, tn))
    for i, n in enumerate(names):  # a variable seen with numbers and text: all as text
        if kinds[n] == "string" and isinstance(values[i], float):
            values[i] = repr(values[i])
    series = series_from_lists(
        [names[i] for i in order],
        (tn[order] / 1e9).tolist(),
        [values[i] for i in order],
        [sources[i] for i in order],
        kinds,
    )
    return Log(p, "rrd", series, None, len(names), warnings=notes)
