"""Realistic ``.alog`` files of other MOOS-IvP communities, with the truth of what they hold.

Written here, not by our writer, after the layouts of logs in public MOOS-IvP repositories:

- ``moos2007``: core MOOS pLogger of 2007/08 (``moos-ivp/ivp/src/app_glogview/test.alog``):
  source field 10 wide, doubles in C++'s general format (``-29.155``, ``1e+06``) padded to 12;
- ``moos2021``: core MOOS 10 (the shared PEARL log): source field 15, doubles fixed with 5
  decimals, ``src:aux`` sources;
- ``ivp2025``: MOOS-IvP's missions of 2025: times with 5 decimals, a 16-digit LOGSTART;
- ``precise``: ``DoublePrecision = 10``: every double is 12 characters or more, none padded;
- ``marked``: ``MarkDataType = true``: ``D:``/``S:`` before each value;
- ``foreign``: not pLogger (scripts, converters): single spaces or tabs, numbers unpadded, so
  (the documented rule) every value reads as a string.

A multi-line value's lines that look like entries (``1 alpha OK``) are put only in files in
pLogger's columns, where its time field tells them from entries.

Options add what field logs hold: multi-line values (MOOSDB's ``DB_VARSUMMARY`` table, an app
report with blank and indented lines, an NMEA ``AIS_REPORT`` ending in ``\\r\\n``), CRLF line
ends, tabs, external-community sources (``src@community``), empty string posts, binary values
in a ``.blog``, wild times (a LOGSTART centuries off, outliers, a block far back in time), a cut
last line, and a planted garbage value.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bus.logs.alog.write import AlogWriter
from bus.logs.types import Log, Message

GENERATIONS = ("moos2007", "moos2021", "ivp2025", "precise", "marked", "foreign")
DOUBLES = ("NAV_X", "NAV_Y", "NAV_HEADING", "NAV_SPEED", "NAV_DEPTH", "DESIRED_RUDDER",
           "DESIRED_THRUST", "DB_UPTIME", "IMU_GYROZ")
STRINGS = ("IVPHELM_STATE", "MOOS_DEBUG", "NODE_REPORT_LOCAL", "DB_CLIENTS", "GPS_UTC_DATE",
           "APPCAST", "IVPHELM_MODESET", "BHV_IPF")
SOURCES = {"NAV_X": "uSimMarine", "NAV_Y": "uSimMarine", "NAV_HEADING": "uSimMarine",
           "NAV_SPEED": "uSimMarine", "NAV_DEPTH": "uSimMarine", "DESIRED_RUDDER": "pMarinePID",
           "DESIRED_THRUST": "pMarinePID", "DB_UPTIME": "MOOSDB_alpha", "IMU_GYROZ": "iIMU",
           "IVPHELM_STATE": "pHelmIvP", "MOOS_DEBUG": "pMarinePID", "GPS_UTC_DATE": "iGPS",
           "NODE_REPORT_LOCAL": "pNodeReporter", "DB_CLIENTS": "MOOSDB_alpha",
           "APPCAST": "uProcessWatch", "IVPHELM_MODESET": "pHelmIvP", "BHV_IPF": "pHelmIvP",
           "DB_VARSUMMARY": "MOOSDB_alpha", "USV_REPORT": "pReportApp", "AIS_REPORT": "iAIS",
           "CAMERA_FRAME": "iCamera"}


@dataclass
class Entry:
    """One entry as written: line number, time, name, source, value and kind."""

    line: int
    t: float
    name: str
    src: str
    value: float | str | bytes
    kind: str


@dataclass
class Made:
    """A generated log: its text, its ``.blog`` (or None) and the entries a reader must find."""

    text: str
    blog: bytes | None
    entries: list[Entry] = field(default_factory=list)
    dropped: list[Entry] = field(default_factory=list)
    continuation_lines: int = 0

    def truth(self) -> dict[str, dict]:
        """Per variable: ``count``, ``kind``, ``sources`` (first appearance, time order) and
        ``values`` (time order, ties in file order) -- what ``auv log info`` must say."""
        out: dict[str, dict] = {}
        for e in sorted(self.entries, key=lambda e: e.t):  # sorted() is stable
            d = out.setdefault(e.name, {"count": 0, "kind": e.kind, "sources": [], "values": []})
            d["count"] += 1
            d["values"].append(e.value)
            if e.src not in d["sources"]:
                d["sources"].append(e.src)
        return out


def _double_text(v: float, gen: str) -> str:
    if gen == "moos2007":
        return f"{v:<12g}"
    if gen == "foreign":
        return repr(v)
    return f"{v:<12.{10 if gen == 'precise' else 5}f}"


def _time_text(t: float, gen: str) -> str:
    if gen == "foreign":
        return f"{t:.3f}"
    return f"{t:<15.{5 if gen == 'ivp2025' else 3}f}"


def _line(t: str, name: str, src: str, value: str, gen: str, tabs: bool) -> str:
    if gen == "foreign":
        sep = "\t" if tabs else " "
        return f"{t.strip()}{sep}{name}{sep}{src}{sep}{value}"
    if tabs:  # pLogger's fields, tabs between them
        return f"{t.strip()}\t{name}\t{src}\t{value} "
    width = 10 if gen == "moos2007" else 15
    return f"{t} {name:<20} {src:<{width}} {value} "


def header(gen: str, logstart: float, marked: bool = False) -> list[str]:
    """Banner lines of each generation."""
    if gen == "foreign":
        return [f"%% LOGSTART {logstart:.6f}", "%% written by a conversion script"]
    ls = f"{logstart:>20.12g}" if gen != "ivp2025" else f"{logstart:>20.6f}"
    label = "%% LOGFILE:        " if gen == "moos2007" else "%% LOG FILE:       "
    out = ["%" * 59, f"{label}./LOG_X/LOG_X.alog", "%% FILE OPENED ON  Mon Jun  2 01:38:39 2008",
           f"%% LOGSTART        {ls}"]
    if marked:
        out.append("%% DATATYPE MARKING ON")
    return [*out, "%" * 59]


def _varsummary(rng: np.random.Generator, names: list[str]) -> str:
    """MOOSDB's DB_VARSUMMARY: one row a variable, each ending in a newline."""
    rows = []
    for n in names:
        kind = "D" if n in DOUBLES else "S"
        val = f"{rng.normal() * 10:.1f}" if kind == "D" else "PARK,a=b..."
        rows.append(f"{n:<20} {'17:48:51.767':<20} {SOURCES.get(n, 'app'):<20} "
                    f"{rng.uniform(0, 20):4.1f}Hz {kind:<2} {val}\n")
    return "".join(rows)


