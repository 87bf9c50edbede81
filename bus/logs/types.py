"""The types every log format shares: :class:`Log`, :class:`Series`, :class:`Message`,
:class:`LogError`. The readers and writers of :mod:`bus.logs` import this module; it imports none
of them.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Value kinds of a series. MOOS has doubles, strings and binary strings.
KINDS = ("double", "string", "binary")


class LogError(ValueError):
    """A log file that cannot be read: the message names the file (and line, where known).

    Parameters
    ----------
    path : str or Path
        The file.
    message : str
        What is wrong, without the file name.
    line : int, optional
        1-based line number in the file.
    """

    def __init__(self, path: str | Path, message: str, line: int | None = None) -> None:
        self.path = str(path)
        self.line = line
        self.reason = message
        where = f"{self.path}:{line}" if line is not None else self.path
        super().__init__(f"{where}: {message}")


@contextmanager
def reading(path: str | Path) -> Iterator[None]:
    """Turn the OS's errors of opening or reading ``path`` into a :class:`LogError` saying
    which file and why (no such file, a directory, no permission, ...)."""
    try:
        yield
    except FileNotFoundError:
        raise LogError(path, "no such file") from None
    except IsADirectoryError:
        raise LogError(path, "is a directory, not a log file") from None
    except OSError as exc:
        raise LogError(path, f"cannot read: {exc.strerror or exc}") from None


class LogWarning(str):
    """One kind of oddity met while reading a log: the text a person reads, plus its parts.

    It is a ``str`` (``"run.alog:278: 3 values of NAV_HEADING are not numbers: dropped ..."``),
    so it prints and compares as text; :meth:`as_dict` gives the parts for ``--json``.

    Attributes
    ----------
    kind : str
        What happened, e.g. ``"bad_value"``, ``"out_of_order"``, ``"continuation"``.
    count : int
        How many lines (or entries) it concerns.
    line : int or None
        1-based line of the first of them (None when not about lines).
    variable : str or None
        The variable concerned, when there is one.
    """

    kind: str
    count: int
    line: int | None
    variable: str | None

    def __new__(cls, text: str, kind: str, count: int = 1, line: int | None = None,
                variable: str | None = None) -> LogWarning:
        self = super().__new__(cls, text)
        self.kind, self.count, self.line, self.variable = kind, int(count), line, variable
        return self

    def as_dict(self) -> dict:
        """``kind``, ``count``, ``line`` (first), ``variable`` and ``message`` (the text)."""
        return {"kind": self.kind, "count": self.count, "line": self.line,
                "variable": self.variable, "message": str(self)}


class WarningSet:
    """Collects oddities by (kind, variable): a count, the first line and the first detail.

    Parameters
    ----------
    path : str or Path
        The file, named in every warning's text.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = str(path)
        self._seen: dict[tuple[str, str | None], list] = {}

    def add(self, kind: str, line: int | None = None, variable: str | None = None,
            detail: str = "", count: int = 1) -> None:
        """Count ``count`` occurrences; the first one's line and detail are kept."""
        slot = self._seen.get((kind, variable))
        if slot is None:
            self._seen[(kind, variable)] = [count, line, detail]
        else:
            slot[0] += count
            if slot[1] is None or (line is not None and line < slot[1]):
                slot[1], slot[2] = line, detail

    def __len__(self) -> int:
        return len(self._seen)

    def finish(self, texts: dict[str, str]) -> list[LogWarning]:
        """The warnings in order of first line, each worded by ``texts[kind]``.

        ``texts[kind]`` is a format string with the fields ``n`` (count), ``var``, ``detail``,
        and ``s``/``ies`` for plurals (``value{s}``, ``entr{ies}``).
        """
        out = []
        for (kind, var), (n, line, detail) in self._seen.items():
            where = f"{self.path}:{line}" if line is not None else self.path
            body = texts.get(kind, "{n} x " + kind + ": {detail}").format(
                n=n, var=var, detail=detail, s="" if n == 1 else "s", ies="y" if n == 1 else "ies")
            out.append(LogWarning(f"{where}: {body}", kind, n, line, var))
        return sorted(out, key=lambda w: (w.line is None, w.line or 0))


@dataclass(frozen=True)
class Series:
    """All samples of one variable, in time order.

    Attributes
    ----------
    name : str
        Variable name, e.g. ``"NAV_DEPTH"``.
    kind : str
        ``"double"``, ``"string"`` or ``"binary"``.
    times : numpy.ndarray, shape (n,), float64
        Seconds since the log's start (``LOGSTART`` of an ``.alog``), non-decreasing.
    values : numpy.ndarray, shape (n,)
        ``float64`` for ``"double"``; ``object`` array of ``str`` for ``"string"``; ``object``
        array of ``bytes`` (``None`` where the payload could not be read) for ``"binary"``.
    sources : numpy.ndarray, shape (n,), object
        Source of each sample as written in the log (``"pHelmIvP"`` or ``"pHelmIvP:aux"``).
    seq : numpy.ndarray, shape (n,), int64
        Position of each sample in the whole log's time order (ties in file order). Merging all
        series by ``seq`` gives back the log's messages in order.
    """

    name: str
    kind: str
    times: np.ndarray
    values: np.ndarray
    sources: np.ndarray
    seq: np.ndarray

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"series {self.name}: kind {self.kind!r} is not one of {KINDS}")
        n = len(self.times)
        if not (len(self.values) == len(self.sources) == len(self.seq) == n):
            raise ValueError(f"series {self.name}: times, values, sources, seq differ in length")

    def __len__(self) -> int:
        return len(self.times)

    @property
    def numeric(self) -> bool:
        """True for a ``"double"`` series (values are ``float64``)."""
        return self.kind == "double"

    @property
    def apps(self) -> np.ndarray:
        """Source app of each sample, without the ``:aux`` part (object array, shape (n,))."""
        return np.array([s.split(":", 1)[0] for s in self.sources], dtype=object)

    def unique_sources(self) -> list[str]:
        """Distinct sources in order of first appearance."""
        return list(dict.fromkeys(self.sources.tolist()))


