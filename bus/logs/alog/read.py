"""Reading ``.alog`` files as pLogger writes them (layout and rules: :mod:`bus.logs.alog`)."""

from __future__ import annotations

import gzip
import math
from pathlib import Path

from bus.logs.alog.layout import (
    BINARY_REF,
    FIELDS,
    HEADER_FILE,
    HEADER_LOGSTART,
    HEADER_MARKING,
    HEADER_OPENED,
    SOURCE_WIDTH,
    is_double_text,
)
from bus.logs.types import Log, LogError, series_from_lists


def _parse_header(line: str, header: dict[str, str]) -> None:
    for key, label in (("file", HEADER_FILE), ("opened", HEADER_OPENED)):
        if line.startswith(label):
            header[key] = line[len(label) :].strip()
            return
    if line.startswith(HEADER_LOGSTART):
        header["logstart"] = line[len(HEADER_LOGSTART) :].strip()
    elif line.startswith(HEADER_MARKING):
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
        m = FIELDS.match(line)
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
            binary[n] = v.startswith("<MOOS_BINARY>") and BINARY_REF.match(v) is not None
    for n, ok in binary.items():
        if ok:
            kinds[n] = "binary"
    return kinds


def _binary_payload(
    alog: Path, ref: str, resolve: bool, warnings: list[str], blogs: dict[Path, bytes | None]
) -> bytes | None:
    if not resolve:
        return None
    m = BINARY_REF.match(ref)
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
