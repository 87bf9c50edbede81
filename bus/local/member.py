"""An app's membership of an in-memory community: :class:`LocalMember` (lockstep frames only).

A member whose posts are collected in its lockstep frame unencoded (a finite double of a known
double variable as a ``(name, value, time, seq)`` tuple, made a :class:`bus.wire.Message` only
if some member registered for it); receipt, admission and counting are
:class:`bus.member.Member`'s, and what encoding would reject is checked with the same errors
(:func:`bus.wire.check_carried`).
"""

from __future__ import annotations

import itertools
import operator
from collections.abc import Callable

from bus import wire
from bus.member import Member
from bus.wire import Message, WireError

_SOURCE = operator.attrgetter("source")


class LocalMember(Member):
    """One app's membership of an in-memory community (lockstep frame mode only).

    Parameters
    ----------
    hub:
        The :class:`bus.local.lockstep.LocalLockstep` the member belongs to (liveliness;
        not imported here: the lockstep imports this module).
    app, community, time_fn, period, retain_received:
        As :class:`bus.member.Member`.
    """

    def __init__(self, hub, app: str, community: str, *,
                 time_fn: Callable[[], float], period: int = 1,
                 retain_received: bool = False) -> None:
        super().__init__(app, community, time_fn=time_fn, retain_received=retain_received,
                         frame_mode=True, period=period)
        self.hub = hub
        self._mail_event = _NoEvent()
        #: The posts relayed to this member since its last tick, in relay order
        #: (:class:`LocalLockstep` holds its ``append``).
        self._inbox: list[Message] = []

    def _filer(self, name: str) -> Callable[[Message], None]:
        """What the relay calls with each post of ``name`` for this member: its inbox's
        ``append``."""
        return self._inbox.append

    def _take_inbox(self) -> list[tuple[str, list[Message]]]:
        """The posts relayed since the last call as frames ``[(app, [Message, ...]), ...]``:
        one for a member whose every post goes to the mail (the frame's app matters only to
        the routes), else one per run of posts of one app (an in-memory post's source is the
        app whose frame it is in)."""
        inbox = self._inbox
        if not inbox:
            return []
        msgs = inbox.copy()
        inbox.clear()
        if not self._callbacks and not self.writers:
            return [("", msgs)]
        return [(app, list(g)) for app, g in itertools.groupby(msgs, _SOURCE)]

    # -- posting -------------------------------------------------------------------------
    def _post_double(self, name: str, value: float, t: float) -> bool:
        # (name, value, time, seq): the relay makes the Message, if anyone registered for it
        self._seq += 1
        self._frame.append((name, value, t, self._seq))
        return True

    def _post_doubles(self, run: list[tuple[str, float]], t: float) -> int:
        # :meth:`_post_double` of each, in one pass
        seq = self._seq
        self._frame += [(name, value, t, seq + i) for i, (name, value) in enumerate(run, 1)]
        self._seq = seq + len(run)
        self.stats["sent"] += len(run)
        return len(run)

    def _post(self, msg: Message) -> None:
        # the value as a receiver decodes it: doubles as float, binary as bytes
        if msg.kind == "D":
            msg.value = float(msg.value)
        elif msg.kind == "B":
            msg.value = bytes(msg.value)
        self._frame.append(msg)

    # -- registering ---------------------------------------------------------------------
    def register(self, pattern: str, *, allow_nonfinite: bool = False,
                 callback: Callable[[Message], None] | None = None,
                 history: bool = True) -> None:
        """As :meth:`bus.community.Community.register` (no history: every post of the
        lockstep reaches a member in its frames)."""
        wire.pattern_key(self.community, pattern)  # the same check of the pattern
        self._add_pattern(pattern, allow_nonfinite, callback)
        self.hub._index.clear()

    def watch_alive(self, on_change: Callable[[str, bool, float], None]) -> None:
        """Call ``on_change(app, alive, monotonic_time)`` on every join and death, with history."""
        self.hub.watch_alive(on_change)

    def alive(self, timeout: float = 1.0) -> list[str]:
        """Names of the apps alive now."""
        return self.hub.alive()

    # -- receiving -----------------------------------------------------------------------
    def _frame_messages(self, frames: list[tuple[str, list[Message]]],
                        callbacks: bool = False) -> list:
        """:meth:`bus.tick_receiver.TickReceiver._frame_messages` for frames of messages (only
        this member's: the relay routed them, and dropped those that encoding and decoding
        would have, :func:`_carried`): the same routes, write rules and admission, for the
        mail or the callbacks. Admission is the value rules
        (:meth:`bus.mailbox.Mailbox._admit_values`): an in-memory member is never handed a
        message twice, nor a history reply."""
        out: list = []
        plain = not self._callbacks and not self.writers  # every post goes to the mail
        if plain and callbacks:
            return out
        for app, msgs in frames:
            if not plain:
                msgs = self._routed(app, msgs, callbacks)
            ok = self._admit_values(msgs)
            if callbacks:
                routes = self._routes
                out += [(m, routes[m.name][2], routes[m.name][1]) for m in ok]
            else:
                out += ok
        if out:
            self.stats["received"] += len(out)
        return out

    def _routed(self, app: str, msgs: list[Message], callbacks: bool) -> list[Message]:
        """The posts of ``app``'s frame for the callbacks, or for the mail, that ``app`` may
        write (:attr:`writers`)."""
        routes, writers, out = self._routes, self.writers, []
        for m in msgs:
            route = routes.get(m.name, False)
            if route is False:
                route = routes[m.name] = self._route_name(m.name)
            if route is None or (not route[2] if callbacks else (route[2] or not route[1])):
                continue
            if writers and m.name in writers and app not in writers[m.name]:
                self._reject("acl", f"{m.name} in the frame of {app}: not a writer of it")
                continue
            out.append(m)
        return out

def _carried(m: Message, targets: list[LocalMember]) -> bool:
    """Whether ``m`` would survive encoding and decoding; if not, each member it was for
    counts and warns the rejection, as each Zenoh member would on decoding it."""
    try:
        wire.check_carried(m)
    except WireError as exc:
        for mem in targets:
            mem._reject(exc.reason, str(exc))
        return False
    return True


class _NoEvent:
    """The mail event of a member that nobody waits on (one thread: no lock)."""

    def set(self) -> None:
        """Nothing to wake."""

    def clear(self) -> None:
        """Nothing to reset."""

    def wait(self, timeout: float | None = None) -> bool:
        """Never blocks: there is nobody to post meanwhile."""
        return False
