"""A MOOS client in pure Python: the core-moos 10 TCP protocol, no libMOOS, no Zenoh.

- :mod:`bus.moos.protocol` — the bytes: a message (``CMOOSMsg``) and the packet of messages
  (``CMOOSCommPkt``), little-endian, and an incremental reader that never trusts a length;
- :mod:`bus.moos.clock` — MOOS time (wall × warp + skew) and the skew estimate from the
  MOOSDB's timing replies;
- :mod:`bus.moos.client` — :class:`~bus.moos.client.MoosClient`: the handshake, notify,
  register (with a period, and by wildcard), the asynchronous mail, timing messages, and
  reconnection when the MOOSDB goes away.

Used by the MOOS bridge app (``apps/moosbridge``) and the MOOS benchmark; tested against a real
MOOSDB built from the vendored core-moos source.
"""
