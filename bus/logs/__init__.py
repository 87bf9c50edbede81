"""Logs of a run, whatever their file format: :func:`load_log` over ``.alog`` and ``.rrd``.

A :class:`Log` holds one :class:`Series` per variable: the times (s since the log's start,
sorted, ties kept in file order), the values (``float64`` for numeric variables, ``str`` for
strings, ``bytes`` for binary data) and the source of each sample (the posting app, written
``src:aux`` when the logger recorded an aux source). Nothing here knows about vehicles; tools in
:mod:`apps` load logs through this module and hand plain arrays to :mod:`vehicle`.

This module does not import :mod:`rerun`: reading an ``.alog`` stays fast (rerun costs ≈0.75 s
to import), and :mod:`bus.logs.rrd` is imported only when an ``.rrd`` is read.

- :mod:`bus.logs.types`: :class:`Log`, :class:`Series`, :class:`Message`, :class:`LogError`;
- :mod:`bus.logs.alog`: pLogger's ``.alog`` — layout, reader, the logger's writer;
- :mod:`bus.logs.rrd`: Rerun ``.rrd`` — entity layout, writer, reader.
"""

from __future__ import annotations

from pathlib import Path

from bus.logs.types import Log, LogError, reading

__all__ = ["Log", "LogError", "load_log", "sniff_format"]

#: First bytes of an ``.rrd`` file (Rerun's stream header).
RRD_MAGIC = b"RRF2"


def sniff_format(path: Path) -> str:
    """``"rrd"`` if the file starts with Rerun's magic bytes, else ``"alog"``.

    Raises
    ------
    LogError
        When the file cannot be opened.
    """
    with reading(path), open(path, "rb") as f:
        head = f.read(4)
    return "rrd" if head == RRD_MAGIC else "alog"


def load_log(path: str | Path) -> Log:
    """Load an ``.alog`` (MOOS pLogger) or ``.rrd`` (Rerun) file.

    The format is told by the file's first bytes, not its name.

    Parameters
    ----------
    path : str or Path
        The log file.

    Returns
    -------
    Log
        Per variable: times (s since the log's start), values and sources.

    Raises
    ------
    LogError
        Missing, unreadable or malformed file (the message gives file and line).
    """
    p = Path(path)
    if sniff_format(p) == "rrd":
        from bus.logs.rrd.read import read_rrd

        return read_rrd(p)
    from bus.logs.alog.read import read_alog

    return read_alog(p)
