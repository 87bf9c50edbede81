"""Closed-loop figures of vehicle.design.performance on synthetic arrays (issue 7 item 3)."""

import math

import numpy as np
import pytest

from vehicle.design import performance as vm


def test_half_band_rms_and_rms_about_mean():
    x = np.array([1.0, -3.0, 2.0, 0.0])
    assert vm.half_band(x) == pytest.approx(2.5)           # (2 − (−3))/2
    assert vm.rms(x) == pytest.approx(math.sqrt(14.0 / 4.0))
    assert vm.rms_about_mean(x) == pytest.approx(np.std(x))
    # a constant offset widens neither the band nor the RMS about the mean, but the RMS
    rng = np.random.default_rng(3)
    y = rng.normal(0.0, 0.2, 500)
    assert vm.half_band(y + 8.0) == pytest.approx(vm.half_band(y), abs=1e-12)
    assert vm.rms_about_mean(y + 8.0) == pytest.approx(vm.rms_about_mean(y), abs=1e-12)
    assert vm.rms(y + 8.0) > 7.9


def test_sine_band_and_rms():
    t = np.linspace(0.0, 100.0, 10001)
    x = 0.5 * np.sin(2 * np.pi * t / 10.0)
    assert vm.half_band(x) == pytest.approx(0.5, abs=1e-6)
    assert vm.rms(x) == pytest.approx(0.5 / math.sqrt(2.0), rel=1e-3)


@pytest.mark.parametrize("bad", [[], [1.0, np.nan], [np.inf]])
def test_empty_or_nonfinite_rejected(bad):
    with pytest.raises(ValueError, match="no samples|non-finite"):
        vm.half_band(bad)


def test_angle_error_wraps():
    np.testing.assert_allclose(vm.angle_error_deg([359.0, 1.0, 280.0, 100.0],
                                                  [1.0, 359.0, 300.0, 280.0]),
                               [-2.0, 2.0, -20.0, -180.0], atol=1e-12)
    # MOOS angle180's range, [-180, 180): half a turn either way is -180
    assert float(vm.angle_error_deg(190.0, 10.0)) == -180.0
    assert float(vm.angle_error_deg(-170.0, 10.0)) == -180.0
    assert float(vm.angle_error_deg(10.0, 189.0)) == pytest.approx(-179.0)


def test_window_half_open():
    t = np.arange(10.0)
    tt, xx = vm.window(t, 2 * t, 3.0, 6.0)
    np.testing.assert_allclose(tt, [3.0, 4.0, 5.0])
    np.testing.assert_allclose(xx, [6.0, 8.0, 10.0])
    with pytest.raises(ValueError, match="differ in shape"):
        vm.window(t, t[:-1], 0.0)


def test_straight_run_figures_leave_out_the_settling():
    t = np.arange(0.0, 300.0, 0.1)
    # heading: a trim transient decaying from −8°, then ±0.3° of ripple about a 0.5° offset
    herr = 0.5 + 0.3 * np.sin(t) - 8.0 * np.exp(-t / 20.0)
    pitch = -1.8 + 0.2 * np.cos(0.5 * t)
    derr = 0.05 * np.sin(0.1 * t)
    f = vm.straight_run_figures((t, herr), (t, pitch), (t, derr), 150.0, 300.0)
    assert f.heading_band_deg == pytest.approx(0.3, abs=2e-3)
    assert f.heading_rms_deg == pytest.approx(math.sqrt(0.5 ** 2 + 0.3 ** 2 / 2), rel=0.01)
    assert f.pitch_band_deg == pytest.approx(0.2, abs=1e-3)
    assert f.pitch_rms_deg == pytest.approx(0.2 / math.sqrt(2.0), rel=0.01)
    assert f.depth_band_m == pytest.approx(0.05, abs=1e-4)
    assert f.depth_rms_m == pytest.approx(0.05 / math.sqrt(2.0), rel=0.02)
    # from the start the transient dominates the band
    g = vm.straight_run_figures((t, herr), (t, pitch), (t, derr), 0.0)
    assert g.heading_band_deg > 4.0
    assert set(f.as_dict()) == {"heading_band_deg", "heading_rms_deg", "pitch_band_deg",
                                "pitch_rms_deg", "depth_band_m", "depth_rms_m"}
    with pytest.raises(ValueError, match="no depth samples"):
        vm.straight_run_figures((t, herr), (t, pitch), (t[:10], derr[:10]), 150.0)


def _second_order(t, t_step, zeta, wn):
    """Unit step response of a standard second-order system (0 before the step)."""
    s = np.clip(t - t_step, 0.0, None)
    wd = wn * math.sqrt(1 - zeta ** 2)
    phi = math.acos(zeta)
    y = 1 - np.exp(-zeta * wn * s) * np.sin(wd * s + phi) / math.sqrt(1 - zeta ** 2)
    return np.where(t >= t_step, y, 0.0)


