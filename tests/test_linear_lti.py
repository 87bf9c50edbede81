"""vehicle.linear.lti (numpy tf2ss, zero-order hold, expm) against scipy's implementations."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm as scipy_expm
from scipy.signal import cont2discrete
from scipy.signal import tf2ss as scipy_tf2ss

from vehicle.linear.lti import expm, tf2ss, zoh


def test_expm_matches_scipy_on_random_and_stiff_matrices():
    rng = np.random.default_rng(7)
    for n, scale in ((1, 0.1), (3, 1.0), (6, 5.0), (8, 40.0)):
        M = scale * rng.standard_normal((n, n))
        np.testing.assert_allclose(expm(M), scipy_expm(M), rtol=1e-11, atol=1e-12)
    # a rotation: e^{[[0, -w], [w, 0]] t} = rotation by w t (exact invariant)
    w = 3.0
    R = expm(np.array([[0.0, -w], [w, 0.0]]))
    np.testing.assert_allclose(R, [[np.cos(w), -np.sin(w)], [np.sin(w), np.cos(w)]], atol=1e-13)


def test_tf2ss_matches_scipy_for_the_actuator_models():
    # caribou.md §7: rudder and elevator 4th-order models, and a biproper case
    cases = [([0.0036, -0.0429, 0.2222], [0.00014, 0.00279, 0.02535, 0.10950, 0.22222]),
             ([0.0045, -0.0333, 0.2222], [0.00014, 0.00279, 0.02450, 0.12222, 0.22222]),
             ([2.0, 1.0, 3.0], [1.0, 4.0, 5.0])]
    for num, den in cases:
        for mine, ref in zip(tf2ss(num, den), scipy_tf2ss(num, den), strict=True):
            np.testing.assert_allclose(mine, np.atleast_2d(ref), rtol=1e-12, atol=1e-14)


def test_zoh_matches_cont2discrete_and_keeps_the_dc_gain():
    num, den = [0.0036, -0.0429, 0.2222], [0.00014, 0.00279, 0.02535, 0.10950, 0.22222]
    A, B, C, D = tf2ss(num, den)
    for h in (0.001, 0.01, 0.1):
        Ad, Bd = zoh(A, B, h)
        ref = cont2discrete((A, B, C, D), h, method="zoh")
        np.testing.assert_allclose(Ad, ref[0], rtol=1e-10, atol=1e-13)
        np.testing.assert_allclose(Bd, ref[1], rtol=1e-10, atol=1e-13)
        dc = (C @ np.linalg.solve(np.eye(4) - Ad, Bd) + D).item()
        np.testing.assert_allclose(dc, 0.2222 / 0.22222, rtol=1e-9)  # the DC gain num/den at 0


def test_bad_inputs_are_rejected():
    with pytest.raises(ValueError, match="improper"):
        tf2ss([1.0, 2.0, 3.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="denominator"):
        tf2ss([1.0], [0.0])
    with pytest.raises(ValueError, match="positive"):
        zoh(np.eye(2), np.ones((2, 1)), 0.0)
    with pytest.raises(ValueError, match="square"):
        expm(np.ones((2, 3)))
