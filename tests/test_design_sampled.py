"""The sampled loop's delay model (vehicle.design.sampled): Padé delays, the loop delays of the
lockstep community, the pitch app's desired-rate filter in the tuner's polynomials. The steps
flown by the apps themselves (the tuner's check) are tests/test_launch_flights.py."""

from __future__ import annotations

import numpy as np
import pytest

from vehicle.design import objective as dt
from vehicle.design import polys as tm
from vehicle.design.sampled import loop_delays, pade
from vehicle.model.files import load_vehicle

VEH = load_vehicle("caribou_extended")
A = VEH.linear_sets["A"]


def test_pade_unit_gain_and_phase_of_the_delay():
    num, den = pade(0.15)
    w = np.array([0.1, 1.0, 3.0])
    h = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    np.testing.assert_allclose(np.abs(h), 1.0, rtol=1e-12)          # all-pass
    # phase −2 atan(wτ/2) ≈ −wτ to within (wτ)³/12
    np.testing.assert_allclose(np.angle(h), -w * 0.15, atol=(3.0 * 0.15) ** 3 / 12 + 1e-12)
    n0, d0 = pade(0.0)
    assert n0.tolist() == [1.0] and d0.tolist() == [1.0]
    with pytest.raises(ValueError, match="delay"):
        pade(-0.1)


def test_loop_delays_of_the_lockstep_community():
    assert loop_delays(0.1, 0.2) == pytest.approx((0.15, 0.15))    # 1.5 T; (P + T)/2
    assert loop_delays(0.1, 0.1) == pytest.approx((0.15, 0.1))
    with pytest.raises(ValueError, match="depth tick"):
        loop_delays(0.1, 0.05)


def test_the_navigation_latency_joins_the_inner_loops_delay():
    from vehicle.design.goals import TuneGoals

    # the field twin's 0.2 s posting delay as its fits find it (0.3 s with the 10 Hz sampling)
    inner, depth = dt.goal_delays(TuneGoals(nav_latency_s=0.3))
    assert (inner, depth) == (pytest.approx(0.15 + 0.3), pytest.approx(0.15))
    assert dt.goal_delays(TuneGoals(nav_latency_s=0.3, model_delay=False)) == (0.0, 0.0)
    with pytest.raises(ValueError, match="nav_latency_s must be in"):
        TuneGoals(nav_latency_s=-0.1)


def test_rate_filter_factor_matches_the_filtered_difference_of_white_noise():
    from vehicle.control import lowpass_step
    from vehicle.design.goals import rate_filter_factor

    rng = np.random.default_rng(11)
    n = rng.standard_normal(200_001)
    x = np.diff(n)                                   # √2 RMS, lag-one covariance −1
    for tau in (0.3, 0.6, 2.0):
        y, out = 0.0, np.empty(x.size)
        for i, xi in enumerate(x):
            y = lowpass_step(y, xi, 0.2, tau)
            out[i] = y
        got = np.std(out[1000:]) / np.std(x)
        assert got == pytest.approx(rate_filter_factor(0.2, tau), rel=0.02)
    assert rate_filter_factor(0.2, 0.0) == 1.0
    with pytest.raises(ValueError, match="period"):
        rate_filter_factor(0.0, 0.6)


def test_depth_loop_with_the_rate_filter():
    """τ → 0 gives the unfiltered loop; a filter keeps a unit steady depth step."""
    g = VEH.gain_sets["A1"]
    pl = dt.plant_polys(A, VEH.linear_mass, VEH.actuator)
    base = dt.loop_polys("depth", pl, g, "error", "measurement")
    tiny = dt.loop_polys("depth", pl, g, "error", "measurement", rate_tau=1e-9)
    np.testing.assert_allclose(np.sort_complex(tm.closed_loop_roots(tiny))[-6:],
                               np.sort_complex(tm.closed_loop_roots(base))[-6:], rtol=1e-5)
    filt = dt.loop_polys("depth", pl, g, "error", "measurement", rate_tau=0.6)
    roots = tm.closed_loop_roots(filt)
    assert roots.size == tm.closed_loop_roots(base).size + 1 and np.all(roots.real < 0)
    ch, _ = tm.strip_origin(filt.char)
    r, _ = tm.strip_origin(filt.r_num)
    assert np.polyval(r, 0.0) / np.polyval(ch, 0.0) == pytest.approx(1.0, rel=1e-9)
