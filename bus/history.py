"""Late joiners' history: every member answers queries for the latest value of each variable it
posted (or received), and a member that registers asks for them (MOOSDB's behaviour without a
MOOSDB). Functions on a :class:`bus.community.Community`; only :mod:`bus` uses them.

- :func:`ask` queries ``auv/<c>/var/<pattern>``; of the replies, the newest per variable is filed
  into the member's mail (or passed to the registration's callback), oldest first, marked as
  history so that a value already received is not delivered twice.
- :func:`answer` replies to such a query with this member's latest payloads.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable

from bus import wire
from bus.wire import Message, WireError


def ask(com, keyexpr: str, callback: Callable[[Message], None] | None) -> None:
    """Query the community for the latest values matching ``keyexpr`` (no wait; 1 s timeout)."""
    session = com._session
    if session is None:
        return
    with contextlib.suppress(Exception):
        session.get(keyexpr, _handler(com, callback), timeout=1.0)


def _handler(com, callback: Callable[[Message], None] | None):
    import zenoh

    best: dict[str, tuple[float, str, bytes]] = {}

    def on_reply(reply) -> None:
        try:
            sample = reply.ok
        except Exception:
            return
        if sample is None:
            return
        key, payload = str(sample.key_expr), sample.payload.to_bytes()
        try:
            m = wire.decode(wire.name_from_key(key), payload, 0.0)
        except WireError:
            return
        if m.name not in best or m.time >= best[m.name][0]:
            best[m.name] = (m.time, key, payload)

    def on_done() -> None:
        for _t, key, payload in sorted(best.values()):
            if callback is None:
                com._mail.append((key, payload, True))
            else:
                m = com._accept(key, payload, True)
                if m is not None:
                    callback(m)

    return zenoh.handlers.Callback(on_reply, on_done)


def answer(com, query) -> None:
    """Reply to a history query with the member's latest payload of each matching variable."""
    try:
        qk = query.key_expr
        for name, payload in list(com._latest.items()):
            key = wire.var_key(com.community, name)
            if qk.intersects(key):
                query.reply(key, payload)
    except Exception:  # a broken query must never take the app down
        pass
    finally:
        query.drop()
