"""sysid windows: markers, fallbacks (flags, command sources), screens."""

from __future__ import annotations

import numpy as np
import pytest

from vehicle.sysid.extent import ScreenLimits
from vehicle.sysid.signals import Signal, hold_previous
from vehicle.sysid.steps import parse_marker
from vehicle.sysid.windows import (
    find_windows,
    screen_windows,
    warnings,
)


def test_hold_previous_is_a_zero_order_hold():
    t = np.array([1.0, 2.0, 2.0, 4.0])
    v = np.array([10.0, 20.0, 21.0, 40.0])
    got = hold_previous(t, v, np.array([0.5, 1.0, 1.5, 2.0, 3.9, 4.0, 9.0]))
    np.testing.assert_array_equal(got, [10.0, 10.0, 10.0, 21.0, 21.0, 40.0, 40.0])
    got = hold_previous(t, v, np.array([0.5]), before=-1.0)
    np.testing.assert_array_equal(got, [-1.0])


def test_parse_marker():
    m = parse_marker("event=start, plane=yaw,index=2,deflection_deg=-10,duration_s=10,junk")
    assert m == {"event": "start", "plane": "yaw", "index": "2", "deflection_deg": "-10",
                 "duration_s": "10"}


def _sig(t, v, src=None):
    t = np.asarray(t, dtype=float)
    vals = np.asarray(v, dtype=object if isinstance(v[0], str) else float)
    return Signal(t, vals, None if src is None else np.asarray(src, dtype=object))


def _log(step_t0=20.0, step_t1=30.0, rudder=-10.0, markers=True, flags=True, end=True,
         pitch_rate_noise=0.05, elevator_kick=0.0, roll=0.0):
    """A hand-made log: 10 Hz nav, rudder step between step_t0 and step_t1."""
    rng = np.random.default_rng(5)
    t = np.round(np.arange(0.0, 60.0, 0.1), 3)
    step = (t >= step_t0) & (t < step_t1)
    rud = np.where(step, rudder, 6.0)
    src = np.where(step, "pHelm", "pMarinePID")
    elev = np.where(step & (t > step_t0 + 3), elevator_kick, 0.0)
    sig = {
        "NAV_YAW_RATE": _sig(t, np.where(step, -(t - step_t0), 0.0)),
        "NAV_PITCH_RATE": _sig(t, pitch_rate_noise * rng.normal(size=t.size)),
        "NAV_ROLL": _sig(t, np.full(t.size, roll)),
        "NAV_SPEED": _sig(t, np.full(t.size, 1.3)),
        "DESIRED_RUDDER": _sig(t, rud, src),
        "DESIRED_ELEVATOR": _sig(t, elev, ["pMarinePID"] * t.size),
    }
    if markers:
        texts = [f"event=start,plane=yaw,index=1,deflection_deg={rudder:g},duration_s=10"]
        times = [step_t0]
        if end:
            texts.append("event=end,plane=yaw,index=1")
            times.append(step_t1)
        sig["SYSID_STEP"] = _sig(times, texts)
    if flags:
        sig["HEADING_CONTROL"] = _sig([0.0, step_t0, step_t1], ["true", "false", "true"])
    return sig


def test_windows_from_markers():
    w = find_windows(_log(), "yaw", window_s=8.0, log="a.alog")
    assert len(w) == 1
    assert (w[0].t0, w[0].t1, w[0].index, w[0].origin) == (20.0, 28.0, 1, "marker")
    assert w[0].deflection_deg == -10.0 and w[0].duration_s == 10.0
    assert w[0].label == "a.alog yaw #1 (-10°)"
    # the end marker cuts a window that asks for more than the step lasted
    w = find_windows(_log(step_t1=25.0), "yaw", window_s=10.0)
    assert w[0].t1 == 25.0
    # no end marker: the window is window_s long
    w = find_windows(_log(end=False), "yaw", window_s=10.0)
    assert w[0].t1 == 30.0
    assert find_windows(_log(), "pitch") == []


