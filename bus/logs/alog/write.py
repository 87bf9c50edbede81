"""Writing ``.alog`` files: whole lines straight to the kernel, binary values to a ``.blog``.

The layout is described in :mod:`bus.logs.alog`.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

from bus.logs.alog.layout import (
    DOUBLE_DECIMALS,
    DOUBLE_WIDTH,
    TIME_DECIMALS,
    TIME_WIDTH,
    format_fields,
    format_header,
    format_value,
)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


class AlogWriter:
    """Write an ``.alog`` one whole line at a time (usable by a logger process).

    The file is opened once; each :meth:`write` formats the complete line and hands it to the
    kernel in one ``os.write`` (no user-space buffer), so a process killed at any point leaves an
    ``.alog`` of whole lines holding everything written before.

    Parameters
    ----------
    path : str or Path
        The ``.alog`` to create (truncated if it exists).
    logstart : float, optional
        Unix time (s) of time zero for the header (default: now). Times given to :meth:`write`
        are seconds since this instant (for a simulation: sim time).
    opened : str, optional
        ``FILE OPENED ON`` text (default: ``time.ctime()``).
    log_file : str, optional
        ``LOG FILE`` text (default: ``path`` as given).
    time_decimals, double_decimals : int
        Decimals of times (3) and doubles (5), as pLogger's defaults (``DoublePrecision``).
    mark_datatype : bool
        pLogger's ``MarkDataType``: ``D:``/``S:`` before each value.
    fsync : bool
        Also ``fsync`` after every line (survives an OS crash, not only a killed process; slow).
    """

    def __init__(
        self,
        path: str | Path,
        *,
        logstart: float | None = None,
        opened: str | None = None,
        log_file: str | None = None,
        time_decimals: int = TIME_DECIMALS,
        double_decimals: int = DOUBLE_DECIMALS,
        mark_datatype: bool = False,
        fsync: bool = False,
    ) -> None:
        self.path = Path(path)
        self.blog_path = self.path.with_suffix(".blog")
        self.logstart = time.time() if logstart is None else float(logstart)
        self.time_decimals = int(time_decimals)
        self.double_decimals = int(double_decimals)
        self.mark_datatype = bool(mark_datatype)
        self.fsync = bool(fsync)
        self.lines = 0
        #: (name, src, aux) -> the printf format of a double's line after its time field (its
        #: checked, padded name and source fields and the value's format); (name, src, aux,
        #: str) -> that of a text line (:meth:`_line_format`).
        self._lines: dict[tuple, str] = {}
        self._time_format = f"%-{TIME_WIDTH}.{self.time_decimals}f"
        self._blog_fd: int | None = None
        self._blog_pos = 0
        self._fd: int | None = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        header = format_header(
            str(path) if log_file is None else log_file,
            self.logstart,
            opened,
            mark_datatype=self.mark_datatype,
        )
        self._emit(header)

    def _emit(self, text: str) -> None:
        if self._fd is None:
            raise ValueError(f"{self.path}: alog writer is closed")
        _write_all(self._fd, text.encode("utf-8", "surrogateescape"))
        if self.fsync:
            os.fsync(self._fd)

    def write(
        self,
        name: str,
        t: float,
        value: float | int | str | bytes,
        src: str,
        aux: str | None = None,
    ) -> None:
        """Write one message as one line.

        Parameters
        ----------
        name : str
            Variable name (no spaces).
        t : float
            Seconds since LOGSTART.
        value : float, int, bool, str or bytes
            Numbers are written as doubles, ``str`` as text, ``bytes`` to the ``.blog``.
        src : str
            Source app (no spaces).
        aux : str, optional
            Aux source, written ``src:aux``.
        """
        fields = format_fields(t, name, src, aux, time_decimals=self.time_decimals)
        if isinstance(value, (bytes, bytearray, memoryview)):
            line = fields + self._write_binary(fields, bytes(value)) + "\n"
        else:
            line = (
                fields
                + format_value(
                    value, double_decimals=self.double_decimals, mark_datatype=self.mark_datatype
                )
                + "\n"
            )
        self._emit(line)
        self.lines += 1

    def write_many(self, items) -> None:
        """Write several messages ``(name, t, value, src, aux)`` with one ``os.write``.

        Every line is whole: a process killed during the call leaves the file ending at a line
        boundary (the kernel takes the whole buffer or, for a pipe or full disk, a prefix that
        :func:`_write_all` completes).

        The lines are formatted by one ``%`` over the joined formats of all of them: a double's
        or a text's line format (its checked, padded name and source fields) is cached per
        (name, source, aux), and each time's field is formatted once per call (a tick's posts
        share their time); other lines go in as text. The same text as :meth:`write` of each.
        """
        fmts: list[str] = []
        args: list = []
        fmt, arg = fmts.append, args.append
        lines, times = self._lines, {}
        plain, isfinite = not self.mark_datatype, math.isfinite
        for name, t, value, src, aux in items:
            if plain and type(t) is float and isfinite(t):
                if type(value) is float:  # the common line: a double
                    line = lines.get((name, src, aux))
                    if line is None:
                        line = self._line_format(name, src, aux, float)
                elif type(value) is str:
                    line = lines.get((name, src, aux, str))
                    if line is None:
                        line = self._line_format(name, src, aux, str)
                    if "\n" in value or "\r" in value:
                        value = value.replace("\r\n", " ").replace("\n", " ").replace("\r", " ")
                else:
                    line = None
                if line is not None:
                    tf = times.get(t)
                    if tf is None:  # printf's text, as f"{t:<W.df}" (3x faster)
                        tf = times[t] = self._time_format % t
                    fmt(line)
                    arg(tf)
                    arg(value)
                    continue
            fields = format_fields(t, name, src, aux, time_decimals=self.time_decimals)
            if isinstance(value, (bytes, bytearray, memoryview)):
                text = fields + self._write_binary(fields, bytes(value)) + "\n"
            else:
                text = fields + format_value(value, double_decimals=self.double_decimals,
                                             mark_datatype=self.mark_datatype) + "\n"
            fmt(text.replace("%", "%%"))
        if fmts:
            self._emit("".join(fmts) % tuple(args))
            self.lines += len(fmts)

    def _line_format(self, name: str, src: str, aux: str | None, kind: type) -> str:
        """The printf format of a line after its time field (``%s``): the name and source
        fields, checked (:func:`format_fields`) and padded, and the value's format; cached
        (up to 100,000 of them)."""
        mid = format_fields(0.0, name, src, aux)[TIME_WIDTH:].replace("%", "%%")
        line = f"%s{mid}%-{DOUBLE_WIDTH}.{self.double_decimals}f \n" if kind is float \
            else f"%s{mid}%s \n"
        if len(self._lines) < 100_000:
            self._lines[(name, src, aux) if kind is float else (name, src, aux, str)] = line
        return line

    def _write_binary(self, fields: str, payload: bytes) -> str:
        if self._blog_fd is None:
            self._blog_fd = os.open(self.blog_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            self._blog_pos = 0
        prefix = fields.encode("utf-8", "surrogateescape")
        _write_all(self._blog_fd, prefix)
        offset = self._blog_pos + len(prefix)
        _write_all(self._blog_fd, payload + b"\n")
        self._blog_pos = offset + len(payload) + 1
        return (
            f"<MOOS_BINARY>File={self.blog_path.name},Offset={offset},"
            f"Bytes={len(payload)}</MOOS_BINARY>"
        )

    def close(self) -> None:
        """Close the files (safe to call twice, e.g. from a signal handler and ``finally``)."""
        for attr in ("_fd", "_blog_fd"):
            fd = getattr(self, attr)
            if fd is not None:
                setattr(self, attr, None)
                os.close(fd)

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._fd is None

    def __enter__(self) -> AlogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
