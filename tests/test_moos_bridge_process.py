"""The MOOS bridge as a process between a real MOOSDB and a community: moos-client (libMOOS)
to a Zenoh app and ``auv scope``, ``auv poke`` to moos-client, no echo, a killed and restarted
MOOSDB, and a fake MOOSDB sending hostile bytes."""

from __future__ import annotations

import json
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, recorder_lines, wait_for
from moosdb import connected, mail_of

from bus.moos import protocol as P
from bus.moos.client import MoosClient

pytestmark = [pytest.mark.moos, pytest.mark.process]
WARP = 2.0


def records(path: Path) -> list[dict]:
    return [r for r in recorder_lines(path) if "name" in r]


def appcast(rows: list[dict], app: str = "moosbridge") -> dict:
    casts = [json.loads(r["v"]) for r in rows if r["name"] == "APPCAST"]
    casts = [c for c in casts if c["app"] == app]
    return casts[-1] if casts else {}


def start_bridge(procs, port: int, origin: float, **config) -> subprocess.Popen:
    cfg = {"server": f"127.0.0.1:{port}", "retry_s": 0.1, "appcast_interval": 0.5, **config}
    return procs.start(["-m", "apps.moosbridge", "--config-json", json.dumps(cfg),
                        "--warp", str(WARP), "--time-origin", str(origin)])


def auv(*args: str, timeout: float = 30) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "apps.cli", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=timeout)


def test_values_cross_both_ways_with_type_time_source_and_no_echo(moosdb, procs, tmp_path):
    origin = time.time() - 100.0
    out = tmp_path / "rec.jsonl"
    # `auv bridge moos` alone first: the community's first member, as when run by hand
    bridge = procs.start(["-m", "apps.cli", "bridge", "moos", "--server",
                          f"127.0.0.1:{moosdb.port}", "--to-moos", "POKED", "FX", "--from-moos",
                          "FX", "FS", "POKED", "PY_*->CAR_*", "--warp", str(WARP),
                          "--time-origin", str(origin), "--config-json",
                          json.dumps({"appcast_interval": 0.5})])
    procs.busapp("recorder", "rec", json.dumps({
        "patterns": ["FX", "FS", "CAR_*", "POKED", "APPCAST"], "out": str(out)}))
    foreign = moosdb.client("--post", "FX=3.25", "--post", "FS:=a text, with commas",
                            "--listen", "POKED", "--listen", "FX", seconds=60, rate=5)
    wait_for(lambda: appcast(records(out)).get("link") == "up", 20)
    rows = wait_for(lambda: [r for r in records(out) if r["name"] == "FX"], 10)
    fx = rows[-1]
    assert (fx["k"], fx["v"], fx["src"], fx["aux"]) == ("D", 3.25, "moosbridge", "moos-client")
    # time: the MOOS post time, in community time (warp 2, origin 100 s ago)
    own = [r for r in mail_of(foreign) if r[0] == "FX"]
    moos_t = {round((t - origin) * WARP, 3) for _n, _s, t, _k, _v in own}
    assert round(fx["t"], 3) in moos_t
    fs = [r for r in records(out) if r["name"] == "FS"][-1]
    assert (fs["k"], fs["v"], fs["aux"]) == ("S", "a text, with commas", "moos-client")
    # a binary and an aux from another MOOS client, renamed by PY_*->CAR_*
    with MoosClient("127.0.0.1", moosdb.port, "py-poster") as py:
        assert py.wait_connected(5)
        py.notify("PY_BLOB", bytes([0, 1, 254, 255]), aux="cam")
        b = wait_for(lambda: [r for r in records(out) if r["name"] == "CAR_BLOB"], 10)[-1]
    assert (b["k"], b["v"], b["src"], b["aux"]) == ("B", "0001feff", "moosbridge", "py-poster:cam")
    # auv scope sees the bridge and the MOOS source
    sc = auv("scope", "FX", "--community", procs.community, "--port", str(procs.port),
             "--once", "--wait", "1.0")
    line = next(ln for ln in sc.stdout.splitlines() if ln.startswith("FX "))
    assert "3.25" in line and "moosbridge:moos-client" in line, sc.stdout
    # auv poke -> moos-client, at the MOOS time of the poke's community time
    pk = auv("poke", "POKED=12.5", "--community", procs.community, "--port", str(procs.port))
    assert pk.returncode == 0, pk.stderr
    t_poke = float(pk.stdout.split("at t=")[1])
    got = wait_for(lambda: [r for r in mail_of(foreign) if r[0] == "POKED"], 10)
    assert got[0][1:4:2] == ("moosbridge", "D") and float(got[0][4]) == 12.5
    np.testing.assert_allclose(got[0][2], t_poke / WARP + origin, atol=2e-3)
    time.sleep(1.0)
    # no echo: moos-client hears FX only from itself, the community hears POKED only from poke
    assert {s for n, s, *_ in mail_of(foreign) if n == "FX"} == {"moos-client"}
    assert len(got) == len([r for r in mail_of(foreign) if r[0] == "POKED"]) == 1
    pok = [r for r in records(out) if r["name"] == "POKED"]
    assert [(r["src"], r["v"]) for r in pok] == [("poke", 12.5)]
    ac = appcast(records(out))
    assert ac["relayed"]["echo_from_moos"] >= 1 and ac["relayed"]["echo_from_bus"] >= 2
    assert ac["relayed"]["to_moos"] == 1 and ac["moos"]["community"] == moosdb.community
    assert bridge.poll() is None