def _string_value(rng: np.random.Generator, name: str, i: int) -> str:
    if name == "IVPHELM_STATE":
        return ["PARK", "DRIVE"][int(i > 3)]
    if name == "MOOS_DEBUG":
        return f"YAW_PID_KP             = 0.{i:03d}"
    if name == "NODE_REPORT_LOCAL":
        return f"NAME=alpha,X={rng.normal():.2f},Y=2,SPD=1.5,HDG=90,TYPE=kayak"
    if name == "DB_CLIENTS":
        return "pHelmIvP,pLogger,uSimMarine,"
    if name == "GPS_UTC_DATE":
        return f"0408{i % 100:02d}"  # looks like a number, posted as a string
    if name == "APPCAST":
        return f"proc=uProcessWatch!@#iter={i}!@#messages=All Present!@  pLogger   OK"
    if name == "IVPHELM_MODESET":
        return ""
    return f"P,bhv_loiter_A{i},1,1,H,14,{i}:bhv_loiter_A,2,12"


def make(seed: int, gen: str = "moos2021", *, n: int = 300, multiline: bool = False,
         crlf: bool = False, tabs: bool = False, external: bool = False, binary: bool = False,
         wild: tuple[str, ...] = (), cut: bool = False, plant: str | None = None) -> Made:
    """A log of ``n`` messages from a seeded random mission, with the chosen oddities.

    Parameters
    ----------
    wild : tuple of str
        ``"centuries"`` (LOGSTART ≈ 450 years from the messages: times ≈ −1.4e10 s),
        ``"outlier"`` (one time 1e12 s and one −1e300 s), ``"back"`` (a block 500 s back),
        ``"negative"`` (a few times before LOGSTART).
    cut : bool
        End in the middle of a double value, without a newline (it is dropped).
    plant : str, optional
        Replace one NAV_HEADING value with this garbage text (it is dropped).
    """
    rng = np.random.default_rng(seed)
    marked = gen == "marked"
    logstart = 1628104076.48
    shift = -1.4e10 if "centuries" in wild else 0.0
    lines = header(gen, logstart, marked)
    made = Made("", None)
    blog = bytearray()
    t = 0.0
    names = list(DOUBLES + STRINGS)
    extra = ["DB_VARSUMMARY", "USV_REPORT", "AIS_REPORT"] if multiline else []
    extra += ["CAMERA_FRAME"] if binary else []
    planted = False
    for i in range(n):
        t += float(rng.choice([0.0, 0.001, 0.05, 0.2]))
        tt = t + shift
        if "back" in wild and n // 2 <= i < n // 2 + 5:
            tt -= 500.0
        if "negative" in wild and i in (3, 4):
            tt = -0.25 * i
        if "outlier" in wild and i == n // 3:
            tt = 1e12
        if "outlier" in wild and i == n // 3 + 1:
            tt = -1e300
        name = str(rng.choice(names + extra * 2)) if i > 5 else names[i]
        src = SOURCES[name] + (":waypt_square" if name == "BHV_IPF" else "")
        if external and name == "NODE_REPORT_LOCAL":
            src += "@shoreside"
        kind = "double" if name in DOUBLES else "binary" if name == "CAMERA_FRAME" else "string"
        value: float | str | bytes
        if kind == "double":
            value = float(rng.normal() * 10.0 ** int(rng.integers(-2, 5)))
            text = _double_text(value, gen)
            value = float(text)
            if gen == "foreign" or (gen == "precise" and tabs):
                # no padding and no column layout left: numbers read as text (the rule)
                kind, value = "string", text
        elif kind == "binary":
            value = bytes(rng.integers(0, 256, size=int(rng.integers(0, 40)), dtype=np.uint8))
        elif name == "DB_VARSUMMARY":
            value = _varsummary(rng, names[: int(rng.integers(2, 8))])
        elif name == "USV_REPORT":
            value = f"Status: OK\n  depth: {rng.uniform(0, 5):.1f} m\n\n-------\n%CPU 12"
            if gen != "foreign" and not tabs:  # lines only pLogger's columns tell from entries
                value += f"\n1 alpha OK\n{rng.uniform(0, 3):.1f} m/s reached at 12:00"
        elif name == "AIS_REPORT":
            value = f"!AIVDM,1,1,,A,15M67FC000G?ufbE`FepT@3n00Sa,0*{i % 99:02X}\r\n"
        else:
            value = _string_value(rng, name, i)
        tstr = f"{tt:.3f}" if abs(tt) > 1e15 else _time_text(tt, gen)
        tt = float(tstr)
        prefix = ("D:" if kind == "double" else "S:") if marked else ""
        if kind == "binary":
            fields = _line(tstr, name, src, "", gen, tabs)[:-2] + " "
            off = len(blog) + len(fields)
            blog += fields.encode() + value + b"\n"
            shown = f"<MOOS_BINARY>File=LOG_X.blog,Offset={off},Bytes={len(value)}</MOOS_BINARY>"
        elif kind == "double":
            shown = prefix + text
        else:
            shown = prefix + str(value)
            if crlf and "\r" in shown:
                continue  # unix2dos would turn the value's own \r\n into \r\r\n
        entry = Entry(len(lines) + 1, tt, name, src, value, kind)
        if plant is not None and name == "NAV_HEADING" and not planted and i > n // 4:
            shown, planted = prefix + plant, True
            made.dropped.append(entry)
        else:
            made.entries.append(entry)
        physical = _line(tstr, name, src, shown, gen, tabs).split("\n")
        made.continuation_lines += len(physical) - 1
        lines += physical
    if cut:
        t += 0.1
        tstr = _time_text(t + shift, gen)
        line = _line(tstr, "NAV_X", "uSimMarine", prefix_cut(marked), gen, tabs)
        lines.append(line.rstrip(" ").rstrip("0"))  # "... 12.3": a writer killed mid-value
        if gen in ("foreign", "marked"):  # a string there / a D:-marked number: no way to tell
            v: float | str = "12.3" if gen == "foreign" else 12.3
            made.entries.append(Entry(len(lines), float(tstr), "NAV_X", "uSimMarine", v,
                                      "string" if gen == "foreign" else "double"))
    text = "\n".join(lines) + ("" if cut else "\n")
    made.text = text.replace("\n", "\r\n") if crlf else text
    made.blog = bytes(blog) if binary else None
    return made


def prefix_cut(marked: bool) -> str:
    """A double value cut by a killed writer (no padding left)."""
    return ("D:" if marked else "") + "12.30000"


# --- our own writer, for tests that need a log written by it ----------------------------------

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
            w.write(m.name, m.t, m.value, m.source)
        return w.lines


def alog_line(t: float, name: str, value, src: str, aux: str | None = None) -> str:
    """The data line (with its newline) that :meth:`AlogWriter.write` writes for one message."""
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "one.alog"
        with AlogWriter(p, logstart=0.0, opened="now") as w:
            w.write(name, t, value, src, aux)
        return p.read_text().splitlines(keepends=True)[-1]
