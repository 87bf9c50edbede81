"""The member that keeps a run's posts in memory: :class:`LocalRecorder`.

A batch flight's figures come from a few variables recorded as posted (``auv batch``, the
design tools). The relay files each post for the recorder into its inbox like any member's;
the recorder never ticks. At the end :meth:`LocalRecorder.take_log` turns the inbox into a
:class:`bus.logs.types.Log` in bulk: when the inbox already is what the mail would be — one
kind per variable (the first value's) and the posts in the mail's order (time, source, seq) —
it builds the columns straight from it (a few list passes and numpy comparisons), else it
takes the mail (:meth:`bus.mailbox.Mailbox.fetch_mail`: admission one by one and the sort).
The lockstep relays a tick's frames sorted by app and each app's posts in its order, all at
the tick's time, so the bulk path is the common one; both give the same log.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bus import wire
from bus.local.member import LocalMember
from bus.logs.types import Log, series_from_lists
from bus.wire import Message

#: The kinds of :class:`bus.wire.Message` as :mod:`bus.logs` names them.
_KINDS = {"D": "double", "S": "string", "B": "binary"}


class LocalRecorder(LocalMember):
    """A member that keeps every post matching its patterns (NaN/inf allowed) and never
    ticks (:meth:`bus.local.LocalLockstep.add_recorder`)."""

    def fetch_mail(self, until: float | None = None) -> list[Message]:
        """Everything recorded so far as mail: admitted one by one, in time order."""
        self.deliver_tick(wire.FINAL_RELAY, self.time_fn(), self._take_inbox())
        return super().fetch_mail(until)

    def take_log(self, path: str | Path) -> Log:
        """Everything recorded so far as a :class:`bus.logs.types.Log` (format ``"memory"``,
        at ``path``), the doubles as posted (an ``.alog`` rounds them to 5 decimals)."""
        msgs = self._inbox.copy()
        self._inbox.clear()  # in place: the relay holds its append
        cols = None if self._mail or self._held else self._columns(msgs)
        if cols is None:  # the general path: the mail
            self._inbox[:0] = msgs
            msgs = self.fetch_mail()
            cols = _columns_of(msgs)
        names, times, values, sources, kinds, _mixed = cols
        return Log(Path(path), "memory",
                   series_from_lists(names, times, values, sources,
                                     {n: _KINDS[k] for n, k in kinds.items()}),
                   lines=len(names))

    def _columns(self, msgs: list[Message]) -> tuple | None:
        """The columns of ``msgs`` if they are the mail as it stands (admission would pass
        each and the sort change nothing), else None."""
        cols = _columns_of(msgs)
        _names, times, _values, sources, kinds, mixed = cols
        if mixed or any(self._types.get(n, k) != k for n, k in kinds.items()):
            return None  # a variable with values of two kinds: admission rejects some
        if not _in_mail_order(times, sources, [m.seq for m in msgs]):
            return None
        for n, k in kinds.items():
            self._types[n] = k
        if msgs:
            self.stats["received"] += len(msgs)
        return cols


def _columns_of(msgs: list[Message]) -> tuple:
    """(names, times, values, sources, {name: its first kind}, whether some name has values
    of two kinds) of ``msgs``; a source with its aux is ``source:aux``."""
    names = [m.name for m in msgs]
    pairs = dict.fromkeys(zip(names, [m.kind for m in msgs], strict=True))
    kinds = {}
    for n, k in pairs:
        kinds.setdefault(n, k)
    return (names, [m.time for m in msgs], [m.value for m in msgs],
            [f"{m.source}:{m.aux}" if m.aux else m.source for m in msgs], kinds,
            len(kinds) != len(pairs))


def _in_mail_order(times: list[float], sources: list[str], seqs: list[int]) -> bool:
    """Whether the rows are sorted strictly by (time, source, seq), as
    :meth:`bus.mailbox.Mailbox.fetch_mail` sorts mail (a tie in all three: not known to be)."""
    if len(times) < 2:
        return True
    t = np.asarray(times, dtype=np.float64)
    rank = {s: i for i, s in enumerate(sorted(set(sources)))}
    s = np.fromiter(map(rank.__getitem__, sources), dtype=np.int64, count=len(sources))
    q = np.asarray(seqs, dtype=np.int64)
    dt, ds, dq = np.diff(t), np.diff(s), np.diff(q)
    return bool(np.all((dt > 0) | ((dt == 0) & ((ds > 0) | ((ds == 0) & (dq > 0))))))
