"""MOOS ``.alog`` files: a reader that copes with real pLogger output and a writer of its layout.

The layout, as pLogger writes it (MOOS ``Essentials/pLogger/MOOSLogger.cpp``, ``DoBanner`` and
``DoAsyncLog``) and as the real log in ``shared/data/alog/`` shows it::

    %%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%     (59 '%')
    %% LOG FILE:       ./LOG_X/LOG_X.alog
    %% FILE OPENED ON  Wed Aug  4 15:07:56 2021                    (C ctime, local time)
    %% LOGSTART               1628104076.48                         (%20.12g, right-aligned)
    %%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%
    0.659           LOGGER_DIRECTORY     pLogger         ./LOG_X␠
    0.868           PNODEREPORTER_PID    pNodeReporter   1634.00000␠␠␠
    0.868           NODE_REPORT_LOCAL_FIRST pNodeReporter   NAME=pearl,TYPE=ship,…␠

Each field is written left-aligned to its width *and then one space*, and a field longer than
its width is written whole (C++ ``setw`` never truncates), so long names push the rest of the
line right by their excess (``NODE_REPORT_LOCAL_FIRST`` above):

- time since LOGSTART: fixed, 3 decimals, width 15, then ``' '``;
- variable name: width 20, then ``' '``;
- source: width 15 (``src:aux`` when aux logging is on), then ``' '``;
- value: a double is fixed with 5 decimals, left-aligned in width 12 (``1634.00000␠␠``); a
  string is written as is; then a final ``' '`` (every pLogger line ends with a space).

Binary values go, as in pLogger, to a ``.blog`` beside the ``.alog``: the line's time, name and
source fields, then the raw bytes, then a newline; the ``.alog`` line holds the reference
``<MOOS_BINARY>File=NAME.blog,Offset=N,Bytes=M</MOOS_BINARY>`` (offset of the first payload
byte). With ``mark_datatype`` a ``%% DATATYPE MARKING ON`` header line is written and values get
pLogger's ``D:``/``S:`` prefixes.

Reading: ``%%`` lines anywhere are header/comment lines; data lines are sorted stably by time;
a variable is a double when every one of its values has pLogger's double layout (a fixed-point
number left-aligned in 12 columns, see :func:`is_double_text`); an unmarked ``.alog`` records no
types, and app strings that look like numbers (``040821``, ``9001``) are not padded, so they stay
strings (a string written padded exactly like a double would read back as a double). Strings
keep their exact text (leading spaces, commas, ``=`` …): the value starts where the source
field's padding ends and loses only the final separator space.

Writing is one ``os.write`` of one whole line per message on an unbuffered file descriptor, so a
logger killed at any moment leaves only whole lines, and nothing it wrote before is lost. Newlines
inside a string value are written as spaces (a line is a message).
"""

from __future__ import annotations

import gzip
import math
import os
import re
import time
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from bus.logs import Log, LogError, Message, series_from_lists

TIME_WIDTH = 15
NAME_WIDTH = 20
SOURCE_WIDTH = 15
DOUBLE_WIDTH = 12
TIME_DECIMALS = 3
DOUBLE_DECIMALS = 5
BANNER = "%" * 59

_FIELDS = re.compile(r"([^ \t]+)[ \t]+([^ \t]+)[ \t]+([^ \t]+)")
_DOUBLE = re.compile(r"[-+]?(?:\d+(?:\.\d*)?|nan|inf)\Z", re.IGNORECASE)
_BINARY = re.compile(r"<MOOS_BINARY>File=(.*),Offset=(\d+),Bytes=(\d+)</MOOS_BINARY>\Z")
_HEADER_FILE = "%% LOG FILE:"
_HEADER_OPENED = "%% FILE OPENED ON"
_HEADER_LOGSTART = "%% LOGSTART"
_HEADER_MARKING = "%% DATATYPE MARKING ON"


