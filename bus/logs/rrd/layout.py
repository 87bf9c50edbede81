"""How bus variables sit in an ``.rrd``: entity paths, the ``sim_time`` timeline, the footer.

Described in :mod:`bus.logs.rrd`.
"""

from __future__ import annotations

import os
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
ROW_ID = "rerun.controls.RowId"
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


