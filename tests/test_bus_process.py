"""The bus between real processes on loopback, a fresh community per test."""

from __future__ import annotations

import json
import signal
import threading
import time

import pytest
from conftest import recorder_lines, wait_for

from bus.community import Community
from bus.netconf import NetConfig

pytestmark = pytest.mark.process


def records(path):
    """Messages (not stats lines) a recorder wrote."""
    return [r for r in recorder_lines(path) if "name" in r]


def last_stats(path):
    rows = [r for r in recorder_lines(path) if "stats" in r]
    return rows[-1]["stats"] if rows else {}


def test_two_apps_exchange_all_three_types(procs, tmp_path):
    out = tmp_path / "rec.jsonl"
    procs.busapp("recorder", "rec", json.dumps({"out": str(out), "patterns": ["PING_*"]}))
    procs.busapp("pinger", "ping", json.dumps({"app_tick": 20, "count": 5}))
    wait_for(lambda: {r["name"] for r in records(out) if r["v"] in (5.0,)} == {"PING_N"})
    recs = records(out)
    kinds = {r["name"]: r["k"] for r in recs}
    assert kinds == {"PING_N": "D", "PING_S": "S", "PING_B": "B"}
    ns = [r["v"] for r in recs if r["name"] == "PING_N"]
    assert ns == sorted(ns) and ns[-1] == 5.0
    assert [r for r in recs if r["name"] == "PING_B"][-1]["v"] == "0500ff"
    assert "n=5, t=" in [r for r in recs if r["name"] == "PING_S"][-1]["v"]
    assert {r["src"] for r in recs} == {"ping"}


def test_late_joiner_gets_latest_value_with_original_time_and_source(procs, tmp_path, community,
                                                                      port):
    procs.busapp("pinger", "ping", json.dumps({"app_tick": 50, "count": 3}))
    with Community("probe", community, port=port) as c:
        got = []
        c.register("PING_*", callback=got.append)
        # the pinger's last posts, all three (S and B follow N): after them it posts no more
        wait_for(lambda: {(m.name, str(m.value).split(",")[0]) for m in got} >= {
            ("PING_N", "3.0"), ("PING_S", "n=3"), ("PING_B", str(bytes([3, 0, 255])))})
    out = tmp_path / "late.jsonl"
    procs.busapp("recorder", "late", json.dumps({"out": str(out), "patterns": ["PING_*"]}))
    wait_for(lambda: len(records(out)) >= 3)
    time.sleep(0.3)
    recs = records(out)
    by = {r["name"]: r for r in recs}
    assert len(recs) == 3, recs  # one latest value each, no duplicates
    assert by["PING_N"]["v"] == 3.0 and by["PING_N"]["src"] == "ping"
    assert by["PING_N"]["t"] < by["PING_N"]["at"]  # its original (earlier) time


def test_wildcard_registration_matches_only_the_pattern(procs, tmp_path):
    out = tmp_path / "wild.jsonl"
    procs.busapp("recorder", "rec", json.dumps({"out": str(out), "patterns": ["*_N"]}))
    procs.busapp("pinger", "p1", json.dumps({"prefix": "ALPHA", "count": 3, "app_tick": 20}))
    procs.busapp("pinger", "p2", json.dumps({"prefix": "BETA", "count": 3, "app_tick": 20}))
    wait_for(lambda: {r["name"] for r in records(out)} >= {"ALPHA_N", "BETA_N"})
    time.sleep(0.3)
    assert {r["name"] for r in records(out)} == {"ALPHA_N", "BETA_N"}


def test_type_mismatch_garbage_and_nan_rejected_without_crash(procs, tmp_path, community, port):
    import zenoh

    out = tmp_path / "rec.jsonl"
    rec = procs.busapp("recorder", "rec", json.dumps({"out": str(out), "patterns": ["X"]}))
    with Community("poker", community, port=port) as c:
        wait_for(lambda: "rec" in c.alive())
        time.sleep(0.3)
        c.notify("X", 1.0)
        key = f"auv/{community}/var/X"
        s = c.session
        for bad in (b"\xff\x00garbage", b"{nope", b'{"v": "text", "k": "S"}',
                    b'{"v": NaN, "k": "D"}', b'{"v": Infinity}', b'{"v": "' + b"a" * 70000 + b'"}'):
            s.put(key, bad, congestion_control=zenoh.CongestionControl.BLOCK)
        c.notify("X", 2.0)
        wait_for(lambda: [r["v"] for r in records(out)] == [1.0, 2.0])
        wait_for(lambda: last_stats(out).get("rejected", 0) >= 6)
    st = last_stats(out)
    assert st["rejected_undecodable"] == 2
    assert st["rejected_type"] == 1
    assert st["rejected_nonfinite"] == 2
    assert st["rejected_size"] == 1
    assert rec.poll() is None  # still running


