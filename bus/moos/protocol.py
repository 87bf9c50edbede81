"""The MOOS wire format of core-moos 10: messages, packets and the opening handshake.

The byte layout (little-endian ``CMOOSMsg`` and ``CMOOSCommPkt``, the ``i``/``W``/``K``
handshake after the 32-byte :data:`PROTOCOL` name) is written out in docs/moos.md ("The
bytes"). :class:`PacketReader` takes bytes as they come off the socket and returns whole
packets; it checks every length against what is left and against :data:`MAX_PACKET_BYTES`, so
that bytes from a broken or hostile peer raise :class:`ProtocolError` and nothing else.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

#: The protocol name core-moos 10 speaks ("ELKS CAN'T DANCE 2/8/10"), sent NUL-padded.
PROTOCOL = b"ELKS CAN'T DANCE 2/8/10"
PROTOCOL_BYTES = 32
#: Largest packet accepted from the peer (bytes); larger is a protocol error.
MAX_PACKET_BYTES = 64 * 1024 * 1024

NOTIFY, REGISTER, UNREGISTER = "N", "R", "U"
WILDCARD_REGISTER, WILDCARD_UNREGISTER = "*", "/"
TIMING, DATA, WELCOME, POISON, NULL, SERVER_REQUEST = "T", "i", "W", "K", ".", "Q"
DOUBLE, STRING, BINARY = "D", "S", "B"
#: Header of a packet: total bytes, message count, compressed flag.
PACKET_HEADER = struct.Struct("<iiB")
_HEAD = struct.Struct("<iicc")     # length, id, type, data type
_INT = struct.Struct("<i")
_DOUBLES = struct.Struct("<ddd")
#: The smallest message: its four header fields, five empty strings, three doubles.
MIN_MSG_BYTES = _HEAD.size + 5 * _INT.size + _DOUBLES.size


class ProtocolError(ValueError):
    """Bytes that are not the MOOS protocol (bad length, truncated field, oversized packet)."""


class Refused(ConnectionError):
    """The MOOSDB refused the client (a poison message, e.g. its name is taken)."""


@dataclass(slots=True)
class MoosMsg:
    """One MOOS message.

    Attributes
    ----------
    type: message type letter (:data:`NOTIFY` ...). key: the variable name.
    data_type: ``D``, ``S`` or ``B``. double: the double value (and time replies' DB time).
    string: the string or binary value, as bytes. time: MOOS time (s). source, aux: the
    posting client and its auxiliary text. community: the originating community.
    double2: second double. msg_id: the poster's counter.
    """

    type: str
    key: str = ""
    data_type: str = DOUBLE
    double: float = -1.0
    string: bytes = b""
    time: float = -1.0
    source: str = ""
    aux: str = ""
    community: str = ""
    double2: float = -1.0
    msg_id: int = -1

    @property
    def value(self) -> float | str | bytes:
        """The value as Python data: float (D), str (S, UTF-8 with replacement) or bytes (B)."""
        if self.data_type == DOUBLE:
            return self.double
        if self.data_type == BINARY:
            return self.string
        return self.string.decode("utf-8", "replace")


def _text(s: str) -> bytes:
    b = s.encode("utf-8")
    return _INT.pack(len(b)) + b


def encode_msg(m: MoosMsg) -> bytes:
    """The bytes of one message (its length field first)."""
    body = b"".join((
        _text(m.source), _text(m.aux), _text(m.community), _text(m.key),
        _DOUBLES.pack(m.time, m.double, m.double2), _INT.pack(len(m.string)), m.string))
    n = _HEAD.size + len(body)
    return _HEAD.pack(n, m.msg_id, m.type.encode("latin-1"), m.data_type.encode("latin-1")) + body


def encode_packet(msgs: list[MoosMsg]) -> bytes:
    """A packet of ``msgs`` (header, then each message)."""
    body = b"".join([encode_msg(m) for m in msgs])
    return PACKET_HEADER.pack(PACKET_HEADER.size + len(body), len(msgs), 0) + body


def read_welcome(w: MoosMsg) -> tuple[str, str]:
    """(community, DB host name) of the MOOSDB's answer to the handshake.

    Raises
    ------
    Refused
        A poison message (its reason in the text).
    ProtocolError
        Anything but a welcome of an asynchronous MOOSDB.
    """
    text = w.string.decode("utf-8", "replace")  # a welcome is a double with a string
    if w.type == POISON:
        raise Refused(f"refused by the MOOSDB: {text}")
    if w.type != WELCOME:
        raise ProtocolError(f"expected a welcome message, got type {w.type!r}")
    if text != "asynchronous":
        raise ProtocolError(f"the MOOSDB does not take asynchronous clients ({text!r}); "
                            "core-moos 10 or later is needed")
    host = next((kv.split("=", 1)[1] for kv in w.aux.split(",") if kv.startswith("hostname=")),
                "")
    return w.community, host


def protocol_preamble() -> bytes:
    """The 32 bytes a client sends first: the protocol name padded with NULs."""
    return PROTOCOL.ljust(PROTOCOL_BYTES, b"\0")


def notify_msg(key: str, value: float | str | bytes, time: float, source: str,
               aux: str = "", msg_id: int = -1) -> MoosMsg:
    """A notification of ``key = value`` (float → double, str → string, bytes → binary)."""
    if isinstance(value, (bytes, bytearray, memoryview)):
        return MoosMsg(NOTIFY, key, BINARY, -1.0, bytes(value), time, source, aux, "", -1.0,
                       msg_id)
    if isinstance(value, str):
        return MoosMsg(NOTIFY, key, STRING, -1.0, value.encode("utf-8"), time, source, aux, "",
                       -1.0, msg_id)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{key}: a MOOS value is a float, str or bytes, not "
                        f"{type(value).__name__}")
    return MoosMsg(NOTIFY, key, DOUBLE, float(value), b"", time, source, aux, "", -1.0, msg_id)


def _string(buf: bytes, pos: int, end: int, what: str) -> tuple[bytes, int]:
    if pos + 4 > end:
        raise ProtocolError(f"{what}: truncated length at byte {pos}")
    (n,) = _INT.unpack_from(buf, pos)
    pos += 4
    if n < 0 or pos + n > end:
        raise ProtocolError(f"{what}: length {n} at byte {pos - 4} runs past the message end")
    return buf[pos:pos + n], pos + n


def _name(b: bytes) -> str:
    return b.decode("utf-8", "replace")


def decode_msg(buf: bytes, pos: int, end: int) -> tuple[MoosMsg, int]:
    """The message starting at ``pos`` of ``buf`` (not beyond ``end``) and the position after.

    Raises
    ------
    ProtocolError
        For a length that does not fit, or a field that runs past the message's own length.
    """
    if pos + _HEAD.size > end:
        raise ProtocolError(f"message header truncated at byte {pos}")
    n, msg_id, mtype, dtype = _HEAD.unpack_from(buf, pos)
    if n < MIN_MSG_BYTES or pos + n > end:
        raise ProtocolError(f"message length {n} at byte {pos} (at least {MIN_MSG_BYTES}, "
                            f"at most {end - pos} left)")
    stop = pos + n
    p = pos + _HEAD.size
    src, p = _string(buf, p, stop, "source")
    aux, p = _string(buf, p, stop, "source aux")
    comm, p = _string(buf, p, stop, "community")
    key, p = _string(buf, p, stop, "key")
    if p + _DOUBLES.size > stop:
        raise ProtocolError(f"doubles truncated at byte {p}")
    t, d, d2 = _DOUBLES.unpack_from(buf, p)
    sval, p = _string(buf, p + _DOUBLES.size, stop, "string value")
    m = MoosMsg(mtype.decode("latin-1"), _name(key), dtype.decode("latin-1"), d, sval, t,
                _name(src), _name(aux), _name(comm), d2, msg_id)
    return m, stop  # the declared length governs (as libMOOS): trailing bytes are skipped


def _packet_at(buf: bytes, pos: int, total: int) -> list[MoosMsg]:
    """The messages of the packet of ``total`` bytes at ``pos`` (its length already checked)."""
    _total, count, compressed = PACKET_HEADER.unpack_from(buf, pos)
    if compressed:
        raise ProtocolError(f"compressed packets are not supported (flag {compressed})")
    if count < 0 or count * MIN_MSG_BYTES > total - PACKET_HEADER.size:
        raise ProtocolError(f"{count} messages cannot fit in a packet of {total} bytes")
    msgs, p, end = [], pos + PACKET_HEADER.size, pos + total
    for _ in range(count):
        m, p = decode_msg(buf, p, end)
        msgs.append(m)
    return msgs


class PacketReader:
    """Reassembles packets from a byte stream.

    Bytes of an unfinished packet wait in a buffer until the packet's declared length has
    arrived (a large packet in many reads is copied once, not once per read).

    Parameters
    ----------
    max_packet:
        Largest packet accepted (bytes).
    """

    def __init__(self, max_packet: int = MAX_PACKET_BYTES) -> None:
        self.max_packet = int(max_packet)
        self._buf = bytearray()
        self._need = 4  # bytes the buffer must hold before a packet can complete

    def _length(self, data: bytes, pos: int) -> int:
        (total,) = _INT.unpack_from(data, pos)
        if total < PACKET_HEADER.size or total > self.max_packet:
            raise ProtocolError(f"packet length {total} (from {PACKET_HEADER.size} to "
                                f"{self.max_packet} bytes)")
        return total

    def feed(self, data: bytes) -> list[list[MoosMsg]]:
        """Add ``data``; returns the packets completed by it, each a list of messages.

        Raises
        ------
        ProtocolError
            The stream cannot be MOOS (the reader is then unusable: drop the connection).
        """
        buf = self._buf
        if buf:
            buf += data
            if self._need == 4 and len(buf) >= 4:
                self._need = self._length(buf, 0)
            if len(buf) < self._need:
                return []
            data = bytes(buf)
            buf.clear()
        out, pos, n = [], 0, len(data)
        while n - pos >= 4:
            total = self._length(data, pos)
            if n - pos < total:
                break
            out.append(_packet_at(data, pos, total))
            pos += total
        if pos < n:
            buf += data[pos:]
            self._need = self._length(buf, 0) if len(buf) >= 4 else 4
        return out

    @property
    def pending(self) -> int:
        """Bytes received that do not yet make a whole packet."""
        return len(self._buf)


def finite_or(x: float, default: float) -> float:
    """``x`` if finite, else ``default`` (for times from the peer)."""
    return x if math.isfinite(x) else default
