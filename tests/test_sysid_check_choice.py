"""``auv sysid`` decides from the data whether the rudder stepper's position check is modelled
(§11.1; :mod:`vehicle.sysid.check_choice`).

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
from vehicle.sysid.check_choice import describes_check, identify_choosing_check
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
        calls.append(args[3].position_check)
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
    ident, phrase = identify_choosing_check(ident_fn, _mission(True), FIELD, START,
                                            Options(plane="yaw", check_phase_s=0.0))
    assert calls == [False, True]  # without first, then with it
    assert phrase is not None and phrase.startswith("position check: modelled")
    assert ident.options.position_check and ident.defaults[0] == phrase
    assert ident.verdict.ok, ident.verdict.problems
    # the swings explained: the rate error at the noise, the truth's roots recovered
    assert ident.result.rms_after < 0.25  # deg/s; the noise is 0.1 deg/s on the rate
    assert _worst_root_error(plane_tf(ident.fitted_set, FIELD.linear_mass, "yaw")) < 0.15


def test_a_trusted_fit_at_the_noise_is_not_fitted_again():
    ident_fn, calls = _counting()
    ident, phrase = identify_choosing_check(ident_fn, _mission(False), FIELD, START,
                                            Options(plane="yaw"))
    assert calls == [False] and phrase is None
    assert ident.verdict.ok and not ident.options.position_check
    assert _worst_root_error(plane_tf(ident.fitted_set, FIELD.linear_mass, "yaw")) < 0.15


def _fake(rms: dict, ok: dict):
    """An identify standing in for the real one: the RMS and verdict per check setting."""
    calls = []

    def ident(logs, vehicle, initial, options, progress=None):
        c = options.position_check
        calls.append(c)
        return SimpleNamespace(options=options, defaults=[], data=[],
                               result=SimpleNamespace(rms_after=rms[c]),
                               verdict=SimpleNamespace(ok=ok[c]))

    return ident, calls


@pytest.mark.parametrize(("rms", "ok", "kept"), [
    ({False: 1.0, True: 0.3}, {False: False, True: True}, True),    # refused, then explained
    ({False: 1.0, True: 0.8}, {False: False, True: True}, False),   # hardly better: not kept
    ({False: 1.0, True: 0.3}, {False: True, True: False}, False),   # trusted beats refused
])
def test_the_rule_keeps_the_check_only_when_it_clearly_explains_more(monkeypatch, rms, ok, kept):
    import vehicle.sysid.check_choice as cc

    monkeypatch.setattr(cc, "noise_levels", lambda data: (0.1, None))
    ident_fn, calls = _fake(rms, ok)
    got, phrase = identify_choosing_check(ident_fn, [], FIELD, START, Options(plane="yaw"))
    assert calls == [False, True]
    assert got.options.position_check is kept
    assert phrase.startswith("position check: modelled" if kept else
                             "position check: not modelled")
    assert got.defaults == [phrase]


def test_only_an_undecided_yaw_fit_on_a_vehicle_with_a_check_is_fitted_twice(monkeypatch):
    import vehicle.sysid.check_choice as cc

    monkeypatch.setattr(cc, "noise_levels", lambda data: (0.1, None))
    refused = ({False: 1.0, True: 0.3}, {False: False, True: True})
    for opts, veh in ((Options(plane="pitch"), FIELD),
                      (Options(plane="yaw", position_check=True), FIELD),
                      (Options(plane="yaw"), SimpleNamespace(actuator=SimpleNamespace()))):
        ident_fn, calls = _fake(*refused)
        _, phrase = identify_choosing_check(ident_fn, [], veh, START, opts)
        assert len(calls) == 1 and phrase is None
    # a trusted first fit that leaves 1.6× the noise is tried again
    ident_fn, calls = _fake({False: 0.16, True: 0.1}, {False: True, True: True})
    got, _ = identify_choosing_check(ident_fn, [], FIELD, START, Options(plane="yaw"))
    assert calls == [False, True] and got.options.position_check
