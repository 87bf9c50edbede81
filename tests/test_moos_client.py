"""bus.moos.client against a real MOOSDB, with libMOOS's own client (moos-client) on the other
side: both directions for every type, register with a period and by wildcard, the DB's warp
and timing replies, a refused name, and reconnection after the MOOSDB is killed."""

from __future__ import annotations

import threading
import time

import pytest
from conftest import wait_for
from moosdb import MoosDB, connected, mail_of

from bus.moos.client import MoosClient

pytestmark = [pytest.mark.moos, pytest.mark.process]


class Inbox:
    """Mail of one of our clients, thread-safe."""

    def __init__(self) -> None:
        self.msgs, self.lock = [], threading.Lock()

    def __call__(self, msgs) -> None:
        with self.lock:
            self.msgs.extend(msgs)

    def named(self, key):
        with self.lock:
            return [m for m in self.msgs if m.key == key]


def client(db, name="py", **kw) -> tuple[MoosClient, Inbox]:
    box = Inbox()
    c = MoosClient("127.0.0.1", db.port, name, on_mail=box, retry_s=0.1, **kw)
    return c, box


def test_both_directions_every_type(moosdb):
    foreign = moosdb.client("--post", "FX=3.25", "--post", "FS:=a text, with commas",
                            "--listen", "PY_*", seconds=4, rate=10)
    c, box = client(moosdb)
    c.register("FX")
    c.register("FS")
    with c.start():
        assert c.wait_connected(5)
        assert c.community == moosdb.community and c.clock.warp == 1.0
        wait_for(lambda: connected(foreign), 5)
        time.sleep(0.2)  # its wildcard registration reaches the DB
        t_post = time.time()
        assert c.notify("PY_D", -12.5, aux="test-aux")
        assert c.notify("PY_S", "héllo wörld = 1")
        assert c.notify("PY_B", bytes(range(7)))
        got = wait_for(lambda: len(box.named("FX")) >= 3 and box.named("FS"), 5)
        fx = box.named("FX")[-1]
        assert (fx.data_type, fx.value, fx.source) == ("D", 3.25, "moos-client")
        assert abs(fx.time - time.time()) < 1.0  # MOOS time = wall time at warp 1
        fs = box.named("FS")[-1]
        assert (fs.data_type, fs.value) == ("S", "a text, with commas") and got
        rows = wait_for(lambda: {r[0]: r for r in mail_of(foreign)}.keys() >= {
            "PY_D", "PY_S", "PY_B"} and {r[0]: r for r in mail_of(foreign)}, 5)
    assert rows["PY_D"][1:4:2] == ("py", "D") and float(rows["PY_D"][4]) == -12.5
    assert abs(rows["PY_D"][2] - t_post) < 0.5
    assert rows["PY_S"][3:] == ("S", "héllo wörld = 1")
    assert rows["PY_B"][3:] == ("B", "7")  # moos-client prints a binary's size
    assert c.stats["sent"] == 3 and c.stats["dropped_offline"] == 0


def test_register_with_a_period_and_by_wildcard(moosdb):
    moosdb.client("--post", "FAST_A=1", "--post", "FAST_B=2", seconds=3, rate=40)
    c, box = client(moosdb)
    c.register("FAST_A", interval=0.5)    # at most 2 per second
    c.register_pattern("FAST_?", "moos-*")  # every one of both
    with c.start():
        assert c.wait_connected(5)
        time.sleep(2.0)
    a, b = box.named("FAST_A"), box.named("FAST_B")
    # the wildcard asks for every FAST_A too, so the DB sends it at the wildcard's period
    assert len(b) >= 25, len(b)
    assert abs(len(a) - len(b)) <= 3
    c2, box2 = client(moosdb, name="py2")
    c2.register("FAST_A", interval=0.5)
    with c2.start():
        assert c2.wait_connected(5)
        time.sleep(1.6)
    n = len(box2.named("FAST_A"))
    assert 2 <= n <= 5, n  # one immediately (the latest value), then one per 0.5 s


def test_warp_timing_and_a_refused_name(moos_bin, tmp_path):
    db = MoosDB(moos_bin, tmp_path, warp=5.0).start()
    try:
        c, _ = client(db)
        with c.start():
            assert c.wait_connected(5)
            assert c.clock.warp == 5.0  # read off the DB's clock
            wait_for(lambda: c.clock.skew.rtt == c.clock.skew.rtt, 3)  # a timing reply
            st = c.status()
            assert 0 < st["rtt_ms"] < 200 and st["skew_applied"] is False
            twin, _ = client(db)  # the same name again: the DB poisons it
            with twin.start():
                wait_for(lambda: "already exists" in twin.last_error, 5)
                assert not twin.connected
    finally:
        db.stop()


def test_reconnects_after_the_moosdb_is_killed(moosdb):
    c, box = client(moosdb, link_timeout_s=2.0)
    c.register("AFTER")
    links = []
    c.on_link = lambda up, text: links.append((up, text))
    with c.start():
        assert c.wait_connected(5)
        moosdb.kill()
        wait_for(lambda: not c.connected, 5)
        assert not c.notify("LOST", 1.0) and c.stats["dropped_offline"] == 1
        moosdb.start()
        assert c.wait_connected(10)
        foreign = moosdb.client("--post", "AFTER=7", seconds=2, rate=10)
        wait_for(lambda: box.named("AFTER"), 5)  # the registration was sent again
        foreign.wait(5)
    assert c.stats["connects"] == 2
    assert [up for up, _ in links][:2] == [True, False] and links[-1][0] is True
    assert "link lost" in links[1][1]
