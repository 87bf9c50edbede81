"""The MOOS wire format (bus.moos.protocol), the clock helpers and the bridge's routes: pure
code, no MOOSDB (the real one is in test_moos_client.py and test_moos_bridge_process.py)."""

from __future__ import annotations

import json
import math
import struct
import time

import numpy as np
import pytest

from apps.moosbridge.app import MoosBridgeConfig, parse_server
from apps.moosbridge.routes import Router, TimeMap, parse_route
from bus.config import ConfigError, from_mapping
from bus.moos import protocol as P
from bus.moos.clock import SkewEstimate, warp_from_db_time


def _one_packet(data: bytes) -> list:
    """The messages of ``data``, one whole packet, as the client's stream reader reads it."""
    packets = P.PacketReader().feed(data)
    assert len(packets) == 1
    return packets[0]


def _random_msg(rng) -> P.MoosMsg:
    def text(n):
        return "".join(chr(c) for c in rng.integers(0x20, 0x2FF, n))

    kind = rng.choice(["D", "S", "B"])
    value = (float(rng.normal() * 1e6) if kind == "D" else text(int(rng.integers(0, 50)))
             if kind == "S" else bytes(rng.integers(0, 256, int(rng.integers(0, 80))).tolist()))
    return P.notify_msg(text(int(rng.integers(1, 20))), value, float(rng.uniform(0, 2e9)),
                        text(int(rng.integers(0, 12))), text(int(rng.integers(0, 12))),
                        int(rng.integers(-5, 1 << 30)))


def test_message_layout_is_core_moos():
    """The bytes of one notify, field by field (MOOSMsg.cpp's Serialize order)."""
    m = P.notify_msg("NAV_X", 2.5, 100.0, "sim", "aux", 7)
    b = P.encode_msg(m)
    n, mid, mtype, dtype = struct.unpack_from("<iicc", b)
    assert (n, mid, mtype, dtype) == (len(b), 7, b"N", b"D")
    pos, fields = 10, []
    for _ in range(4):  # source, aux, community, key
        (k,) = struct.unpack_from("<i", b, pos)
        fields.append(b[pos + 4:pos + 4 + k])
        pos += 4 + k
    assert fields == [b"sim", b"aux", b"", b"NAV_X"]
    assert struct.unpack_from("<ddd", b, pos) == (100.0, 2.5, -1.0)
    assert struct.unpack_from("<i", b, pos + 24) == (0,) and len(b) == pos + 28
    pkt = P.encode_packet([m, m])
    assert struct.unpack_from("<iiB", pkt) == (len(pkt), 2, 0)
    assert P.protocol_preamble() == b"ELKS CAN'T DANCE 2/8/10" + b"\0" * 9


def test_round_trip_of_random_messages_split_anywhere():
    rng = np.random.default_rng(17)
    msgs = [_random_msg(rng) for _ in range(300)]
    stream = b"".join(P.encode_packet(msgs[i:i + 7]) for i in range(0, 300, 7))
    reader, got = P.PacketReader(), []
    cuts = sorted(rng.integers(0, len(stream), 400).tolist())
    for a, b in zip([0, *cuts], [*cuts, len(stream)], strict=True):
        for pkt in reader.feed(stream[a:b]):
            got.extend(pkt)
    assert reader.pending == 0
    assert got == msgs
    assert [m.value for m in got] == [m.value for m in msgs]
    for head in (1, 2, 3, 4, 5, 9, 60):  # a few bytes, then all the rest at once
        reader = P.PacketReader()
        assert reader.feed(stream[:head]) == [] and reader.pending == head
        assert [m for p in reader.feed(stream[head:]) for m in p] == msgs
        assert reader.pending == 0


def test_relayed_doubles_with_aux_encode_as_json_dumps_would():
    """bus.wire's quick path for a double with aux (every post the bridge relays) gives the
    very bytes of the general encoder."""
    import json

    from bus import wire

    rng = np.random.default_rng(5)
    for _ in range(500):
        aux = "".join(chr(c) for c in rng.integers(0x20, 0x3000, int(rng.integers(1, 12))))
        m = wire.Message("X", float(rng.normal() * 10.0 ** rng.integers(-5, 15)), "D",
                         float(rng.uniform(-1e6, 1e9)), "moosbridge", aux,
                         int(rng.integers(0, 10**9)))
        obj = {"v": m.value, "k": "D", "t": m.time, "src": m.source, "seq": m.seq, "aux": aux}
        assert wire.encode(m) == json.dumps(obj, separators=(",", ":")).encode()
        assert wire.decode(m.name, wire.encode(m), 0.0) == m


def test_trailing_bytes_of_a_longer_message_are_skipped():
    """The declared length governs (as libMOOS reads it): a newer peer's extra fields pass."""
    body = bytearray(P.encode_msg(P.notify_msg("A", 1.0, 2.0, "x")))
    struct.pack_into("<i", body, 0, len(body) + 5)
    extra = bytes(body) + b"12345"
    pkt = struct.pack("<iiB", 9 + len(extra) + len(P.encode_msg(P.notify_msg("B", 2.0, 3.0, "y"))),
                      2, 0) + extra + P.encode_msg(P.notify_msg("B", 2.0, 3.0, "y"))
    assert [m.key for m in _one_packet(pkt)] == ["A", "B"]


