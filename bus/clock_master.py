"""The lockstep clock master: advances a community in fixed ticks (see :mod:`bus.clock`).

The master waits for every expected app to announce itself, then publishes tick after tick,
each only once every live app scheduled at the previous one has sent its end-of-tick frame,
and relays those frames to the apps at their next ticks. :meth:`LockstepMaster.run_inline`
starts each tick from the Zenoh callback that completes the previous one.
"""

from __future__ import annotations

import contextlib
import json
import threading
import time
from collections.abc import Callable

from bus import wire
from bus.clock import reliable_publisher
from bus.community import direct


class LockstepMaster:
    """Advances a lockstep community in ticks of ``dt`` seconds (see :mod:`bus.clock`).

    Parameters
    ----------
    session:
        An open Zenoh session (the launcher's).
    community:
        Community name.
    dt:
        Tick length (s of community time).
    expected:
        Names of the apps that must be ready before the first tick.
    local:
        The :class:`bus.community.Community` of this process, if it observes the ticks: it
        is handed each tick's frames directly (make it with ``relay_ticks=False``).
    """

    def __init__(self, session, community: str, dt: float, expected: list[str],
                 local=None) -> None:
        import zenoh

        if not 0.0 < dt <= 10.0:
            raise ValueError(f"lockstep tick must be in (0, 10] s, got {dt}")
        self.session = session
        self.local = local
        self.dt = float(dt)
        self.base = f"{wire.PREFIX}/{community}/clock"
        self.expected = set(expected)
        self.periods: dict[str, int] = {}
        self.done: dict[str, int] = {}
        self.dead: set[str] = set()
        self._frames: list[tuple[str, bytes]] = []
        #: Per period (ticks): the frames since that period's last tick (sent at its next one).
        self._pending: dict[int, list[tuple[str, bytes]]] = {}
        self._outstanding: set[str] = set()
        #: Apps that answered a probe on their tick key (before the first tick).
        self._probed: set[str] = set()
        #: Inline mode (:meth:`run_inline`): whether to start the tick after ``t``, or None.
        self._keep_going: Callable[[float], bool] | None = None
        self._sending = False
        self._app_pubs: dict[int, object] = {}
        #: Per app: summed seconds from a tick's publication to the app's end-of-tick frame.
        self.latency: dict[str, float] = {}
        self._tick_sent = time.perf_counter()
        self.k = -1
        self._cond = threading.Condition()
        self._zenoh = zenoh
        self._tick_pub = reliable_publisher(session, f"{self.base}/tick")
        self._keep = [
            session.declare_subscriber(f"{self.base}/ready/*", self._on_ready),
            session.declare_subscriber(f"{self.base}/done/*", direct(self._on_done)),
            session.liveliness().declare_subscriber(
                f"{wire.PREFIX}/{community}/alive/*", self._on_alive, history=True),
        ]

    def _on_ready(self, sample) -> None:
        name = str(sample.key_expr).rsplit("/", 1)[-1]
        try:
            ready = json.loads(sample.payload.to_bytes())
            period = max(1, int(ready["period"]))
            probed = ready.get("probe") is True
        except (ValueError, KeyError, TypeError, AttributeError):
            return
        with self._cond:
            self._pending.setdefault(period, [])
            self.periods[name] = period
            if probed:
                self._probed.add(name)
            self._cond.notify_all()

    def _on_done(self, sample) -> None:
        name = str(sample.key_expr).rsplit("/", 1)[-1]
        payload = sample.payload.to_bytes()
        try:
            k = wire.frame_tick(payload)
        except ValueError:
            return
        now = time.perf_counter()
        with self._cond:
            self._frames.append((name, payload))
            self.latency[name] = self.latency.get(name, 0.0) + (now - self._tick_sent)
            self.done[name] = max(k, self.done.get(name, -1))
            if name in self._outstanding and k >= self.k:
                self._outstanding.discard(name)
                if not self._outstanding and self._keep_going is None:
                    self._cond.notify_all()  # the last of the tick: wake the master once
        if self._keep_going is not None and not self._outstanding:
            self._advance()

    def _on_alive(self, sample) -> None:
        name = str(sample.key_expr).rsplit("/", 1)[-1]
        with self._cond:
            if sample.kind == self._zenoh.SampleKind.DELETE:
                self.dead.add(name)
                self.periods.pop(name, None)
                for p in set(self._pending) - set(self.periods.values()):
                    del self._pending[p]  # no app of that period left
                self._outstanding.discard(name)
            else:
                self.dead.discard(name)  # back (restarted); it announces its period again
            self._cond.notify_all()
        if self._keep_going is not None and not self._outstanding:
            self._advance()

    def wait_ready(self, timeout: float, probe_every: float = 0.02) -> list[str]:
        """Wait until every expected app announced itself and answered a probe sent on its
        tick key (so the first tick will reach it); returns the missing ones (if any)."""
        deadline = time.monotonic() + timeout
        probe = wire.encode_tick(wire.PROBE, 0.0, [])
        next_probe = 0.0
        with self._cond:
            while True:
                missing = sorted(self.expected - (set(self.periods) & self._probed))
                now = time.monotonic()
                if not missing or now >= deadline:
                    return missing
                if now >= next_probe:  # at most one round per probe_every: answers wake us
                    next_probe = now + probe_every
                    periods = {p for a, p in self.periods.items() if a not in self._probed}
                    self._cond.release()
                    try:
                        for p in periods:
                            self._group_pub(p).put(probe)
                    finally:
                        self._cond.acquire()
                self._cond.wait(max(0.0, next_probe - time.monotonic()))

    def _group_pub(self, p: int):
        """The publisher of the tick messages of period ``p``."""
        pub = self._app_pubs.get(p)
        if pub is None:
            pub = self._app_pubs[p] = reliable_publisher(self.session, f"{self.base}/tick/p{p}")
        return pub

    def step(self, stop: threading.Event | None = None, timeout: float = 30.0) -> bool:
        """Publish the next tick and wait until every app scheduled at it is done.

        Returns False if an app neither finished nor died within ``timeout`` s.
        """
        with self._cond:
            k, t, frames, deliveries = self._prepare()
            scheduled = [a for a, p in self.periods.items() if k % p == 0]
        self._send(k, t, frames, deliveries)
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                waiting = [a for a in scheduled
                           if a not in self.dead and self.done.get(a, -1) < k]
                if not waiting:
                    break
                if (stop is not None and stop.is_set()) or time.monotonic() >= deadline:
                    return False
                self._cond.wait(0.05)
        return True

    def _prepare(self) -> tuple[int, float, list, dict[int, list]]:
        """Start tick ``k + 1`` (locked): its frames, deliveries and the apps it waits for."""
        self.k += 1
        k = self.k
        frames, self._frames = sorted(self._frames), []
        deliveries = self._take_pending(frames, [p for p in self._pending if k % p == 0])
        self._outstanding = {a for a, p in self.periods.items() if k % p == 0
                             and a not in self.dead and self.done.get(a, -1) < k}
        self._tick_sent = time.perf_counter()
        return k, round(k * self.dt, 9), frames, deliveries

    def _advance(self) -> None:
        """Inline mode: start the next tick if the current one is complete (any thread).

        Called by the callback that completes a tick (the last frame, or a death), so ticks
        follow one another with no wake-up of the main thread. One thread sends at a time;
        a tick completed while another thread was sending is started by that thread.
        """
        while True:
            with self._cond:
                keep = self._keep_going
                if keep is None or self._sending or self._outstanding:
                    return
                if not keep(self.t):
                    self._keep_going = None
                    self._cond.notify_all()
                    return
                self._sending = True
                k, t, frames, deliveries = self._prepare()
            try:
                self._send(k, t, frames, deliveries)
            finally:
                with self._cond:
                    self._sending = False
                    if self._keep_going is None:
                        self._cond.notify_all()  # run_inline may wait for the last send

    def run_inline(self, keep_going: Callable[[float], bool], stop: threading.Event,
                   on_poll: Callable[[float], None] | None = None, poll: float = 0.05,
                   stall_timeout: float = 10.0) -> bool:
        """Tick while ``keep_going(t)`` is true after each complete tick at ``t``.

        Each tick is started by the Zenoh callback that completes the previous one (the
        last app's frame, or its death), so the master's main thread is not woken per tick:
        it calls ``on_poll(t)`` every ``poll`` s (watchdog, progress) and returns when
        ``keep_going`` said no or ``stop`` was set (True), or when no tick completed for
        ``stall_timeout`` s (False). ``keep_going`` runs on Zenoh's thread: keep it short.
        The same sequence of ticks as :meth:`step` in a loop, so runs stay deterministic.
        """
        def keep(t: float) -> bool:
            return not stop.is_set() and keep_going(t)

        with self._cond:
            self._keep_going = keep
        self._advance()
        last_k, last_change, ok = self.k, time.monotonic(), True
        with self._cond:
            while self._keep_going is not None:
                self._cond.wait(poll)
                if self._keep_going is None:
                    break
                k = self.k
                self._cond.release()
                try:
                    if on_poll is not None:
                        on_poll(self.t)
                finally:
                    self._cond.acquire()
                now = time.monotonic()
                if k != last_k:
                    last_k, last_change = k, now
                elif now - last_change > stall_timeout or stop.is_set():
                    ok = stop.is_set()
                    break
            self._keep_going = None
            while self._sending:
                self._cond.wait(poll)
        return ok

    def wait_done(self, timeout: float) -> bool:
        """Wait until every live app scheduled at the last tick has sent its frame."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                k = self.k
                waiting = [a for a, p in self.periods.items()
                           if k % p == 0 and a not in self.dead and self.done.get(a, -1) < k]
                if not waiting:
                    return True
                if time.monotonic() >= deadline:
                    return False
                self._cond.wait(0.05)

    def flush(self) -> None:
        """Relay the frames of the last tick without starting a new one (at the end of a run).

        The message has ``k = -1``: members file its posts into their mail, and no app iterates.
        """
        with self._cond:
            frames, self._frames = sorted(self._frames), []
            deliveries = self._take_pending(frames, list(self._pending))
        self._send(-1, round(max(self.k, 0) * self.dt, 9), frames, deliveries)

    def _take_pending(self, frames: list, periods: list[int]) -> dict[int, list]:
        """Add ``frames`` to every period's pending frames; take those of ``periods`` (locked)."""
        out = {}
        for pending in self._pending.values():
            pending.extend(frames)
        for p in periods:
            if p in self._pending:
                out[p], self._pending[p] = self._pending[p], []
        return out

    def _send(self, k: int, t: float, frames: list, deliveries: dict[int, list]) -> None:
        """Put the observers' tick and each scheduled period group's tick message."""
        everything = wire.encode_tick(k, t, frames)
        if self.local is not None:
            self.local.deliver_tick(k, t, frames)
        self._tick_pub.put(everything)
        for p, mine in sorted(deliveries.items()):
            self._group_pub(p).put(everything if mine == frames else wire.encode_tick(k, t, mine))

    @property
    def t(self) -> float:
        """Community time of the last tick (s)."""
        return max(self.k, 0) * self.dt

    def run(self, until: float, stop: threading.Event,
            on_tick: Callable[[float], bool] | None = None) -> float:
        """Tick until community time ``until``, ``stop`` is set, or ``on_tick(t)`` returns False."""
        while not stop.is_set() and self.t < until:
            if not self.step(stop):
                break
            if on_tick is not None and not on_tick(self.t):
                break
        return self.t

    def close(self) -> None:
        """Undeclare the master's subscribers and publisher."""
        for obj in [*self._keep, self._tick_pub, *self._app_pubs.values()]:
            with contextlib.suppress(Exception):
                obj.undeclare()