def test_step_overshoot_and_settling_match_second_order_theory():
    zeta, wn = 0.5, 0.5
    t = np.arange(0.0, 200.0, 0.01)
    y = 20.0 * _second_order(t, 100.0, zeta, wn)       # 0 → 20 (deg) at t = 100 s
    f = vm.step_figures(t, y - 20.0, +1.0, 100.0, 200.0, band=2.0)
    # peak overshoot exp(−ζπ/√(1−ζ²)) = 16.3 %
    assert f.overshoot == pytest.approx(20.0 * math.exp(-zeta * math.pi / math.sqrt(0.75)),
                                        rel=1e-4)
    # last exit of the ±2° (10 %) band: the envelope e^{-ζωn t}/√(1−ζ²) bounds it
    env = -math.log(0.1 * math.sqrt(0.75)) / (zeta * wn)
    assert f.settled and 0.5 * env < f.settling_s <= env
    assert abs(y[-1] - 20.0) < 1e-6 and abs(f.final_error) < 1e-3
    # the same step downwards (20 → 0) by the direction
    g = vm.step_figures(t, (20.0 - y) - 0.0, -1.0, 100.0, 200.0, band=2.0)
    assert g.overshoot == pytest.approx(f.overshoot, rel=1e-9)
    assert g.settling_s == pytest.approx(f.settling_s, abs=1e-9)


def test_step_without_overshoot_and_exact_settling_time():
    t = np.arange(0.0, 60.0, 0.5)
    err = np.where(t < 10.0, -1.0, -1.0 * np.exp(-(t - 10.0) / 5.0))   # from below, no overshoot
    f = vm.step_figures(t, err, +1.0, 10.0, 60.0, band=0.1)
    assert f.overshoot == 0.0
    # first sample after the last |e| > 0.1: e(t) = 0.1 at t = 10 + 5 ln 10 = 21.51 s → 22.0 s
    assert f.settling_s == pytest.approx(12.0)
    assert f.settled


def test_unsettled_step_is_censored_at_the_leg_length():
    t = np.arange(0.0, 120.0, 0.1)
    err = np.full_like(t, -8.4)          # A1's steady heading error with the −6° offset
    f = vm.step_figures(t, err, +1.0, 0.0, 120.0, band=2.0)
    assert not f.settled
    assert f.settling_s == pytest.approx(120.0)
    assert f.overshoot == 0.0
    # past the goal in the direction of the step: the offset counts as overshoot
    g = vm.step_figures(t, err, -1.0, 0.0, 120.0, band=2.0)
    assert g.overshoot == pytest.approx(8.4)


def test_step_inside_the_band_from_the_start():
    t = np.arange(5.0, 20.0, 1.0)
    f = vm.step_figures(t, np.zeros_like(t), 1.0, 4.0, 20.0, band=1.0)
    assert f.settled and f.settling_s == pytest.approx(1.0)    # first sample at 5 s


@pytest.mark.parametrize("kw, match", [
    (dict(direction=0.0), "direction"),
    (dict(band=0.0), "band"),
    (dict(t_end=1.0), "after"),
    (dict(t_step=500.0, t_end=600.0), "no samples"),
])
def test_step_figures_bad_arguments(kw, match):
    args = dict(direction=1.0, t_step=2.0, t_end=10.0, band=1.0) | kw
    t = np.arange(0.0, 12.0)
    with pytest.raises(ValueError, match=match):
        vm.step_figures(t, np.zeros_like(t), **args)


def test_worst_step_and_improvement():
    a = vm.StepFigures(3.0, 16.0, True, 2.0, 0.1)
    b = vm.StepFigures(2.0, 120.0, False, 2.0, -0.4)
    w = vm.worst_step([a, b])
    assert (w.overshoot, w.settling_s, w.settled, w.final_error) == (3.0, 120.0, False, -0.4)
    assert vm.worst_step([a]).settling_s == 16.0
    with pytest.raises(ValueError, match="no steps"):
        vm.worst_step([])
    assert vm.improvement(9.3, 3.1) == pytest.approx(3.0)
    assert vm.improvement(0.0, 0.0) == 1.0
    assert math.isinf(vm.improvement(1.0, 0.0))
    with pytest.raises(ValueError, match=">= 0"):
        vm.improvement(-1.0, 1.0)


def test_noise_floor_band_closed_form_and_scaling():
    # n = 2: half band = |z1 − z2|/2, mean σ/√π, sd σ √(1/2 − 1/π)
    f = vm.noise_floor_band(1.0, 2, trials=40000, seed=5)
    assert f.mean == pytest.approx(1.0 / math.sqrt(math.pi), rel=0.01)
    assert f.sd == pytest.approx(math.sqrt(0.5 - 1.0 / math.pi), rel=0.02)
    a = vm.noise_floor_band(0.1, 1500, trials=500, seed=1)
    b = vm.noise_floor_band(0.01, 1500, trials=500, seed=1)
    assert a.mean == pytest.approx(10.0 * b.mean, rel=1e-12)          # linear in σ
    assert 3.0 < a.mean / 0.1 < 3.5                                   # ≈ E[max of 1500] ≈ 3.2σ
    assert a.tolerance() == pytest.approx(2.0 * a.sd)
    assert vm.noise_floor_band(0.0, 10).mean == 0.0
    with pytest.raises(ValueError, match="sigma"):
        vm.noise_floor_band(-1.0, 10)


def test_verdict_yes_tie_no():
    f = vm.NoiseFloor(sigma=0.1, n=1500, mean=0.335, sd=0.024)
    assert vm.verdict(0.394, 0.39, f) == "yes"
    assert vm.verdict(0.394, 0.398, f) == "tie"                        # +0.004 < 0.048
    assert vm.verdict(0.394, 0.45, f) == "no"                          # beyond 2 sd
    assert vm.verdict(0.60, 0.61, f) == "no"                           # above 1.5 × floor
    assert vm.verdict(0.394, 0.398) == "no"                            # no floor: strict
    assert set(vm.VERDICTS) == {"yes", "tie", "no"}