@dataclass(frozen=True)
class Message:
    """One message of a log: what a logger receives and writes as one line.

    Attributes
    ----------
    t : float
        Seconds since the log's start.
    name : str
        Variable name.
    value : float or str or bytes
        The value (``None`` only for binary data whose payload was lost).
    source : str
        Source as written (``"src"`` or ``"src:aux"``).
    """

    t: float
    name: str
    value: float | str | bytes | None
    source: str


@dataclass(frozen=True)
class Log:
    """A loaded log.

    Attributes
    ----------
    path : Path
        The file it came from.
    format : str
        ``"alog"`` or ``"rrd"``.
    series : dict of str to Series
        One entry per variable, in order of first appearance in the file.
    logstart : float or None
        Unix time (s) of time zero, when the file records it (``%% LOGSTART``; rounded by pLogger
        to 12 significant digits, i.e. 10 ms).
    lines : int
        Entries (``.alog``: entry lines kept, not counting continuation lines) or samples
        (``.rrd``) read: the sum of the series' lengths.
    header : dict of str to str
        Header fields as text (``.alog``: ``"file"``, ``"opened"``, ``"logstart"``).
    warnings : list of LogWarning
        Things worth telling the user that did not stop the load (a cut last line, values
        dropped, times out of order, ...): text with kind, count and first line.
    dropped : dict of str to int
        Per variable, entries read but left out of its series (a garbage value in a numeric
        variable, an unusable time); each is named in a warning.
    continuation_lines : int
        Lines that continue a multi-line value (``.alog``), joined to their entry's value.
    """

    path: Path
    format: str
    series: dict[str, Series]
    logstart: float | None = None
    lines: int = 0
    header: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    dropped: dict[str, int] = field(default_factory=dict)
    continuation_lines: int = 0

    def __getitem__(self, name: str) -> Series:
        try:
            return self.series[name]
        except KeyError:
            raise KeyError(f"{self.path}: no variable {name!r}") from None

    def __contains__(self, name: object) -> bool:
        return name in self.series

    def names(self) -> list[str]:
        """Variable names in order of first appearance."""
        return list(self.series)

    @property
    def span(self) -> tuple[float, float] | None:
        """(first, last) time over all variables in s, or None for an empty log."""
        if not self.series:
            return None
        return (
            min(float(s.times[0]) for s in self.series.values()),
            max(float(s.times[-1]) for s in self.series.values()),
        )

    def messages(self) -> Iterator[Message]:
        """All messages in time order (ties in file order)."""
        total = sum(len(s) for s in self.series.values())
        slots: list[tuple[Series, int] | None] = [None] * total
        for s in self.series.values():
            for i, k in enumerate(s.seq.tolist()):
                slots[k] = (s, i)
        for slot in slots:
            if slot is None:  # pragma: no cover - seq is a permutation by construction
                continue
            s, i = slot
            v = s.values[i]
            yield Message(float(s.times[i]), s.name, float(v) if s.numeric else v, s.sources[i])


def series_from_lists(
    names: list[str], times: list[float] | np.ndarray, values: list, sources: list[str],
    kinds: dict[str, str],
) -> dict[str, Series]:
    """Group parallel per-message lists into time-sorted :class:`Series`.

    Parameters
    ----------
    names, times, values, sources : list, length m
        One entry per message, in file order. Values of ``"double"`` variables must be floats.
    kinds : dict of str to str
        Kind of each variable name.

    Returns
    -------
    dict of str to Series
        In order of first appearance; each sorted stably by time.
    """
    m = len(names)
    t = np.asarray(times, dtype=np.float64)
    order = np.argsort(t, kind="stable")
    seq_of = np.empty(m, dtype=np.int64)
    seq_of[order] = np.arange(m, dtype=np.int64)
    index, ids = name_ids(names)
    grouped = order[np.argsort(ids[order], kind="stable")]  # by variable, then time order
    bounds = np.concatenate([[0], np.cumsum(np.bincount(ids, minlength=len(index)))])
    vals = np.empty(m, dtype=object)
    vals[:] = values
    srcs = np.empty(m, dtype=object)
    srcs[:] = sources
    out: dict[str, Series] = {}
    for k, n in enumerate(index):
        idx = grouped[bounds[k]:bounds[k + 1]]
        kind = kinds[n]
        v = vals[idx].astype(np.float64) if kind == "double" else vals[idx]
        out[n] = Series(n, kind, t[idx], v, srcs[idx], seq_of[idx])
    return out


def name_ids(names: list[str]) -> tuple[dict[str, int], np.ndarray]:
    """Number the distinct names in order of first appearance.

    Returns
    -------
    index : dict of str to int
        Name to its number.
    ids : numpy.ndarray, shape (m,), int64
        The number of each name.
    """
    index: dict[str, int] = dict.fromkeys(names, 0)
    for k, n in enumerate(index):
        index[n] = k
    ids = np.fromiter(map(index.__getitem__, names), dtype=np.int64, count=len(names))
    return index, ids


def positions_by_name(names: list[str]) -> dict[str, np.ndarray]:
    """Positions (file order) of each name's entries, names in order of first appearance."""
    index, ids = name_ids(names)
    grouped = np.argsort(ids, kind="stable")
    bounds = np.concatenate([[0], np.cumsum(np.bincount(ids, minlength=len(index)))])
    return {n: grouped[bounds[k]:bounds[k + 1]] for k, n in enumerate(index)}