@pytest.mark.parametrize("data, match", [
    (struct.pack("<iiB", 5, 0, 0), r"packet length 5"),
    (struct.pack("<iiB", -40, 0, 0), r"packet length -40"),
    (struct.pack("<iiB", 2**31 - 1, 0, 0), r"packet length 2147483647"),
    (struct.pack("<iiB", 9, 3, 0), r"3 messages cannot fit"),
    (struct.pack("<iiB", 9, -1, 0), r"-1 messages cannot fit"),
    (struct.pack("<iiB", 9, 0, 1), r"compressed packets"),
    (struct.pack("<iiB", 9 + 60, 1, 0) + struct.pack("<i", 1000) + b"\0" * 56,
     r"message length 1000"),
    (struct.pack("<iiB", 9 + 60, 1, 0) + struct.pack("<iicci", 60, 0, b"N", b"D", 999)
     + b"\0" * 46, r"source: length 999"),
    (struct.pack("<iiB", 9 + 60, 1, 0) + struct.pack("<iicci", 60, 0, b"N", b"D", -3)
     + b"\0" * 46, r"source: length -3"),
])
def test_hostile_packets_raise_protocol_error(data, match):
    with pytest.raises(P.ProtocolError, match=match):
        P.PacketReader(max_packet=1 << 20).feed(data)


def test_fuzzed_streams_only_ever_raise_protocol_error():
    """Seeded, bounded: mutated real packets and random bytes either parse or raise
    ProtocolError, and each parsed message has the documented field types."""
    rng = np.random.default_rng(3)
    good = P.encode_packet([_random_msg(rng) for _ in range(5)])
    t0, outcomes = time.monotonic(), {"parsed": 0, "error": 0, "pending": 0}
    for i in range(3000):
        if i % 3 == 0:
            data = bytes(rng.integers(0, 256, int(rng.integers(1, 300))).tolist())
        else:
            buf = bytearray(good)
            for _ in range(int(rng.integers(1, 6))):
                buf[int(rng.integers(0, len(buf)))] = int(rng.integers(0, 256))
            if i % 3 == 2:  # and cut short
                buf = buf[: int(rng.integers(1, len(buf) + 1))]
            data = bytes(buf)
        reader = P.PacketReader(max_packet=1 << 16)
        try:
            pkts = reader.feed(data)
        except P.ProtocolError:
            outcomes["error"] += 1
            continue
        outcomes["parsed" if pkts else "pending"] += 1
        for m in (m for p in pkts for m in p):
            assert isinstance(m.key, str) and isinstance(m.string, bytes)
            assert isinstance(m.double, float) and isinstance(m.time, float)
            assert isinstance(m.value, (float, str, bytes))
    assert time.monotonic() - t0 < 20
    assert min(outcomes.values()) > 50, outcomes  # the fuzz reached every outcome


def test_warp_from_db_time_and_skew_estimate():
    wall = 1.7e9
    assert warp_from_db_time(5 * wall + 3.0, wall) == 5.0
    assert warp_from_db_time(0.25 * wall, wall) == 0.25
    with pytest.raises(ValueError, match="not a MOOS clock"):
        warp_from_db_time(-1.0, wall)
    with pytest.raises(ValueError, match="gives a warp"):
        warp_from_db_time(1e6 * wall, wall)
    sk = SkewEstimate()
    # the DB runs 2.5 s ahead; exchanges with queueing on one leg or the other
    for sent, rtt, share in [(10.0, 0.010, 0.9), (11.0, 0.002, 0.5), (12.0, 0.030, 0.1)]:
        sk.add(sent, sent + share * rtt + 2.5, sent + rtt)
    np.testing.assert_allclose(sk.skew, 2.5, atol=1e-9)  # from the 2 ms exchange
    np.testing.assert_allclose(sk.rtt, 0.002)


def test_routes_rename_and_reject():
    r = Router((parse_route("NAV_HEADING->NAV_HEADING_CARIBOU", "to_moos"),
                parse_route("NAV_*->CARIBOU_*", "to_moos"), parse_route("APPCAST", "to_moos")))
    assert r.target("NAV_HEADING") == "NAV_HEADING_CARIBOU"
    assert r.target("NAV_DEPTH") == "CARIBOU_DEPTH"
    assert r.target("APPCAST") == "APPCAST" and r.target("HELM_STATE") is None
    f = parse_route("DESIRED_?EAD*@0.5", "from_moos")
    assert f.wildcard and f.period_s == 0.5
    assert Router((f,)).target("DESIRED_HEADING") == "DESIRED_HEADING"
    assert Router((f,)).target("DESIRED_DEPTH") is None
    for text, side, match in [
        ("NAV X", "to_moos", "bad pattern"),
        ("NAV_*->A", "to_moos", "needs a '\\*' in the new name"),
        ("NAV_*_*->A_*", "to_moos", "exactly one '\\*'"),
        ("X->", "from_moos", "nothing after '->'"),
        ("X@-1", "from_moos", "out of range"),
        ("X@soon", "from_moos", "not a number"),
        ("X@1", "to_moos", "only for from_moos"),
        ("DB#1", "from_moos", "not a name on the bus"),
        ("DB_*->9X*", "from_moos", "bad name on the bus"),
    ]:
        with pytest.raises(ValueError, match=match):
            parse_route(text, side)


