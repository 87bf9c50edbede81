"""The links of a loopback community: Unix sockets between its members, TCP for everyone else.

Members on one machine that ask for it (``NetConfig(unix_sockets=True)``; off by default, it
lost messages under a burst: docs/speed.md) link through Unix sockets in a private folder (a
hop ~20 µs cheaper than loopback TCP); the TCP rendezvous port stays for outside Zenoh tools
and older members, and a joiner that finds no live rendezvous socket takes TCP.
"""

from __future__ import annotations

import contextlib
import json
import os
import threading

import pytest

from bus.community import Community
from bus.netconf import NetConfig, rendezvous_endpoint, unix_endpoint

pytestmark = pytest.mark.process


def _established(port: int) -> int:
    """TCP connections of this machine (as in /proc/net/tcp*) from or to ``port``."""
    n = 0
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        with contextlib.suppress(FileNotFoundError), open(name) as f:
            for row in f.read().splitlines()[1:]:
                cols = row.split()
                ports = {int(cols[1].split(":")[1], 16), int(cols[2].split(":")[1], 16)}
                if cols[3] == "01" and port in ports:
                    n += 1
    return n


def test_members_link_through_unix_sockets_and_remove_them(tmp_path, monkeypatch, community,
                                                           port):
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path))
    got: dict[str, list[float]] = {"b": [], "c": []}
    both = threading.Event()

    def on(who):
        def cb(m) -> None:
            got[who].append(m.value)
            if got["b"] and got["c"]:
                both.set()
        return cb

    net = NetConfig(unix_sockets=True)
    with Community("a", community, port=port, net=net) as a, \
            Community("b", community, port=port, net=net) as b, \
            Community("c", community, port=port, net=net) as c:
        b.register("X", callback=on("b"), history=False)
        c.register("X", callback=on("c"), history=False)
        for _ in range(200):  # until both registrations have reached the poster
            a.notify("X", 2.5)
            if both.wait(0.05):
                break
        assert both.is_set()
        assert set(got["b"]) == set(got["c"]) == {2.5}
        socks = sorted(p.name for p in (tmp_path / "auv").glob("*.sock"))
        rv = unix_endpoint(str(tmp_path / "auv"), community, port).rsplit("/", 1)[1]
        assert rv in socks and len(socks) == 3  # the rendezvous and one of each joiner
        assert _established(port) == 0  # nobody came in through the TCP rendezvous
    assert list((tmp_path / "auv").glob("*.sock")) == []


def test_joiner_past_a_stale_socket_takes_tcp(tmp_path, monkeypatch, community, port):
    import zenoh

    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path))
    (tmp_path / "auv").mkdir(mode=0o700)
    # a first member that listens on TCP only (an outside Zenoh tool, an older version) and
    # a socket file left by a killed process where the rendezvous socket would be
    stale = unix_endpoint(str(tmp_path / "auv"), community, port).split("/", 1)[1]
    open(stale, "w").close()
    cfg = zenoh.Config()
    for key, value in {"mode": "peer", "scouting/multicast/enabled": False,
                       "listen/endpoints": [rendezvous_endpoint(port)]}.items():
        cfg.insert_json5(key, json.dumps(value))
    seen = threading.Event()
    values: list[float] = []

    def on(sample) -> None:
        values.append(json.loads(sample.payload.to_bytes())["v"])
        seen.set()

    with zenoh.open(cfg) as outside:
        sub = outside.declare_subscriber(f"auv/{community}/var/X", on)
        try:
            with Community("b", community, port=port, net=NetConfig(unix_sockets=True)) as b:
                for _ in range(200):
                    b.notify("X", 4.0)
                    if seen.wait(0.05):
                        break
                assert _established(port) >= 2  # both ends of b's TCP link
        finally:
            sub.undeclare()
    assert seen.is_set() and set(values) == {4.0}
    assert os.path.exists(stale)  # not ours to remove: only a bind replaces it


def test_a_network_thread_keeps_one_python_thread_state(community, port):
    # Zenoh's threads are not Python's: without bus.community._keep_thread_state each callback
    # ran in a fresh Python thread state, and a threading.local was empty at every message.
    local = threading.local()
    calls: list[tuple[int, int]] = []  # (OS thread, callbacks this thread state had seen)
    first, enough = threading.Event(), threading.Event()

    def cb(m) -> None:
        local.n = getattr(local, "n", 0) + 1
        calls.append((threading.get_ident(), local.n))
        first.set()
        if len(calls) >= 51:
            enough.set()

    with Community("a", community, port=port) as a, Community("b", community, port=port) as b:
        b.register("X", callback=cb, history=False)
        for _ in range(200):  # until the registration has reached the poster
            a.notify("X", 1.0)
            if first.wait(0.05):
                break
        assert first.is_set()
        for i in range(50):
            a.notify("X", float(i))
        assert enough.wait(10.0)
    python_threads = {t.ident for t in threading.enumerate() if t.ident is not None}
    by_thread: dict[int, list[int]] = {}
    for ident, n in calls:
        by_thread.setdefault(ident, []).append(n)
    assert not python_threads & set(by_thread)  # the callbacks ran on Zenoh's threads
    for counts in by_thread.values():
        assert counts == list(range(1, len(counts) + 1))
    assert max(len(c) for c in by_thread.values()) >= 26
