"""What every community member is, whatever carries its messages: posting, registering, mail.

:class:`Member` is the common base of :class:`bus.community.Community` (a member on Zenoh) and
:class:`bus.local.LocalMember` (a member of an in-memory community, :mod:`bus.local`). It
holds a member's state — its registrations, the type table (the kind of each variable fixed by
the first value seen), the duplicate and time bookkeeping, the mail queue, the lockstep frame,
the counters — and the one implementation of

- :meth:`notify`: the kind check against the first value seen, the sequence number and the
  counters; the carrier only sends (:meth:`_post_double`, :meth:`_post`);
- registration bookkeeping (:meth:`_add_pattern`); the carrier subscribes;
- admission and the mail (:class:`bus.mailbox.Mailbox`) and the lockstep tick messages
  (:class:`bus.tick_receiver.TickReceiver`), both mixed in here.
"""

from __future__ import annotations

import collections
import math
import threading
from collections.abc import Callable

from bus import wire
from bus.mailbox import Mailbox
from bus.tick_receiver import TickReceiver
from bus.wire import Message


class Member(TickReceiver, Mailbox):
    """A member's state and its carrier-independent behaviour (see the module docstring).

    Parameters
    ----------
    app:
        This app's name (the ``source`` of everything it posts).
    community:
        Community name.
    time_fn:
        Returns community time (s); used for posting and for payloads without a time.
    retain_received:
        Keep the latest payload of each variable received (for late joiners' queries).
    frame_mode:
        Lockstep: collect this tick's posts in a frame (:meth:`take_frame`).
    period:
        Lockstep: the app's period in ticks.
    writers:
        Variable -> apps allowed to post it, checked on relayed lockstep frames.
    """

    def __init__(self, app: str, community: str, *, time_fn: Callable[[], float],
                 retain_received: bool = True, frame_mode: bool = False, period: int = 1,
                 writers: dict | None = None) -> None:
        self.writers = dict(writers or {})
        self.app = wire.check_name(app)
        self._src_json = wire.json_text(self.app)
        self.community = wire.check_community(community)
        self.time_fn = time_fn
        self.retain_received = retain_received
        self.period = max(1, int(period))
        self._mail: collections.deque = collections.deque()
        self._latest: dict[str, bytes] = {}
        self._types: dict[str, str] = {}
        self._patterns: list[tuple[str, bool]] = []
        self._last: dict[tuple[str, str], tuple[int, float]] = {}
        self._held: list[Message] = []
        #: Lockstep: community time of the first tick this member received. The frames carry
        #: everything posted from then on, so history replies that new are dropped: otherwise
        #: a reply racing the frames would move a message into another tick's batch.
        self._first_tick_t: float | None = None
        #: Set once the lockstep master's last relay (``k = -1``, sent before it stops the
        #: apps) has been filed into the mail.
        self.final_relay = threading.Event()
        self._seq = 0
        self.frame_mode = frame_mode
        self._frame: list = []
        self._callbacks: list[tuple[str, Callable[[Message], None]]] = []
        #: A frame line's name -> (name, for the mail queue, callbacks), or None for a name
        #: nobody here registered (rebuilt on every registration).
        self._routes: dict = {}
        #: Frame mode: finds the lines of registered names (:func:`bus.wire.frame_scanner`).
        self._scan = None
        self._tick_listeners: list[Callable[[int, float], None]] = []
        self._name_time: dict[str, float] = {}
        self.stats: collections.Counter[str] = collections.Counter()
        self.warnings: collections.deque[str] = collections.deque(maxlen=50)

    # -- posting -------------------------------------------------------------------------
    def notify(self, name: str, value: float | str | bytes, t: float | None = None,
               aux: str = "") -> bool:
        """Post ``name = value``; returns False (counted and warned) if the kind does not match.

        Parameters
        ----------
        name:
            Variable name.
        value:
            float/int (double), str (string) or bytes (binary).
        t:
            Community time of the post (default: now).
        aux:
            Auxiliary source text (MOOS ``src:aux``).
        """
        if type(value) is float and not aux and self._types.get(name) == "D":
            # the common post (a double of a known double variable)
            tt = self.time_fn() if t is None else float(t)
            if math.isfinite(value) and math.isfinite(tt) and self._post_double(name, value, tt):
                self.stats["sent"] += 1
                return True
        self._prepare(name)
        kind = "D" if type(value) is float else wire.kind_of(value)
        fixed = self._types.setdefault(name, kind)
        if fixed != kind:
            self._reject("type", f"notify {name}: {wire.KIND_NAMES[kind]} value but the variable"
                         f" is {wire.KIND_NAMES[fixed]}")
            return False
        self._seq += 1
        self._post(Message(name, value, kind, self.time_fn() if t is None else float(t),
                           self.app, aux, self._seq))
        self.stats["sent"] += 1
        return True

    def notify_many(self, items, t: float | None = None) -> int:
        """:meth:`notify` of each ``(name, value)`` of ``items``, in order, all at community
        time ``t`` (default: now); returns how many were posted. The common posts (finite
        doubles of known double variables) are checked here and sent in runs
        (:meth:`_post_doubles`), counted once per run."""
        tt = self.time_fn() if t is None else float(t)
        types, isfinite = self._types, math.isfinite
        finite_t = isfinite(tt)
        run: list[tuple[str, float]] = []
        n = 0
        for name, value in items:
            if type(value) is float and finite_t and types.get(name) == "D" and isfinite(value):
                run.append((name, value))
                continue
            if run:
                n += self._post_doubles(run, tt)
                run = []
            n += self.notify(name, value, tt)
        if run:
            n += self._post_doubles(run, tt)
        return n

    def _post_doubles(self, run: list[tuple[str, float]], t: float) -> int:
        """Send a run of common posts (:meth:`_post_double`; those it cannot send take
        :meth:`notify`'s general path), count them; returns how many were posted."""
        n = 0
        for name, value in run:
            if self._post_double(name, value, t):
                self.stats["sent"] += 1
                n += 1
            else:
                n += self.notify(name, value, t)
        return n

    def _prepare(self, name: str) -> None:
        """Before a post on the general path: check a name not seen yet (raises WireError)."""
        if name not in self._types:
            wire.check_name(name)

    def _post_double(self, name: str, value: float, t: float) -> bool:
        """Send a finite double of a known double variable (the common post), taking the next
        sequence number; False if this carrier cannot here (the general path then runs)."""
        raise NotImplementedError

    def _post(self, msg: Message) -> None:
        """Send a post of the general path (its sequence number taken)."""
        raise NotImplementedError

    def take_frame(self) -> list:
        """The posts collected since the last call (frame mode)."""
        frame, self._frame = self._frame, []
        return frame

    # -- registering ---------------------------------------------------------------------
    def _add_pattern(self, pattern: str, allow_nonfinite: bool,
                     callback: Callable[[Message], None] | None) -> None:
        """Record a registration (the carrier subscribes); the routes are rebuilt."""
        self._patterns.append((pattern, allow_nonfinite))
        self._routes.clear()
        self._scan = None
        if callback is not None:
            self._callbacks.append((pattern, callback))

    def add_tick_listener(self, fn: Callable[[int, float], None]) -> None:
        """Call ``fn(k, t)`` for every lockstep tick, after its relayed mail is queued."""
        self._tick_listeners.append(fn)
