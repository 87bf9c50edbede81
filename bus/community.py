"""A MOOS-style community of processes on Zenoh, with no central process.

:class:`Community` is one app's membership: ``notify`` posts a variable, ``register`` subscribes
to a name or wildcard pattern, ``fetch_mail`` returns the mail received since the last call in
time order. The MOOSDB semantics are kept without a database process (the latest value on
register, types fixed by the first write, liveliness tokens), and the first member of a
community takes the rendezvous port: docs/bus.md ("A community without a MOOSDB").
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import replace

from bus import history, liveliness, wire
from bus.member import Member
from bus.netconf import (
    DEFAULT_PORT,
    NetConfig,
    listening,
    make_zenoh_config,
    rendezvous_endpoint,
    socket_dir,
    sweep_stale,
    unix_endpoint,
)
from bus.wire import Message

_OPEN_LOCK = threading.Lock()


def direct(fn: Callable):
    """A Zenoh callback run on the network thread itself (``indirect=False``).

    Zenoh-python's default runs each subscriber's callbacks on its own Python thread, which
    loses the order between subscribers; run directly, one peer's messages reach all our
    subscribers in the order they were sent (the lockstep clock relies on it), and a thread
    hop is saved. Such callbacks must be short and must not block. The network thread keeps
    one Python thread state from its first callback on (:func:`_keep_thread_state`).
    """
    import zenoh

    def run(sample, _fn=fn, _kept=_THREAD) -> None:
        try:
            _kept.state  # noqa: B018 (set once this thread's Python state is kept)
        except AttributeError:
            _keep_thread_state()
        _fn(sample)

    return zenoh.handlers.Callback(run, indirect=False)


_THREAD = threading.local()


def _keep_thread_state() -> None:
    """Keep the calling (Zenoh network) thread's Python thread state for the process's life.

    Zenoh's threads are not Python's: each callback's ``PyGILState_Ensure``/``Release`` made
    and destroyed a thread state, with its frame stack, every time (a third of a hop's time:
    docs/speed.md). One more ``PyGILState_Ensure``, never released, keeps the count above
    zero, so later callbacks only take the GIL (CPython's documented way for a foreign thread
    that calls in repeatedly). Elsewhere than CPython nothing is done.
    """
    _THREAD.state = True
    if sys.implementation.name == "cpython":
        import ctypes

        ctypes.pythonapi.PyGILState_Ensure()


class Community(Member):
    """One app's membership of a community; use as a context manager.

    Parameters
    ----------
    app:
        This app's name (the ``source`` of everything it posts; its liveliness token).
    community:
        Community name: the key prefix ``auv/<community>/`` isolates concurrent runs.
    net:
        Network settings. With no ``connect`` endpoints the loopback rendezvous on ``port``
        is used.
    port:
        Rendezvous port on 127.0.0.1 (default :data:`bus.netconf.DEFAULT_PORT`).
    time_fn:
        Returns community time (s); used for posting and for payloads without a time.
    retain_received:
        Also answer late joiners' queries with the latest values this member received.
    frame_mode:
        Lockstep: collect this tick's posts in a frame (:meth:`take_frame`) that the clock
        sends as the app's end-of-tick marker, instead of one put per post.
    period:
        Lockstep: the app's period in ticks; it receives the ticks of its period group only
        (``clock/tick/p<period>``). Members not in frame mode receive every tick.
    relay_ticks:
        Subscribe to the lockstep ticks' relayed frames (False in the process of the
        master, which hands them over with :meth:`deliver_tick`).
    """

    _sockets = 0  # members of this process with a Unix socket of their own (for its name)

    def __init__(
        self,
        app: str,
        community: str = "default",
        *,
        net: NetConfig | None = None,
        port: int = DEFAULT_PORT,
        time_fn: Callable[[], float] = time.time,
        retain_received: bool = True,
        frame_mode: bool = False,
        period: int = 1,
        relay_ticks: bool = True,
    ) -> None:
        super().__init__(app, community, time_fn=time_fn, retain_received=retain_received,
                         frame_mode=frame_mode, period=period,
                         writers=net.security.writers if net and net.security else None)
        self.net = net or NetConfig()
        self.port = port
        self.relay_ticks = relay_ticks
        self._session = None
        self._publishers: dict[str, object] = {}
        self._subs: list[object] = []
        self._keep: list[object] = []
        self._frame_sub = None
        self._joined = False
        self._timers: list[threading.Timer] = []

    # -- session -------------------------------------------------------------------------
    def __enter__(self) -> Community:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self) -> None:
        """Open the Zenoh session and declare the liveliness token and the history queryable."""
        import zenoh

        net = self.net
        self._joined = True
        if not net.connect and net.config_file is None:
            rv = rendezvous_endpoint(self.port)
            # on one machine, Unix sockets beside the TCP ones if asked (NetConfig.unix_sockets)
            sockets = socket_dir() if net.unix_sockets and net.listen == NetConfig.listen \
                else None
            rv_unix = unix_endpoint(sockets, self.community, self.port) if sockets else None
            first = replace(net, listen=(rv, rv_unix) if rv_unix else (rv,))
            with _OPEN_LOCK:
                try:
                    self._session = zenoh.open(make_zenoh_config(first))
                    self._joined = False
                except Exception as exc:  # the port is taken: someone else is first
                    if "in use" not in str(exc).lower() and "bind" not in str(exc).lower():
                        raise
                    joiner = replace(net, connect=(rv,))
                    if rv_unix:
                        # our own socket first: peers that meet by gossip take the first
                        # locator that answers
                        sweep_stale(sockets)
                        Community._sockets += 1
                        own = unix_endpoint(sockets, self.community, self.port,
                                            f"{os.getpid()}-{Community._sockets}")
                        joiner = replace(net, listen=(own, *net.listen),
                                         connect=(rv_unix,) if listening(rv_unix) else (rv,))
                    self._session = zenoh.open(make_zenoh_config(joiner))
        else:
            self._session = zenoh.open(make_zenoh_config(net))
        s = self._session
        base = f"{wire.PREFIX}/{self.community}"
        if self._joined:
            # Wait (briefly) for the link to the community, so that the first history query
            # and the first posts reach the members already there.
            deadline = time.monotonic() + 2.0
            while not (list(s.info.peers_zid()) or list(s.info.routers_zid())):
                if time.monotonic() > deadline:
                    break
                time.sleep(0.005)
        self._keep.append(s.liveliness().declare_token(f"{base}/alive/{self.app}"))
        self._keep.append(s.declare_queryable(f"{base}/var/**", self._on_query, complete=False))

    def close(self) -> None:
        """Undeclare everything and close the session (idempotent, never hangs on callbacks)."""
        s, self._session = self._session, None
        if s is None:
            return
        for tm in self._timers:
            tm.cancel()
        for obj in [*self._subs, *self._keep, *self._publishers.values()]:
            with contextlib.suppress(Exception):
                obj.undeclare()  # type: ignore[attr-defined]
        self._subs.clear()
        self._keep.clear()
        self._publishers.clear()
        s.close()

    @property
    def session(self):
        """The open :class:`zenoh.Session` (for :mod:`bus` internals such as the clock)."""
        if self._session is None:
            raise RuntimeError("community session is not open")
        return self._session

    # -- posting (the checks and counters: bus.member.Member.notify) ----------------------
    def _prepare(self, name: str) -> None:
        if self.frame_mode:
            super()._prepare(name)
        elif name not in self._publishers:
            self._declare_publisher(wire.check_name(name))

    def _post_double(self, name: str, value: float, t: float) -> bool:
        pub = None if self.frame_mode else self._publishers.get(name)
        if pub is None and not self.frame_mode:
            return False
        self._seq += 1
        body = wire.encode_double(value, t, self._src_json, self._seq)
        self._latest[name] = body
        if pub is None:
            self._frame.append(b"%s %s" % (name.encode(), body))
        else:
            pub.put(body)  # type: ignore[attr-defined]
        return True

    def _post(self, msg: Message) -> None:
        if self.frame_mode:
            line = wire.frame_line(msg)
            self._frame.append(line)
            self._latest[msg.name] = line[len(msg.name) + 1:]
        else:
            payload = wire.encode(msg)
            self._latest[msg.name] = payload  # one dict store: atomic under the GIL
            self._publishers[msg.name].put(payload)  # type: ignore[attr-defined]

    def _declare_publisher(self, name: str):
        import zenoh

        pub = self.session.declare_publisher(
            wire.var_key(self.community, name),
            congestion_control=zenoh.CongestionControl.BLOCK,
            reliability=zenoh.Reliability.RELIABLE,
            express=True,
        )
        self._publishers[name] = pub
        return pub

    # -- registering ---------------------------------------------------------------------
    def register(self, pattern: str, *, allow_nonfinite: bool = False,
                 callback: Callable[[Message], None] | None = None,
                 history: bool = True) -> None:
        """Subscribe to a variable name or wildcard pattern (``NAV_*``, ``*``).

        Parameters
        ----------
        pattern:
            A name, or a pattern where ``*`` matches any characters.
        allow_nonfinite:
            Accept NaN/inf doubles on these variables (rejected by default).
        callback:
            If given, each accepted message is passed to it at once from Zenoh's thread instead
            of waiting in the mail queue (for latency-critical tools; keep it short).
        history:
            Ask the community for the latest value of each matching variable already posted.
        """
        keyexpr = wire.pattern_key(self.community, pattern)
        self._add_pattern(pattern, allow_nonfinite, callback)
        self._ensure_frame_sub()
        if callback is None:
            def handler(sample, _q=self._mail) -> None:
                _q.append((str(sample.key_expr), sample.payload.to_bytes(), False))
        else:
            def handler(sample, _cb=callback) -> None:
                m = self._accept(str(sample.key_expr), sample.payload.to_bytes(), False)
                if m is not None:
                    _cb(m)
        self._subs.append(self.session.declare_subscriber(keyexpr, direct(handler)))
        if history:
            # Ask now, and again shortly: declarations of members met moments ago may still
            # be on their way. Repeated answers are dropped as duplicates.
            self._ask_history(keyexpr, callback)
            for delay in (0.25, 1.0):
                tm = threading.Timer(delay, self._ask_history, (keyexpr, callback))
                tm.daemon = True
                self._timers.append(tm)
                tm.start()

    def add_tick_listener(self, fn: Callable[[int, float], None]) -> None:
        """Call ``fn(k, t)`` for every lockstep tick, after its relayed mail is queued."""
        super().add_tick_listener(fn)
        self._ensure_frame_sub()

    def _ensure_frame_sub(self) -> None:
        if self._frame_sub is None and self.relay_ticks:
            # a lockstep app gets its period group's ticks only; observers every tick's frames
            key = f"{wire.PREFIX}/{self.community}/clock/tick"
            self._frame_sub = self.session.declare_subscriber(
                f"{key}/p{self.period}" if self.frame_mode else key, direct(self._on_tick))
            self._subs.append(self._frame_sub)

    def _ask_history(self, keyexpr: str, callback: Callable[[Message], None] | None) -> None:
        history.ask(self, keyexpr, callback)

    def _on_query(self, query) -> None:
        history.answer(self, query)

    # -- liveliness ----------------------------------------------------------------------
    def watch_alive(self, on_change: Callable[[str, bool, float], None]) -> None:
        """Call ``on_change(app, alive, monotonic_time)`` on every join and death, with history."""
        self._keep.append(liveliness.watch(self.session, self.community, on_change))

    def alive(self, timeout: float = 1.0) -> list[str]:
        """Names of the apps alive now (a liveliness query)."""
        return liveliness.alive(self.session, self.community, timeout)