def test_reconnects_when_the_moosdb_restarts(moosdb, procs, tmp_path):
    out = tmp_path / "rec.jsonl"
    procs.busapp("recorder", "rec", json.dumps({"patterns": ["FX", "APPCAST"],
                                                "out": str(out)}))
    start_bridge(procs, moosdb.port, time.time(), to_moos=["POKED"], from_moos=["FX"],
                 link_timeout_s=2.0)
    wait_for(lambda: appcast(records(out)).get("link") == "up", 20)
    assert auv("poke", "POKED=4.5", "--community", procs.community, "--port",
               str(procs.port)).returncode == 0
    moosdb.kill()
    down = wait_for(lambda: appcast(records(out)).get("link") == "down"
                    and appcast(records(out)), 10)
    assert "MOOS_LINK" in down["run_warnings"]
    n_before = len([r for r in records(out) if r["name"] == "FX"])
    moosdb.start()
    up = wait_for(lambda: appcast(records(out)).get("moos", {}).get("connects") == 2
                  and appcast(records(out)), 15)
    assert "MOOS_LINK" not in up["run_warnings"] and up["relayed"]["reposted"] == 1
    foreign = moosdb.client("--post", "FX=8", "--listen", "POKED", seconds=3, rate=10)
    rows = wait_for(lambda: [r for r in records(out) if r["name"] == "FX"][n_before:], 10)
    assert rows[-1]["v"] == 8.0 and rows[-1]["aux"] == "moos-client"
    # the restarted MOOSDB got the newest POKED again from the bridge
    got = wait_for(lambda: [r for r in mail_of(foreign) if r[0] == "POKED"], 5)
    assert got[0][1] == "moosbridge" and float(got[0][4]) == 4.5
    assert connected(foreign)


def test_a_hung_moosdb_is_left_and_found_again(moosdb, procs, tmp_path):
    """SIGSTOP: the MOOSDB neither reads nor answers. The bridge stays a live member of its
    community, reports the link down after link_timeout_s, and connects again on SIGCONT."""
    out = tmp_path / "rec.jsonl"
    procs.busapp("recorder", "rec", json.dumps({"patterns": ["APPCAST"], "out": str(out)}))
    start_bridge(procs, moosdb.port, time.time(), to_moos=["POKED"], from_moos=["FX"],
                 link_timeout_s=1.5)
    wait_for(lambda: appcast(records(out)).get("link") == "up", 20)
    moosdb.proc.send_signal(signal.SIGSTOP)
    try:
        down = wait_for(lambda: appcast(records(out)).get("link") == "down"
                        and appcast(records(out)), 10)
        assert "nothing from the MOOSDB for 1.5 s" in down["link_text"]
        n = len(records(out))
        time.sleep(1.5)
        assert len(records(out)) > n  # its APPCAST goes on: Zenoh's side never stalled
    finally:
        moosdb.proc.send_signal(signal.SIGCONT)
    # generous: while hung the DB's kernel still accepts, so each try waits out its welcome
    # (5 s) and the retry doubles to 5 s; after SIGCONT the DB first drains those dead tries
    wait_for(lambda: appcast(records(out)).get("moos", {}).get("connects", 0) >= 2
             and appcast(records(out)).get("link") == "up", 60)


class FakeDB:
    """A MOOSDB impostor: the handshake (or not), then the bytes of ``script(i)`` per session."""

    def __init__(self, script) -> None:
        self.script = script
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.sessions = 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.serve, daemon=True)
        self.thread.start()

    def serve(self) -> None:
        self.sock.settimeout(0.2)
        while not self.stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except TimeoutError:
                continue
            with conn:
                conn.settimeout(2.0)
                i, self.sessions = self.sessions, self.sessions + 1
                try:
                    conn.recv(4096)  # the preamble and the hello packet
                    for chunk in self.script(i):
                        if chunk is None:
                            time.sleep(0.3)
                        else:
                            conn.sendall(chunk)
                    # Close gracefully: our end first (FIN), then read until the bridge closes
                    # too. Closing with its bytes unread would reset the connection, and a
                    # reset discards what the bridge had not yet read — on a busy machine a
                    # welcome would then be lost before the bridge saw it.
                    conn.shutdown(socket.SHUT_WR)
                    while conn.recv(65536):
                        pass
                except OSError:
                    pass

    def close(self) -> None:
        self.stop.set()
        self.thread.join(2)
        self.sock.close()


