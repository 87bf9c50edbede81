"""A MOOS client over plain sockets, speaking to a core-moos 10 MOOSDB as an asynchronous
client (``MOOSAsyncCommClient``'s side of the protocol, written from its description).

:class:`MoosClient` runs one thread per client. It connects, handshakes (the protocol name,
the client's name, the MOOSDB's welcome), re-sends every registration, then reads: the
MOOSDB pushes each notification to an asynchronous client as soon as it is posted, so mail
is handed to ``on_mail`` from this thread at once. Posting (``notify``) sends one packet from
the caller's thread under a lock; ``notify_many`` sends many in one packet; with
``outbox=True`` posts are queued and sent by a thread of their own (:mod:`bus.moos.outbox`),
so that the caller never waits for the network. Every
``timing_period_s`` the client sends a timing message: the MOOSDB answers with its clock (the
skew estimate, :mod:`bus.moos.clock`) and its requested outgoing delay, and the traffic
keeps the DB from dropping a silent client. When the MOOSDB goes away (closed socket, nothing
heard for ``link_timeout_s``, a poison message, bytes that are not MOOS) the client closes the
socket, tells ``on_link`` and connects again after ``retry_s`` (doubling up to
``retry_max_s``), until :meth:`close`.
"""

from __future__ import annotations

import collections
import contextlib
import select
import socket
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable

from bus.moos import protocol as P
from bus.moos.clock import MoosClock, warp_from_db_time
from bus.moos.outbox import Outbox


