"""Fast loop figures of the tuner (vehicle.design.polys) against vehicle.design.analysis, closed
forms and invariants; goals and requirement functions (vehicle.design.goals)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vehicle.design import analysis as design
from vehicle.design import objective as dt
from vehicle.design import polys as tm
from vehicle.design import responses, trim
from vehicle.design.goals import (
    TuneGoals,
    deflection_noise,
    depth_saturation,
    integral_limits,
)
from vehicle.model.files import load_vehicle
from vehicle.model.params import GainSet, PIDGains

VEH = load_vehicle("caribou_extended")
MASS, ACT = VEH.linear_mass, VEH.actuator


def _plants(name):
    return dt.plant_polys(VEH.linear_sets[name], MASS, ACT)


@pytest.mark.parametrize("set_name", ["A", "C2_0"])
@pytest.mark.parametrize("gains_name", ["A1", "B"])
@pytest.mark.parametrize("path", ["error", "measurement"])
def test_loops_match_vehicle_design(set_name, gains_name, path):
    lin, g = VEH.linear_sets[set_name], VEH.gain_sets[gains_name]
    ref = design.analyse_loops(lin, MASS, g, ACT, path)
    pl = _plants(set_name)
    for name in ("heading", "pitch", "depth"):
        lp = dt.loop_polys(name, pl, g, pitch_path=path, ref_path=path)
        got = np.sort_complex(tm.closed_loop_roots(lp))
        want = ref[name].poles
        want = np.sort_complex(want[np.abs(want) > 1e-9])  # structural origin root dropped
        assert got.size == want.size
        np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-9)
        gm, pm = tm.grid_margins(lp.l_num, lp.l_den)
        np.testing.assert_allclose(gm, ref[name].gain_margin, rtol=0.01)
        np.testing.assert_allclose(pm, ref[name].phase_margin, atol=1.0)
        # the reference path shares the loop's denominator: T = R/(1+L)
        T = ref[name].loop.closed_loop()
        t, y = responses.step_response(*_stripped(lp), 100.0, 512)
        t2, y2 = responses.step_response_expm(T.num, T.den, 100.0, 512)
        np.testing.assert_allclose(y, y2, atol=1e-9)


def _stripped(lp):
    char, k = tm.strip_origin(lp.char)
    r, kr = tm.strip_origin(lp.r_num)
    return np.polymul(r, np.r_[1.0, np.zeros(kr - k)]), char


def test_depth_poles_follow_pitch_path_not_reference_path():
    pl, g = _plants("A")["pitch"], VEH.gain_sets["A1"]
    p, d = g.pitch, g.depth
    a = tm.depth_loop(pl, (p.kp, p.kd), d.kp, d.ki, 0.0, "error", "measurement")
    b = tm.depth_loop(pl, (p.kp, p.kd), d.kp, d.ki, 0.0, "error", "error")
    c = tm.depth_loop(pl, (p.kp, p.kd), d.kp, d.ki, 0.0, "measurement", "measurement")
    np.testing.assert_allclose(a.char, b.char, rtol=1e-12)
    assert np.max(np.abs(np.sort_complex(tm.closed_loop_roots(a))
                         - np.sort_complex(tm.closed_loop_roots(c)))) > 0.05
    assert not np.allclose(a.r_num[-3:], b.r_num[-3:])


def test_step_response_closed_forms():
    t, y = responses.step_response([2.0], [1.0, 2.0], 5.0, 101)   # 2/(s+2): 1 − e^{−2t}
    np.testing.assert_allclose(y, 1.0 - np.exp(-2.0 * t), atol=1e-12)
    for zeta in (0.2, 0.5, 0.8):
        wn = 1.7
        lp = tm.LoopPolys(np.array([wn * wn]), np.array([1.0, 2 * zeta * wn, 0.0]),
                          np.array([wn * wn]), np.array([1.0]))
        f = responses.loop_step_figures(lp, t_end=60.0, n=20001)
        want = math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
        np.testing.assert_allclose(f.overshoot, want, rtol=1e-5)


def test_step_response_partial_fractions_equal_expm():
    rng = np.random.default_rng(7)
    for _ in range(30):
        poles = -rng.uniform(0.05, 8.0, 3)
        pair = complex(-rng.uniform(0.05, 2.0), rng.uniform(0.1, 5.0))
        den = np.real(np.poly(np.r_[poles, pair, pair.conjugate()]))
        num = rng.normal(size=3)
        _, y1 = responses.step_response(num, den, 50.0, 400)
        _, y2 = responses.step_response_expm(num, den, 50.0, 400)
        np.testing.assert_allclose(y1, y2, atol=1e-9 * max(1.0, np.max(np.abs(y2))))
    # repeated poles: the fallback gives the exact t e^{-t} response of 1/(s+1)^2
    t, y = responses.step_response([1.0], [1.0, 2.0, 1.0], 10.0, 201)
    np.testing.assert_allclose(y, 1.0 - np.exp(-t) * (1.0 + t), atol=1e-10)


def test_compiled_modal_sum_is_numpys_to_the_bit():
    """The compiled partial-fraction sum gives, bit for bit, what numpy's
    ``(expm1(outer(t, p)) * q).sum(axis=1)`` gives (the tuner's searches stay the same):
    real and complex root sets, stable and not, up to 30 poles (both of numpy's sums)."""
    rng = np.random.default_rng(11)
    kinds = set()
    for _ in range(400):
        m = int(rng.integers(1, 16))
        nreal = int(rng.integers(0, m + 1))
        re = -np.abs(rng.normal(size=m)) * 10.0 ** rng.uniform(-2, 1, size=m)
        if rng.random() < 0.2:
            re[0] = 0.01 * abs(re[0])   # an unstable pole
        c = re[nreal:] + 1j * rng.normal(size=m - nreal)
        p = np.roots(np.real(np.poly(np.r_[re[:nreal], c, np.conj(c)])))
        q = rng.normal(size=p.size) + (1j * rng.normal(size=p.size) if np.iscomplexobj(p)
                                       else 0.0)
        t = np.linspace(0.0, float(rng.uniform(10.0, 800.0)), 512)
        with np.errstate(all="ignore"):
            want = (np.expm1(np.outer(t, p)) * q).sum(axis=1)
        yr, yi = np.empty(t.size), np.empty(t.size)
        responses._modal_sum(t, p.real.copy(), p.imag.copy(), q.real.copy(),
                             np.imag(q).copy(), not np.iscomplexobj(p), yr, yi)
        np.testing.assert_array_equal(yr, want.real)
        np.testing.assert_array_equal(yi, np.imag(want))
        kinds.add((np.iscomplexobj(p), p.size >= 8))
    assert kinds == {(False, False), (False, True), (True, False), (True, True)}


def test_compiled_frequency_response_is_numpys_to_the_bit():
    """``frequency_response`` gives, bit for bit, numpy's ``polyval(num, s)/polyval(den, s)``
    (the margins and residues the tuner searches with stay the same): on the margins' grid
    and on real and complex root sets, numerators and denominators over eight decades."""
    rng = np.random.default_rng(5)
    for _ in range(300):
        n = int(rng.integers(1, 16))
        d = n + int(rng.integers(0, 4))
        num = rng.normal(size=n) * 10.0 ** rng.uniform(-4, 4, size=n)
        den = rng.normal(size=d) * 10.0 ** rng.uniform(-4, 4, size=d)
        for s in (1j * tm.W_GRID, np.roots(den[:6]), rng.normal(size=7)):
            with np.errstate(all="ignore"):
                want = np.polyval(num, s) / np.polyval(den, s)
                got = tm.frequency_response(num, den, s)
            assert got.dtype == want.dtype
            np.testing.assert_array_equal(got, want)
    with np.errstate(all="ignore"):   # a zero divisor: numpy's inf/nan, not an exception
        np.testing.assert_array_equal(tm.frequency_response([1.0], [0.0], np.array([2j])),
                                      np.polyval([1.0], [2j]) / np.polyval([0.0], [2j]))


def test_loop_roots_found_once_are_the_step_responses():
    """A loop's roots found once (``char_roots``) give the same step response as roots found
    again from its characteristic polynomial."""
    num = np.array([0.3, 0.2, 0.01])
    lp = tm.LoopPolys(num, np.array([1.0, 2.1, 1.3, 0.2, 0.0]), num, num)
    r, char = responses.cancel_origin(lp.r_num, lp.char, "reference")
    t1, y1 = responses.step_response(r, char, 200.0, 512)
    t2, y2 = responses.step_response(r, char, 200.0, 512, lp.char_roots)
    np.testing.assert_array_equal(y1, y2)
    np.testing.assert_array_equal(t1, t2)
    np.testing.assert_array_equal(tm.closed_loop_roots(lp), np.roots(char).astype(complex))
    assert lp.char_roots is lp.char_roots   # found once


def test_strip_origin_and_settling_time():
    p, k = tm.strip_origin([1.0, 3.0, 0.0, 0.0])
    assert k == 2
    np.testing.assert_allclose(p, [1.0, 3.0])
    assert tm.strip_origin([1.0, 2.0, 1e-3])[1] == 0
    t = np.linspace(0.0, 10.0, 11)
    y = np.array([0, 0.5, 0.9, 1.1, 1.03, 0.99, 1.0, 1.0, 1.0, 1.0, 1.0])
    assert responses.settling_time(t, y, 1.0, 0.02) == 5.0
    assert responses.settling_time(t, y, 1.0, 0.05) == 4.0
    assert responses.settling_time(t, np.r_[y[:-1], 1.5], 1.0, 0.02) == math.inf
    assert responses.settling_time(t, np.ones(11), 1.0, 0.02) == 0.0


def test_trim_integrated_error_is_d_over_ki():
    # The merit's premise: for a constant input disturbance d, the integral term must reach d,
    # so ∫e dt = d/Ki (heading) and d/(Kp_θ Ki_d) (depth).
    pl = _plants("A")
    h = tm.inner_loop(pl["yaw"], 0.65, 1.5, 0.02, "measurement")
    t, y = responses.step_response(*_dist(h), 3000.0, 60001)
    np.testing.assert_allclose(abs(np.trapezoid(y, t)), 1.0 / 0.02, rtol=2e-3)
    d = tm.depth_loop(pl["pitch"], (0.8, 1.9), 0.13, 0.004)
    t, y = responses.step_response(*_dist(d), 4000.0, 80001)
    np.testing.assert_allclose(abs(np.trapezoid(y, t)), 1.0 / (0.8 * 0.004), rtol=5e-3)
    f = responses.trim_figures(h, math.radians(6.0), math.radians(2.0), t_end=600.0)
    assert f.final == pytest.approx(0.0, abs=1e-12)
    assert 0.0 < f.trim_time < 600.0 and f.peak > 1.0


def _dist(lp):
    char, k = tm.strip_origin(lp.char)
    num, kn = tm.strip_origin(lp.d_num)
    return np.polymul(num, np.r_[1.0, np.zeros(kn - k)]), char


def test_pole_figures():
    roots = np.array([-1.0 + 1.0j, -1.0 - 1.0j, -0.3 + 0.1j, -0.3 - 0.1j, -0.05, -5 + 9j,
                      -5 - 9j])
    f = tm.pole_figures(roots, slow_band=1.0)
    assert f.sigma == pytest.approx(0.05)
    assert f.zeta_slow == pytest.approx(0.3 / math.hypot(0.3, 0.1))  # |−1 ± i| = 1.41 > 1
    assert f.zeta_all == pytest.approx(5 / math.hypot(5, 9))
    assert tm.pole_figures(np.array([0.1, -2.0]), 1.0).sigma == pytest.approx(-0.1)


def test_integral_needs_and_steady_errors():
    # A1 (T10.1): heading limit 0.01 rad cannot hold an 8° bias: (8° − 0.573°)/0.65 = 11.4°;
    # 6° (the §9.2 offset): 8.35°, the "~9° off" of the field.
    a1 = VEH.gain_sets["A1"].heading
    for bias, want in ((8.0, 11.426), (6.0, 8.349)):
        e = trim.steady_error(trim.heading_integral_need(math.radians(bias)), a1.ki_limit, a1.kp,
                            a1.ki)
        np.testing.assert_allclose(math.degrees(e), want, atol=2e-3)
    need = trim.depth_integral_need(0.8, math.radians(0.9), 0.0)
    np.testing.assert_allclose(need, math.radians(0.9) / 0.8, rtol=1e-12)
    # A1 depth limit 0.004 rad: (0.0196 − 0.004)/0.13 = 0.12 m (brief: ~0.11 m); B's 0.05: 0
    np.testing.assert_allclose(trim.steady_error(need, 0.004, 0.13, 0.001), 0.1201, atol=1e-3)
    assert trim.steady_error(need, 0.05, 0.12, 0.004) == 0.0
    assert trim.steady_error(need, 0.05, 0.12, 0.0) == pytest.approx(need / 0.12)  # no integral
    with pytest.raises(ValueError, match="pitch Kp must be positive"):
        trim.depth_integral_need(0.0, 0.01, 0.0)


def test_integral_limits_scale_with_speed():
    g = TuneGoals()
    h, d = integral_limits(g, 0.8, [1.5, 2.0])
    np.testing.assert_allclose(h, 1.25 * math.radians(8.0), rtol=1e-12)
    np.testing.assert_allclose(d, 1.25 * math.radians(0.9) / 0.8, rtol=1e-12)
    _, d1 = integral_limits(g, 0.8, [1.0, 1.5])
    np.testing.assert_allclose(d1 / d, (1.5 / 1.0) ** 2, rtol=1e-12)  # trim forces ∝ U²


def test_deflection_noise_and_saturation():
    g = TuneGoals()
    a1 = VEH.gain_sets["A1"]
    a, r, n = math.radians(0.1), math.radians(0.1), 0.01
    want = math.degrees(math.sqrt((0.8 * a) ** 2 + (1.9 * r) ** 2 + (0.8 * 0.13 * n) ** 2
                                  + (1.9 * 0.13 * math.sqrt(2) * n / 0.2) ** 2))
    np.testing.assert_allclose(deflection_noise("depth", a1, g), want, rtol=1e-12)
    np.testing.assert_allclose(deflection_noise("heading", a1, g),
                               math.degrees(math.hypot(0.65 * a, 1.5 * r)), rtol=1e-12)
    with pytest.raises(ValueError, match="expected heading or depth"):
        deflection_noise("pitch", a1, g)
    sat = depth_saturation(a1, g)
    np.testing.assert_allclose(sat, (0.13 + math.radians(0.9) / 0.8) / math.radians(15.0),
                               rtol=1e-12)
    big = GainSet(a1.heading, a1.pitch, PIDGains(0.3, 0.0, 0.001, 0.05))
    assert depth_saturation(big, g) > 1.0 > sat


@pytest.mark.parametrize("kw, msg", [
    ({"zeta_slow": 1.2}, "zeta_slow"),
    ({"gain_margin": 0.5}, "gain_margin"),
    ({"overshoot": {"pitch": 0.1}}, "overshoot"),
    ({"rudder_bias_deg": 13.0}, "15° rudder limit"),
    ({"pitch_path": "integral"}, "pitch_path"),
    ({"objective": {"heading": "sigma", "pitch": "integral", "depth": "sigma"}}, "objective"),
    ({"noise_depth": -0.1}, "noise levels"),
])
def test_goals_rejected(kw, msg):
    with pytest.raises(ValueError, match=msg):
        TuneGoals(**kw)
