"""An ``.alog``'s text cut into entries, header lines and continuation lines.

The rules (MOOS-IvP's, with the deviations) are described in :mod:`bus.logs.alog`; this module
applies them to a whole decoded text at once: one regular-expression pass gives a tuple per
physical line (:data:`bus.logs.alog.layout.LINE`), and list operations do the rest, so that a
100 MB log is cut in a few seconds.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from itertools import compress, repeat
from operator import itemgetter, ne

import numpy as np

from bus.logs.alog.layout import (
    HEADERS,
    LINE,
    SOURCE_WIDTH,
    TIME_WIDTH,
    is_double_text,
    time_laid_out,
)
from bus.logs.types import WarningSet


@dataclass
class Records:
    """The entries of a log in file order, and what else its lines held.

    Attributes
    ----------
    lines : numpy.ndarray, shape (m,), int64
        1-based line number of each entry.
    times : numpy.ndarray, shape (m,), float64
        Time of each entry (s since LOGSTART, as written; may be inf for ``1e999``).
    names, sources : list of str
        Variable name and source (``src``, ``src:aux``) of each entry.
    texts : numpy.ndarray, shape (m,), object
        Value text of each entry's own line: after the source field's padding, without a final
        ``\\r`` and without pLogger's final separator space.
    cont : dict of int to (str, list of (int, str))
        For an entry (by position) followed by continuation lines: its line's value text before
        the final space was taken off, and the continuation lines (line number, text).
    header : dict of str to str
        Header fields (``file``, ``opened``, ``logstart``, ``datatype_marking``).
    complete : bool
        False when the file does not end with a newline (it may have been cut).
    first_stray : (int, str) or None
        Line number and text (shortened) of the first line that belongs to no entry.
    layout : bool
        In most of the first 2000 entries, times shorter than 15 characters (or, when there are
        none, sources) are padded to 15 columns and a space, as pLogger writes them: the file
        is pLogger's, whatever its doubles look like.
    """

    lines: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    names: list[str] = field(default_factory=list)
    sources: list[str] = field(default_factory=list)
    texts: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=object))
    cont: dict[int, tuple[str, list[tuple[int, str]]]] = field(default_factory=dict)
    header: dict[str, str] = field(default_factory=dict)
    complete: bool = True
    first_stray: tuple[int, str] | None = None
    layout: bool = False


_TIME = itemgetter(0)


def _pad(src: str) -> int:
    """Blanks pLogger puts after a source: its field's padding plus the separator."""
    return SOURCE_WIDTH + 1 - len(src) if len(src) < SOURCE_WIDTH else 1


def value_text(src: str, space: str, rest: str, strip: bool = True, crlf: bool = False) -> str:
    """The value of an entry line from its source, the blanks after it and the rest.

    The value starts where the source field's padding ends (a string keeps leading spaces of
    its own); with tabs or fewer blanks than the padding it starts at the first non-blank.
    In a CRLF file one final ``\\r`` goes; with ``strip`` pLogger's final separator space.
    """
    if crlf and rest.endswith("\r"):
        rest = rest[:-1]
    n = len(space)
    if n > 1 and "\t" not in space:
        pad = _pad(src)
        if n > pad:
            rest = space[pad:] + rest
    if strip and rest.endswith(" "):
        return rest[:-1]
    return rest


def _texts(ss: tuple[str, ...], ww: tuple[str, ...], rest: tuple[str, ...], crlf: bool
           ) -> list[str]:
    """:func:`value_text` of every entry, fast for lines in pLogger's layout."""
    if crlf:
        rest = tuple(map(str.removesuffix, rest, repeat("\r")))
    pads = {s: " " * _pad(s) for s in set(ss)}  # the blanks of a line in pLogger's layout
    texts = list(map(str.removesuffix, rest, repeat(" ")))  # pLogger's final space
    for i in compress(range(len(ss)), map(ne, ww, map(pads.__getitem__, ss))):
        texts[i] = value_text(ss[i], ww[i], rest[i])  # not in the layout: the general rule
    return texts


def _header(line: str, header: dict[str, str], seen_entry: bool, lineno: int,
            warn: WarningSet) -> None:
    for key, rx in HEADERS.items():
        m = rx.match(line)
        if m is None:
            continue
        val = m.group(1).strip() if key != "datatype_marking" else "on"
        if key not in header:
            header[key] = val
        elif key == "logstart" and val != header[key] and seen_entry:
            warn.add("second_header", lineno, detail=val)
        return


