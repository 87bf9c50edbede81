"""A MOOS client's outbox: posts handed over at once, sent by a thread of its own.

:class:`~bus.moos.client.MoosClient` sends a post from the caller's thread by default. A caller
that must never wait — the MOOS bridge posts from Zenoh's thread, and a MOOSDB that stops
reading would fill the socket and stall that thread, and with it the whole app's Zenoh — gives
the client an :class:`Outbox` instead: ``put`` appends and returns, the outbox's thread sends
everything waiting as one packet (as libMOOS's writing thread does). Bounded: past ``limit``
waiting messages the oldest are dropped and counted, never the caller blocked.
"""

from __future__ import annotations

import collections
import threading
from collections.abc import Callable

from bus.moos import protocol as P


class Outbox:
    """Messages waiting to be sent, and the thread that sends them.

    Parameters
    ----------
    send:
        ``send(packet_bytes, n_messages)``; it counts what it sends or loses (not connected).
    on_drop:
        ``on_drop("outbox_full", n)`` for the oldest messages dropped beyond ``limit``.
    limit:
        Most messages waiting; older ones are dropped beyond it.
    name:
        The thread's name.
    """

    def __init__(self, send: Callable[[bytes, int], object], on_drop: Callable[[str, int], None],
                 limit: int = 100_000, name: str = "moos-outbox") -> None:
        self._send, self._on_drop, self.limit = send, on_drop, int(limit)
        self._q: collections.deque[P.MoosMsg] = collections.deque()
        self._ready = threading.Condition()
        self._closed = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def put(self, msgs: list[P.MoosMsg]) -> None:
        """Queue ``msgs`` for sending (never blocks on the network)."""
        with self._ready:
            self._q.extend(msgs)
            over = len(self._q) - self.limit
            for _ in range(max(0, over)):
                self._q.popleft()
            self._ready.notify()
        if over > 0:
            self._on_drop("outbox_full", over)

    def close(self, timeout: float = 1.0) -> None:
        """Stop the thread (what is still waiting is not sent)."""
        with self._ready:
            self._closed = True
            self._ready.notify()
        self._thread.join(timeout)

    def __len__(self) -> int:
        return len(self._q)

    def _run(self) -> None:
        while True:
            with self._ready:
                while not self._q and not self._closed:
                    self._ready.wait()
                if self._closed:
                    return
                batch = list(self._q)
                self._q.clear()
            self._send(P.encode_packet(batch), len(batch))
