"""Reading the ``/vars/*`` variables of an ``.rrd`` back into a :class:`~bus.logs.types.Log`."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr

from bus.logs.rrd.layout import (
    ESCAPED,
    LOGSTART,
    PAYLOAD,
    PROPS,
    ROW_ID,
    SCALARS,
    SEQ,
    SOURCE,
    TEXT,
    TIME_OFFSET,
    TIME_S,
    TIMELINE,
    has_footer,
    unescape,
    unescape_token,
    variable_name,
)
from bus.logs.types import Log, LogError, Series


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


def _column(batch: pa.RecordBatch, name: str, numeric: bool = False
            ) -> tuple[np.ndarray, np.ndarray] | None:
    """First element of each row of a list column as an array, and a mask of the rows that
    have one; None when the column is absent. Numbers as float64/int64/bool, else objects."""
    if name not in batch.schema.names:
        return None
    col = batch.column(name)
    n = len(col)
    if col.null_count == 0 and np.all(col.value_lengths().to_numpy(zero_copy_only=False) == 1):
        flat = col.flatten()
        if numeric and flat.null_count == 0:
            return flat.to_numpy(zero_copy_only=False), np.ones(n, dtype=bool)
        vals = np.empty(n, dtype=object)
        vals[:] = flat.to_pylist()
        return vals, np.ones(n, dtype=bool)
    rows = [None if not v else v[0] for v in col.to_pylist()]
    vals = np.empty(n, dtype=object)
    vals[:] = rows
    return vals, np.array([v is not None for v in rows], dtype=bool)


def _row_keys(batch: pa.RecordBatch) -> tuple[np.ndarray, np.ndarray]:
    ids = batch.column(ROW_ID)
    raw = np.frombuffer(ids.buffers()[1], dtype=np.uint8)
    raw = raw[ids.offset * 16 : (ids.offset + len(ids)) * 16].reshape(-1, 16)
    hi = raw[:, :8].copy().view(">u8").ravel().astype(np.uint64)
    lo = raw[:, 8:].copy().view(">u8").ravel().astype(np.uint64)
    return hi, lo


def _props(chunks: list) -> dict[str, float]:
    out: dict[str, float] = {}
    for ch in chunks:
        if str(ch.entity_path) != PROPS:
            continue
        b = ch.to_record_batch()
        for key in (TIME_OFFSET, LOGSTART):
            col = _list_column(b, key)
            if col and col[-1] is not None:
                out[key] = float(col[-1])
    return out


def read_rrd(path: str | Path) -> Log:
    """Read the ``/vars/*`` variables of an ``.rrd`` back into a :class:`Log`.

    Works on files without a footer (a killed writer). Other entities are ignored. Times come
    from ``time_s`` where a row has it, else from ``sim_time`` plus the recording's
    ``time_offset_s``; escaped texts, names and sources are unescaped; binary values get their
    ``payload`` back.

    Raises
    ------
    LogError
        Missing or unreadable file.
    """
    p = Path(path)
    if not p.exists():
        raise LogError(p, "no such file")
    parts: dict[str, list[tuple]] = {}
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
    props = _props(chunks)
    offset = props.get(TIME_OFFSET, 0.0)
    for ch in chunks:
        name = variable_name(str(ch.entity_path))
        if name is None or TIMELINE not in ch.timeline_names:
            continue
        part = _chunk_rows(ch.to_record_batch(), offset)
        if part is not None:
            parts.setdefault(name, []).append(part)
    return _assemble(p, parts, props.get(LOGSTART), notes)


def _chunk_rows(b: pa.RecordBatch, offset: float) -> tuple | None:
    """(kind, times, values, sources, seq, row key hi, lo) of the rows of one chunk that hold a
    value, or None when it has no value column."""
    scal, text = _column(b, SCALARS, numeric=True), _column(b, TEXT)
    if scal is None and text is None:
        return None
    t = b.column(TIMELINE).cast(pa.int64()).to_numpy(zero_copy_only=False) / 1e9 + offset
    exact = _column(b, TIME_S, numeric=True)
    if exact is not None:
        t = np.where(exact[1], exact[0], t).astype(np.float64)
    payload = _column(b, PAYLOAD)
    if scal is not None and scal[1].all():
        kind, values, keep = "double", scal[0].astype(np.float64), scal[1]
    elif payload is not None:
        kind, values, keep = "binary", payload[0], np.ones(b.num_rows, dtype=bool)
    elif text is not None:
        kind, (values, keep) = "string", text
        esc = _column(b, ESCAPED, numeric=True)
        if esc is not None:
            for i in np.flatnonzero(esc[0].astype(bool) & keep).tolist():
                values[i] = unescape(values[i])
    else:  # scalars with gaps: a mixed chunk from another writer
        kind, (values, keep) = "double", scal
    n = b.num_rows
    src = _column(b, SOURCE)
    sources = src[0] if src is not None else np.full(n, "", dtype=object)
    if src is not None:
        sources[~src[1]] = ""
        if any("\\" in x for x in set(sources.tolist())):
            sources = np.array([unescape_token(x) for x in sources], dtype=object)
    sq = _column(b, SEQ, numeric=True)
    seq = np.full(n, -1, dtype=np.int64) if sq is None else np.where(
        sq[1], sq[0], -1).astype(np.int64)
    hi, lo = _row_keys(b)
    if not keep.any():
        return None
    return (kind, t[keep], values[keep], sources[keep], seq[keep], hi[keep], lo[keep])


def _assemble(p: Path, parts: dict[str, list[tuple]], logstart: float | None,
              notes: list[str]) -> Log:
    """One Series a variable from its chunks' rows, in the recording's global order (time,
    then stored ``seq``, then row id)."""
    if not parts:
        return Log(p, "rrd", {}, logstart, 0, warnings=notes)
    names = list(parts)
    cols = [np.concatenate([c[k] for n in names for c in parts[n]]) for k in (1, 4, 5, 6)]
    t, seq, hi, lo = cols
    order = np.lexsort((lo, hi, seq, t))
    rank = np.empty(len(t), dtype=np.int64)
    rank[order] = np.arange(len(t), dtype=np.int64)
    series: dict[str, Series] = {}
    start = 0
    for n in names:
        chunks = parts[n]
        m = sum(len(c[1]) for c in chunks)
        r = rank[start:start + m]
        start += m
        kinds = {c[0] for c in chunks}
        if len(kinds) == 1:
            kind = kinds.pop()
            values = np.concatenate([c[2] for c in chunks])
        else:  # a variable seen with numbers and text: all as text
            kind = "string"
            values = np.empty(m, dtype=object)
            values[:] = [repr(float(v)) if c[0] == "double" else v
                         for c in chunks for v in c[2].tolist()]
        by = np.argsort(r, kind="stable")
        series[n] = Series(n, kind, t[start - m:start][by], values[by],
                           np.concatenate([c[3] for c in chunks])[by], r[by])
    series = dict(sorted(series.items(), key=lambda kv: int(kv[1].seq[0])))
    return Log(p, "rrd", series, logstart, len(t), warnings=notes)