def is_double_text(text: str) -> bool:
    """True when ``text`` is a double as pLogger writes one: a fixed-point number (or ``nan``,
    ``inf``) left-aligned in a field of 12 (``"1.50000     "``, ``"190758.00000"``).

    Strings that merely look like numbers (``"040821"``, ``"9001"``, ``"1.5"``) are not padded
    and stay strings: this is how the reader tells doubles from strings in an unmarked file.
    """
    num = text.rstrip(" ")
    return len(text) == max(DOUBLE_WIDTH, len(num)) and _DOUBLE.match(num) is not None


#: Tokens (names, sources) already checked: a log repeats a few dozen of them.
_GOOD_TOKENS: set[str] = set()


def _check_token(what: str, text: str) -> str:
    if type(text) is str and text in _GOOD_TOKENS:
        return text
    if not isinstance(text, str) or not text or any(c.isspace() for c in text):
        raise ValueError(f"alog {what} must be a non-empty string without spaces, got {text!r}")
    if len(_GOOD_TOKENS) < 100_000:
        _GOOD_TOKENS.add(text)
    return text


def format_header(
    log_file: str,
    logstart: float,
    opened: str | None = None,
    *,
    mark_datatype: bool = False,
) -> str:
    """pLogger's banner.

    Parameters
    ----------
    log_file : str
        Text after ``%% LOG FILE:`` (pLogger writes the path it opened).
    logstart : float
        Unix time (s) of time zero; written ``%20.12g`` like pLogger (10 ms at today's epoch).
    opened : str, optional
        Text after ``%% FILE OPENED ON`` (default: ``time.ctime()`` now, as MOOSGetDate).
    mark_datatype : bool
        Add the ``%% DATATYPE MARKING ON`` line.

    Returns
    -------
    str
        The header lines, each ending in a newline.
    """
    if opened is None:
        opened = time.ctime()
    lines = [
        BANNER,
        f"{_HEADER_FILE}       {log_file}",
        f"{_HEADER_OPENED}  {opened}",
        f"{_HEADER_LOGSTART}        {logstart:>20.12g}",
    ]
    if mark_datatype:
        lines.append(_HEADER_MARKING)
    lines.append(BANNER)
    return "\n".join(lines) + "\n"


def format_fields(
    t: float, name: str, src: str, aux: str | None = None, *, time_decimals: int = TIME_DECIMALS
) -> str:
    """The time, name and source fields of a line, each padded and followed by one space.

    Parameters
    ----------
    t : float
        Seconds since LOGSTART (finite).
    name, src : str
        Variable name and source app (no spaces).
    aux : str, optional
        Aux source; written ``src:aux`` when not empty.
    time_decimals : int
        Decimals of the time (pLogger: 3).
    """
    t = float(t)
    if not math.isfinite(t):
        raise ValueError(f"alog time must be finite, got {t!r}")
    _check_token("variable name", name)
    _check_token("source", src)
    if aux:
        src = f"{src}:{_check_token('aux source', aux)}"
    return f"{t:<{TIME_WIDTH}.{time_decimals}f} {name:<{NAME_WIDTH}} {src:<{SOURCE_WIDTH}} "


def format_value(
    value: float | int | str, *, double_decimals: int = DOUBLE_DECIMALS, mark_datatype: bool = False
) -> str:
    """A double or string value as pLogger writes it, with the final separator space."""
    if isinstance(value, str):
        text = value.replace("\r\n", " ").replace("\n", " ").replace("\r", " ")
        return f"S:{text} " if mark_datatype else f"{text} "
    if isinstance(value, (bool, int, float, np.integer, np.floating)):
        text = f"{float(value):<{DOUBLE_WIDTH}.{double_decimals}f}"
        return f"D:{text} " if mark_datatype else f"{text} "
    raise TypeError(f"alog value must be a number, str or bytes, got {type(value).__name__}")