def welcome() -> bytes:
    w = P.MoosMsg(P.WELCOME, "", P.DOUBLE, 0.0, b"asynchronous", time.time(),
                  aux="hostname=fake", community="fake")
    return P.encode_packet([w])


@pytest.mark.slow
def test_hostile_bytes_from_the_tcp_side_never_crash_the_bridge(procs, tmp_path):
    """Seeded and bounded: 60 sessions of a fake MOOSDB, each a different kind of bad input
    (at the handshake, in the framing, in the values), then a well-behaved session whose
    value must reach the community."""
    rng = np.random.default_rng(11)
    good = P.encode_packet([P.notify_msg("FZ", 1.0, time.time(), "fuzzer")])

    def bad_values(i):  # valid framing, hostile contents: each must be dropped and counted
        now = time.time()
        msgs = [P.notify_msg("FZ", 0.0, now, "x"),  # fixes FZ's type: double
                P.notify_msg("FZ", float("nan"), now, "x"),
                P.notify_msg("FZ", "now a string", now, "x"),
                P.notify_msg("BAD NAME", 1.0, now, "x"),
                P.notify_msg("BIG", "y" * 70_000, now, "x"),
                P.notify_msg("FZ", 2.0, float("inf"), "x"),
                P.MoosMsg(P.NOTIFY, "FZ", "Q", 1.0, b"", now, "x"),
                P.MoosMsg(P.NOTIFY, "UTF", P.STRING, 0.0, b"\xff\xfe bad", now, "x")]
        return [welcome(), P.encode_packet(msgs)]

    def script(i):
        if i >= 60:
            return [welcome(), good, None, good]
        kind = i % 6
        if kind == 0:  # garbage instead of a welcome
            return [bytes(rng.integers(0, 256, int(rng.integers(1, 200))).tolist())]
        if kind == 1:  # poisoned, or a welcome of the wrong kind
            reason = P.MoosMsg(P.POISON, "", P.STRING, 0.0, b"go away", time.time())
            return [P.encode_packet([reason if i % 12 == 1 else P.notify_msg("X", 1, 1, "s")])]
        if kind == 2:  # a huge length after the welcome
            return [welcome(), struct.pack("<i", 2**31 - 1) + b"\0" * 32]
        if kind == 3:  # a mutated real packet
            buf = bytearray(good)
            for _ in range(4):
                buf[int(rng.integers(0, len(buf)))] = int(rng.integers(0, 256))
            return [welcome(), bytes(buf)]
        if kind == 4:  # random bytes after the welcome
            return [welcome(), bytes(rng.integers(0, 256, 500).tolist())]
        return bad_values(i)

    fake = FakeDB(script)
    try:
        out = tmp_path / "rec.jsonl"
        procs.busapp("recorder", "rec", json.dumps({"patterns": ["FZ", "UTF", "APPCAST"],
                                                    "out": str(out)}))
        bridge = start_bridge(procs, fake.port, time.time(), to_moos=[], from_moos=["*"],
                              retry_s=0.05)
        t0 = time.monotonic()
        rows = wait_for(lambda: [r for r in records(out)
                                 if r["name"] == "FZ" and r["aux"] == "fuzzer"], 60)
        assert time.monotonic() - t0 < 60
        assert bridge.poll() is None
        assert fake.sessions > 60
        assert rows[0]["v"] == 1.0
        ac = wait_for(lambda: appcast(records(out)).get("link") == "up"
                      and appcast(records(out)), 10)
        counts = ac["moos"]["counts"]
        # Every session fed was seen, as a connect or a failed handshake: 20 never welcomed
        # the bridge (garbage, a poison or a wrong first message); 40 welcomed it and then
        # sent bad bytes (a failed handshake too when those bytes came in the welcome's read,
        # which depends on the machine's speed); then the good one.
        assert counts["handshake_failures"] >= 20
        assert ac["moos"]["connects"] + counts["handshake_failures"] >= 61
        assert counts["protocol_errors"] >= 15
        r = ac["relayed"]
        assert r["dropped_nonfinite"] >= 1 and r["dropped_type"] >= 2
        assert r["dropped_name"] >= 1 and r["dropped_size"] >= 1
        utf = [x for x in records(out) if x["name"] == "UTF"]
        assert utf and utf[0]["v"] == "\ufffd\ufffd bad"
    finally:
        fake.close()
