"""Closed-loop analysis (vehicle.design.analysis) against the thesis's A1 figures (§8, issue 7)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vehicle.design import analysis as design
from vehicle.linear.tf import TransferFunction
from vehicle.model.files import load_vehicle

VEH = load_vehicle("caribou_extended")
SET_A = VEH.linear_sets["A"]
A1 = VEH.gain_sets["A1"]

# Issue 7 (from the thesis): closed-loop poles of model A with controller A1.
HEADING_A1 = [-7.66, -5.22 - 6.43j, -5.22 + 6.43j, -1.01 - 1.84j, -1.01 + 1.84j,
              -0.374 - 0.215j, -0.374 + 0.215j, -0.0015]
PITCH_A1 = [-11.39, -4.14 - 6.73j, -4.14 + 6.73j, -0.826 - 1.81j, -0.826 + 1.81j,
            -0.448 - 0.199j, -0.448 + 0.199j, 0.0]
DEPTH_A1 = [-11.37, -4.12 - 6.73j, -4.12 + 6.73j, -0.777 - 1.70j, -0.777 + 1.70j,
            -0.439 - 0.275j, -0.439 + 0.275j, -0.160, -0.0081, 0.0]


def _match_poles(got: np.ndarray, expected: list[complex]):
    """Each published pole has a computed pole within 1 % of |p| (or half a unit of the last
    printed digit for the 2-significant-figure −0.0015 and −0.0081); counts must agree."""
    got = list(got)
    assert len(got) == len(expected)
    for p in expected:
        j = int(np.argmin([abs(g - p) for g in got]))
        tol = max(0.01 * abs(p), 5e-5 if abs(p) < 0.01 else 0.0, 1e-12)
        assert abs(got[j] - p) <= tol, f"published pole {p}: nearest computed {got[j]}"
        got.pop(j)


@pytest.fixture(scope="module")
def a1():
    return design.analyse_loops(SET_A, VEH.linear_mass, A1, VEH.actuator)


def test_actuator_fits_match_section_7():
    r = design.actuator_tf(VEH.actuator.rudder)
    e = design.actuator_tf(VEH.actuator.elevator)
    # §7 rudder poles −3.75 ± 3.3072i, −5.9524 ± 5.1281i; elevator −10, −3.33, −3.7037 ± 5.9720i
    np.testing.assert_allclose(np.sort_complex(r.poles()),
                               np.sort_complex([-5.9524 - 5.1281j, -5.9524 + 5.1281j,
                                                -3.75 - 3.3072j, -3.75 + 3.3072j]), rtol=1e-4)
    np.testing.assert_allclose(np.sort_complex(e.poles()),
                               np.sort_complex([-10, -3.7037 - 5.9720j, -3.7037 + 5.9720j,
                                                -3.3333]), rtol=1e-4)
    # §7 polynomials, scaled so the constant terms are 0.22222
    for tf, num, den in (
        (r, [0.0036, -0.0429, 0.2222], [0.00014, 0.00279, 0.02535, 0.10950, 0.22222]),
        (e, [0.0045, -0.0333, 0.2222], [0.00014, 0.00279, 0.02450, 0.12222, 0.22222]),
    ):
        scale = 0.22222 / tf.den[-1]
        np.testing.assert_allclose(tf.num * scale, num, rtol=0.01, atol=5e-5)
        np.testing.assert_allclose(tf.den * scale, den, rtol=0.01, atol=5e-6)
        np.testing.assert_allclose(tf.dc_gain(), 1.0, rtol=1e-12)
    # The delay fit is an all-pass: |G| is that of the 2nd-order lag alone.
    for tf, ch in ((r, VEH.actuator.rudder), (e, VEH.actuator.elevator)):
        w = np.array([0.3, 3.0, 30.0])
        np.testing.assert_allclose(np.abs(tf.freqresp(w)),
                                   1.0 / np.abs(np.polyval(ch.lag_den, 1j * w)), rtol=1e-9)


def test_heading_poles_A1(a1):
    _match_poles(a1["heading"].poles, HEADING_A1)


def test_pitch_poles_A1_including_origin(a1):
    _match_poles(a1["pitch"].poles, PITCH_A1)
    assert np.min(np.abs(a1["pitch"].poles)) == 0.0  # PID form with Ki = 0: pole at 0


def test_depth_poles_A1(a1):
    _match_poles(a1["depth"].poles, DEPTH_A1)


def test_pitch_derivative_on_measurement_does_not_reproduce_depth_poles():
    """The published depth poles need the pitch PD acting on the error (θ_d − θ)."""
    meas = design.analyse_loops(SET_A, VEH.linear_mass, A1, VEH.actuator,
                                reference_path="measurement")
    # The heading and pitch poles are the same (feedback path unchanged) ...
    _match_poles(meas["heading"].poles, HEADING_A1)
    _match_poles(meas["pitch"].poles, PITCH_A1)
    # ... but the depth loop around the closed pitch loop is not.
    with pytest.raises(AssertionError, match="published pole"):
        _match_poles(meas["depth"].poles, DEPTH_A1)


def test_bandwidths_A1(a1):
    # §8: A1 bandwidths pitch 2.5733, depth 0.2056 rad/s (−3 dB below the DC gain)
    np.testing.assert_allclose(a1["pitch"].bandwidth, 2.5733, rtol=0.01)
    np.testing.assert_allclose(a1["depth"].bandwidth, 0.2056, rtol=0.01)
    # §8 heading 0.0015 rad/s is the slowest closed-loop pole, not the −3 dB point of T.
    np.testing.assert_allclose(a1["heading"].slowest_pole, 0.0015, atol=5e-5)
    assert a1["heading"].bandwidth > 1.0
    integral = design.analyse_loops(SET_A, VEH.linear_mass, A1, VEH.actuator,
                                    reference_path="integral")
    np.testing.assert_allclose(integral["heading"].bandwidth, a1["heading"].slowest_pole,
                               rtol=0.01)
    assert integral["pitch"].bandwidth is None  # Ki = 0: no reference path at all


def test_dominant_pair_and_damping(a1):
    h = a1["heading"]
    np.testing.assert_allclose(h.dominant, -0.372 + 0.2164j, rtol=0.01)
    np.testing.assert_allclose(h.damping, -h.dominant.real / abs(h.dominant), rtol=1e-12)
    np.testing.assert_allclose(h.natural_frequency, abs(h.dominant), rtol=1e-12)
    assert 0 < h.damping < 1 and all(a.stable for a in a1.values())


def test_margins_agree_with_python_control(a1):
    ct = pytest.importorskip("control")
    for name, a in a1.items():
        L = a.loop.open_loop
        with np.errstate(invalid="ignore"):
            gm, pm, _, wpc, wgc, _ = ct.stability_margins(ct.tf(L.num, L.den))
        np.testing.assert_allclose(a.gain_margin, gm, rtol=1e-6, err_msg=name)
        np.testing.assert_allclose(a.phase_margin, pm, rtol=1e-6, err_msg=name)
        np.testing.assert_allclose(a.phase_crossover, wpc, rtol=1e-6, err_msg=name)
        np.testing.assert_allclose(a.gain_crossover, wgc, rtol=1e-6, err_msg=name)
    # The gain margin really is the factor that puts a pole on the imaginary axis.
    h = a1["heading"]
    k, roots = design.root_locus(h.loop.open_loop, [h.gain_margin])
    np.testing.assert_allclose(np.max(roots.real), 0.0, atol=1e-6)


def test_margins_and_bandwidth_simple_systems():
    # L = 8/(s+1)³: phase crossover at √3 rad/s, |L| = 1 there → gain margin 1 (8/8)
    L = TransferFunction.make([8.0], np.poly([-1, -1, -1]))
    gm, wpc, pm, wgc = design.margins(L)
    np.testing.assert_allclose([gm, wpc], [1.0, np.sqrt(3)], rtol=1e-9)
    # first order 2/(s + 0.5): |T| = 10^(−3/20)·|T(0)| (70.79 %, MATLAB's bandwidth()) at
    # ω = 0.5·sqrt(10^0.3 − 1), just below the pole's 0.5 rad/s (the 1/√2 point)
    np.testing.assert_allclose(design.bandwidth(TransferFunction.make([2.0], [1.0, 0.5])),
                               0.5 * np.sqrt(10 ** 0.3 - 1.0), rtol=1e-9)
    assert design.bandwidth(TransferFunction.make([1.0, 0.0], [1.0, 1.0])) is None


def test_root_locus_at_unit_gain_is_the_closed_loop(a1):
    for a in a1.values():
        _, roots = design.root_locus(a.loop.open_loop, [1.0])
        np.testing.assert_allclose(np.sort_complex(roots[0]), np.sort_complex(a.poles),
                                   atol=1e-6)


def test_gains_scale_poles_and_reference_path_validation():
    faster = dataclasses.replace(A1, heading=dataclasses.replace(A1.heading, kp=0.9))
    r = design.analyse_loops(SET_A, VEH.linear_mass, faster, VEH.actuator)
    assert not np.allclose(np.sort_complex(r["heading"].poles),
                           np.sort_complex(np.array(HEADING_A1)), atol=0.01)
    with pytest.raises(ValueError, match="reference_path 'x'"):
        design.pid_tf(A1.heading, "x")


def test_as_dict_keys(a1):
    d = a1["depth"].as_dict()
    for key in ("poles", "dominant", "damping", "bandwidth", "gain_margin", "phase_margin"):
        assert key in d
    assert len(d["poles"]) == 10 and len(d["dominant"]) == 2