class MoosClient:
    """One client of a MOOSDB (see the module docstring).

    Parameters
    ----------
    host, port:
        The MOOSDB's address.
    name:
        This client's name at the MOOSDB (the ``source`` of its posts; unique per DB).
    on_mail:
        ``on_mail(msgs)`` with the notifications of each packet (a list of
        :class:`~bus.moos.protocol.MoosMsg`), from the client's thread; keep it short.
    on_connect:
        Called after each handshake, once the registrations are re-sent.
    on_link:
        ``on_link(up, text)`` on every connection and loss, with a reason.
    warp:
        The MOOS community's time warp; 0 reads it from the MOOSDB's clock at each handshake.
    outbox:
        Queue posts for a sending thread instead of sending from the caller's thread.
    """

    def __init__(self, host: str, port: int, name: str, *,
                 on_mail: Callable[[list[P.MoosMsg]], None] | None = None,
                 on_connect: Callable[[], None] | None = None,
                 on_link: Callable[[bool, str], None] | None = None,
                 warp: float = 0.0, retry_s: float = 0.5, retry_max_s: float = 5.0,
                 connect_timeout_s: float = 2.0, link_timeout_s: float = 5.0,
                 send_timeout_s: float = 5.0, timing_period_s: float = 1.0,
                 max_packet: int = P.MAX_PACKET_BYTES, outbox: bool = False) -> None:
        if not name or any(c.isspace() for c in name):
            raise ValueError(f"bad MOOS client name {name!r} (no spaces)")
        self.host, self.port, self.name = host, int(port), name
        self.on_mail, self.on_connect, self.on_link = on_mail, on_connect, on_link
        self.fixed_warp = float(warp)
        self.clock = MoosClock(warp or 1.0)
        self.retry_s, self.retry_max_s = retry_s, retry_max_s
        self.connect_timeout_s, self.link_timeout_s = connect_timeout_s, link_timeout_s
        self.send_timeout_s, self.timing_period_s = send_timeout_s, timing_period_s
        self.max_packet = max_packet
        self.stats: collections.Counter[str] = collections.Counter()
        self.community = ""
        self.db_host = ""
        self.last_error = ""
        self.outgoing_delay_s = 0.0
        self._sock: socket.socket | None = None
        self._send_lock = threading.Lock()
        self._registrations: dict[tuple[str, str], P.MoosMsg] = {}
        self._reg_lock = threading.Lock()
        self._next_id = 0
        self._stop = threading.Event()
        self._up = threading.Event()
        self._thread: threading.Thread | None = None
        self._early: list[list[P.MoosMsg]] = []
        self._last_note = ""
        self._last_timing = 0.0
        self._outbox = Outbox(self._send_counted, self._dropped, name=f"moos-out-{name}") \
            if outbox else None

    # -- life ----------------------------------------------------------------------------
    def start(self) -> MoosClient:
        """Start the client's thread (it connects, and reconnects until :meth:`close`)."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name=f"moos-{self.name}",
                                            daemon=True)
            self._thread.start()
        return self

    def wait_connected(self, timeout: float) -> bool:
        """Block until the handshake is done (True) or ``timeout`` s pass (False)."""
        return self._up.wait(timeout)

    @property
    def connected(self) -> bool:
        """True while the link to the MOOSDB is up."""
        return self._up.is_set()

    def close(self, timeout: float = 2.0) -> None:
        """Disconnect and stop the thread (idempotent)."""
        self._stop.set()
        if self._outbox is not None:
            self._outbox.close()
        self._drop_socket()
        if self._thread is not None:
            self._thread.join(timeout)

    def __enter__(self) -> MoosClient:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- posting and registering -----------------------------------------------------------
    def notify(self, key: str, value: float | str | bytes, t: float | None = None,
               aux: str = "") -> bool:
        """Post ``key = value`` at MOOS time ``t`` (default now); False if not connected."""
        return self.notify_many([(key, value, t, aux)]) == 1

    def notify_many(self, items: Iterable[tuple[str, float | str | bytes, float | None, str]]
                    ) -> int:
        """Post ``(key, value, t, aux)`` items in one packet; returns how many were sent."""
        msgs = []
        for key, value, t, aux in items:
            self._next_id += 1
            msgs.append(P.notify_msg(key, value, self.clock.now() if t is None else t,
                                     self.name, aux, self._next_id))
        if not msgs:
            return 0
        if not self.connected:
            self.stats["dropped_offline"] += len(msgs)
            return 0
        if self._outbox is not None:
            self._outbox.put(msgs)  # counted as sent once the outbox's thread has sent them
            return len(msgs)
        return len(msgs) if self._send_counted(P.encode_packet(msgs), len(msgs)) else 0

    def _send_counted(self, data: bytes, n: int) -> bool:
        if not self._send(data):
            self.stats["dropped_offline"] += n
            return False
        self.stats["sent"] += n
        return True

    def _dropped(self, reason: str, n: int) -> None:
        self.stats[reason] += n

    def register(self, key: str, interval: float = 0.0) -> None:
        """Ask for every post of ``key``, at most one per ``interval`` s (0: all of them)."""
        self._add_registration(("R", key), P.MoosMsg(P.REGISTER, key, P.DOUBLE, float(interval),
                                                     source=self.name))

    def register_pattern(self, var_pattern: str, app_pattern: str = "*",
                         interval: float = 0.0) -> None:
        """Ask for the variables matching ``var_pattern`` posted by clients matching
        ``app_pattern`` (``*`` and ``?`` wildcards), now and as they appear."""
        spec = f"AppPattern={app_pattern},VarPattern={var_pattern},Interval={interval:g}"
        self._add_registration(("*", var_pattern + ":" + app_pattern), P.MoosMsg(
            P.WILDCARD_REGISTER, self.name, P.STRING, -1.0, spec.encode(), source=self.name))

    def _add_registration(self, slot: tuple[str, str], msg: P.MoosMsg) -> None:
        with self._reg_lock:
            self._registrations[slot] = msg
        if self.connected:
            self._send(P.encode_packet([self._stamped(msg)]))

    def _stamped(self, msg: P.MoosMsg) -> P.MoosMsg:
        msg.time = self.clock.now()
        return msg

    # -- status --------------------------------------------------------------------------
    def status(self) -> dict:
        """The link as data (for an APPCAST)."""
        sk = self.clock.skew
        return {
            "server": f"{self.host}:{self.port}", "name": self.name,
            "connected": self.connected, "community": self.community, "db_host": self.db_host,
            "warp": self.clock.warp, "skew_ms": round(1e3 * sk.skew, 3),
            "skew_applied": self.clock.apply_skew,
            "rtt_ms": None if sk.rtt != sk.rtt else round(1e3 * sk.rtt, 3),
            "db_outgoing_delay_ms": round(1e3 * self.outgoing_delay_s, 3),
            "connects": self.stats.get("connects", 0), "last_error": self.last_error,
            "counts": {k: v for k, v in sorted(self.stats.items()) if k != "connects"},
        }

    # -- the connection ------------------------------------------------------------------
    def _send(self, data: bytes) -> bool:
        sock = self._sock
        if sock is None or not self._up.is_set():
            return False
        with self._send_lock:
            try:
                sock.sendall(data)
            except OSError as exc:  # a timeout too: the stream is cut mid-packet, drop it
                self.last_error = f"send failed: {exc}"
                self._drop_socket()
                return False
        self.stats["bytes_sent"] += len(data)
        return True

    def _drop_socket(self) -> None:
        sock = self._sock
        if sock is not None:
            with contextlib.suppress(OSError):
                sock.shutdown(socket.SHUT_RDWR)

    def _run(self) -> None:
        delay = self.retry_s
        while not self._stop.is_set():
            reader = P.PacketReader(self.max_packet)
            try:
                sock = self._handshake(reader)
            except (OSError, P.ProtocolError, ValueError) as exc:
                self.stats["handshake_failures"] += 1
                if isinstance(exc, P.ProtocolError):
                    self.stats["protocol_errors"] += 1
                self._note_failure(f"cannot connect to {self.host}:{self.port}: {exc}")
                if self._stop.wait(delay):
                    break
                delay = min(2 * delay, self.retry_max_s)
                continue
            delay = self.retry_s
            reason = "closed"
            try:
                self._sock = sock
                self._up.set()
                self.stats["connects"] += 1
                self._last_note = ""
                self._send_registrations()
                self._link(True, f"connected to {self.host}:{self.port} "
                                 f"(community {self.community!r})")
                if self.on_connect is not None:
                    try:
                        self.on_connect()
                    except Exception as exc:  # the link survives a bad hook
                        self.stats["hook_errors"] += 1
                        print(f"moos client {self.name}: on_connect failed: {exc!r}",
                              file=sys.stderr)
                self._read_loop(sock, reader)
            except (OSError, P.ProtocolError) as exc:
                reason = str(exc) or type(exc).__name__
            except Exception as exc:  # a bug here must not end the client: report, reconnect
                self.stats["internal_errors"] += 1
                reason = f"internal error: {exc!r}"
                traceback.print_exc()
            finally:
                self._up.clear()
                self._sock = None
                with contextlib.suppress(OSError):
                    sock.close()
            if self._stop.is_set():
                break
            self.stats["disconnects"] += 1
            self._note_failure(f"link lost: {reason}")
            if self._stop.wait(self.retry_s):
                break

    def _note_failure(self, text: str) -> None:
        if text != self._last_note:  # a repeated failure (the DB stays down) is told once
            self._link(False, text)
        self._last_note = self.last_error = text

    def _link(self, up: bool, text: str) -> None:
        if self.on_link is not None:
            try:
                self.on_link(up, text)
            except Exception as exc:  # a status hook must not end the link
                print(f"moos client {self.name}: on_link failed: {exc!r}", file=sys.stderr)

    def _handshake(self, reader: P.PacketReader) -> socket.socket:
        sock = socket.create_connection((self.host, self.port), timeout=self.connect_timeout_s)
        try:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            sock.settimeout(self.send_timeout_s)
            hello = P.MoosMsg(P.DATA, "asynchronous", P.STRING, -1.0, self.name.encode(),
                              self.clock.local())
            sock.sendall(P.protocol_preamble() + P.encode_packet([hello]))
            deadline = time.monotonic() + max(self.connect_timeout_s, 5.0)
            poll = select.poll()
            poll.register(sock, select.POLLIN)
            while True:
                left = deadline - time.monotonic()
                if left <= 0 or not poll.poll(1e3 * left):
                    raise TimeoutError("no welcome from the MOOSDB")
                data = sock.recv(65536)
                if not data:
                    raise ConnectionError("the MOOSDB closed the connection in the handshake")
                pkts = reader.feed(data)
                if pkts:
                    break
            if not pkts[0]:
                raise P.ProtocolError("empty welcome packet")
            self._welcome(pkts[0][0])
            self._early = [pkts[0][1:], *pkts[1:]]  # anything sent right behind the welcome
            return sock
        except BaseException:
            sock.close()
            raise

    def _welcome(self, w: P.MoosMsg) -> None:
        self.community, self.db_host = P.read_welcome(w)
        self.clock.warp = self.fixed_warp or warp_from_db_time(w.time)
        self.clock.skew.reset()
        # as libMOOS: correct our clock only when the DB runs on another machine
        self.clock.apply_skew = bool(self.db_host) and self.db_host != socket.gethostname()
        if self.clock.apply_skew:
            self.clock.skew.add(self.clock.local(), w.time, self.clock.local())

    def _send_registrations(self) -> None:
        with self._reg_lock:
            regs = [self._stamped(m) for m in self._registrations.values()]
        timing = P.MoosMsg(P.TIMING, "_async_timing", P.DOUBLE, 0.0, b"", self.clock.local(),
                           self.name)
        self._last_timing = time.monotonic()
        self._send(P.encode_packet([timing, *regs]))

    def _read_loop(self, sock: socket.socket, reader: P.PacketReader) -> None:
        last_rx = time.monotonic()
        early, self._early = self._early, []
        for pkt in early:
            self._dispatch(pkt)
        poll = select.poll()
        poll.register(sock, select.POLLIN)
        while not self._stop.is_set():
            ready = poll.poll(250)
            now = time.monotonic()
            if ready:
                data = sock.recv(1 << 18)
                if not data:
                    raise ConnectionError("the MOOSDB closed the connection")
                last_rx = now
                self.stats["bytes_received"] += len(data)
                try:
                    pkts = reader.feed(data)
                except P.ProtocolError:
                    self.stats["protocol_errors"] += 1
                    raise
                for pkt in pkts:
                    self._dispatch(pkt)
            elif now - last_rx > self.link_timeout_s:
                raise TimeoutError(f"nothing from the MOOSDB for {self.link_timeout_s:g} s")
            if now - self._last_timing >= self.timing_period_s:
                self._last_timing = now
                self._send(P.encode_packet([P.MoosMsg(
                    P.TIMING, "_async_timing", P.DOUBLE, 0.0, b"", self.clock.local(),
                    self.name)]))

    def _dispatch(self, pkt: list[P.MoosMsg]) -> None:
        self.stats["packets"] += 1
        mail = []
        for m in pkt:
            if m.type == P.NOTIFY:
                mail.append(m)
            elif m.type == P.TIMING:
                self.clock.skew.add(m.time, m.double, self.clock.local())
                self.outgoing_delay_s = P.finite_or(m.double2, 0.0)
            elif m.type == P.POISON:
                raise P.Refused(f"poisoned by the MOOSDB: {m.string.decode('utf-8', 'replace')}")
            elif m.type != P.NULL:
                self.stats["ignored"] += 1
        if mail:
            self.stats["received"] += len(mail)
            if self.on_mail is not None:
                try:
                    self.on_mail(mail)
                except Exception as exc:  # the link survives a bad handler
                    self.stats["mail_handler_errors"] += 1
                    self.last_error = f"on_mail failed: {exc!r}"
                    print(f"moos client {self.name}: on_mail failed: {exc!r}", file=sys.stderr)
