"""How bus variables sit in an ``.rrd``: entity paths, the ``sim_time`` timeline, the footer.

Described in :mod:`bus.logs.rrd`.
"""

from __future__ import annotations

import codecs
import os
import re
import shutil
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import rerun as rr

#: First part of every variable's entity path.
VARS = "vars"
#: The main timeline.
TIMELINE = "sim_time"
SCALARS = "Scalars:scalars"
TEXT = "TextLog:text"
SOURCE = "source"
SEQ = "seq"
#: Exact time (s since the log's start, float64) of rows the ns timeline cannot hold exactly.
TIME_S = "time_s"
#: True on rows whose text was escaped (it held bytes that are not UTF-8).
ESCAPED = "escaped"
#: The bytes of a binary value (null where the payload was lost).
PAYLOAD = "payload"
#: Static entity with properties of the whole recording: ``time_offset_s``, ``logstart``.
PROPS = f"/{VARS}"
TIME_OFFSET = "time_offset_s"
LOGSTART = "logstart"
ROW_ID = "rerun.controls.RowId"
#: Largest |time| (ns) put on the timeline; beyond it rows sit at the edge, exact in ``time_s``.
LIMIT_NS = 2**62
#: The last 12 bytes of an ``.rrd`` with a footer start with this (Rerun 0.41 file format).
FOOTER_MAGIC = b"RRF2FOOT"


def escape(text: str) -> str:
    """``text`` as valid UTF-8: bytes that were not UTF-8 (``surrogateescape``) as ``\\xNN``,
    a backslash doubled. :func:`unescape` gives the text back exactly."""
    raw = text.replace("\\", "\\\\").encode("utf-8", "surrogateescape")
    return raw.decode("utf-8", "backslashreplace")


def unescape(text: str) -> str:
    """Inverse of :func:`escape`."""
    if "\\" not in text:
        return text
    return codecs.escape_decode(text.encode("utf-8"))[0].decode("utf-8", "surrogateescape")


def needs_escape(text: str) -> bool:
    """True when ``text`` cannot be encoded as UTF-8 (it holds ``surrogateescape`` bytes)."""
    if text.isascii():
        return False
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return True
    return False


def escape_token(text: str) -> str:
    """A name or source as stored: :func:`escape` when it holds a backslash or non-UTF-8 bytes
    (always undone by :func:`unescape_token`), else itself."""
    return escape(text) if "\\" in text or needs_escape(text) else text


def unescape_token(text: str) -> str:
    """Inverse of :func:`escape_token`."""
    return unescape(text)


def entity_path(name: str) -> str:
    """Entity path of a variable: ``/vars/NAV_DEPTH`` (any name, see :func:`escape_token`)."""
    return f"/{VARS}/{rr.escape_entity_path_part(escape_token(name))}"


_PATH_ESCAPE = re.compile(r"\\(?:u\{([0-9A-Fa-f]+)\}|(.))", re.DOTALL)
_PATH_CHARS = {"n": "\n", "t": "\t", "r": "\r", "0": "\0"}


def variable_name(path: str) -> str | None:
    """Inverse of :func:`entity_path`; None for an entity outside ``/vars``."""
    prefix = f"/{VARS}/"
    if not path.startswith(prefix):
        return None
    part = path[len(prefix):]
    if re.search(r"(?<!\\)(?:\\\\)*/", part):
        return None  # a deeper entity, not a variable
    part = _PATH_ESCAPE.sub(
        lambda m: chr(int(m.group(1), 16)) if m.group(1) else _PATH_CHARS.get(m.group(2),
                                                                              m.group(2)), part)
    return unescape_token(part) or None


def to_nanos(times: Iterable[float] | np.ndarray, offset_s: float = 0.0) -> np.ndarray:
    """Seconds to int64 nanoseconds after ``offset_s``, rounded (not truncated: 0.3 s →
    300000000 ns) and held within ±:data:`LIMIT_NS` (NaN → 0).

    Parameters
    ----------
    times : array_like, shape (n,)
        Seconds.
    offset_s : float
        Subtracted first (a recording's ``time_offset_s``).

    Returns
    -------
    numpy.ndarray, shape (n,), int64
    """
    t = np.asarray(times, dtype=np.float64)
    if offset_s:
        t = t - offset_s
    if len(t) and not (np.abs(t).max() < LIMIT_NS / 1e9):
        t = np.nan_to_num(np.clip(t, -LIMIT_NS / 1e9, LIMIT_NS / 1e9), nan=0.0)
    return np.round(t * 1e9).astype(np.int64)


def inexact(times: np.ndarray, ns: np.ndarray, offset_s: float = 0.0) -> bool:
    """True when ``ns`` (from :func:`to_nanos`) does not give ``times`` back to the last bit."""
    return bool(len(times)) and not np.array_equal(ns / 1e9 + offset_s, times)


def time_offset(times: np.ndarray) -> float:
    """Offset (s) for a recording whose times lie beyond the ns timeline (±146 years): the
    median, in whole seconds; 0 when every time fits."""
    t = np.asarray(times, dtype=np.float64)
    t = t[np.isfinite(t)]
    if len(t) == 0 or np.abs(t).max() < LIMIT_NS / 2e9:
        return 0.0
    return float(np.round(np.median(t)))


def time_column(times: Iterable[float] | np.ndarray, timeline: str = TIMELINE,
                offset_s: float = 0.0) -> rr.TimeColumn:
    """A ``sim_time`` duration column for :func:`rerun.send_columns` (seconds in, rounded ns,
    after ``offset_s``)."""
    return rr.TimeColumn(timeline, duration=to_nanos(times, offset_s).astype("timedelta64[ns]"))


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


