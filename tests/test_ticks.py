"""Late and skipped real-time ticks: counted on a driven clock, and reported by a slowed app."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import recorder_lines, wait_for

from bus.ticks import CATCH_UP_TICKS, TickTiming


def _fly(durations, period=0.1):
    """Drive the real-time loop's schedule with tick ``k`` taking ``durations[k]`` s."""
    timing, now, due = TickTiming(period), 0.0, 0.0
    for d in durations:
        now = max(now, due)  # the loop sleeps until the tick is due
        timing.started(now, due)
        now += d
        due = timing.next_due(due, now)
    return timing


def test_a_prompt_app_has_no_late_tick():
    rng = np.random.default_rng(3)
    t = _fly(rng.uniform(0.0, 0.09, 500))
    assert (t.ticks, t.late, t.skipped) == (500, 0, 0)
    assert t.worst_late_s == 0.0


def test_one_slow_tick_makes_the_next_ones_late_until_the_loop_catches_up():
    # binary-exact times: period 1/8 s, work 1/128 s, one tick of 0.5 s
    t = _fly([1 / 128] * 10 + [0.5] + [1 / 128] * 10, period=0.125)
    # the next tick starts 0.375 s late, the one after 0.25 + 1/128, then 0.125 + 2/128 (late:
    # more than a period), then 3/128: caught up
    assert (t.late, t.skipped) == (3, 0)
    assert t.worst_late_s == 0.375


def test_far_behind_skips_instead_of_running_ticks_back_to_back():
    # a 1 s stall is 8 periods: more than CATCH_UP_TICKS, so the loop resumes from now
    assert CATCH_UP_TICKS < 8
    t = _fly([1 / 128] * 5 + [1.0] + [1 / 128] * 5, period=0.125)
    assert t.skipped == 7 and t.late == 0 and t.ticks == 11
    again = TickTiming.from_log(f"app: stopped at t=9; {t.line()}\n")
    assert again == t


@pytest.mark.process
def test_a_slowed_app_reports_its_late_ticks_and_a_prompt_one_none(procs, tmp_path):
    out = tmp_path / "rec.jsonl"
    procs.busapp("recorder", "rec", json.dumps({"out": str(out), "patterns": ["APPCAST"]}))
    # 10 Hz with 0.25 s of work a tick: every tick after the first is late
    slow = procs.busapp("pinger", "slow", json.dumps({"app_tick": 10, "sleep_s": 0.25,
                                                      "appcast_interval": 0.5}))
    # 2 Hz with no work: late would need half a second of stall (a busy machine gives ms)
    prompt = procs.busapp("pinger", "prompt", json.dumps({"app_tick": 2,
                                                          "appcast_interval": 0.5}))

    def casts(app):
        return [json.loads(r["v"]) for r in recorder_lines(out)
                if r.get("name") == "APPCAST" and r.get("src") == app]

    late = wait_for(lambda: [c for c in casts("slow") if c["ticks"]["late"] >= 3], 60.0)[-1]
    assert late["ticks"]["worst_late_s"] > 0.1
    assert "late_ticks" in late["run_warnings"]
    wait_for(lambda: [c for c in casts("prompt") if c["ticks"]["ticks"] >= 4], 60.0)
    for p in (slow, prompt):
        procs.stop(p, timeout=10.0)
    slow_t = TickTiming.from_log(Path(slow.stderr_path).read_text())
    prompt_t = TickTiming.from_log(Path(prompt.stderr_path).read_text())
    assert slow_t.late >= 3 and slow_t.worst_late_s > 0.1 and slow_t.period == 0.1
    assert prompt_t.ticks >= 4 and (prompt_t.late, prompt_t.skipped) == (0, 0)
    # the warning is raised once, not per tick
    assert Path(slow.stderr_path).read_text().count("warning: a tick started") == 1
