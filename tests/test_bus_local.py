"""The in-memory community (bus.local): the lockstep semantics of bus.clock in one thread —
mail posted before the tick, period groups, mail after the tick, the last relay — and a
member's admission rules (bus.mailbox) on posts that are never encoded."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

import pytest

from bus.app import App, BaseConfig
from bus.local import LocalLockstep
from bus.wire import MAX_VALUE_BYTES


@dataclass(frozen=True)
class ProbeConfig(BaseConfig):
    """A test app's settings."""

    appcast_interval: float = 0.0
    posts: tuple = ()               # (name, kind) posted every iteration
    patterns: tuple = ()            # registered
    nonfinite: bool = False
    fail_at: float = -1.0           # raise in iterate at this time (s)
    app_tick: float = field(default=10.0, metadata={"range": (0.01, 1000.0)})


class Probe(App):
    """Posts ``posts`` each iteration (its value: the iteration count) and records its mail."""

    NAME = "probe"
    Config = ProbeConfig

    def on_start_up(self) -> None:
        self.got: list[tuple[float, list]] = []  # (tick time, [(name, value, time, src)])
        self.afters = 0
        for p in self.config.patterns:
            self.register(p, allow_nonfinite=self.config.nonfinite)

    def on_new_mail(self, msgs) -> None:
        self.got.append((self.t, [(m.name, m.value, m.time, m.source) for m in msgs]))

    def iterate(self, t: float) -> None:
        if 0 <= self.config.fail_at <= t:
            raise RuntimeError("probe failure")
        n = float(self.iterations)
        for name, kind in self.config.posts:
            value = {"D": n, "S": f"n={n:g}", "N": math.nan, "L": "x" * (MAX_VALUE_BYTES + 1),
                     "B": b"\x00\x01"}[kind]
            self.notify(name, value)


class LateProbe(Probe):
    """A probe that takes its mail after the tick (as the logger)."""

    MAIL_AFTER_TICK = True

    def after_tick(self) -> None:
        self.afters += 1


def community(*apps, dt: float = 0.1):
    """A started LocalLockstep with ``(cls, name, config)`` apps; returns (lock, {name: app})."""
    lock = LocalLockstep("test", dt)
    out = {}
    for cls, name, cfg in apps:
        config = ProbeConfig(**cfg)
        period = max(1, round(1.0 / (config.app_tick * dt)))
        app = cls(config, lock.member(name, period), name)
        app.on_start_up()
        out[name] = (app, period)
    for app, period in out.values():
        lock.add(app, period)
    return lock, {n: a for n, (a, _p) in out.items()}


def test_each_app_sees_the_mail_posted_before_its_tick():
    lock, apps = community((Probe, "a", {"posts": (("X", "D"),)}),
                           (Probe, "b", {"patterns": ("X",)}))
    for _ in range(4):
        lock.step()
    got = apps["b"].got
    # tick k (t = 0.1 k) brings a's post of tick k-1, with its time and source
    assert got == [(round(0.1 * k, 9), [("X", float(k - 1), round(0.1 * (k - 1), 9), "a")])
                   for k in (1, 2, 3)]


def test_a_slower_app_gets_every_tick_of_its_period():
    lock, apps = community((Probe, "a", {"posts": (("X", "D"),)}),
                           (Probe, "slow", {"patterns": ("X",), "app_tick": 2.0}))
    for _ in range(11):
        lock.step()
    slow = apps["slow"]
    assert slow.iterations == 3  # ticks 0, 5, 10
    times = [t for t, _m in slow.got]
    assert times == [0.5, 1.0]
    assert [v for _n, v, _t, _s in slow.got[1][1]] == [5.0, 6.0, 7.0, 8.0, 9.0]


def test_mail_after_the_tick_and_the_last_relay():
    """A MAIL_AFTER_TICK app iterates before its mail and gets it in its after-tick turn; at
    the finish the last relay brings the posts of the final tick, which wait in its mail for
    its stop (the logger takes them in on_shutdown), as on Zenoh."""
    lock, apps = community((Probe, "a", {"posts": (("X", "D"),)}),
                           (LateProbe, "log", {"patterns": ("X",)}))
    for _ in range(3):
        lock.step()
    log = apps["log"]
    assert log.afters == 3 and [t for t, _m in log.got] == [0.1, 0.2]
    assert log.mail_count == 2
    lock.finish()  # the final relay: a's post of tick 2
    assert log.got[-1][1] == [("X", 1.0, 0.1, "a")] and log.afters == 4
    rest = log.community.fetch_mail()
    assert [(m.name, m.value, m.time) for m in rest] == [("X", 2.0, 0.2)]


