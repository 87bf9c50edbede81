"""Angle wrapping, rotations, Euler rates and the model ↔ bus conversion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference_physics import euler_rates

from vehicle.model import frames as F


def test_wrap_functions_ranges_and_values():
    rng = np.random.default_rng(1)
    a = rng.uniform(-50.0, 50.0, 2000)
    w = F.wrap_pi(a)
    assert np.all(w >= -math.pi) and np.all(w < math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    for x in a[:200]:
        wf = F.wrap_pi(float(x))
        assert -math.pi <= wf < math.pi
        np.testing.assert_allclose(wf, F.wrap_pi(np.array([x]))[0], atol=1e-12)
    assert F.wrap_pi(math.pi) == -math.pi and F.wrap_pi(-math.pi) == -math.pi
    assert 0.0 <= F.wrap_2pi(-1e-300) < 2 * math.pi
    assert 0.0 <= F.wrap_2pi(np.array([-1e-300]))[0] < 2 * math.pi
    np.testing.assert_allclose(F.wrap_2pi(-0.5), 2 * math.pi - 0.5, rtol=1e-15)
    assert F.wrap_360_deg(360.0) == 0.0 and F.wrap_360_deg(-90.0) == 270.0
    assert F.wrap_360_deg(-1e-15) < 360.0
    np.testing.assert_allclose(F.wrap_360_deg(np.array([-450.0, 725.0])), [270.0, 5.0])
    assert F.angle180(180.0) == -180.0 and F.angle180(190.0) == -170.0
    assert F.angle180(-190.0) == 170.0
    # pMarinePID's heading error angle180(nav - desired): nav 350, desired 10 -> -20
    assert F.angle180(350.0 - 10.0) == pytest.approx(-20.0, abs=1e-12)
    assert F.angle180(10.0 - 350.0) == pytest.approx(20.0, abs=1e-12)
    np.testing.assert_array_equal(F.angle180(np.array([180.0, 190.0, -190.0, 540.0])),
                                  [-180.0, -170.0, 170.0, -180.0])


def test_guard_cos_is_a_clamp_with_sign():
    assert F.guard_cos(0.5, 0.01) == 0.5
    assert F.guard_cos(-0.5, 0.01) == -0.5
    assert F.guard_cos(0.001, 0.01) == 0.01
    assert F.guard_cos(-0.001, 0.01) == -0.01
    assert F.guard_cos(0.0, 0.01) == 0.01
    np.testing.assert_array_equal(F.guard_cos(np.array([0.0, -1e-9, 0.3, -0.7]), 0.01),
                                  [0.01, -0.01, 0.3, -0.7])


def test_rotation_is_orthonormal_and_matches_the_frame_signs():
    rng = np.random.default_rng(2)
    for _ in range(50):
        phi, th, psi = rng.uniform(-3, 3, 3)
        R = F.rotation_body_to_world(phi, th, psi)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    # Positive theta = nose down: the body x axis points below the horizon (z up).
    nose = F.rotation_body_to_world(0.0, 0.2, 0.0) @ [1.0, 0.0, 0.0]
    assert nose[2] < 0
    # Positive psi turns the nose to port: from east (psi 0) towards north.
    nose = F.rotation_body_to_world(0.0, 0.0, 0.3) @ [1.0, 0.0, 0.0]
    assert nose[1] > 0
    # Positive phi puts the starboard side (-y) down.
    stbd = F.rotation_body_to_world(0.2, 0.0, 0.0) @ [0.0, -1.0, 0.0]
    assert stbd[2] < 0
    # Depth rate -zdot = U sin(theta) - w cos(theta) (§5.8)
    th = 0.1
    zdot = (F.rotation_body_to_world(0.0, th, 0.0) @ [1.5, 0.0, 0.2])[2]
    np.testing.assert_allclose(-zdot, 1.5 * math.sin(th) - 0.2 * math.cos(th), rtol=1e-14)


def test_euler_rates_match_finite_differences_of_the_rotation():
    rng = np.random.default_rng(3)
    for _ in range(20):
        phi, th, psi = rng.uniform(-1.2, 1.2, 3)
        p, q, r = rng.uniform(-1, 1, 3)
        dphi, dth, dpsi = euler_rates(phi, th, p, q, r)
        dt = 1e-6
        R0 = F.rotation_body_to_world(phi, th, psi)
        R1 = F.rotation_body_to_world(phi + dphi * dt, th + dth * dt, psi + dpsi * dt)
        omega_skew = R0.T @ (R1 - R0) / dt  # S(omega) in body axes
        np.testing.assert_allclose([omega_skew[2, 1], omega_skew[0, 2], omega_skew[1, 0]],
                                   [p, q, r], atol=1e-5)


def test_euler_rates_finite_at_vertical():
    for th in (math.pi / 2, -math.pi / 2, math.pi / 2 + 1e-12):
        rates = euler_rates(0.3, th, 0.1, 0.2, 0.3, c_min=0.01)
        assert all(math.isfinite(x) for x in rates)
        assert abs(rates[2]) <= (0.2 + 0.3) / 0.01 + 1e-9


def _nav_to_state(nav):
    """The model state of NAV_* values through the bus → model functions."""
    return np.array([
        nav["NAV_X"], nav["NAV_Y"], F.depth_to_model(nav["NAV_DEPTH"]),
        F.roll_to_model(nav["NAV_ROLL"]), F.pitch_to_model(nav["NAV_PITCH"]),
        F.psi_from_heading_deg(nav["NAV_HEADING"]),
        nav["NAV_U"], F.velocity_to_model(nav["NAV_V"]), F.velocity_to_model(nav["NAV_W"]),
        F.roll_to_model(nav["NAV_ROLL_RATE"]), F.rate_to_model(nav["NAV_PITCH_RATE"]),
        F.rate_to_model(nav["NAV_YAW_RATE"])])


def test_state_nav_round_trip_and_conventions():
    rng = np.random.default_rng(4)
    for _ in range(100):
        s = np.concatenate([rng.uniform(-100, 100, 3), rng.uniform(-1.2, 1.2, 2),
                            rng.uniform(-10, 10, 1), rng.uniform(-2, 2, 6)])
        nav = F.state_to_nav(s)
        assert set(nav) == {"NAV_X", "NAV_Y", "NAV_DEPTH", "NAV_Z", "NAV_HEADING", "NAV_PITCH",
                            "NAV_ROLL", "NAV_SPEED", "NAV_YAW_RATE", "NAV_PITCH_RATE",
                            "NAV_ROLL_RATE", "NAV_U", "NAV_V", "NAV_W"}
        assert 0.0 <= nav["NAV_HEADING"] < 360.0
        back = _nav_to_state(nav)
        np.testing.assert_allclose(back[[0, 1, 2, 3, 4, 6, 7, 8, 9, 10, 11]],
                                   s[[0, 1, 2, 3, 4, 6, 7, 8, 9, 10, 11]], atol=1e-10)
        np.testing.assert_allclose(F.wrap_pi(back[5] - s[5]), 0.0, atol=1e-10)
    s = np.zeros(12)
    s[2], s[4], s[5], s[11], s[10] = -4.0, 0.1, 0.0, 0.05, 0.02
    nav = F.state_to_nav(s)
    assert nav["NAV_DEPTH"] == 4.0 and nav["NAV_Z"] == -4.0
    assert nav["NAV_HEADING"] == 90.0           # psi = 0 points east
    assert nav["NAV_PITCH"] == pytest.approx(-math.degrees(0.1))  # theta > 0 is nose down
    assert nav["NAV_YAW_RATE"] < 0              # r > 0 turns to port: heading decreases
    assert nav["NAV_PITCH_RATE"] < 0            # q > 0 pitches nose down
    s[5] = math.radians(90.0 + 80.0)            # heading -80 deg = 280 deg
    assert F.state_to_nav(s)["NAV_HEADING"] == pytest.approx(280.0, abs=1e-9)


def test_initial_state_and_deflection_signs():
    s = F.initial_state(depth=4.0, heading_deg=-80.0, speed=1.5, x=3.0, y=-2.0, pitch_deg=5.0)
    nav = F.state_to_nav(s)
    np.testing.assert_allclose([nav["NAV_DEPTH"], nav["NAV_HEADING"], nav["NAV_SPEED"],
                                nav["NAV_X"], nav["NAV_Y"], nav["NAV_PITCH"]],
                               [4.0, 280.0, 1.5, 3.0, -2.0, 5.0], atol=1e-12)
    # deflections keep their sign (positive rudder: heading grows; positive elevator: nose up)
    assert F.deflection_to_model(-10.0) == pytest.approx(-math.pi / 18)
    assert F.deflection_to_bus(F.deflection_to_model(-7.5)) == pytest.approx(-7.5)


def test_conversions_give_the_same_bits_on_floats_and_arrays():
    """The apps convert floats, the logger and sysid whole arrays: one function, same numbers,
    and the same as the math-module forms the apps used before (``-math.radians(x)``)."""
    x = np.random.default_rng(7).uniform(-720.0, 720.0, 500)
    pairs = [(F.rate_to_model, lambda v: -math.radians(v)),
             (F.rate_to_bus, lambda v: -math.degrees(v)),
             (F.pitch_to_model, lambda v: -math.radians(v)),
             (F.pitch_to_bus, lambda v: -math.degrees(v)),
             (F.deflection_to_model, math.radians), (F.deflection_to_bus, math.degrees),
             (F.roll_to_model, math.radians), (F.velocity_to_model, lambda v: -v),
             (F.psi_from_heading_deg, lambda v: F.wrap_pi(math.radians(90.0 - v))),
             (F.heading_deg_from_psi, lambda v: F.wrap_360_deg(90.0 - math.degrees(v)))]
    for fn, ref in pairs:
        floats = [fn(v) for v in x.tolist()]
        assert all(type(f) is float for f in floats), fn.__name__
        np.testing.assert_array_equal(floats, [ref(v) for v in x.tolist()], err_msg=fn.__name__)
        np.testing.assert_array_equal(fn(x), floats, err_msg=fn.__name__)
