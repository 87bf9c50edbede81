"""``auv sysid`` decides from the data whether the rudder stepper's position check (§11.1) and
the navigation latency (§12) are modelled (:mod:`vehicle.sysid.choices`).

Synthetic rudder step missions (:func:`vehicle.sysid.synth.simulate_mission`, truth T9.3's
C1_3, the missions' gains A1 and noise, the field's −6° zero) flown with and without the
stepper's −10° swing every 10 s; the fit starts from set A and is told nothing.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from vehicle.linear.plane import plane_tf
from vehicle.model.files import load_vehicle
from vehicle.sysid.choices import describes_check, identify_choosing_timings
from vehicle.sysid.identify import identify
from vehicle.sysid.options import Options
from vehicle.sysid.synth import RUDDER_STEPS, simulate_mission

FIELD = load_vehicle("caribou_field")  # its file describes the check: −10° every 10 s, 1 s
TRUTH = FIELD.linear_sets["C1_3"]      # T9.3, day 2 at 1.3 m/s
START = load_vehicle("caribou_extended").linear_sets["A"]


def _mission(check: bool, seed: int = 3):
    return [("steps.alog", simulate_mission(
        FIELD, TRUTH, RUDDER_STEPS, rng=np.random.default_rng(seed), gains="A1",
        angle_noise_deg=0.1, depth_m=8.0, position_check=check))]


def _counting():
    calls = []

    def ident(*args, **kw):
        calls.append((args[3].position_check, args[3].latency_s))
        return identify(*args, **kw)

    return ident, calls


def _worst_root_error(tf) -> float:
    true = plane_tf(TRUTH, FIELD.linear_mass, "yaw")
    worst = 0.0
    for t, g in ((true.poles(), tf.poles()), (true.zeros(), tf.zeros())):
        t, g = t[np.abs(t) > 1e-9], g[np.abs(g) > 1e-9]
        worst = max(worst, max(np.min(np.abs(g - z)) / abs(z) for z in t))
    return worst


def test_the_vehicle_files_describe_the_check():
    assert describes_check(FIELD)
    assert describes_check(load_vehicle("caribou_extended"))  # described, flown off
    no = SimpleNamespace(actuator=SimpleNamespace(position_check=SimpleNamespace(
        swing_deg=0.0, period=10.0)))
    assert not describes_check(no)
    assert not describes_check(SimpleNamespace(actuator=SimpleNamespace()))


def test_a_log_with_the_swings_is_fitted_with_the_check():
    ident_fn, calls = _counting()
    # the synthetic stepper's clock starts at 0: its checks at 10, 20, ... s (the phase scan
    # that finds it is tests/test_sysid_scan.py's)
    ident, phrases = identify_choosing_timings(ident_fn, _mission(True), FIELD, START,
                                               Options(plane="yaw", check_phase_s=0.0))
    # without first (refused or well above the noise), then with it; explained, so the
    # latency is not tried
    assert calls == [(False, 0.0), (True, 0.0)]
    assert len(phrases) == 1 and phrases[0].startswith("position check: modelled")
    assert ident.options.position_check and ident.defaults[0] == phrases[0]
    assert ident.verdict.ok, ident.verdict.problems
    # the swings explained: the rate error near the noise, the truth's roots recovered
    assert ident.result.rms_after < 0.25  # deg/s; the noise is 0.1 deg/s on the rate
    assert _worst_root_error(plane_tf(ident.fitted_set, FIELD.linear_mass, "yaw")) < 0.15


def test_a_trusted_fit_at_the_noise_is_not_fitted_again():
    ident_fn, calls = _counting()
    ident, phrases = identify_choosing_timings(ident_fn, _mission(False), FIELD, START,
                                               Options(plane="yaw"))
    assert calls == [(False, 0.0)] and phrases == []
    assert ident.verdict.ok and not ident.options.position_check
    assert _worst_root_error(plane_tf(ident.fitted_set, FIELD.linear_mass, "yaw")) < 0.15


def _fake(table: dict):
    """An identify standing in for the real one: ``(rms, trusted)`` per (check, latency)."""
    calls = []

    def ident(logs, vehicle, initial, options, progress=None):
        key = (options.position_check, options.latency_s)
        calls.append(key)
        rms, ok = table[key]
        return SimpleNamespace(options=options, defaults=["given"], data=[],
                               result=SimpleNamespace(rms_after=rms),
                               settings=SimpleNamespace(rate_sigma=0.1),  # deg/s
                               verdict=SimpleNamespace(ok=ok))

    return ident, calls


@pytest.mark.parametrize(("second", "first_ok", "kept"), [
    ((0.3, True), False, True),    # refused, then explained
    ((0.8, False), False, False),  # hardly better, still refused: not kept
    ((0.9, True), False, True),    # trusted where the first was refused, and less left
    ((0.3, False), True, False),   # a trusted fit beats a refused one
])
def test_the_rule_keeps_a_refit_only_when_it_explains_more(second, first_ok, kept):
    ident_fn, calls = _fake({(False, 0.0): (1.0, first_ok), (True, 0.0): second})
    got, phrases = identify_choosing_timings(ident_fn, [], FIELD, START, Options(plane="yaw"),
                                             latency=False, windows=False)
    assert calls == [(False, 0.0), (True, 0.0)]
    assert got.options.position_check is kept
    assert len(phrases) == 1
    assert phrases[0].startswith("position check: modelled" if kept else
                                 "position check: not modelled")
    assert got.defaults == [*phrases, "given"]


def test_the_latency_is_tried_after_the_check_on_what_the_check_left():
    table = {(False, 0.0): (1.0, False), (True, 0.0): (0.5, False), (True, None): (0.3, True)}
    ident_fn, calls = _fake(table)
    got, phrases = identify_choosing_timings(ident_fn, [], FIELD, START, Options(plane="yaw"))
    assert calls == [(False, 0.0), (True, 0.0), (True, None)]  # trusted: windows not tried
    assert got.options.position_check and got.options.latency_s is None
    assert [p.split(":")[0] for p in phrases] == ["position check", "navigation latency"]
    assert all(": modelled" in p for p in phrases)
    # the pitch plane has no check: its latency only
    table = {(False, 0.0): (0.34, False), (False, None): (0.30, True)}
    ident_fn, calls = _fake(table)
    got, phrases = identify_choosing_timings(ident_fn, [], FIELD, START, Options(plane="pitch"))
    assert calls == [(False, 0.0), (False, None)] and got.options.latency_s is None
    assert len(phrases) == 1 and phrases[0].startswith("navigation latency: modelled")


def test_only_what_no_option_fixed_is_fitted_again():
    refused = {(False, 0.0): (1.0, False), (True, 0.0): (0.3, True),
               (False, None): (0.9, False), (True, 0.2): (0.3, True)}
    for opts, veh, kw in ((Options(plane="pitch"), FIELD, {"latency": False}),
                          (Options(plane="yaw", position_check=True), FIELD, {"latency": False}),
                          (Options(plane="yaw"), FIELD, {"check": False, "latency": False}),
                          (Options(plane="yaw"), SimpleNamespace(actuator=SimpleNamespace()),
                           {"latency": False}),
                          (Options(plane="yaw", latency_s=None), FIELD, {"check": False})):
        kw = {"windows": False, **kw}
        ident_fn, calls = _fake(refused)
        _, phrases = identify_choosing_timings(ident_fn, [], veh, START, opts, **kw)
        assert len(calls) == 1 and phrases == [], (opts, kw)
    # a trusted first fit that leaves 1.6× the noise is tried again
    ident_fn, calls = _fake({(False, 0.0): (0.16, True), (True, 0.0): (0.1, True)})
    got, _ = identify_choosing_timings(ident_fn, [], FIELD, START, Options(plane="yaw"),
                                       latency=False)
    assert calls == [(False, 0.0), (True, 0.0)] and got.options.position_check


def _fake_windows(table: dict):
    """As :func:`_fake`, keyed by ``after_s`` (None: the recoveries too; 0: the steps)."""
    calls = []

    def ident(logs, vehicle, initial, options, progress=None):
        calls.append(options.after_s)
        rms, ok = table[options.after_s]
        return SimpleNamespace(options=options, defaults=["given"], data=[],
                               result=SimpleNamespace(rms_after=rms),
                               settings=SimpleNamespace(rate_sigma=0.1),  # deg/s
                               verdict=SimpleNamespace(ok=ok))

    return ident, calls


@pytest.mark.parametrize(("table", "opts", "want"), [
    ({None: (0.27, False), 0.0: (0.21, True)}, Options(plane="yaw"), [None, 0.0]),  # kept
    ({None: (0.27, False), 0.0: (0.21, False)}, Options(plane="yaw"), [None, 0.0]),  # tried
    ({None: (0.5, True), 0.0: (0.2, True)}, Options(plane="yaw"), [None]),  # trusted: no try
    ({None: (0.27, False)}, Options(plane="yaw", window_s=10.0), [None]),  # windows given
    ({20.0: (0.27, False)}, Options(plane="yaw", after_s=20.0), [20.0]),
])
def test_a_refused_fit_is_tried_on_the_steps_alone(table, opts, want):
    ident_fn, calls = _fake_windows(table)
    got, phrases = identify_choosing_timings(ident_fn, [], FIELD, START, opts, check=False,
                                             latency=False)
    assert calls == want
    if len(want) == 1:
        assert phrases == [] and got.options.after_s == want[0]
        return
    kept = table[0.0][1]
    assert got.options.after_s == (0.0 if kept else None)
    assert phrases[0].startswith("windows: fitted on the steps alone" if kept
                                 else "windows: tried the steps alone")