def test_windows_fall_back_to_flags_then_sources():
    w = find_windows(_log(markers=False), "yaw")
    assert len(w) == 1 and w[0].origin == "flag"
    assert w[0].t0 == pytest.approx(20.0) and w[0].t1 == pytest.approx(30.0)
    assert w[0].deflection_deg == pytest.approx(-10.0)
    w = find_windows(_log(markers=False, flags=False), "yaw")
    assert len(w) == 1 and w[0].origin == "source"
    assert w[0].t0 == pytest.approx(20.0) and w[0].t1 == pytest.approx(30.0)
    with pytest.raises(ValueError, match="unknown plane"):
        find_windows(_log(), "roll")
    with pytest.raises(ValueError, match="positive"):
        find_windows(_log(), "yaw", window_s=0.0)


def test_screens_accept_a_clean_window_and_say_why_others_fail():
    lim = ScreenLimits()
    ok = screen_windows(_log(), find_windows(_log(), "yaw"))
    assert ok[0].accepted and ok[0].rejected == ""
    swing = _log()
    pr = swing["NAV_PITCH_RATE"]
    swing["NAV_PITCH_RATE"] = Signal(pr.times, pr.values + 4.0 * np.sin(0.5 * pr.times))
    cases = [
        (_log(step_t1=23.0), "only 3.0 s"),
        (swing, "disturbed in the pitch plane: NAV_PITCH_RATE RMS"),
        (_log(elevator_kick=9.0), "disturbed in the pitch plane: DESIRED_ELEVATOR moved 9.0°"),
        (_log(roll=12.0), "rolled 12.0°"),
    ]
    for sig, reason in cases:
        w = screen_windows(sig, find_windows(sig, "yaw"), limits=lim)
        assert not w[0].accepted
        assert reason in w[0].rejected, w[0].rejected
    # white noise on the other plane's rate is not a disturbance (rates differenced from
    # attitude carry 1–2 deg/s at 10 Hz): the screens look at a 1 s mean
    noisy = _log(pitch_rate_noise=3.0)
    assert screen_windows(noisy, find_windows(noisy, "yaw"))[0].accepted
    sig = _log()
    rud = sig["DESIRED_RUDDER"]
    vals = rud.values.copy()
    vals[(rud.times > 24.0) & (rud.times < 26.0)] = -12.0
    sig["DESIRED_RUDDER"] = Signal(rud.times, vals, rud.sources)
    w = screen_windows(sig, find_windows(sig, "yaw"))
    assert "rudder command not held: it moved 2.00°" in w[0].rejected
    sig = _log()
    ts = sig["NAV_SPEED"].times
    sig["NAV_SPEED"] = Signal(ts, np.where(ts > 22.0, 1.0, 1.5))
    w = screen_windows(sig, find_windows(sig, "yaw"))
    assert w[0].accepted  # a turn slows the vehicle: said, not rejected
    assert warnings(sig, w[0]) == ["speed changed by 0.50 m/s (1.50 → 1.00); the model holds "
                                   "U at the mean of all windows"]
    assert warnings(_log(), w[0]) == []
    # a looser limit lets the disturbed window through
    sig = _log(pitch_rate_noise=3.0)
    w = screen_windows(sig, find_windows(sig, "yaw"), limits=ScreenLimits(max_cross_rate_dps=5))
    assert w[0].accepted


def test_hold_previous_counts_a_post_from_a_rounding_error_before_it():
    t, v = np.array([0.0, 20.3]), np.array([6.0, 15.0])
    grid = 10.2 + 0.01 * np.arange(1100)  # 10.2 + 1010 steps lands a hair short of 20.3
    k = int(np.argmin(np.abs(grid - 20.3)))
    assert grid[k] != 20.3 and abs(grid[k] - 20.3) < 1e-9
    assert hold_previous(t, v, grid)[k] == 15.0
    assert hold_previous(t, v, np.array([20.3 - 1e-5]))[0] == 6.0  # but not 10 µs early