def test_admission_on_the_receiver_kind_nonfinite_size():
    """The rules of Mailbox on posts that were never encoded: the first kind seen fixes a
    variable's (a later post of another kind is rejected), NaN only where allowed, values
    past MAX_VALUE_BYTES rejected as encoding would ('size'); every rejection counted."""
    lock, apps = community((Probe, "a", {"posts": (("V", "D"), ("N", "N"), ("L", "L"))}),
                           (Probe, "c", {"posts": (("V", "S"), ("BIN", "B"))}),
                           (Probe, "strict", {"patterns": ("*",)}),
                           (Probe, "lax", {"patterns": ("N",), "nonfinite": True}))
    for _ in range(3):
        lock.step()
    strict, lax = apps["strict"], apps["lax"]
    names = {(n, src) for _t, msgs in strict.got for n, _v, _tt, src in msgs}
    # a is first in each tick's sorted frames: V is a double for strict, c's string rejected
    assert ("V", "a") in names and ("V", "c") not in names and ("BIN", "c") in names
    assert ("N", "a") not in names and ("L", "a") not in names
    st = strict.community.stats
    assert st["rejected_type"] == 2 and st["rejected_nonfinite"] == 2 and st["rejected_size"] == 2
    assert all(math.isnan(v) for _t, msgs in lax.got for _n, v, _tt, _s in msgs)
    assert len(lax.got) == 2 and lax.community.stats.get("rejected", 0) == 0


def test_an_app_whose_tick_raises_dies_and_the_others_go_on():
    seen = []
    lock, apps = community((Probe, "a", {"posts": (("X", "D"),), "fail_at": 0.25}),
                           (Probe, "b", {"patterns": ("X",)}))
    lock.watch_alive(lambda app, up, _t: seen.append((app, up)))
    for _ in range(6):
        lock.step()
    assert "a" in lock.errors and lock.errors["a"][0] == pytest.approx(0.3)
    assert "probe failure" in lock.errors["a"][2]
    assert ("a", False) in seen and lock.alive() == ["b"]
    assert apps["b"].iterations == 6 and apps["a"].iterations == 3


def test_names_and_patterns_are_checked_as_on_zenoh():
    lock = LocalLockstep("test", 0.1)
    m = lock.member("x")
    from bus.wire import WireError

    with pytest.raises(WireError, match="name"):
        m.register("bad name")
    with pytest.raises(WireError, match="name"):
        m.notify("no spaces", 1.0)
    with pytest.raises(ValueError, match="already"):
        lock.add(Probe(ProbeConfig(), m, "x"), 1)
        lock.member("x")
    with pytest.raises(ValueError, match="tick"):
        LocalLockstep("test", 0.0)


def test_notify_many_posts_what_notify_posts_one_by_one():
    """A run of posts through notify_many gives the receiver the same messages (values,
    kinds, order, sequence numbers) and the poster the same counts as notify one by one: a
    double of a known double variable, a first post, a string, NaN, a kind mismatch."""
    items = [("A", 1.5), ("B", 2.0), ("S", "text"), ("A", math.nan), ("A", "x"), ("B", 3.25),
             ("C", 4)]
    got = {}
    for way in ("one", "many"):
        lock = LocalLockstep("test", 0.1)
        poster, rec = lock.member("p"), lock.add_recorder(("*",))
        poster.notify("A", 0.5, 0.0)  # A is known as a double before the run
        if way == "one":
            posted = sum(poster.notify(n, v, 0.1) for n, v in items)
        else:
            posted = poster.notify_many(items, 0.1)
        lock._frames.append(("p", poster.take_frame()))
        lock.finish()
        msgs = [(m.name, m.value, m.kind, m.time, m.seq) for m in rec.fetch_mail()]
        got[way] = (posted, poster.stats["sent"], poster.stats["rejected_type"], msgs)
    assert got["many"][0] == got["one"][0] == 6  # ("A", "x") rejected: A is a double
    assert got["many"][1:3] == got["one"][1:3] == (7, 1)
    one, many = got["one"][3], got["many"][3]
    assert len(many) == len(one) == 7 and all(
        a[:2] == b[:2] or (math.isnan(a[1]) and math.isnan(b[1])) for a, b in zip(one, many,
                                                                                 strict=True))
    assert [m[2:] for m in many] == [m[2:] for m in one]
    assert [m[4] for m in many] == [1, 2, 3, 4, 5, 6, 7] and many[-1][:3] == ("C", 4.0, "D")
    assert math.isnan(many[4][1]) and many[3][:3] == ("S", "text", "S")


