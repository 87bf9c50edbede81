"""Reading ``.alog`` files as pLogger writes them (layout and rules: :mod:`bus.logs.alog`)."""

from __future__ import annotations

import gc
import gzip
import math
import zlib
from pathlib import Path

import numpy as np

from bus.logs.alog.kinds import classify, pads_doubles
from bus.logs.alog.records import split_records
from bus.logs.alog.times import bad_times, check_times
from bus.logs.types import Log, LogError, Series, WarningSet, positions_by_name, reading

#: How each kind of warning reads (fields: n, var, detail; s and ies for plurals).
TEXTS = {
    "bad_value": "{n} value{s} of {var} not of its kind, dropped (first: {detail})",
    "bad_time": "{n} entr{ies} of {var} with an unusable time, dropped (first: {detail})",
    "continuation": "{n} continuation line{s} of multi-line values of {var}, joined to them",
    "entry_like": "{n} line{s} that look like entries, but not in pLogger's columns, continue a "
                  "multi-line value (first: {detail})",
    "stray_line": "{n} line{s} belonging to no entry, ignored (first: {detail})",
    "cut_line": "cut last line ignored: {detail}",
    "no_newline": "last line has no newline (file may have been cut)",
    "second_header": "a second header (logs joined?) with LOGSTART {detail}; times kept as written",
    "before_start": "{n} entr{ies} before LOGSTART (negative time), {detail}",
    "time_outlier": "{n} entr{ies} far outside the log's times (first: {detail})",
    "out_of_order": "{n} entr{ies} earlier than an entry above them, sorted by time "
                    "(largest step back {detail})",
    "blog_missing": "binary data refers to {detail}, which cannot be read",
    "blog_short": "{detail} is shorter than a reference needs",
    "bad_logstart": "LOGSTART {detail} is not a number",
    "nul": "{n} NUL byte{s} in the text, kept",
}

#: Share of control bytes in the first 64 KiB beyond which a file is binary, not an ``.alog``.
BINARY_SHARE = 0.1


def _read(p: Path) -> bytes:
    with reading(p):
        raw = p.read_bytes()
    if raw[:2] == b"\x1f\x8b":  # pLogger's CompressAlogs writes .alog.gz
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError, zlib.error) as exc:
            raise LogError(p, f"bad gzip data: {exc}", 1) from None
    head = raw[:65536]
    ctrl = sum(head.count(bytes([c])) for c in (*range(9), 11, 12, *range(14, 32), 127))
    if head and ctrl > BINARY_SHARE * len(head):
        first = next((i for i, c in enumerate(head) if c < 9 or 13 < c < 32 or c in (11, 12)), 0)
        raise LogError(p, "binary data, not a text .alog", head[:first].count(b"\n") + 1)
    return raw


def read_alog(path: str | Path, *, resolve_binary: bool = True) -> Log:
    """Read an ``.alog`` written by pLogger (or :class:`AlogWriter`), plain or gzipped.

    Parameters
    ----------
    path : str or Path
        The file.
    resolve_binary : bool
        Read the payload of binary values from the ``.blog`` beside the file (else ``None``).

    Returns
    -------
    Log
        Every entry, grouped per variable and sorted stably by time; warnings (kind, count,
        first line) for whatever was odd, dropped or joined.

    Raises
    ------
    LogError
        Missing or unreadable file, bad gzip data, or a binary file (file and line given).
    """
    p = Path(path)
    raw = _read(p)
    collecting = gc.isenabled()
    gc.disable()  # millions of small objects, none cyclic: the collector would only slow it
    try:
        return _read_text(p, raw, resolve_binary)
    finally:
        if collecting:
            gc.enable()


def _read_text(p: Path, raw: bytes, resolve_binary: bool) -> Log:
    warn = WarningSet(p)
    nul = raw.count(b"\x00")
    if nul:
        warn.add("nul", raw[: raw.index(b"\x00")].count(b"\n") + 1, count=nul)
    rec = split_records(raw.decode("utf-8", "surrogateescape"), warn)
    del raw
    m = len(rec.times)
    if m == 0 and rec.first_stray is not None:
        line, text = rec.first_stray
        raise LogError(p, f"no alog entries (want TIME NAME SOURCE VALUE), e.g. {text}", line)
    t = rec.times
    keep = bad_times(t, rec.lines, rec.names, warn)
    marked = "datatype_marking" in rec.header
    padded = pads_doubles(rec)
    groups = positions_by_name(rec.names)
    blogs: dict[Path, bytes | None] = {}
    parts, joined = {}, 0
    for name, pos in groups.items():
        kind, values, good, n_joined = classify(rec, pos, marked, padded, warn, p, resolve_binary,
                                                    blogs)
        keep[pos] &= good
        parts[name] = (kind, values)
        joined += n_joined
    check_times(t[keep], rec.lines[keep], warn)
    kept = np.flatnonzero(keep)
    seq_of = np.full(m, -1, dtype=np.int64)
    seq_of[kept[np.argsort(t[kept], kind="stable")]] = np.arange(len(kept), dtype=np.int64)
    sources = np.empty(m, dtype=object)
    sources[:] = rec.sources
    series: dict[str, Series] = {}
    dropped: dict[str, int] = {}
    for name, pos in groups.items():
        kind, values = parts[name]
        good = keep[pos]
        if not good.all():
            dropped[name] = int(len(good) - good.sum())
            pos, values = pos[good], values[good]
        if len(pos) == 0:
            continue
        order = np.argsort(t[pos], kind="stable")
        pos = pos[order]
        series[name] = Series(name, kind, t[pos], values[order], sources[pos], seq_of[pos])
    logstart = None
    if "logstart" in rec.header:
        try:
            logstart = float(rec.header["logstart"])
        except ValueError:
            logstart = math.nan
        if not math.isfinite(logstart):
            warn.add("bad_logstart", detail=repr(rec.header["logstart"][:40]))
            logstart = None
    return Log(p, "alog", series, logstart, len(kept), rec.header, warn.finish(TEXTS),
               dropped, joined)