def _with_marker(sig, t0, plane="yaw"):
    m = sig["SYSID_STEP"]
    texts = list(m.values) + [f"event=start,plane={plane},index=9,deflection_deg=5"]
    return {**sig, "SYSID_STEP": _sig(list(m.times) + [t0], texts)}


def test_windows_go_on_into_the_recovery_up_to_the_next_step():
    sig = _log()  # step 20-30 s, log to 59.9 s, the controller's 6° after it
    assert find_windows(sig, "yaw")[0].t_end is None
    w = find_windows(sig, "yaw", after_s=15.0)[0]
    assert (w.t1, w.t_end, w.end) == (30.0, 45.0, 45.0)
    assert find_windows(sig, "yaw", after_s=60.0)[0].t_end == pytest.approx(59.9)
    # stopped short of the next step of either plane
    assert find_windows(_with_marker(sig, 40.0), "yaw", after_s=15.0)[0].t_end == 39.5
    assert find_windows(_with_marker(sig, 36.0, "pitch"), "yaw", after_s=15.0)[0].t_end == 35.5
    # a window cut before the step's end does not skip ahead into the recovery
    assert find_windows(sig, "yaw", window_s=5.0, after_s=15.0)[0].t_end is None
    with pytest.raises(ValueError, match="recovery length"):
        find_windows(sig, "yaw", after_s=-1.0)


def test_recovery_is_screened_for_the_other_plane_not_for_a_held_command():
    sig = _log()
    w = screen_windows(sig, find_windows(sig, "yaw", after_s=15.0))
    assert w[0].accepted  # the rudder goes back from -10 to 6° after the step: allowed
    el = sig["DESIRED_ELEVATOR"]
    kicked = {**sig, "DESIRED_ELEVATOR": Signal(el.times, np.where(
        (el.times > 33.0) & (el.times < 36.0), 9.0, 0.0), el.sources)}
    assert screen_windows(kicked, find_windows(kicked, "yaw"))[0].accepted
    w = screen_windows(kicked, find_windows(kicked, "yaw", after_s=15.0))
    assert "DESIRED_ELEVATOR moved 9.0°" in w[0].rejected


def test_the_other_plane_is_judged_against_what_it_does_outside_the_windows():
    # a loop working against sensor noise or an ever-present fault (the stepper's swings,
    # §11.1) moves its fin as much between the steps as inside them: not a disturbance
    sig = _log()
    t = sig["DESIRED_ELEVATOR"].times
    jitter = 5.0 * np.sign(np.sin(2 * np.pi * t / 7.0))  # 1 s mean spans ~10°
    busy = {**sig, "DESIRED_ELEVATOR": _sig(t, jitter, ["pMarinePID"] * t.size)}
    w = screen_windows(busy, find_windows(busy, "yaw"))
    assert w[0].accepted, w[0].rejected
    # the same command with a 9° kick inside the step: 9° more than its background
    kick = jitter + np.where((t > 23.0) & (t < 30.0), 9.0, 0.0)
    kicked = {**sig, "DESIRED_ELEVATOR": _sig(t, kick, ["pMarinePID"] * t.size)}
    w = screen_windows(kicked, find_windows(kicked, "yaw"))
    assert "disturbed in the pitch plane: DESIRED_ELEVATOR moved 19.0°" in w[0].rejected
    assert "more than the 10.0° it moves outside the windows" in w[0].rejected
    # without a quiet stretch (a record that starts at the step) the limit is absolute
    early = {k: Signal(v.times, v.values, v.sources) for k, v in busy.items()}
    w = screen_windows(early, find_windows(early, "yaw", after_s=60.0))
    assert "DESIRED_ELEVATOR moved" in w[0].rejected