def test_the_in_memory_community_does_not_import_zenoh():
    import subprocess

    code = ("import sys; import bus.local, bus.app, apps.launch.inproc; "
            "print('zenoh' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True)
    assert out.stdout.strip() == "False"


def _log_rows(log) -> list[tuple]:
    return sorted((s.name, s.kind, int(q), float(t), src, repr(v)) for s in log.series.values()
                  for t, v, src, q in zip(s.times, s.values, s.sources, s.seq, strict=True))


@pytest.mark.parametrize("case", ["common", "two_kinds", "out_of_order", "two_posters"])
def test_the_recorders_log_is_its_mail(case, tmp_path):
    """take_log builds each series from its variable's posts when they already are the mail,
    else takes the mail: either way the log holds what fetch_mail returns (admitted, in time
    order; "two_posters": a variable posted by two apps, one with an aux source)."""
    logs = []
    for way in ("take_log", "fetch_mail"):
        lock = LocalLockstep("test", 0.1)
        p, q = lock.member("p"), lock.member("q")
        rec = lock.add_recorder(("*",))
        for k in range(3):
            t = round(0.1 * k, 9)
            p.notify_many([("X", 1.0 + k), ("Y", math.nan), ("S", f"s{k}")], t)
            q.notify("Z", 2.0 * k, t)
            if case == "two_kinds" and k == 1:
                q.notify("X", "text", t)  # q has not seen X: a string of a double variable
            if case == "out_of_order" and k == 2:
                q.notify("Z", -1.0, 0.05)  # stamped before the posts of the earlier ticks
            if case == "two_posters":
                q.notify("W", 10.0 + k, t, aux="a")
                p.notify("W", 20.0 + k, t)
            lock._frames += [("p", p.take_frame()), ("q", q.take_frame())]
            lock._relay()
        lock.finish()
        if way == "take_log":
            mailed = []
            rec.fetch_mail = lambda f=rec.fetch_mail, m=mailed: m.append(1) or f()
            logs.append(rec.take_log(tmp_path / "a.recorded"))
            assert bool(mailed) == (case in ("two_kinds", "out_of_order"))  # else in bulk
        else:
            from bus.logs.types import Log, series_from_lists

            msgs = rec.fetch_mail()
            kinds = {"D": "double", "S": "string", "B": "binary"}
            logs.append(Log(tmp_path / "b", "memory", series_from_lists(
                [m.name for m in msgs], [m.time for m in msgs], [m.value for m in msgs],
                [f"{m.source}:{m.aux}" if m.aux else m.source for m in msgs],
                {m.name: kinds[m.kind] for m in msgs}), lines=len(msgs)))
        rejected = rec.stats["rejected_type"]
    new, old = logs
    assert new.lines == old.lines == {"common": 12, "two_kinds": 12, "out_of_order": 13,
                                      "two_posters": 18}[case]
    assert _log_rows(new) == _log_rows(old)
    assert list(new.series) == list(old.series)
    assert rejected == (case == "two_kinds")
    assert list(new.series["Z"].times) == ([0.0, 0.1, 0.2] if case != "out_of_order"
                                           else [0.0, 0.05, 0.1, 0.2])
    assert list(new.series["Z"].seq) == sorted(new.series["Z"].seq)
    if case == "two_posters":  # p's post before q's at each tick: the mail sorts by source
        assert list(new.series["W"].values) == [20.0, 10.0, 21.0, 11.0, 22.0, 12.0]
        assert list(new.series["W"].sources) == ["p", "q:a"] * 3


def test_a_tick_of_known_doubles_is_posted_as_one_run():
    """notify_many of finite doubles of known double variables (a simulator's tick) posts
    them in order with consecutive sequence numbers, as notify would one by one; one post
    that is not such (a NaN) sends the tick the general way, with the same result."""
    for bad in (None, 2):
        lock = LocalLockstep("test", 0.1)
        poster, rec = lock.member("p"), lock.add_recorder(("*",))
        names = [f"N{i}" for i in range(5)]
        for n in names:
            poster.notify(n, 0.0, 0.0)
        values = [0.5 + i for i in range(5)]
        if bad is not None:
            values[bad] = math.nan
        assert poster.notify_many(zip(names, values, strict=True), 0.1) == 5
        assert poster.stats["sent"] == 10 and poster._seq == 10
        lock._frames.append(("p", poster.take_frame()))
        lock.finish()
        got = [(m.name, m.value, m.time, m.seq) for m in rec.fetch_mail() if m.time == 0.1]
        assert [g[0] for g in got] == names and [g[3] for g in got] == [6, 7, 8, 9, 10]
        assert [g[1] for g in got if not math.isnan(g[1])] == [v for v in values
                                                               if not math.isnan(v)]