def test_sigkill_seen_by_watcher_within_100ms(procs, community, port):
    events = []
    with Community("watcher", community, port=port) as c:
        c.watch_alive(lambda app, alive, t: events.append((app, alive, t)))
        p = procs.busapp("pinger", "victim", "{}")
        wait_for(lambda: ("victim", True) in [(a, al) for a, al, _ in events])
        time.sleep(0.2)
        t_kill = time.monotonic()
        p.send_signal(signal.SIGKILL)
        wait_for(lambda: ("victim", False) in [(a, al) for a, al, _ in events])
        t_dead = next(t for a, al, t in events if a == "victim" and not al)
    assert t_dead - t_kill < 0.100


def test_hung_process_seen_within_the_lease(procs, community, port):
    events = []
    with Community("watcher", community, port=port, net=NetConfig(lease_ms=1000)) as c:
        c.watch_alive(lambda app, alive, t: events.append((app, alive, t)))
        p = procs.busapp("pinger", "hung", "{}", "--lease-ms", "1000")
        wait_for(lambda: ("hung", True) in [(a, al) for a, al, _ in events])
        time.sleep(0.2)
        t_stop = time.monotonic()
        p.send_signal(signal.SIGSTOP)
        wait_for(lambda: ("hung", False) in [(a, al) for a, al, _ in events])
        t_dead = next(t for a, al, t in events if a == "hung" and not al)
        p.send_signal(signal.SIGCONT)
    assert 0.3 < t_dead - t_stop < 1.6  # lease 1 s (+ keep-alive jitter)


def test_two_communities_do_not_see_each_other(tmp_path, community, port):
    from conftest import Procs

    from bus.netconf import free_port

    a = Procs(community + "a", port, tmp_path)
    b = Procs(community + "b", free_port(), tmp_path)
    try:
        outa, outb = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
        a.busapp("recorder", "rec", json.dumps({"out": str(outa), "patterns": ["*"]}))
        b.busapp("recorder", "rec", json.dumps({"out": str(outb), "patterns": ["*"]}))
        a.busapp("pinger", "pa", json.dumps({"prefix": "A", "app_tick": 20}))
        b.busapp("pinger", "pb", json.dumps({"prefix": "B", "app_tick": 20}))
        wait_for(lambda: len(records(outa)) > 20 and len(records(outb)) > 20)
        assert {r["src"] for r in records(outa)} - {"rec"} == {"pa"}
        assert {r["src"] for r in records(outb)} - {"rec"} == {"pb"}
    finally:
        a.close()
        b.close()


def test_sigterm_ends_every_app_within_2s(procs, tmp_path, community, port):
    ps = [procs.busapp("pinger", f"p{i}", json.dumps({"listen_to": "*"})) for i in range(3)]
    ps.append(procs.busapp("recorder", "rec", json.dumps({"out": str(tmp_path / "r.jsonl")})))
    with Community("w", community, port=port) as c:
        wait_for(lambda: len(c.alive()) == 5)
    time.sleep(0.5)
    for p in ps:
        p.send_signal(signal.SIGTERM)
    t0 = time.monotonic()
    for p in ps:
        p.wait(5)
    assert time.monotonic() - t0 < 2.0
    assert [p.returncode for p in ps] == [0, 0, 0, 0]


def run_lockstep(tmp_path, community, port, tag, ticks=60, inline=False):
    from conftest import Procs

    from bus.clock_master import LockstepMaster

    procs = Procs(community, port, tmp_path)

    out = tmp_path / f"ls_{tag}.jsonl"
    slow = tmp_path / f"ls_{tag}_slow.jsonl"
    lock = ["--clock", "lockstep", "--tick", "0.05"]
    procs.busapp("recorder", "rec", json.dumps({"out": str(out), "app_tick": 20}), *lock)
    # a 4 Hz recorder: woken every fifth tick only, with the frames of the five
    procs.busapp("recorder", "slow", json.dumps({"out": str(slow), "app_tick": 4}), *lock)
    # the same as "rec", taking its mail after each tick (as the logger does)
    late = tmp_path / f"ls_{tag}_late.jsonl"
    procs.busapp("late_recorder", "late", json.dumps({"out": str(late), "app_tick": 20}), *lock)
    procs.busapp("pinger", "pa", json.dumps({"prefix": "A", "app_tick": 20, "listen_to": "B_*"}),
                 *lock)
    procs.busapp("pinger", "pb", json.dumps({"prefix": "B", "app_tick": 10, "listen_to": "A_*"}),
                 *lock)
    with Community("master", community, port=port) as c:
        # an observer of the relayed frames: a callback on A_N and mail on A_* overlap
        cb_got = []
        c.register("A_N", callback=cb_got.append, history=False)
        c.register("A_*", history=False)
        m = LockstepMaster(c.session, community, 0.05, ["rec", "slow", "late", "pa", "pb"])
        assert m.wait_ready(10.0) == []
        stop = threading.Event()
        if inline:  # ticks started by the callback that completes the previous one
            assert m.run_inline(lambda t: t < (ticks - 1.5) * 0.05, stop, stall_timeout=10)
            assert m.k == ticks - 1
        else:
            for _ in range(ticks):
                assert m.step(stop, timeout=10)
        assert m.wait_done(5.0)
        m.flush()
        time.sleep(0.3)
        m.close()
        mail = c.fetch_mail()
    procs.close()
    # each message reaches each of its deliveries once: the callback, and the mail
    run_lockstep.observer = ([(x.time, x.value) for x in cb_got],
                             [(x.time, x.value) for x in mail if x.name == "A_N"],
                             {x.name for x in mail})
    run_lockstep.slow = [(r["at"], r["t"], r["name"], r["v"], r["src"]) for r in records(slow)]
    run_lockstep.late = [(r["at"], r["t"], r["name"], r["v"], r["src"]) for r in records(late)]
    return [(r["at"], r["t"], r["name"], r["v"], r["src"]) for r in records(out)]