def test_config_errors_name_the_key():
    with pytest.raises(ConfigError, match=r"test: server: 'db' is not HOST:PORT|port"):
        from_mapping(MoosBridgeConfig, {"server": "db:0"}, "test")
    with pytest.raises(ConfigError, match=r"from_moos: 'X->'"):
        from_mapping(MoosBridgeConfig, {"from_moos": ["X->"]}, "test")
    assert parse_server("10.0.0.2:9001") == ("10.0.0.2", 9001)
    assert parse_server("vehicle") == ("vehicle", 9000)


@pytest.mark.parametrize("warp, moos_warp, skew", [(1.0, 1.0, 0.0), (5.0, 1.0, 0.0),
                                                   (10.0, 10.0, -3.2), (0.5, 2.0, 7.0)])
def test_time_map_round_trip_and_rates(warp, moos_warp, skew):
    origin = 1.75e9
    tm = TimeMap(origin, warp, moos_warp, skew)
    for t in (0.0, 12.25, 3600.0):
        np.testing.assert_allclose(tm.to_community(tm.to_moos(t)), t, atol=1e-5)
    # one wall second is `warp` community seconds and `moos_warp` MOOS seconds
    np.testing.assert_allclose(tm.to_moos(warp) - tm.to_moos(0.0), moos_warp, rtol=1e-6)
    # community time 0 is the origin on the wall clock
    np.testing.assert_allclose((tm.to_moos(0.0) - skew) / moos_warp, origin, rtol=1e-12)
    assert math.isfinite(tm.to_community(0.0))


def test_bridge_command_line_becomes_the_apps():
    import argparse

    from apps.commands.bridge import add_arguments, app_argv

    p = argparse.ArgumentParser()
    add_arguments(p)
    args = p.parse_args(["moos", "--server", "10.0.0.2:9001", "--community", "c1", "--port",
                         "7000", "--to-moos", "NAV_*", "APPCAST->CARIBOU_APPCAST",
                         "--from-moos", "DESIRED_*@0.2", "--warp", "4", "--connect", "tcp/a:1"])
    argv = app_argv(args)
    cfg = json.loads(argv[argv.index("--config-json") + 1])
    assert cfg == {"server": "10.0.0.2:9001", "to_moos": ["NAV_*", "APPCAST->CARIBOU_APPCAST"],
                   "from_moos": ["DESIRED_*@0.2"]}
    assert argv[:argv.index("--config-json")] == ["--community", "c1", "--port", "7000",
                                                  "--connect", "tcp/a:1", "--warp", "4.0"]


def test_lockstep_is_refused_by_the_mission_with_file_and_line():
    from apps.launch.mission import MissionError, load_mission

    with pytest.raises(MissionError, match=r"-D clock.mode: apps.moosbridge: moosbridge runs "
                                           r"with the real clock, not lockstep: a MOOSDB has no "
                                           r"lockstep clock"):
        load_mission("moos_heading_change", ["clock.mode=lockstep"])
    m = load_mission("moos_heading_change", ["clock.warp=5"])
    assert m.clock.mode == "real" and "moosbridge" in [a.name for a in m.apps]


@pytest.mark.process
def test_lockstep_is_refused_by_the_app(community, port):
    import subprocess
    import sys

    from conftest import ROOT

    r = subprocess.run([sys.executable, "-m", "apps.moosbridge", "--clock", "lockstep",
                        "--community", community, "--port", str(port)],
                       capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert r.returncode == 2
    assert "moosbridge: error: moosbridge: a MOOSDB has no lockstep clock" in r.stderr


def test_outbox_sends_in_batches_and_drops_the_oldest_beyond_its_limit():
    import threading

    from bus.moos.outbox import Outbox

    sent, dropped, gate = [], [], threading.Event()

    def send(data, n):
        gate.wait(5)  # a MOOSDB that does not read: the caller must not wait for it
        sent.append([m.key for m in _one_packet(data)])

    box = Outbox(send, lambda why, n: dropped.append((why, n)), limit=5)
    box.put([P.notify_msg("A0", 0.0, 1.0, "me")])
    time.sleep(0.1)  # A0 is being sent (blocked in send)
    t0 = time.monotonic()
    box.put([P.notify_msg(f"B{i}", float(i), 1.0, "me") for i in range(8)])
    assert time.monotonic() - t0 < 0.05  # put never blocks
    assert dropped == [("outbox_full", 3)] and len(box) == 5
    gate.set()
    deadline = time.monotonic() + 5
    while len(sent) < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert sent == [["A0"], ["B3", "B4", "B5", "B6", "B7"]]  # the waiting five: one packet
    box.close()
