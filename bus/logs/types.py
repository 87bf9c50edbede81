"""The types every log format shares: :class:`Log`, :class:`Series`, :class:`Message`,
:class:`LogError`. The readers and writers of :mod:`bus.logs` import this module; it imports none
of them.
"""

from __future__ import annotations

from collections.abc import Iterator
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
        Data lines (``.alog``) or samples (``.rrd``) read.
    header : dict of str to str
        Header fields as text (``.alog``: ``"file"``, ``"opened"``, ``"logstart"``).
    warnings : list of str
        Things worth telling the user that did not stop the load (e.g. a cut last line).
    """

    path: Path
    format: str
    series: dict[str, Series]
    logstart: float | None = None
    lines: int = 0
    header: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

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
    names: list[str], times: list[float], values: list, sources: list[str], kinds: dict[str, str]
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
    t = np.asarray(times, dtype=np.float64)
    order = np.argsort(t, kind="stable")
    seq_of = np.empty(len(t), dtype=np.int64)
    seq_of[order] = np.arange(len(t), dtype=np.int64)
    by_name: dict[str, list[int]] = {}
    for i, n in enumerate(names):
        by_name.setdefault(n, []).append(i)
    out: dict[str, Series] = {}
    vals = np.empty(len(values), dtype=object)
    vals[:] = values
    srcs = np.empty(len(sources), dtype=object)
    srcs[:] = sources
    for n, idx_list in by_name.items():
        idx = np.asarray(idx_list, dtype=np.int64)
        idx = idx[np.argsort(seq_of[idx], kind="stable")]
        kind = kinds[n]
        v = vals[idx].astype(np.float64) if kind == "double" else vals[idx]
        out[n] = Series(n, kind, t[idx], v, srcs[idx], seq_of[idx])
    return out