def test_lockstep_gives_identical_message_sequences(tmp_path, community, port):
    from bus.netconf import free_port

    one = run_lockstep(tmp_path, community, port, "1")
    late = run_lockstep.late
    two = run_lockstep(tmp_path, community + "x", free_port(), "2", inline=True)
    # mail taken after the tick (MAIL_AFTER_TICK): the same messages at the same ticks
    assert late == one
    assert len(one) > 100
    assert one == two  # and the master's two ways of ticking give the same run
    cb_an, mail_an, mail_names = run_lockstep.observer
    assert len(cb_an) >= 55 and cb_an == mail_an  # 60 ticks of pa at 20 Hz, the last unsent
    assert [v for _t, v in cb_an] == [float(n) for n in range(1, len(cb_an) + 1)]
    assert mail_names == {"A_N", "A_S", "A_B", "A_GOT"}
    # each app sees exactly the mail posted before its tick: pa (every tick) at t sees pb's
    # posts of t - 0.05 at the latest; the recorder sees everything up to its previous tick
    seen_at = {}
    for at, t, name, _v, _src in one:
        assert t < at - 1e-9
        seen_at.setdefault(round(t, 6), set()).add(name)
    gots = [r for r in one if r[2] == "A_GOT"]
    assert gots[-1][3] > 0  # pa received pb's posts
    # the 4 Hz recorder got the same messages (of pa, pb), in batches at its own ticks only
    slow = run_lockstep.slow
    ats = {round(r[0], 6) for r in slow}
    assert len(ats) >= 10 and all(abs(a / 0.25 - round(a / 0.25)) < 1e-6 for a in ats)
    cut, mine = max(ats), {"pa", "pb"}  # all posted before the slow recorder's last tick

    def posted(rows):
        return {r[1:] for r in rows if r[4] in mine and r[1] < cut - 1e-9}
    assert len(posted(slow)) > 50 and posted(slow) == posted(one)


_BURSTER = """
import sys, threading
from bus.community import Community
args = sys.argv[1:]
n, community = int(args[0]), args[args.index("--community") + 1]
port = int(args[args.index("--port") + 1])
with Community("burster", community, port=port) as c:
    go, stop = threading.Event(), threading.Event()
    c.register("PING", callback=lambda m: c.notify("PONG", m.value), history=False)
    c.register("GO", callback=lambda m: go.set(), history=False)
    c.register("STOP", callback=lambda m: stop.set(), history=False)
    while not go.wait(0.05):  # until the peer has heard it (its subscription may be on its way)
        c.notify("READY", 1.0)
    for i in range(n):  # from the main thread, while the network thread answers pings
        c.notify("BURST", float(i))
    c.notify("BURST_DONE", float(n))
    stop.wait(120)
"""


def test_a_burst_beside_callback_answers_loses_nothing(procs, community, port):
    # A burst posted from an app's main thread while its network thread answers pings: with
    # Zenoh's transmit on that network thread (issue 28's first layout), or over Unix-socket
    # links, a put waited Zenoh's 5 s wait_before_close and the link was closed with the rest
    # of the burst (docs/speed.md, "The transmit hand-over, measured again"). All must arrive.
    n = 20_000
    got = {"BURST": 0, "PONG": 0}
    done, ready = threading.Event(), threading.Event()

    def count(m) -> None:
        got[m.name] += 1

    with Community("peer", community, port=port) as c:
        c.register("BURST", callback=count, history=False)
        c.register("PONG", callback=count, history=False)
        c.register("BURST_DONE", callback=lambda m: done.set(), history=False)
        c.register("READY", callback=lambda m: ready.set(), history=False)
        p = procs.start(["-c", _BURSTER, str(n)], name="burster")
        assert ready.wait(60)
        stop_pings = threading.Event()

        def pings() -> None:
            k = 0
            while not stop_pings.is_set():
                k += 1
                c.notify("PING", float(k))
                time.sleep(0.0002)

        pinger = threading.Thread(target=pings, daemon=True)
        pinger.start()
        try:
            wait_for(lambda: got["PONG"] > 0)  # the answers are flowing before the burst
            c.notify("GO", 1.0)
            wait_for(done.is_set, timeout=120)
            wait_for(lambda: got["BURST"] >= n, timeout=30)
        finally:
            stop_pings.set()
            pinger.join(5)
            c.notify("STOP", 1.0)
        assert got["BURST"] == n
        assert p.wait(30) == 0
