"""Linear plane models: model A against the published §6.3 transfer functions (caribou.md §5/§6)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from vehicle.linear import plane as linear
from vehicle.linear.tf import TransferFunction, count_origin_roots

# Model A, T9.3 (yaw and pitch rows), extended configuration.
YAW_A = SimpleNamespace(Yv=-570, Nv=-390, Yr=428, Nr=-858, Ydr=354, Ndr=-644, Yvdot=-632,
                        Izz=469, Nrdot=-458)
PITCH_A = SimpleNamespace(Zw=-570, Mw=390, Zq=-428, Mq=-858, Zde=-354, Mde=-644, Zwdot=-632,
                          zcm=-0.021, Iyy=469, Mqdot=-458)
SET_A = SimpleNamespace(thrust_pct=58, U=1.5, yaw=YAW_A, pitch=PITCH_A)
# caribou.md §2/§6: m ≈ 632 kg, x_CM ≈ 0.09 m, Y_ṙ = N_v̇ = 57.1, Z_q̇ = M_ẇ = −57.1, g = 9.81.
MASS = SimpleNamespace(m=632.0, xcm=0.09, Yrdot=57.1, Nvdot=57.1, Zqdot=-57.1, Mwdot=-57.1,
                       g=9.81)


def _coeff_close(tf: TransferFunction, num, den, rtol=0.02):
    np.testing.assert_allclose(tf.num, num, rtol=rtol)
    np.testing.assert_allclose(tf.den[: len(den)], den, rtol=rtol)


def test_yaw_tf_model_a_matches_published():
    tf = linear.plane_tf(SET_A, MASS, "yaw")
    # §6.3: ψ/δr = (−0.6944 s − 0.4325) / (s³ + 1.471 s² + 0.2891 s)
    assert tf.den.size == 4 and tf.num.size == 2
    _coeff_close(tf, [-0.6944, -0.4325], [1.0, 1.471, 0.2891])
    assert abs(tf.den[3]) < 1e-12
    np.testing.assert_allclose(tf.poles().real, [-1.2369, -0.2337, 0.0], rtol=0.02, atol=1e-12)
    np.testing.assert_allclose(tf.poles().imag, 0.0, atol=1e-12)
    np.testing.assert_allclose(tf.zeros().real, [-0.6229], rtol=0.02)
    assert count_origin_roots(tf.den) == 1


def test_pitch_tf_model_a_matches_published():
    tf = linear.plane_tf(SET_A, MASS, "pitch")
    # §6.3: θ/δe = (−0.6944 s − 0.4325) / (s³ + 1.471 s² + 0.4288 s + 0.06328), DC −6.83
    _coeff_close(tf, [-0.6944, -0.4325], [1.0, 1.471, 0.4288, 0.06328])
    p = tf.poles()
    np.testing.assert_allclose(p.real, [-1.1442, -0.1632, -0.1632], rtol=0.02)
    np.testing.assert_allclose(np.sort(p.imag), [-0.1693, 0.0, 0.1693], rtol=0.02, atol=1e-12)
    np.testing.assert_allclose(tf.zeros().real, [-0.6229], rtol=0.02)
    np.testing.assert_allclose(tf.dc_gain(), -6.83, rtol=0.02)


def test_depth_tf_model_a_matches_published():
    tf = linear.plane_tf(SET_A, MASS, "depth")
    # §6.3: −z/δe = (−1.0416 s − 0.6488) / (s⁴ + 1.471 s³ + 0.4288 s² + 0.06328 s)
    _coeff_close(tf, [-1.0416, -0.6488], [1.0, 1.471, 0.4288, 0.06328])
    assert tf.den.size == 5 and abs(tf.den[4]) < 1e-12
    # depth = U/s · θ exactly, without the heave term
    th = linear.plane_tf(SET_A, MASS, "pitch")
    np.testing.assert_allclose(tf.num, SET_A.U * th.num, rtol=1e-12)
    np.testing.assert_allclose(tf.den[:4], th.den, rtol=1e-12)


def test_depth_heave_term_adds_minus_w():
    ss = linear.depth_state_space(SET_A, MASS, heave=True)
    rng = np.random.default_rng(3)
    x = rng.normal(size=4)
    xdot = ss.A @ x
    np.testing.assert_allclose(xdot[3], SET_A.U * x[2] - x[0], rtol=1e-12)


def test_steady_turn_rate_formula_equals_state_space_dc():
    for U, yaw in ((1.5, YAW_A), (1.3, SimpleNamespace(**{**vars(YAW_A), "Nv": -159}))):
        lin = SimpleNamespace(U=U, yaw=yaw, pitch=PITCH_A)
        ss = linear.yaw_state_space(lin, MASS)
        # steady r per δr from the [v, r] block (ψ row decoupled)
        A2, B2 = ss.A[:2, :2], ss.B[:2]
        dc = -np.linalg.solve(A2, B2)[1]
        np.testing.assert_allclose(linear.steady_turn_rate(yaw, U, MASS), dc, rtol=1e-10)
        np.testing.assert_allclose(ss.tf().dc_gain(strip_integrators=1), dc, rtol=1e-8)
    # §6.3 TF: r/δr(0) = −0.4325/0.2891 = −1.496 rad/s per rad
    np.testing.assert_allclose(linear.steady_turn_rate(YAW_A, 1.5, MASS), -0.4325 / 0.2891,
                               rtol=0.02)


def test_steady_pitch_formula_equals_state_space_dc():
    rng = np.random.default_rng(7)
    for _ in range(5):
        f = rng.uniform(0.8, 1.2, size=6)
        p = SimpleNamespace(**{**vars(PITCH_A), "Zw": -570 * f[0], "Mw": 390 * f[1],
                               "Zq": -428 * f[2], "Mq": -858 * f[3], "Zde": -354 * f[4],
                               "Mde": -644 * f[5]})
        lin = SimpleNamespace(U=1.5, yaw=YAW_A, pitch=p)
        ss = linear.pitch_state_space(lin, MASS)
        x = -np.linalg.solve(ss.A, ss.B)  # steady state per unit elevator
        np.testing.assert_allclose(linear.steady_pitch(p, MASS), x[2], rtol=1e-10)
        np.testing.assert_allclose(x[1], 0.0, atol=1e-12)
        d = linear.depth_state_space(lin, MASS, heave=True)
        # steady depth rate: ḋ = Uθ − w at the pitch steady state
        np.testing.assert_allclose(linear.steady_depth_rate(lin, MASS, heave=True),
                                   (d.A @ np.r_[x, 0.0] + d.B)[3], rtol=1e-10)


def test_stability_factor_sign_and_determinant():
    C = linear.stability_factor(YAW_A, 1.5, MASS)
    _, K, _ = linear.yaw_matrices(YAW_A, 1.5, MASS)
    np.testing.assert_allclose(C, np.linalg.det(K[:2, :2]), rtol=1e-12)
    assert C > 0  # model A is straight-line stable: its non-zero yaw poles are negative
    # A strongly destabilising (more negative) N_v makes C < 0: a pole in the right half plane.
    bad = SimpleNamespace(**{**vars(YAW_A), "Nv": -1500.0})
    lin = SimpleNamespace(U=1.5, yaw=bad, pitch=PITCH_A)
    assert linear.stability_factor(bad, 1.5, MASS) < 0
    assert np.max(linear.plane_tf(lin, MASS, "yaw").poles().real) > 0


def test_matrices_equation_rows():
    """M ẋ + K x = b δ holds for the explicit A, B (random states)."""
    rng = np.random.default_rng(11)
    for plane, mats in (("yaw", linear.yaw_matrices(YAW_A, 1.5, MASS)),
                        ("pitch", linear.pitch_matrices(PITCH_A, 1.5, MASS))):
        ss = linear.plane_state_space(SET_A, MASS, plane)
        M, K, b = mats
        x, u = rng.normal(size=3), rng.normal()
        np.testing.assert_allclose(M @ (ss.A @ x + ss.B * u) + K @ x, b * u, atol=1e-9)


def test_pitch_restoring_term_is_minus_w_zcm():
    _, K, _ = linear.pitch_matrices(PITCH_A, 1.5, MASS)
    np.testing.assert_allclose(K[1, 2], -632 * 9.81 * -0.021, rtol=1e-12)
    assert K[1, 2] > 0  # CM below CB: restoring


def test_unknown_plane_rejected():
    with pytest.raises(ValueError, match="unknown plane 'roll'"):
        linear.plane_state_space(SET_A, MASS, "roll")


def test_plane_summary_units():
    s = linear.plane_summary(SET_A, MASS, "yaw")
    assert s.steady_state_units == "rad/s per rad" and s.stability_factor > 0
    s = linear.plane_summary(SET_A, MASS, "depth")
    np.testing.assert_allclose(s.steady_state, 1.5 * linear.steady_pitch(PITCH_A, MASS))
    assert s.stability_factor is None
