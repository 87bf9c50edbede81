"""The member that keeps a run's posts in memory: :class:`LocalRecorder`.

A batch flight's figures come from a few variables recorded as posted (``auv batch``, the
design tools). The relay files each post for the recorder by its variable, as it delivers it
(one list ``append`` per post, as into any member's inbox); the recorder never ticks. At the
end :meth:`LocalRecorder.take_log` turns each variable's posts into its
:class:`bus.logs.types.Series` in bulk: when they already are what the mail would be — one
kind per variable (the first value's), each variable's posts in the mail's order (time,
source, seq) and no two posts with the same three — it makes the arrays straight from them
(one pass per variable over its posts; the positions in the log's time order from one
``lexsort`` of all), else it takes the mail (:meth:`bus.mailbox.Mailbox.fetch_mail`:
admission one by one and the sort). The lockstep relays a tick's frames sorted by app and
each app's posts in its order, all at the tick's time, so the bulk path is the common one;
both give the same log.
"""

from __future__ import annotations

import operator
from collections.abc import Callable
from pathlib import Path

import numpy as np

from bus import wire
from bus.local.member import LocalMember
from bus.logs.types import Log, Series, series_from_lists
from bus.wire import Message

#: The kinds of :class:`bus.wire.Message` as :mod:`bus.logs` names them.
_KINDS = {"D": "double", "S": "string", "B": "binary"}


class LocalRecorder(LocalMember):
    """A member that keeps every post matching its patterns (NaN/inf allowed) and never
    ticks (:meth:`bus.local.LocalLockstep.add_recorder`)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        #: Variable name -> its posts as relayed (names in the order of their first post).
        self._posts: dict[str, list[Message]] = {}

    def _filer(self, name: str) -> Callable[[Message], None]:
        """The ``append`` of ``name``'s list of posts (the relay holds it)."""
        return self._posts.setdefault(name, []).append

    def _take_inbox(self) -> list[tuple[str, list[Message]]]:
        """Every post filed so far as one frame, variable by variable (admission is per
        variable and the mail's sort stable, so the mail is the same as in relay order)."""
        msgs = [m for lst in self._posts.values() for m in lst]
        for lst in self._posts.values():
            lst.clear()  # in place: the relay holds the appends
        return [("", msgs)] if msgs else []

    def fetch_mail(self, until: float | None = None) -> list[Message]:
        """Everything recorded so far as mail: admitted one by one, in time order."""
        self.deliver_tick(wire.FINAL_RELAY, self.time_fn(), self._take_inbox())
        return super().fetch_mail(until)

    def take_log(self, path: str | Path) -> Log:
        """Everything recorded so far as a :class:`bus.logs.types.Log` (format ``"memory"``,
        at ``path``), the doubles as posted (an ``.alog`` rounds them to 5 decimals)."""
        series = None if self._mail or self._held else self._series()
        if series is None:  # the general path: the mail
            msgs = self.fetch_mail()
            kinds = {}
            for m in msgs:
                kinds.setdefault(m.name, _KINDS[m.kind])
            series = series_from_lists(
                [m.name for m in msgs], [m.time for m in msgs], [m.value for m in msgs],
                [f"{m.source}:{m.aux}" if m.aux else m.source for m in msgs], kinds)
        return Log(Path(path), "memory", series,
                   lines=sum(len(s.times) for s in series.values()))

    def _series(self) -> dict[str, Series] | None:
        """The series of the posts filed so far if they are the mail as it stands (admission
        would pass each and the sort change nothing but interleave the variables), and the
        posts taken; else None (the posts stay)."""
        cols = []
        for name, lst in self._posts.items():
            if not lst:
                continue
            kind = lst[0].kind
            if self._types.get(name, kind) != kind or len({m.kind for m in lst}) > 1:
                return None  # a variable with values of two kinds: admission rejects some
            src = s = [m.source for m in lst]  # the mail sorts by the source alone
            if {m.aux for m in lst} != {""}:  # the log's source with its aux is source:aux
                s = [f"{m.source}:{m.aux}" if m.aux else m.source for m in lst]
            cols.append((name, kind, np.array([m.time for m in lst], dtype=np.float64),
                         [m.value for m in lst], src, s,
                         np.array([m.seq for m in lst], dtype=np.int64)))
        rank = _mail_ranks([c[2] for c in cols], [c[4] for c in cols], [c[6] for c in cols])
        if rank is None:
            return None
        for lst in self._posts.values():
            lst.clear()  # in place: the relay holds the appends
        for name, kind, *_ in cols:
            self._types[name] = kind
        if cols:
            self.stats["received"] += len(rank)
        made = []
        at = 0
        for name, kind, t, v, _src, s, _q in cols:
            seq = rank[at:at + len(t)]
            at += len(t)
            if kind == "D":
                values = np.array(v, dtype=np.float64)
            else:
                values = np.empty(len(v), dtype=object)
                values[:] = v
            sources = np.empty(len(s), dtype=object)
            sources[:] = s
            made.append((int(seq[0]), Series(name, _KINDS[kind], t, values, sources, seq)))
        made.sort(key=operator.itemgetter(0))  # in order of first appearance in the mail
        return {s.name: s for _, s in made}


def _mail_ranks(times: list[np.ndarray], sources: list[list[str]],
                seqs: list[np.ndarray]) -> np.ndarray | None:
    """The position in the mail's order (time, source, seq) of each post, variable after
    variable (each variable's times, sources and seqs), or None if some variable's posts are
    not in that order or two posts tie in all three (not known to be)."""
    if not times:
        return np.empty(0, dtype=np.int64)
    t, q = np.concatenate(times), np.concatenate(seqs)
    n = len(t)
    sets = [set(s) for s in sources]
    code = {x: i for i, x in enumerate(sorted(set().union(*sets)))}
    s = np.concatenate([np.full(len(src), code[next(iter(one))], dtype=np.int64)
                        if len(one) == 1 else
                        np.fromiter(map(code.__getitem__, src), dtype=np.int64, count=len(src))
                        for src, one in zip(sources, sets, strict=True)])
    order = np.lexsort((q, s, t))
    ts, ss, qs = t[order], s[order], q[order]
    dt, ds, dq = np.diff(ts), np.diff(ss), np.diff(qs)
    if not np.all((dt > 0) | ((dt == 0) & ((ds > 0) | ((ds == 0) & (dq > 0))))):
        return None
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n, dtype=np.int64)
    inside = np.ones(max(n - 1, 0), dtype=bool)  # consecutive posts of one variable
    inside[np.cumsum([len(x) for x in times])[:-1] - 1] = False
    if not np.all(np.diff(rank)[inside] > 0):
        return None
    return rank
