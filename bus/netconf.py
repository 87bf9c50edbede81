"""Zenoh session configurations: safe loopback default, router deployments, secure profile.

The defaults keep every byte on the machine: peer mode, no multicast scouting, listening on
``tcp/127.0.0.1`` only, connecting to the community's rendezvous endpoint (:mod:`bus.community`),
a 2 s link lease; with ``NetConfig.unix_sockets`` members on one machine also link through Unix
sockets in a private folder (:func:`socket_dir`, :func:`unix_endpoint`). ``connect``/``listen``
point at a router, ``config_file`` loads a Zenoh JSON5 config, ``security`` adds
authentication and access control; :data:`COMPACT_RUNTIME` runs Zenoh's receive and network
work on one thread and transmit on another (with transmit on the same thread a blocking put
waiting for the queue stalled a tick, and a stop, by 5–10 s). Why each: docs/deployment.md ("Session
configurations").
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import socket
import tempfile
from dataclasses import dataclass, field

#: Default community rendezvous port base (MOOS's 9000 style; Zenoh's own default is 7447).
DEFAULT_PORT = 9300

#: ``ZENOH_RUNTIME`` (RON) for peers and clients: receive, accept and network work handed over to
#: one thread; transmit keeps its own (see the module docstring).
COMPACT_RUNTIME = ("(rx: (handover: app), acc: (handover: app), net: (handover: app), "
                   "app: (worker_threads: 1))")


#: Set beside ``ZENOH_RUNTIME`` when :func:`select_runtime` chose it (not the user): child
#: processes inherit both, and a router started from such a process drops the choice again.
RUNTIME_MARK = "AUV_ZENOH_RUNTIME_CHOSEN"


def select_runtime(mode: str, environ=os.environ) -> str | None:
    """Choose Zenoh's thread layout before the process's first session opens.

    For ``peer`` and ``client``, sets ``ZENOH_RUNTIME`` to :data:`COMPACT_RUNTIME` unless the
    user set it (the user's choice wins). A ``router`` keeps Zenoh's default pools: it removes
    a compact choice it inherited from a parent process (a launcher starting its router).
    Returns the value in effect (None: Zenoh's defaults).
    """
    if mode == "router":
        if environ.get(RUNTIME_MARK) and environ.get("ZENOH_RUNTIME") == COMPACT_RUNTIME:
            del environ["ZENOH_RUNTIME"]
            del environ[RUNTIME_MARK]
    elif "ZENOH_RUNTIME" not in environ:
        environ["ZENOH_RUNTIME"] = COMPACT_RUNTIME
        environ[RUNTIME_MARK] = "1"
    return environ.get("ZENOH_RUNTIME")


@dataclass(frozen=True)
class Security:
    """Username/password authentication plus write access control for a community.

    Parameters
    ----------
    user, password:
        This process's credentials (checked by peers against ``dictionary_file``).
    dictionary_file:
        Path of a ``user:password`` file, one pair per line, shared by the community.
    writers:
        Variable name -> usernames allowed to put it; every other user of ``users`` is denied.
        Variables not named here are writable by every authenticated user.
    users:
        Every username of the community (the apps' names and ``launch``).
    clock:
        Also guard the lockstep keys: ``clock/done/<app>`` only by user ``<app>``,
        ``clock/tick`` only by ``launch`` (the relayed frames are then checked against
        ``writers`` by each receiver, :class:`bus.community.Community`).
    """

    user: str
    password: str
    dictionary_file: str
    writers: dict[str, tuple[str, ...]] = field(default_factory=dict)
    users: tuple[str, ...] = ()
    clock: bool = True


@dataclass(frozen=True)
class NetConfig:
    """How a process joins the Zenoh network.

    Parameters
    ----------
    connect:
        Endpoints to connect to (e.g. ``tcp/127.0.0.1:9300`` or a router's ``tcp/10.0.0.1:7447``).
    listen:
        Endpoints to listen on. Default: ``tcp/127.0.0.1:0`` (loopback, any free port).
    lease_ms:
        Link lease in milliseconds: a peer silent for this long is declared dead.
    config_file:
        A Zenoh JSON5 config file used as the base instead of the built-in one.
    mode:
        ``peer`` (default), ``client`` (talk only through a router) or ``router``.
    security:
        Optional authentication and access control.
    unix_sockets:
        On one machine, also link the members through Unix sockets (:func:`socket_dir`): a
        hop about 20 µs cheaper, but off by default: with eclipse-zenoh 1.10.2, a burst posted
        by an app's main thread while its network thread answered a peer stalled a put for
        Zenoh's 5 s ``wait_before_close`` in 5 of 12 runs, and the link was closed with what
        it held (over loopback TCP: none of 11; docs/speed.md, "The transmit hand-over,
        measured again").
    """

    connect: tuple[str, ...] = ()
    listen: tuple[str, ...] = ("tcp/127.0.0.1:0",)
    lease_ms: int = 2000
    config_file: str | None = None
    mode: str = "peer"
    security: Security | None = None
    unix_sockets: bool = False

    def __post_init__(self) -> None:
        if self.mode not in ("peer", "client", "router"):
            raise ValueError(f"mode must be 'peer', 'client' or 'router', got {self.mode!r}")
        if not 200 <= self.lease_ms <= 600_000:
            raise ValueError(f"lease_ms must be in [200, 600000] ms, got {self.lease_ms}")
        for ep in (*self.connect, *self.listen):
            if "/" not in ep:
                raise ValueError(f"endpoint {ep!r} is not of the form proto/address:port")


def config_entries(net: NetConfig) -> dict[str, object]:
    """Return the Zenoh config as a mapping of ``path -> JSON value`` (pure, testable).

    Parameters
    ----------
    net:
        The network settings.

    Returns
    -------
    dict
        Keys are Zenoh config paths such as ``"scouting/multicast/enabled"``.
    """
    e: dict[str, object] = {
        "mode": net.mode,
        "scouting/multicast/enabled": False,
        "scouting/gossip/enabled": True,
        "connect/endpoints": list(net.connect),
        "listen/endpoints": list(net.listen) if net.mode != "client" else [],
        "transport/link/tx/lease": int(net.lease_ms),
        "transport/link/tx/keep_alive": 4,
        "timestamping/enabled": False,
    }
    if net.security is not None:
        e.update(_security_entries(net.security))
    return e


def _security_entries(sec: Security) -> dict[str, object]:
    """Zenoh ``transport/auth/usrpwd`` and ``access_control`` entries for ``sec``.

    Each peer enforces the rules on what it receives (ingress): a put of a guarded key by a user
    not allowed is dropped there. A process without the right credentials cannot open a link.
    """
    rules: list[dict[str, object]] = []
    subjects: list[dict[str, object]] = []
    policies: list[dict[str, object]] = []
    guarded: dict[str, tuple[str, ...]] = {f"auv/*/var/{v}": tuple(w)
                                           for v, w in sec.writers.items()}
    if sec.clock:
        guarded["auv/*/clock/tick"] = ("launch",)
        guarded["auv/*/clock/tick/*"] = ("launch",)
        for u in sec.users:
            guarded[f"auv/*/clock/done/{u}"] = (u,)
    for i, (key, allowed) in enumerate(sorted(guarded.items())):
        denied = sorted(set(sec.users) - set(allowed))
        if not denied:
            continue
        rules.append({"id": f"r{i}", "messages": ["put", "delete"], "flows": ["ingress"],
                      "permission": "deny", "key_exprs": [key]})
        subjects.append({"id": f"s{i}", "usernames": denied})
        policies.append({"rules": [f"r{i}"], "subjects": [f"s{i}"]})
    entries: dict[str, object] = {
        "transport/auth/usrpwd/user": sec.user,
        "transport/auth/usrpwd/password": sec.password,
        "transport/auth/usrpwd/dictionary_file": sec.dictionary_file,
    }
    if rules:
        entries["access_control"] = {"enabled": True, "default_permission": "allow",
                                     "rules": rules, "subjects": subjects,
                                     "policies": policies}
    return entries


#: Who may write the variables that steer: the helm its goals, the controllers
#: their deflections (and the helm too, for the open-loop identification steps), the speed loop
#: the thrust. A MOOS bridge gets the goals its routes import (the launcher adds it).
STEERING_WRITERS: dict[str, tuple[str, ...]] = {
    "DESIRED_HEADING": ("helm",), "DESIRED_DEPTH": ("helm",),
    "DESIRED_THRUST": ("helm", "speed"), "DESIRED_SPEED": ("helm",),
    "DESIRED_RUDDER": ("heading", "helm"), "DESIRED_ELEVATOR": ("pitch", "helm"),
    "DESIRED_PITCH": ("depth", "helm"),
}


def security_from_file(path: str) -> Security:
    """A :class:`Security` from a JSON file (user, password, dictionary_file, writers, users)."""
    with open(path, encoding="utf-8") as f:
        d = json.load(f)
    return Security(d["user"], d["password"], d["dictionary_file"],
                    {k: tuple(v) for k, v in d.get("writers", {}).items()},
                    tuple(d.get("users", ())), bool(d.get("clock", True)))


def make_zenoh_config(net: NetConfig):
    """Build a :class:`zenoh.Config` from ``net``.

    Raises
    ------
    ValueError
        If Zenoh rejects a key or value (message names it).
    """
    import zenoh

    select_runtime(net.mode)
    cfg = zenoh.Config.from_file(net.config_file) if net.config_file else zenoh.Config()
    for key, value in config_entries(net).items():
        if net.config_file and key in ("connect/endpoints", "listen/endpoints") and not value:
            continue
        try:
            cfg.insert_json5(key, json.dumps(value))
        except Exception as exc:  # zenoh raises ZError
            raise ValueError(f"zenoh config {key} = {value!r}: {exc}") from exc
    return cfg


#: ``LO-HI``: :func:`free_port` draws its ports from this range instead of asking the OS.
PORT_RANGE_ENV = "AUV_FREE_PORTS"

_port_next: dict[tuple[int, int], int] = {}


def port_range(environ=os.environ) -> tuple[int, int] | None:
    """The range ``(lo, hi)`` (inclusive) that ``$AUV_FREE_PORTS`` sets, or None when unset.

    Raises
    ------
    ValueError
        If the value is not ``LO-HI`` with ``1024 <= LO <= HI <= 65535``.
    """
    text = environ.get(PORT_RANGE_ENV, "").strip()
    if not text:
        return None
    try:
        lo, hi = (int(v) for v in text.split("-"))
    except ValueError:
        lo, hi = 0, -1
    if not 1024 <= lo <= hi <= 65535:
        raise ValueError(f"{PORT_RANGE_ENV}={text!r}: expected LO-HI with "
                         "1024 <= LO <= HI <= 65535")
    return lo, hi


def _bindable(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
        return True


def free_port() -> int:
    """A TCP port that is free on 127.0.0.1 right now (for a community, a viewer, a test).

    The OS picks it from its ephemeral range, unless ``$AUV_FREE_PORTS`` is ``LO-HI``
    (:func:`port_range`): then the ports of that range are taken in turn, from a random
    start, each checked by binding it. A port is only free until someone binds it, so
    processes that pick ports at the same time (parallel test workers, whose apps bind the
    port seconds later) each get their own range, outside the ephemeral one that Zenoh's
    ``:0`` listeners and outgoing connections draw from (``tests/conftest.py``).

    Raises
    ------
    OSError
        If every port of the range is taken.
    """
    span = port_range()
    if span is None:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.bind(("127.0.0.1", 0))
            return int(s.getsockname()[1])
    lo, hi = span
    n = hi - lo + 1
    start = _port_next.get(span)
    if start is None:
        start = int.from_bytes(os.urandom(4), "little") % n
    for k in range(n):
        port = lo + (start + k) % n
        if _bindable(port):
            _port_next[span] = (start + k + 1) % n
            return port
    raise OSError(f"no free port in {PORT_RANGE_ENV}={lo}-{hi}")


def rendezvous_endpoint(port: int) -> str:
    """The loopback rendezvous endpoint of a community on ``port``."""
    if not 1 <= port <= 65535:
        raise ValueError(f"port must be in [1, 65535], got {port}")
    return f"tcp/127.0.0.1:{port}"


def socket_dir() -> str | None:
    """This user's folder (mode 700) for the community's Unix sockets; None where there are none.

    ``$XDG_RUNTIME_DIR/auv`` when set, else ``<tmp>/auv-<uid>``. None on systems without Unix
    sockets, or when the folder cannot be made private (the links then stay on TCP).
    """
    if not hasattr(socket, "AF_UNIX") or os.name != "posix":
        return None
    base = os.environ.get("XDG_RUNTIME_DIR")
    path = os.path.join(base, "auv") if base else os.path.join(tempfile.gettempdir(),
                                                                f"auv-{os.getuid()}")
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        st = os.stat(path)
    except OSError:
        return None
    if st.st_uid != os.getuid() or st.st_mode & 0o077:
        return None  # someone else's, or open to others: not ours to listen in
    return path


def unix_endpoint(directory: str, community: str, port: int, member: str = "") -> str:
    """A Unix-socket endpoint in ``directory`` for ``community`` on ``port``.

    With ``member`` empty, the community's rendezvous socket (beside its TCP rendezvous port);
    else one member's own socket. The name is a hash, so any community name fits the 107-byte
    limit of a socket path.
    """
    tag = hashlib.sha256(f"{community}:{port}".encode()).hexdigest()[:16]
    name = f"{tag}-{member}.sock" if member else f"{tag}.sock"
    return f"unixsock-stream/{os.path.join(directory, name)}"


def sweep_stale(directory: str) -> int:
    """Remove the sockets of members that died without closing (SIGKILL); returns how many.

    A listening Zenoh member holds a lock on ``<socket>.lock``; a socket whose lock nobody
    holds is stale. Only members' own sockets (``<hash>-<pid>-<n>.sock``) are swept: a
    rendezvous socket is replaced by the next first member's bind.
    """
    import fcntl

    removed = 0
    for name in os.listdir(directory):
        if not name.endswith(".sock") or name.count("-") != 2:
            continue
        sock = os.path.join(directory, name)
        with contextlib.suppress(OSError), open(sock + ".lock", "a") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                continue  # its member is alive
            os.unlink(sock)
            os.unlink(sock + ".lock")
            removed += 1
    return removed


def listening(endpoint: str) -> bool:
    """Whether something accepts connections on a ``unixsock-stream/PATH`` endpoint now."""
    path = endpoint.split("/", 1)[1]
    if not os.path.exists(path):
        return False
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s, contextlib.suppress(OSError):
        s.settimeout(1.0)
        s.connect(path)
        return True
    return False
