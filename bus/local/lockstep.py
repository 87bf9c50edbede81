"""The lockstep clock of a community in one process: :class:`LocalLockstep`.

The in-process runner (``auv launch --inproc``, ``auv batch``) runs the same app classes with
the same lockstep semantics as processes on Zenoh (:mod:`bus.clock`, :mod:`bus.clock_master`,
:func:`bus.process.run_app`), in one thread: :class:`LocalLockstep` is the clock master and
every app's side of the protocol, tick for tick as docs/architecture.md ("Clocks", in one
process) describes, over members of :mod:`bus.local.member`; :meth:`LocalLockstep.finish` is
the master's last relay and the stop in the launcher's order (the logger last).

An app whose tick raises is a dead process: it leaves the schedule and the liveliness
watchers see it go.
"""

from __future__ import annotations

import contextlib
import operator
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass

from bus import wire
from bus.local.member import LocalMember, _carried
from bus.local.recorder import LocalRecorder
from bus.wire import Message

_APP = operator.itemgetter(0)


_INF = float("inf")


@dataclass
class _Entry:
    """An app in the schedule."""

    name: str
    app: object
    member: LocalMember
    period: int
    deferred: bool
    dead: bool = False


class LocalLockstep:
    """The lockstep clock of one in-memory community (see the module docstring).

    The relay routes each post once, to the members registered for its name (each member's
    inbox holds only its posts since its last tick, handed to it as frames), instead of
    every member reading every post: what the regular expression of a Zenoh member's frame
    scan does at C speed (:func:`bus.wire.frame_scanner`).

    Parameters
    ----------
    community:
        Community name.
    dt:
        Tick length (s of community time), as :class:`bus.clock_master.LockstepMaster`.
    timing:
        Sum each app's wall time per tick (:meth:`tick_ms`; two clock reads per app tick).
    """

    def __init__(self, community: str, dt: float, timing: bool = False) -> None:
        if not 0.0 < dt <= 10.0:
            raise ValueError(f"lockstep tick must be in (0, 10] s, got {dt}")
        self.community = wire.check_community(community)
        self.dt = float(dt)
        self.k = -1
        self.observer: LocalMember | None = None
        self._entries: dict[str, _Entry] = {}
        #: Period -> its apps (the periods in order in ``_periods``).
        self._groups: dict[int, list[_Entry]] = {}
        self._periods: list[int] = []
        #: The frames of the tick being run, [(app, [Message, ...]), ...].
        self._frames: list[tuple[str, list[Message]]] = []
        #: Variable name -> what files a post for each member registered for it (its inbox's
        #: ``append``, :meth:`LocalMember._filer`), and
        #: the members (rebuilt on every registration).
        self._index: dict[str, list[Callable[[Message], None]]] = {}
        self._members: dict[str, list[LocalMember]] = {}
        self._recorders: list[LocalRecorder] = []
        self._watchers: list[Callable[[str, bool, float], None]] = []
        #: App -> (tick time, exception, traceback text) of an app whose tick raised.
        self.errors: dict[str, tuple[float, BaseException, str]] = {}
        self.t = 0.0
        self._timing: dict[str, list] | None = {} if timing else None

    def _now(self) -> float:
        return self.t

    # -- members -------------------------------------------------------------------------
    def member(self, app: str, period: int = 1) -> LocalMember:
        """A new member (an app's community) ticking every ``period`` ticks."""
        if app in self._entries or (self.observer is not None and self.observer.app == app):
            raise ValueError(f"an app named {app!r} is in the community already")
        return LocalMember(self, app, self.community, time_fn=self._now, period=period)

    def add_observer(self, name: str = "launch") -> LocalMember:
        """The member that gets every tick's frames first and posts nothing (the launcher)."""
        self.observer = LocalMember(self, name, self.community, time_fn=self._now)
        self._index.clear()
        return self.observer

    def add_recorder(self, patterns: tuple[str, ...], name: str = "recorder") -> LocalRecorder:
        """A member that keeps every post matching ``patterns`` (NaN/inf allowed) and never
        ticks: after :meth:`finish` its ``take_log(path)`` holds them all, its
        ``fetch_mail()`` returns them in time order (cheaper than a callback per post)."""
        rec = LocalRecorder(self, name, self.community, time_fn=self._now)
        for p in patterns:
            rec.register(p, allow_nonfinite=True)
        self._recorders.append(rec)
        self._index.clear()
        return rec

    def add(self, app, period: int) -> None:
        """Schedule ``app`` (a started :class:`bus.app.App` on a member of :meth:`member`)."""
        e = _Entry(app.name, app, app.community, max(1, int(period)), app.lockstep_deferred)
        self._entries[e.name] = e
        self._groups.setdefault(e.period, []).append(e)
        self._periods = sorted(self._groups)
        self._index.clear()
        for fn in list(self._watchers):
            fn(e.name, True, time.monotonic())

    def watch_alive(self, on_change: Callable[[str, bool, float], None]) -> None:
        """Liveliness: joins (those so far at once) and deaths of the scheduled apps."""
        self._watchers.append(on_change)
        for e in list(self._entries.values()):
            if not e.dead:
                on_change(e.name, True, time.monotonic())

    def alive(self) -> list[str]:
        """Names of the scheduled apps that have not died."""
        return sorted(n for n, e in self._entries.items() if not e.dead)

    # -- relaying ------------------------------------------------------------------------
    def _targets(self, name: str) -> list[Callable[[Message], None]]:
        members = [e.member for e in self._entries.values() if not e.dead]
        if self.observer is not None:
            members.append(self.observer)
        members += self._recorders
        out = self._members[name] = [m for m in members if m._route_name(name) is not None]
        adds = self._index[name] = [m._filer(name) for m in out]
        return adds

    def _relay(self) -> None:
        """File the frames of the tick just run, sorted by app as the master sorts them, into
        the inboxes of the members registered for each post."""
        frames, self._frames = sorted(self._frames, key=_APP), []
        index = self._index
        for app, msgs in frames:
            for m in msgs:
                if type(m) is tuple:  # a finite double of the common path: (name, v, t, seq)
                    adds = index.get(m[0])
                    if adds is None:
                        adds = self._targets(m[0])
                    if not adds:
                        continue  # nobody registered for it: no message to make
                    m = Message(m[0], m[1], "D", m[2], app, "", m[3])
                else:
                    adds = index.get(m.name)
                    if adds is None:
                        adds = self._targets(m.name)
                    if (m.kind != "D" or not -_INF < m.time < _INF) and \
                            not _carried(m, self._members[m.name]):
                        continue
                for add in adds:
                    add(m)

    # -- ticking -------------------------------------------------------------------------
    def step(self) -> None:
        """Run tick ``k + 1``: relay the last tick's frames, step every app scheduled at it."""
        self.k += 1
        k = self.k
        t = self.t = round(k * self.dt, 9)
        self._relay()
        if self.observer is not None:
            self.observer.deliver_tick(k, t, self.observer._take_inbox())
        timing, dt = self._timing, self.dt
        for p in self._periods:
            if k % p:
                continue
            for e in self._groups[p]:
                if e.dead:
                    continue
                t0 = time.perf_counter() if timing is not None else 0.0
                e.member.deliver_tick(k, t, e.member._take_inbox())
                try:
                    self._frames.append((e.name, e.app.lockstep_tick(t, dt)))
                    if e.deferred:
                        e.app.lockstep_after(dt)
                except Exception as exc:  # the process would exit: it dies
                    self._die(e, exc)
                if timing is not None:
                    acc = timing.setdefault(e.name, [0.0, 0])
                    acc[0] += time.perf_counter() - t0
                    acc[1] += 1

    def run(self, keep_going: Callable[[float], bool],
            on_poll: Callable[[float], None] | None = None, poll_s: float = 0.5) -> None:
        """Tick while ``keep_going(t)`` is true after each complete tick at ``t`` (as
        :meth:`bus.clock_master.LockstepMaster.run_inline`); ``on_poll(t)`` every ``poll_s``
        s of wall time (progress)."""
        next_poll = time.monotonic() + poll_s
        step = self.step
        while True:
            step()
            if not keep_going(self.t):
                return
            if on_poll is not None and time.monotonic() >= next_poll:
                next_poll = time.monotonic() + poll_s
                on_poll(self.t)

    def tick_ms(self) -> dict[str, float]:
        """With ``timing``: each app's mean wall time (ms) per tick of its own, mail included."""
        return {n: round(1e3 * s / max(c, 1), 4) for n, (s, c) in sorted(
            (self._timing or {}).items())}

    def _die(self, e: _Entry, exc: BaseException) -> None:
        e.dead = True
        self.errors[e.name] = (self.t, exc, traceback.format_exc())
        self._index.clear()  # no more posts for it
        e.member._take_inbox()
        with contextlib.suppress(Exception):  # a dying app's clean-up may fail too
            e.app.on_shutdown()
        for fn in list(self._watchers):
            fn(e.name, False, time.monotonic())

    def finish(self) -> None:
        """The end of a run, as the launcher ends one: the master's last relay (the frames of
        the last tick and every member's frames since its last tick, ``k = -1``), then every
        app stopped (its ``on_shutdown``), the apps with after-tick work (the logger) last,
        after their after-tick turn with the relayed mail."""
        t = round(max(self.k, 0) * self.dt, 9)
        self._relay()
        if self.observer is not None:
            self.observer.deliver_tick(wire.FINAL_RELAY, t, self.observer._take_inbox())
        live = [e for e in self._entries.values() if not e.dead]
        for mem in [e.member for e in live]:  # a recorder's inbox waits for take_log
            mem.deliver_tick(wire.FINAL_RELAY, t, mem._take_inbox())
        for e in [*(e for e in live if not e.deferred), *(e for e in live if e.deferred)]:
            try:
                if e.deferred:
                    e.app.lockstep_after(self.dt)
                e.app.on_shutdown()
            except Exception as exc:
                e.dead = True
                self.errors[e.name] = (self.t, exc, traceback.format_exc())
