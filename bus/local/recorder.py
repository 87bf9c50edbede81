"""The member that keeps a run's posts in memory: :class:`LocalRecorder`.

A batch flight's figures come from a few variables recorded as posted (``auv batch``, the
design tools). The relay files each post for the recorder as it delivers it, by variable:
its fields go into that variable's columns (time, value, source, aux, seq, kind) while the
post is new; the recorder never ticks. At the end :meth:`LocalRecorder.take_log` makes each
variable's :class:`bus.logs.types.Series` from its columns, with no pass over the posts
(over a flight's 15,000 scattered messages each pass costs about as much as the arrays):
when the columns already are what the mail would be — one kind per variable (the first
value's), each variable's posts in the mail's order (time, source, seq) and no two posts
with the same three — the arrays come straight from them and the positions in the log's
time order from one ``lexsort`` of all; else it takes the mail
(:meth:`bus.mailbox.Mailbox.fetch_mail`: admission one by one and the sort). The lockstep
relays a tick's frames sorted by app and each app's posts in its order, all at the tick's
time, so the bulk path is the common one; both give the same log.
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
        #: Variable name -> its posts as relayed, as columns (time, value, source, aux, seq,
        #: kind); names in the order of their first post.
        self._cols: dict[str, tuple[list, ...]] = {}

    def _filer(self, name: str) -> Callable[[Message], None]:
        """What files a post of ``name`` into its columns (the relay holds it): the post's
        fields taken while it is new, so that the log needs no pass over the posts."""
        cols = self._cols.get(name)
        if cols is None:
            cols = self._cols[name] = ([], [], [], [], [], [])
        t, v, s, a, q, k = (c.append for c in cols)

        def file(m: Message) -> None:
            t(m.time)
            v(m.value)
            s(m.source)
            a(m.aux)
            q(m.seq)
            k(m.kind)

        return file

    def _take_inbox(self) -> list[tuple[str, list[Message]]]:
        """Every post filed so far as one frame, variable by variable (admission is per
        variable and the mail's sort stable, so the mail is the same as in relay order)."""
        msgs = [Message(name, v, k, t, s, a, q) for name, cols in self._cols.items()
                for t, v, s, a, q, k in zip(*cols, strict=True)]
        for cols in self._cols.values():
            for c in cols:
                c.clear()  # in place: the relay holds the appends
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
        would pass each and the sort change nothing but interleave the variables), the
        columns emptied; else None (the columns stay)."""
        cols = []
        for name, (t, v, src, a, q, k) in self._cols.items():
            if not t:
                continue
            kind = k[0]
            if self._types.get(name, kind) != kind or k.count(kind) != len(k):
                return None  # a variable with values of two kinds: admission rejects some
            s = src  # the mail sorts by the source alone
            if a.count("") != len(a):  # the log's source with its aux is source:aux
                s = [f"{x}:{y}" if y else x for x, y in zip(src, a, strict=True)]
            cols.append((name, kind, np.array(t, dtype=np.float64), v, src, s,
                         np.array(q, dtype=np.int64)))
        rank = _mail_ranks([c[2] for c in cols], [c[4] for c in cols], [c[6] for c in cols])
        if rank is None:
            return None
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
        for c in (c for cs in self._cols.values() for c in cs):
            c.clear()  # in place: the relay holds the appends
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
