"""pLogger's ``.alog`` line layout: field widths, the banner, and the text of one line.

The layout is described in :mod:`bus.logs.alog`; the writer (:mod:`bus.logs.alog.write`) and the
reader (:mod:`bus.logs.alog.read`) share these definitions.
"""

from __future__ import annotations

import math
import re
import time

import numpy as np

TIME_WIDTH = 15
NAME_WIDTH = 20
SOURCE_WIDTH = 15
DOUBLE_WIDTH = 12
TIME_DECIMALS = 3
DOUBLE_DECIMALS = 5
BANNER = "%" * 59

#: A number as a time token or a double's text: optional sign, digits with an optional point
#: (or a point and digits), an optional exponent (pLogger before ``ios::fixed``: ``1e+06``).
NUMBER = r"[-+]?+(?:\d++(?:\.\d*+)?+|\.\d++)(?:[eE][-+]?+\d++)?+"
DOUBLE = re.compile(rf"(?:{NUMBER}|[-+]?(?:nan|inf))\Z", re.IGNORECASE)
#: One physical line of an ``.alog``; ``findall`` over the whole text gives one tuple a line:
#: ``(time, name, source, space, rest, other)``. An entry line fills the first five (its time
#: digits, signs, points and exponents -- the reader keeps it only if it reads as a number --
#: with the blanks after it, then a name and a source, each ended by a space or tab; ``space``
#: is the run of blanks after the source and ``rest`` everything after it, ``\r`` included);
#: any other line (header, continuation of a multi-line value, garbage) is ``other``.
LINE = re.compile(
    r"^(?:([-+.0-9][-+.0-9eE]*+[ \t]++)([^ \t\r\n]++)[ \t]++([^ \t\r\n]++)([ \t]*+)"
    r"([^\n]*+)|([^\n]*+))$", re.MULTILINE)
_PADDED = (rf"(?:(?=[^\n]{{12}}(?:\n|\Z))(?:{NUMBER}|[-+]?(?:nan|inf)) *+"
           rf"|(?=[^\n]{{13}})(?:{NUMBER}|[-+]?(?:nan|inf)))")
#: Values joined by newlines that are all in pLogger's double layout (see :func:`is_double_text`).
ALL_DOUBLES = re.compile(rf"(?:{_PADDED}\n)*+{_PADDED}", re.IGNORECASE)
#: One value in pLogger's double layout, as a line of values joined by newlines.
DOUBLE_LINES = re.compile(rf"^{_PADDED}$", re.IGNORECASE | re.MULTILINE)
BINARY_REF = re.compile(r"<MOOS_BINARY>File=(.*),Offset=(\d+),Bytes=(\d+)</MOOS_BINARY>\Z")
HEADER_FILE = "%% LOG FILE:"
HEADER_OPENED = "%% FILE OPENED ON"
HEADER_LOGSTART = "%% LOGSTART"
HEADER_MARKING = "%% DATATYPE MARKING ON"
#: Header lines of every pLogger generation: ``%% LOG FILE:`` (``%% LOGFILE`` in old ones),
#: ``%% FILE OPENED ON``, ``%% LOGSTART``, ``%% DATATYPE MARKING ON``; any spacing or colons.
HEADERS = {
    "file": re.compile(r"%%+\s*LOG\s*FILE\s*:?(.*)", re.IGNORECASE),  # value stripped after
    "opened": re.compile(r"%%+\s*FILE\s*OPENED\s*ON\s*:?(.*)", re.IGNORECASE),
    "logstart": re.compile(r"%%+\s*LOG\s*START\s*:?\s*(\S*)", re.IGNORECASE),
    "datatype_marking": re.compile(r"%%+\s*DATATYPE\s*MARKING\s*(ON)\b", re.IGNORECASE),
}


def time_laid_out(field: str) -> bool:
    """True when a time field (the time and the blanks after it) is as pLogger writes it: the
    time left-aligned in 15 columns, then one space (a longer time, then one space)."""
    n = len(field)
    return field[-1:] == " " and "\t" not in field and (
        n == TIME_WIDTH + 1 or (n > TIME_WIDTH + 1 and field[-2] != " "))


def is_double_text(text: str) -> bool:
    """True when ``text`` is a double as pLogger writes one: a fixed-point number (or ``nan``,
    ``inf``) left-aligned in a field of 12 (``"1.50000     "``, ``"190758.00000"``).

    Strings that merely look like numbers (``"040821"``, ``"9001"``, ``"1.5"``) are not padded
    and stay strings: this is how the reader tells doubles from strings in an unmarked file.
    """
    num = text.rstrip(" ")
    return len(text) == max(DOUBLE_WIDTH, len(num)) and DOUBLE.match(num) is not None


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
        f"{HEADER_FILE}       {log_file}",
        f"{HEADER_OPENED}  {opened}",
        f"{HEADER_LOGSTART}        {logstart:>20.12g}",
    ]
    if mark_datatype:
        lines.append(HEADER_MARKING)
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