def split_records(text: str, warn: WarningSet) -> Records:
    """Cut a decoded ``.alog`` into :class:`Records`; oddities go to ``warn``.

    Parameters
    ----------
    text : str
        The whole file (``surrogateescape``-decoded UTF-8).
    warn : WarningSet
        Receives ``stray_line``, ``cut_line``, ``no_newline``, ``second_header``,
        ``entry_like``.
    """
    rows = LINE.findall(text)
    rec = Records()
    rec.complete = text == "" or text.endswith("\n")
    if rows and rec.complete:
        rows.pop()  # the empty piece after the final newline
    crlf = 2 * text.count("\r\n") > len(rows)  # a CRLF file: one \r ends every line
    checked = False
    while True:
        entries = list(compress(range(len(rows)), map(_TIME, rows)))  # a time field: a candidate
        if not entries:
            break
        tt, nn, ss, ww, rest, _ = zip(*compress(rows, map(_TIME, rows)), strict=True)
        try:
            rec.times = np.fromiter(map(float, tt), dtype=np.float64, count=len(tt))
        except ValueError:  # a first field of digits and signs that is no number: no entry
            _not_entries(rows, entries, tt, text)
            continue
        if not checked:  # once: lines that only look like entries in a pLogger file
            checked = True
            # times shorter than their field tell: every pLogger pads them to 15 columns; when
            # all are longer (a LOGSTART centuries off), sources do: pLogger 10 pads them to 15
            sample = [time_laid_out(t) for t in tt[:2000] if len(t.rstrip()) < TIME_WIDTH] or [
                w == " " * _pad(s) for s, w in zip(ss[:2000], ww[:2000], strict=True)
                if len(s) < SOURCE_WIDTH]
            rec.layout = 2 * sum(sample) > len(sample)
            if rec.layout and _entry_like_lines(rows, entries, tt, text, crlf, warn):
                continue
        rec.lines = np.asarray(entries, dtype=np.int64) + 1
        rec.names, rec.sources = list(nn), list(ss)
        rec.texts = np.empty(len(entries), dtype=object)
        rec.texts[:] = _texts(ss, ww, rest, crlf)
        break
    if len(entries) == len(rows):
        _last_line(rec, rows, warn)
        return rec
    last_data, empty = len(rows) - 1, ("", "\r") if crlf else ("",)
    while last_data >= 0 and not rows[last_data][0] and rows[last_data][5] in empty:
        last_data -= 1  # empty lines at the end of the file belong to nothing
    header = rec.header
    others = np.ones(len(rows), dtype=bool)
    others[entries] = False
    for i in np.flatnonzero(others).tolist():
        line = rows[i][5]
        if crlf and line.endswith("\r"):
            line = line[:-1]
        k = bisect.bisect_left(entries, i) - 1  # the entry before this line, if any
        if line.startswith("%%") or (k < 0 and line.startswith("%")):
            _header(line, header, k >= 0, i + 1, warn)
        elif i > last_data:
            continue
        elif i == len(rows) - 1 and not rec.complete:
            warn.add("cut_line", i + 1, detail=short_text(line))
        elif k < 0:
            if line.strip():
                warn.add("stray_line", i + 1, detail=short_text(line))
                rec.first_stray = rec.first_stray or (i + 1, short_text(line))
        else:
            slot = rec.cont.get(k)
            if slot is None:
                r = rows[entries[k]]
                slot = rec.cont[k] = (value_text(r[2], r[3], r[4], False, crlf), [])
            slot[1].append((i + 1, line))
    _last_line(rec, rows, warn)
    return rec


def _not_entries(rows: list[tuple], entries: list[int], tt: tuple[str, ...], text: str
                 ) -> None:
    """Make the lines whose time field does not read as a number other lines (in place)."""
    lines = text.split("\n")
    for i, tok in zip(entries, tt, strict=True):
        try:
            float(tok)
        except ValueError:
            rows[i] = ("", "", "", "", "", lines[i])


def _entry_like_lines(rows: list[tuple], entries: list[int], tt: tuple[str, ...], text: str,
                      crlf: bool, warn: WarningSet) -> bool:
    """In a file in pLogger's layout, make the candidate entries whose time field is not laid
    out like pLogger's, and that follow a string entry (or its continuation lines), other lines
    of that value (in place). True when any was."""
    lengths = np.fromiter(map(len, tt), dtype=np.int64, count=len(tt))
    odd = np.flatnonzero(lengths != TIME_WIDTH + 1).tolist()  # the usual field: 15 + a space
    suspects = [k for k in odd if not time_laid_out(tt[k])]
    if not suspects:
        return False
    comments = [i for i, r in enumerate(rows) if not r[0] and r[5].startswith("%%")]
    lines: list[str] | None = None
    done: dict[int, int] = {}  # a suspect made a continuation line -> the entry it continues
    for k in suspects:
        i, j = entries[k], done.get(k - 1, k - 1)
        if j < 0:
            continue
        prev = entries[j]
        if bisect.bisect_left(comments, prev) != bisect.bisect_left(comments, i):
            continue  # a header or comment line between: a new start
        r = rows[prev]
        value = value_text(r[2], r[3], r[4], True, crlf)
        if value.startswith("D:") or is_double_text(value[2:] if value[:2] == "S:" else value):
            continue  # after a number: no multi-line value to continue
        lines = text.split("\n") if lines is None else lines
        rows[i] = ("", "", "", "", "", lines[i])
        done[k] = j
        warn.add("entry_like", i + 1, detail=short_text(lines[i]))
    return bool(done)


def _last_line(rec: Records, rows: list[tuple], warn: WarningSet) -> None:
    if not rec.complete and rows and rows[-1][0]:
        warn.add("no_newline", len(rows))


def short_text(text: str, n: int = 40) -> str:
    return repr(text if len(text) <= n else text[: n - 3] + "...")