def format_line(
    t: float,
    name: str,
    value: float | int | str,
    src: str,
    aux: str | None = None,
    *,
    time_decimals: int = TIME_DECIMALS,
    double_decimals: int = DOUBLE_DECIMALS,
    mark_datatype: bool = False,
) -> str:
    """One data line of an ``.alog`` (with its newline) for a double or string message."""
    return (
        format_fields(t, name, src, aux, time_decimals=time_decimals)
        + format_value(value, double_decimals=double_decimals, mark_datatype=mark_datatype)
        + "\n"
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
        #: (name, src, aux) -> the checked, padded name and source fields of a line.
        self._mids: dict[tuple, str] = {}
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
        """
        parts = []
        mids = self._mids
        td, dd = self.time_decimals, self.double_decimals
        for name, t, value, src, aux in items:
            if type(value) is float and type(t) is float and not self.mark_datatype \
                    and math.isfinite(t):  # the common line: a double
                mid = mids.get((name, src, aux))
                if mid is None:
                    mid = format_fields(0.0, name, src, aux)[TIME_WIDTH + 1:]
                    if len(mids) < 100_000:
                        mids[(name, src, aux)] = mid
                parts.append(f"{t:<{TIME_WIDTH}.{td}f} {mid}{value:<{DOUBLE_WIDTH}.{dd}f} \n")
                continue
            fields = format_fields(t, name, src, aux, time_decimals=td)
            if isinstance(value, (bytes, bytearray, memoryview)):
                parts.append(fields + self._write_binary(fields, bytes(value)) + "\n")
            else:
                parts.append(fields + format_value(value, double_decimals=self.double_decimals,
                                                   mark_datatype=self.mark_datatype) + "\n")
        if parts:
            self._emit("".join(parts))
            self.lines += len(parts)

    def write_message(self, msg: Message) -> None:
        """Write a :class:`bus.logs.Message` (its ``source`` may already be ``src:aux``)."""
        self.write(msg.name, msg.t, msg.value, msg.source)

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


def write_alog(
    path: str | Path,
    messages: Log | Iterable[Message],
    *,
    logstart: float | None = None,
    opened: str | None = None,
    log_file: str | None = None,
    **kwargs: object,
) -> int:
    """Write messages (or a whole :class:`Log`, in time order) to a new ``.alog``.

    Header fields default to the log's own header when ``messages`` is a :class:`Log`.
    Extra keyword arguments go to :class:`AlogWriter`. Returns the number of lines written.
    """
    if isinstance(messages, Log):
        log = messages
        if logstart is None and log.logstart is not None:
            logstart = log.logstart
        opened = log.header.get("opened") if opened is None else opened
        log_file = log.header.get("file") if log_file is None else log_file
        messages = log.messages()
    with AlogWriter(path, logstart=logstart, opened=opened, log_file=log_file, **kwargs) as w:
        for m in messages:
            w.write_message(m)
        return w.lines


def _parse_header(line: str, header: dict[str, str]) -> None:
    for key, label in (("file", _HEADER_FILE), ("opened", _HEADER_OPENED)):
        if line.startswith(label):
            header[key] = line[len(label) :].strip()
            return
    if line.startswith(_HEADER_LOGSTART):
        header["logstart"] = line[len(_HEADER_LOGSTART) :].strip()
    elif line.startswith(_HEADER_MARKING):
        header["datatype_marking"] = "on"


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
        Every data line, grouped per variable and sorted stably by time.

    Raises
    ------
    LogError
        Missing or unreadable file, binary garbage, or a line that is neither a ``%%`` header
        line nor ``TIME NAME SOURCE [VALUE]`` with a finite number as TIME (file and line given).
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise LogError(p, "no such file") from None
    except IsADirectoryError:
        raise LogError(p, "is a directory, not a log file") from None
    except OSError as exc:
        raise LogError(p, f"cannot read: {exc.strerror or exc}") from None
    if raw[:2] == b"\x1f\x8b":  # pLogger's CompressAlogs writes .alog.gz
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError) as exc:
            raise LogError(p, f"bad gzip data: {exc}") from None
    if b"\x00" in raw[:65536]:
        raise LogError(p, "binary data, not a text .alog")
    text = raw.decode("utf-8", "surrogateescape")
    lines = text.split("\n")
    complete = True
    if lines and lines[-1] == "":
        lines.pop()
    elif lines:
        complete = False
    header: dict[str, str] = {}
    warnings: list[str] = []
    names: list[str] = []
    times: list[float] = []
    texts: list[str] = []
    sources: list[str] = []
    numeric: dict[str, bool] = {}
    marked = False
    last = len(lines)
    for lineno, line in enumerate(lines, 1):
        if line.endswith("\r"):
            line = line[:-1]
        if line.startswith("%%"):
            _parse_header(line, header)
            marked = marked or "datatype_marking" in header
            continue
        if not line.strip():
            continue
        m = _FIELDS.match(line)
        t = math.nan
        if m is not None:
            try:
                t = float(m.group(1))
            except ValueError:
                t = math.nan
        if m is None or not math.isfinite(t):
            if lineno == last and not complete:
                warnings.append(f"{p}:{lineno}: cut last line ignored")
                break
            got = line if len(line) <= 60 else line[:57] + "..."
            raise LogError(p, f"not an alog line (want TIME NAME SOURCE VALUE): {got!r}", lineno)
        name, src = m.group(2), m.group(3)
        rest = line[m.end() :]
        pad = max(SOURCE_WIDTH - len(src), 0) + 1
        value = rest[pad:] if rest[:pad] == " " * pad else rest.lstrip(" \t")
        if value.endswith(" "):
            value = value[:-1]
        if marked and value[:2] in ("D:", "S:"):
            numeric[name] = numeric.get(name, True) and value[0] == "D"
            value = value[2:]
        elif numeric.get(name, True):
            numeric[name] = is_double_text(value)
        names.append(name)
        times.append(t)
        texts.append(value)
        sources.append(src)
        if lineno == last and not complete:
            warnings.append(f"{p}:{lineno}: last line has no newline (file may have been cut)")
    kinds = _kinds(names, texts, numeric)
    values: list = texts
    blogs: dict[Path, bytes | None] = {}
    for i, n in enumerate(names):
        kind = kinds[n]
        if kind == "double":
            values[i] = float(texts[i])
        elif kind == "binary":
            values[i] = _binary_payload(p, texts[i], resolve_binary, warnings, blogs)
    logstart = None
    if "logstart" in header:
        try:
            logstart = float(header["logstart"])
        except ValueError:
            warnings.append(f"{p}: LOGSTART {header['logstart']!r} is not a number")
    series = series_from_lists(names, times, values, sources, kinds)
    return Log(p, "alog", series, logstart, len(names), header, warnings)


def _kinds(names: list[str], texts: list[str], numeric: dict[str, bool]) -> dict[str, str]:
    kinds = {n: ("double" if ok else "string") for n, ok in numeric.items()}
    binary: dict[str, bool] = {}
    for n, v in zip(names, texts, strict=True):
        if kinds[n] == "string" and binary.get(n, True):
            binary[n] = v.startswith("<MOOS_BINARY>") and _BINARY.match(v) is not None
    for n, ok in binary.items():
        if ok:
            kinds[n] = "binary"
    return kinds


def _binary_payload(
    alog: Path, ref: str, resolve: bool, warnings: list[str], blogs: dict[Path, bytes | None]
) -> bytes | None:
    if not resolve:
        return None
    m = _BINARY.match(ref)
    assert m is not None
    blog = alog.parent / m.group(1)
    if blog not in blogs:
        try:
            blogs[blog] = blog.read_bytes()
        except OSError:
            blogs[blog] = None
            warnings.append(f"{alog}: binary data refers to {blog.name}, which cannot be read")
    data = blogs[blog]
    if data is None:
        return None
    off, n = int(m.group(2)), int(m.group(3))
    if off + n > len(data):
        warnings.append(f"{alog}: {blog.name} is shorter than a reference needs ({off}+{n})")
        return None
    return data[off : off + n]
