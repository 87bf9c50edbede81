"""Wire format: payload round trips, minimal payloads from outside tools, rejections."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bus import wire
from bus.wire import Message, WireError


def test_round_trip_all_kinds():
    rng = np.random.default_rng(7)
    for i in range(200):
        kind = "DSB"[i % 3]
        if kind == "D":
            v = float(rng.normal() * 10.0 ** rng.integers(-5, 8))
        elif kind == "S":
            v = "".join(rng.choice(list("ab ,=:{}\"'é\\"), size=rng.integers(0, 40)))
        else:
            v = rng.integers(0, 256, size=rng.integers(0, 30)).astype(np.uint8).tobytes()
        m = Message(f"VAR_{i}", v, kind, float(rng.uniform(0, 1e4)), "src", "aux" * (i % 2), i)
        assert wire.decode(m.name, wire.encode(m), 0.0) == m


def test_minimal_payloads_from_outside_tools():
    m = wire.decode("DESIRED_HEADING", b"90", now=12.5)
    assert (m.value, m.kind, m.time, m.source) == (90.0, "D", 12.5, "?")
    m = wire.decode("NOTE", b'"hello, world"', now=1.0)
    assert (m.value, m.kind) == ("hello, world", "S")
    m = wire.decode("X", b'{"v": 3}', now=2.0)
    assert (m.value, m.kind, m.time) == (3.0, "D", 2.0)


@pytest.mark.parametrize(
    "payload, reason",
    [
        (b"\xff\xfe", "undecodable"),
        (b"{not json", "undecodable"),
        (b'{"k": "D"}', "undecodable"),
        (b'{"v": "x", "k": "D"}', "type"),
        (b'{"v": 1, "k": "S"}', "type"),
        (b'{"v": true, "k": "D"}', "type"),
        (b'{"v": "!!", "k": "B"}', "undecodable"),
        (b'{"v": 1, "k": "Q"}', "undecodable"),
        (b'{"v": 1, "t": "soon"}', "undecodable"),
        (b'{"v": "' + b"a" * 70000 + b'"}', "size"),
    ],
)
def test_bad_payloads_rejected_with_reason(payload, reason):
    for decode in (wire.decode, wire.decode_fast):
        with pytest.raises(WireError) as ei:
            decode("X", payload, 0.0)
        assert ei.value.reason == reason
    utf16 = '{"v": 1.5}'.encode("utf-16")  # json.loads would take it; the wire is UTF-8
    for decode in (wire.decode, wire.decode_fast):
        with pytest.raises(WireError, match="undecodable"):
            decode("X", utf16, 0.0)


def test_nonfinite_doubles_decode_so_the_receiver_can_reject_them():
    m = wire.decode("X", b'{"v": NaN, "k": "D"}', 0.0)
    assert math.isnan(m.value)


def test_names_and_patterns():
    assert wire.var_key("c1", "NAV_X") == "auv/c1/var/NAV_X"
    assert wire.pattern_key("c1", "NAV_*") == "auv/c1/var/NAV_$*"
    assert wire.pattern_key("c1", "*") == "auv/c1/var/*"
    assert wire.pattern_key("c1", "*_RATE") == "auv/c1/var/$*_RATE"
    for bad in ("NAV/X", "", "a b", "x$"):
        with pytest.raises(WireError, match="bad variable"):
            wire.check_name(bad) if "*" not in bad else None
            wire.pattern_key("c", bad)
    with pytest.raises(ValueError, match="bad community"):
        wire.check_community("a/b")
    with pytest.raises(WireError, match="booleans"):
        wire.kind_of(True)
    assert [wire.kind_of(v) for v in (1, 2.5, "s", b"b")] == ["D", "D", "S", "B"]


def test_mail_orders_by_time_then_source_then_seq():
    from bus.mailbox import _SORT_KEY

    ms = [Message("A", 1.0, "D", 2.0, "b", "", 1), Message("A", 1.0, "D", 1.0, "z", "", 9),
          Message("A", 1.0, "D", 2.0, "a", "", 5), Message("A", 1.0, "D", 2.0, "a", "", 2)]
    got = sorted(ms, key=_SORT_KEY)
    assert [(m.time, m.source, m.seq) for m in got] == [(1.0, "z", 9), (2.0, "a", 2),
                                                        (2.0, "a", 5), (2.0, "b", 1)]


def test_decode_fast_canonical_path_equals_the_json_path():
    import numpy as np

    from bus import wire

    rng = np.random.default_rng(11)
    for _ in range(500):
        v = float(rng.standard_normal() * 10.0 ** rng.integers(-12, 16))
        t = float(abs(rng.standard_normal()) * 10.0 ** rng.integers(-3, 6))
        m = wire.Message("NAV_X", v, "D", t, "sim_2.a-b", "", int(rng.integers(0, 10**9)))
        p = wire.encode(m)
        assert wire._CANONICAL_D.fullmatch(p) is not None  # the quick path is taken
        assert wire.decode_fast("NAV_X", p, 0.0) == wire.decode("NAV_X", p, 0.0) == m
    # not JSON: still rejected; other shapes go through JSON and agree with decode
    with pytest.raises(wire.WireError, match="undecodable"):
        wire.decode_fast("X", b'{"v":05,"k":"D","t":1.0,"src":"s","seq":1}', 0.0)
    for p in (b'{"v":5,"k":"D","t":1.0,"src":"s","seq":1}', b'{"v":1.0,"k":"D","t":1.0,'
              b'"src":"s","aux":"a","seq":1}', b'{"v":"hi","k":"S","t":1.0,"src":"s","seq":1}'):
        assert wire.decode_fast("X", p, 0.0) == wire.decode("X", p, 0.0)


def test_frame_scanner_finds_only_registered_posts_in_order():
    rng = np.random.default_rng(7)
    names = ["NAV_HEADING", "NAV_X", "FOO", "DESIRED_HEADING", "DESIRED_HEADINGS", "A.B-C"]
    posts = []
    for i in range(200):
        name = names[int(rng.integers(len(names)))]
        kind = rng.integers(3)
        value = (float(rng.normal() * 10.0 ** int(rng.integers(-8, 9))) if kind == 0 else
                 f"s {i}\nline" if kind == 1 else bytes([i % 256]))
        posts.append(Message(name, value, wire.kind_of(value), 0.1 * i, "sim", "", i + 1))
    frame = wire.encode_frame(4, [wire.frame_line(m) for m in posts])
    scan = wire.frame_scanner(["NAV_*", "DESIRED_HEADING", "A.B-C"])
    got = []
    for hit in scan.finditer(frame):
        raw, v, t, src, seq, body = hit.groups()
        if v is not None:  # a canonical double: parsed by the scan itself
            got.append(Message(raw.decode(), float(v), "D", float(t), src.decode(), "", int(seq)))
        else:
            got.append(wire.decode(raw.decode(), body, 0.0))
    want = [m for m in posts if m.name.startswith("NAV_") or m.name in ("DESIRED_HEADING",
                                                                         "A.B-C")]
    assert len(want) > 60 and got == want
    assert list(wire.frame_scanner([]).finditer(frame)) == []


def test_tick_messages_round_trip_and_bad_ones_are_rejected():
    import json

    frames = [("sim", b"12\nNAV_X {}"), ("a.b-c", b"12"), ("heading", b"")]
    for k, t in ((0, 0.0), (12, 1.2), (-1, 1e-7), (10**6, 123456.7)):
        b = wire.encode_tick(k, t, frames)
        # the header is plain JSON for any client
        assert json.loads(b[:b.index(b"\n")]) == {"k": k, "t": t,
                                                   "frames": [[a, len(f)] for a, f in frames]}
        assert wire.decode_tick(b) == (k, t, frames)
    other = json.dumps({"t": 1.5, "k": 3, "frames": [["sim", 2]]}).encode() + b"\nab"
    assert wire.decode_tick(other) == (3, 1.5, [("sim", b"ab")])
    for bad, why in ((b"{}\n", "'k'"), (b'{"k":1}x\n', "extra data"), (b"no newline", "not found"),
                     (b'{"k":1,"t":0,"frames":[["a"]]}\n', "unpack")):
        with pytest.raises(WireError, match=why):
            wire.decode_tick(bad)
