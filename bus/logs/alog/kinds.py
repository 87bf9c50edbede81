"""The kind of each variable of an ``.alog`` and its values (docs/logs.md, "The .alog format").

An unmarked ``.alog`` records no types. A value is a double when it has pLogger's padded double
layout (:func:`bus.logs.alog.layout.is_double_text`) in a file whose writer pads doubles
(:func:`pads_doubles`; elsewhere every number is text, as app strings like ``040821`` are), a
binary value when it is a ``.blog`` reference, else a string; with ``%% DATATYPE MARKING ON``
the ``D:``/``S:`` prefix says. A variable takes the kind of a strict majority of its values (a
tie stays ``"string"``, which loses nothing); in a double or binary variable, the few values of
another kind (a garbage or cut value behind a valid time and name) are dropped, each counted in
a ``bad_value`` warning naming its line, and the variable keeps its kind. Continuation lines
are joined to the value of a string entry (with ``"\\n"``, as the value was posted); after a
number they belong to no value.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bus.logs.alog.layout import ALL_DOUBLES, BINARY_REF, DOUBLE, DOUBLE_LINES, is_double_text
from bus.logs.alog.records import Records, short_text
from bus.logs.types import WarningSet

#: First characters of a double's text (a number, nan, inf).
_NUMBER_START = frozenset("+-.0123456789nNiI")


def _strip_mark(v: str) -> str:
    return v[2:] if v[:2] in ("D:", "S:") else v


def pads_doubles(rec: Records) -> bool:
    """True when the file's writer pads doubles like pLogger: its lines have pLogger's column
    layout, or some value is a number left-aligned in 12 columns with blanks after it. Numbers
    of 12 characters or more are written unpadded by pLogger too (every double, with
    ``DoublePrecision`` 10), so they count as doubles only in such a file."""
    return rec.layout or any(v[-1:] == " " and is_double_text(v) for v in rec.texts)


def _classes(vs: list[str], marked: bool, padded: bool) -> tuple[str, list[str] | None]:
    """The kind of a variable's values and, when some differ from it, each value's class
    (``"d"``, ``"b"`` or ``"s"``); ``None`` when all values are of the kind."""
    n = len(vs)
    if not marked:
        joined = "\n".join(vs)
        if padded and ALL_DOUBLES.fullmatch(joined) is not None:
            return "double", None
        starts = sum(v[:1] in _NUMBER_START for v in vs) if padded else 0  # cheap bound
        nd = len(DOUBLE_LINES.findall(joined)) if 2 * starts > n else 0
        nb = ("\n" + joined).count("\n<MOOS_BINARY>")
        if 2 * nd <= n and 2 * nb <= n:
            return "string", None  # strings keep every value, whatever it looks like
    out = []
    for v in vs:
        if marked and v[:2] == "D:":
            out.append("d" if DOUBLE.match(v[2:].strip(" ")) else "s")
        elif marked and v[:2] == "S:":
            out.append("s")
        elif padded and is_double_text(v):
            out.append("d")
        elif v.startswith("<MOOS_BINARY>") and BINARY_REF.match(v):
            out.append("b")
        else:
            out.append("s")
    nd, nb = out.count("d"), out.count("b")
    kind = "double" if 2 * nd > n else "binary" if 2 * nb > n else "string"
    want = kind[0] if kind != "string" else None
    if want is None or (nd if want == "d" else nb) == n:
        return kind, None
    return kind, out


def classify(
    rec: Records, pos: np.ndarray, marked: bool, padded: bool, warn: WarningSet, alog: Path,
    resolve_binary: bool, blogs: dict[Path, bytes | None],
) -> tuple[str, np.ndarray, np.ndarray, int]:
    """Decide one variable's kind and convert its values.

    Parameters
    ----------
    rec : Records
        The log's entries.
    pos : numpy.ndarray, shape (k,), int
        Positions of this variable's entries in ``rec``, in file order.
    marked : bool
        ``%% DATATYPE MARKING ON``.
    padded : bool
        The file's writer pads doubles (:func:`pads_doubles`).
    warn : WarningSet
        Receives ``bad_value``, ``stray_line``, ``continuation``, ``blog_*``.
    alog, resolve_binary, blogs
        The file (for ``.blog`` paths), whether to read payloads, and ``.blog`` files read so far.

    Returns
    -------
    kind : str
    values : numpy.ndarray, shape (k,)
        ``float64``, or ``object`` (str, or bytes/None for binary); junk where ``keep`` is False.
    keep : numpy.ndarray, shape (k,), bool
        False for a value dropped from the variable (a ``bad_value`` warning names its line).
    joined : int
        Continuation lines joined to this variable's values.
    """
    lines, name = rec.lines, rec.names[int(pos[0])]
    plist = pos.tolist()
    vs = rec.texts[pos].tolist()
    kind, cls = _classes(vs, marked, padded)
    keep = np.ones(len(vs), dtype=bool)
    if cls is not None:
        for j, c in enumerate(cls):
            if c != kind[0]:
                keep[j] = False
                warn.add("bad_value", int(lines[plist[j]]), name, short_text(vs[j]))
    if marked:
        vs = [_strip_mark(v) for v in vs]
    conts = [(j, i) for j, i in enumerate(plist) if i in rec.cont] if rec.cont else []
    if kind != "string":
        for _, i in conts:  # after a number or binary reference: no value of theirs
            for line, text in rec.cont[i][1]:
                if text.strip():
                    warn.add("stray_line", line, detail=short_text(text))
    if kind == "double":
        good = vs if cls is None else [v if k else "nan" for v, k in zip(vs, keep, strict=True)]
        return kind, np.fromiter(map(float, good), dtype=np.float64, count=len(vs)), keep, 0
    values = np.empty(len(vs), dtype=object)
    if kind == "binary":
        values[:] = [_payload(alog, v, resolve_binary, warn, blogs, int(lines[i])) if k else None
                     for i, v, k in zip(plist, vs, keep, strict=True)]
        return kind, values, keep, 0
    values[:] = vs
    joined = 0
    for j, i in conts:
        first, more = rec.cont[i]
        v = "\n".join([_strip_mark(first) if marked else first, *(t for _, t in more)])
        values[j] = v[:-1] if v.endswith(" ") else v
        joined += len(more)
        warn.add("continuation", int(lines[i]), name, count=len(more))
    return kind, values, keep, joined


def _payload(alog: Path, ref: str, resolve: bool, warn: WarningSet,
             blogs: dict[Path, bytes | None], line: int) -> bytes | None:
    if not resolve:
        return None
    m = BINARY_REF.match(ref)
    assert m is not None
    blog = alog.parent / m.group(1)
    if blog not in blogs:
        try:
            blogs[blog] = blog.read_bytes()
        except (OSError, ValueError):
            blogs[blog] = None
    data = blogs[blog]
    if data is None:
        warn.add("blog_missing", line, detail=blog.name)
        return None
    off, n = int(m.group(2)), int(m.group(3))
    if off + n > len(data):
        warn.add("blogshort_text", line, detail=f"{blog.name} ({off}+{n} > {len(data)} bytes)")
        return None
    return data[off: off + n]
