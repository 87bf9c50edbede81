"""The lockstep receive path of a community member: tick messages and their relayed frames.

:class:`TickReceiver` is a part of :class:`bus.community.Community` (its base class), kept in
its own module: it files the frames of each tick message into the member's mail or passes
them to its callbacks, reading only the posts the member registered for
(:func:`bus.wire.frame_scanner`), and then passes the tick on to the tick listeners (the
lockstep follower). It uses the member's registrations, type table and counters.
"""

from __future__ import annotations

import fnmatch
import math

from bus import wire
from bus.wire import Message, WireError


class TickReceiver:
    """Lockstep frames into a member's mail (mixed into :class:`bus.community.Community`)."""

    def _on_tick(self, sample) -> None:
        try:
            k, t, frames = wire.decode_tick(sample.payload.to_bytes())
        except WireError as exc:
            self._reject(exc.reason, str(exc))
            return
        self.deliver_tick(k, t, frames)

    def deliver_tick(self, k: int, t: float, frames: list[tuple[str, bytes]]) -> None:
        """File a lockstep tick's relayed frames ``[(app, frame), ...]``, then pass the tick
        ``(k, t)`` to the tick listeners (called for each tick message; ``k < 0``: the
        master's last relay or its probe, see :data:`bus.wire.PROBE`). The lockstep master
        calls it directly for its own process."""
        if self._patterns and frames:
            early: list[Message] = []  # admitted for callbacks, and wanted in the mail too
            if self._callbacks:
                for m, cbs, mail in self._frame_messages(frames, True):
                    for cb in cbs:
                        cb(m)
                    if mail:
                        early.append(m)
            if len(self._callbacks) < len(self._patterns):
                self._mail.append((early, frames, 2))
        if k == wire.FINAL_RELAY:  # not a tick: the frames of the master's last tick
            self.final_relay.set()
            return
        if k < 0:  # wire.PROBE: the master checks it can reach us; the follower answers
            for fn in self._tick_listeners:
                fn(k, t)
            return
        if self._first_tick_t is None:
            self._first_tick_t = t
        for fn in self._tick_listeners:
            fn(k, t)

    def _route(self, raw: bytes) -> tuple[str, bool, tuple] | None:
        """Where a frame line named ``raw`` goes (:meth:`_route_name`), cached by ``raw``."""
        route = self._routes[raw] = self._route_name(raw.decode("utf-8", "replace"))
        return route

    def _route_name(self, name: str) -> tuple[str, bool, tuple] | None:
        """Where a post of ``name`` goes: (name, to the mail queue, its callbacks), or None
        if no registration matches it."""
        if not any(fnmatch.fnmatchcase(name, p) for p, _a in self._patterns):
            return None
        cbs = tuple(cb for pat, cb in self._callbacks if fnmatch.fnmatchcase(name, pat))
        cb_pats = {pat for pat, _cb in self._callbacks}
        mail = any(fnmatch.fnmatchcase(name, p) for p, _a in self._patterns if p not in cb_pats)
        return (name, mail, cbs)

    def _frame_messages(self, frames: list[tuple[str, bytes]], callbacks: bool = False) -> list:
        """The accepted messages of a tick's frames ``[(app, frame), ...]`` for the mail queue
        (``callbacks=False``), or with ``callbacks=True`` ``(message, callbacks, also_mail)``
        for those with callbacks.

        Each message is admitted (duplicate, type and finiteness checks) once: by the callback
        pass (at the tick, on Zenoh's thread) if a callback registration matches it, else by
        the mail pass (:meth:`fetch_mail`).
        """
        out = []
        writers = self.writers
        routes = self._routes
        scan = self._scan
        if scan is None:
            scan = self._scan = wire.frame_scanner([p for p, _a in self._patterns])
        last, types, name_time = self._last, self._types, self._name_time
        retain = self._latest if self.retain_received else None
        me, ok = self.app, 0
        for app, frame in frames:
            for hit in scan.finditer(frame):
                raw, v, t, src, seq, body = hit.groups()
                route = routes.get(raw, False)
                if route is False:
                    route = self._route(raw)
                if route is None:
                    continue
                name, mail, cbs = route
                if (not cbs) if callbacks else (cbs or not mail):
                    continue
                if writers and name in writers and app not in writers[name]:
                    self._reject("acl", f"{name} in the frame of {app}: not a writer of it")
                    continue
                if v is not None and types.get(name) == "D":
                    # A canonical double (finite: the scan's number syntax has no NaN/inf), of a
                    # variable known to be a double: :meth:`_admit` inlined (the frame's hot path).
                    t, src, seq = float(t), src.decode(), int(seq)
                    prev = last.get((name, src))
                    if prev is not None and seq <= prev[0] and t <= prev[1]:
                        continue
                    last[(name, src)] = (seq, t)
                    if t > name_time.get(name, -math.inf):
                        name_time[name] = t
                    if retain is not None and src != me:
                        retain[name] = hit.group(0)[len(raw) + 1:]
                    ok += 1
                    m = Message(name, float(v), "D", t, src, "", seq)
                    out.append((m, cbs, mail) if callbacks else m)
                    continue
                if v is not None:  # a canonical double, parsed by the scan
                    body = hit.group(0)[len(raw) + 1:]
                    m = Message(name, float(v), "D", float(t), src.decode(), "", int(seq))
                else:
                    try:
                        m = wire.decode_fast(name, body, self.time_fn)
                    except WireError as exc:
                        self._reject(exc.reason, str(exc))
                        continue
                m = self._admit(m, body, False)
                if m is not None:
                    out.append((m, cbs, mail) if callbacks else m)
        if ok:
            self.stats["received"] += ok
        return out
