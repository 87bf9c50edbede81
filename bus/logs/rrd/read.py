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
from bus.logs.types import Log, LogError, series_from_lists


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
    names: list[str] = []
    times: list[np.ndarray] = []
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
    props = _props(chunks)
    offset = props.get(TIME_OFFSET, 0.0)
    for ch in chunks:
        name = variable_name(str(ch.entity_path))
        if name is None or TIMELINE not in ch.timeline_names:
            continue
        b = ch.to_record_batch()
        scal, text = _list_column(b, SCALARS), _list_column(b, TEXT)
        if scal is None and text is None:
            continue
        n = b.num_rows
        t = b.column(TIMELINE).cast(pa.int64()).to_numpy(zero_copy_only=False) / 1e9 + offset
        exact = _list_column(b, TIME_S)
        if exact is not None:
            t = np.array([t[i] if x is None else x for i, x in enumerate(exact)], dtype=float)
        src = _list_column(b, SOURCE) or [None] * n
        sq = _list_column(b, SEQ)
        esc = _list_column(b, ESCAPED)
        payload = _list_column(b, PAYLOAD) if PAYLOAD in b.schema.names else None
        hi, lo = _row_keys(b)
        keep = []
        for i in range(n):
            if scal is not None and scal[i] is not None:
                v = float(scal[i])
                kinds[name] = "double" if kinds.get(name, "double") == "double" else "string"
            elif payload is not None:
                v = payload[i]
                kinds[name] = "binary"
            elif text is not None and text[i] is not None:
                v = unescape(text[i]) if esc is not None and esc[i] else str(text[i])
                kinds[name] = "string"
            else:
                continue
            keep.append(i)
            values.append(v)
            sources.append("" if src[i] is None else unescape_token(str(src[i])))
            names.append(name)
        idx = np.asarray(keep, dtype=np.int64)
        times.append(t[idx])
        seqs.append(np.asarray([-1 if sq is None or sq[i] is None else sq[i] for i in keep]))
        keys_hi.append(hi[idx])
        keys_lo.append(lo[idx])
    if not names:
        return Log(p, "rrd", {}, props.get(LOGSTART), 0, warnings=notes)
    tt = np.concatenate(times).astype(np.float64)
    sq_all = np.concatenate(seqs).astype(np.int64)
    order = np.lexsort((np.concatenate(keys_lo), np.concatenate(keys_hi), sq_all, tt))
    for i, n in enumerate(names):  # a variable seen with numbers and text: all as text
        if kinds[n] == "string" and isinstance(values[i], float):
            values[i] = repr(values[i])
    series = series_from_lists(
        [names[i] for i in order],
        tt[order],
        [values[i] for i in order],
        [sources[i] for i in order],
        kinds,
    )
    return Log(p, "rrd", series, props.get(LOGSTART), len(names), warnings=notes)
