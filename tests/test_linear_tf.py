"""Polynomial transfer functions (vehicle.linear.tf): round trips and invariants."""

from __future__ import annotations

import numpy as np
import pytest

from vehicle.linear.tf import TransferFunction, count_origin_roots, roots_as_pairs, trim_poly


def test_trim_poly_drops_roundoff_only():
    np.testing.assert_array_equal(trim_poly([1e-17, 0.0, 2.0, 3.0]), [2.0, 3.0])
    np.testing.assert_array_equal(trim_poly([1e-3, 2.0]), [1e-3, 2.0])
    np.testing.assert_array_equal(trim_poly([0.0, 0.0]), [0.0])


def test_count_origin_roots():
    assert count_origin_roots([1.0, 2.0, 0.0, 0.0]) == 2
    assert count_origin_roots([1.0, 2.0, 1e-3]) == 0


def test_make_monic_and_rejects_zero_den():
    tf = TransferFunction.make([2.0, 4.0], [2.0, 6.0, 8.0])
    np.testing.assert_allclose(tf.den, [1.0, 3.0, 4.0])
    np.testing.assert_allclose(tf.num, [1.0, 2.0])
    with pytest.raises(ValueError, match="zero polynomial"):
        TransferFunction.make([1.0], [0.0])


def test_from_state_space_round_trip_random():
    """Frequency response of the polynomial form equals C (jωI − A)⁻¹ B."""
    rng = np.random.default_rng(42)
    for n in (2, 3, 4, 5):
        A = rng.normal(size=(n, n))
        B = rng.normal(size=n)
        C = rng.normal(size=n)
        tf = TransferFunction.from_state_space(A, B, C)
        for w in (0.1, 1.0, 7.0):
            direct = C @ np.linalg.solve(1j * w * np.eye(n) - A, B)
            np.testing.assert_allclose(tf.freqresp(w), direct, rtol=1e-8)
        np.testing.assert_allclose(np.sort_complex(tf.poles()),
                                   np.sort_complex(np.linalg.eigvals(A)), rtol=1e-7, atol=1e-9)


def test_dc_gain_with_integrators():
    tf = TransferFunction.make([3.0, 6.0], [1.0, 4.0, 0.0])  # (3s+6)/(s(s+4))
    assert count_origin_roots(tf.den) == 1
    assert tf.dc_gain() == float("inf")
    np.testing.assert_allclose(tf.dc_gain(strip_integrators=1), 1.5)
    assert TransferFunction.make([1.0, 0.0], [1.0, 1.0]).dc_gain() == 0.0


def test_series_and_characteristic():
    g = TransferFunction.make([1.0], [1.0, 1.0])
    h = TransferFunction.make([2.0], [1.0, 3.0])
    gh = g * h
    np.testing.assert_allclose(gh.freqresp(0.7), g.freqresp(0.7) * h.freqresp(0.7), rtol=1e-12)
    # 1 + G H = 0 at the roots of the characteristic polynomial
    for s in np.roots(gh.characteristic()):
        np.testing.assert_allclose(1 + complex(np.polyval(gh.num, s) / np.polyval(gh.den, s)),
                                   0.0, atol=1e-9)
    np.testing.assert_allclose((2.0 * g).num, [2.0])
    np.testing.assert_allclose((-g).num, [-1.0])


def test_roots_sorted_and_pairs():
    tf = TransferFunction.make([1.0], np.poly([-1.0, -2.0 + 1j, -2.0 - 1j, 0.0]))
    p = tf.poles()
    np.testing.assert_allclose(p, [-2 - 1j, -2 + 1j, -1, 0], atol=1e-12)
    assert p[-1] == 0
    assert roots_as_pairs(p)[0] == pytest.approx([-2.0, -1.0])
