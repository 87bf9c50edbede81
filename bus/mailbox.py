"""The receiving side of a community member: admission checks and the mail queue.

:class:`Mailbox` is a part of :class:`bus.community.Community` (a base class, like
:class:`bus.tick_receiver.TickReceiver`), kept in its own module: every message that reaches a
member — by subscription, as a history reply or in a lockstep frame — passes :meth:`Mailbox._admit`
(duplicates dropped, the kind fixed by the first value seen, NaN/inf rejected unless the
registration allows them, retention of the latest value for late joiners), and
:meth:`Mailbox.fetch_mail` hands the queued mail to the app in time order. It uses the member's
registrations, type table and counters, set up by :class:`~bus.community.Community`.
"""

from __future__ import annotations

import fnmatch
import math
import operator

from bus import wire
from bus.wire import Message, WireError

_isfinite = math.isfinite
#: Deterministic delivery order of mail: time, then source, then sequence, then name.
_SORT_KEY = operator.attrgetter("time", "source", "seq", "name")


class Mailbox:
    """Admission and mail of a member (mixed into :class:`bus.community.Community`)."""

    def _reject(self, reason: str, detail: str) -> None:
        self.stats[f"rejected_{reason}"] += 1
        self.stats["rejected"] += 1
        self.warnings.append(detail)

    def _allows_nonfinite(self, name: str) -> bool:
        return any(a and fnmatch.fnmatchcase(name, p) for p, a in self._patterns)

    def _accept(self, key: str, payload: bytes, from_history: bool) -> Message | None:
        name = wire.name_from_key(key)
        try:
            m = wire.decode_fast(name, payload, self.time_fn)
        except WireError as exc:
            self._reject(exc.reason, str(exc))
            return None
        if from_history and self.frame_mode and self._first_tick_t is not None \
                and m.time >= self._first_tick_t:
            return None  # posted in the lockstep: it comes (or came) in a frame
        return self._admit(m, payload, from_history)

    def _admit(self, m: Message, payload: bytes | None, from_history: bool) -> Message | None:
        """Duplicate, type and finiteness checks; retention; counting."""
        name = m.name
        if from_history and m.time <= self._name_time.get(name, -math.inf):
            return None  # something as new or newer has arrived already
        if m.seq:
            last = self._last.get((name, m.source))
            if last is not None and m.seq <= last[0] and m.time <= last[1]:
                return None  # seen already (by history and by subscription)
        if not self._admit_values((m,)):
            return None
        if m.seq:
            self._last[(name, m.source)] = (m.seq, m.time)
        if m.time > self._name_time.get(name, -math.inf):
            self._name_time[name] = m.time
        if self.retain_received and m.source != self.app:
            self._latest[name] = payload
        self.stats["received"] += 1
        return m

    def _admit_values(self, msgs) -> list[Message]:
        """The rules on messages' values; returns those that pass. A variable's kind is the
        one its first value seen fixed, and NaN/inf pass only where a registration allows
        them (a rejection is counted and warned). A carrier that cannot deliver a duplicate
        or a history reply (:mod:`bus.local`) needs only these of :meth:`_admit`'s checks."""
        types, out = self._types, []
        append = out.append
        for m in msgs:
            name, kind = m.name, m.kind
            fixed = types.get(name)
            if fixed == kind and (kind != "D" or _isfinite(m.value)):
                append(m)  # the common message: of its variable's kind, finite
                continue
            if fixed is None:
                fixed = types[name] = kind
            if fixed != kind:
                self._reject("type", f"{name} from {m.source}: {wire.KIND_NAMES[kind]} value "
                             f"but the variable is {wire.KIND_NAMES[fixed]}")
            elif kind == "D" and not _isfinite(m.value) and not self._allows_nonfinite(name):
                self._reject("nonfinite", f"{name} from {m.source}: non-finite value {m.value}")
            else:
                out.append(m)
        return out

    def fetch_mail(self, until: float | None = None) -> list[Message]:
        """Accept and return the mail received so far, sorted by (time, source, seq).

        Parameters
        ----------
        until:
            If given, messages with ``time > until`` stay queued for a later call (lockstep).
        """
        q = self._mail
        got = self._held
        while q:
            key, payload, how = q.popleft()
            if how == 2:  # a tick's relayed frames: [(app, frame), ...]
                got.extend(key)  # those its callback pass admitted already
                got.extend(self._frame_messages(payload))
                continue
            m = self._accept(key, payload, bool(how))
            if m is not None:
                got.append(m)
        self._held = []
        if not got:
            return got
        got.sort(key=_SORT_KEY)  # time first: what is held back is a tail of the sorted mail
        if until is not None and got[-1].time > until:
            i = len(got) - 1
            while i > 0 and got[i - 1].time > until:
                i -= 1
            got, self._held = got[:i], got[i:]
        return got
