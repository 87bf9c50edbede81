"""Control laws (vehicle.control): clamps, wraps, integral limit, signs (§8, T10.1)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from vehicle import control

# T10.1 controller A1
A1_HEADING = SimpleNamespace(kp=0.65, kd=1.5, ki=0.001, ki_limit=0.01)
A1_PITCH = SimpleNamespace(kp=0.8, kd=1.9, ki=0.0, ki_limit=0.0)
A1_DEPTH = SimpleNamespace(kp=0.13, kd=0.0, ki=0.001, ki_limit=0.004)


def test_clamp():
    assert control.clamp(5.0, -1.0, 2.0) == 2.0
    assert control.clamp(-5.0, -1.0, 2.0) == -1.0
    assert control.clamp(0.5, -1.0, 2.0) == 0.5
    assert math.isnan(control.clamp(float("nan"), -1.0, 1.0))
    with pytest.raises(ValueError, match="lower bound 2.0 above upper bound 1.0"):
        control.clamp(0.0, 2.0, 1.0)
    assert control.clamp_symmetric(-3.0, -2.0) == -2.0


def test_integrate_clamped_bounds_the_term():
    # Ki·e·dt accumulates; the term never leaves ±limit.
    term = 0.0
    for _ in range(1000):
        term = control.integrate_clamped(term, 0.001, 1.0, 1.0, 0.01)
    assert term == pytest.approx(0.01)
    assert control.integrate_clamped(0.005, 0.001, 2.0, 0.5, 0.01) == pytest.approx(0.006)
    assert control.integrate_clamped(0.005, 0.0, 2.0, 0.5, 0.01) == 0.0  # Ki = 0 resets
    assert control.integrate_clamped(0.005, 0.001, 2.0, 0.0, 0.01) == 0.005  # dt = 0
    assert control.integrate_clamped(-1.0, 0.001, 0.0, 0.1, 0.01) == pytest.approx(-0.01)


def test_heading_sign_wrap_and_saturation():
    pid = control.HeadingPID(A1_HEADING)
    # Desired yaw 10° to port (ψ_d > ψ): the rudder must be negative (turn to port).
    d = pid.update(math.radians(10.0), 0.0, 0.0, 0.1)
    assert d < 0
    np.testing.assert_allclose(d, -(0.65 * math.radians(10.0) + 0.001 * math.radians(10) * 0.1))
    pid.reset()
    # Across ±π: desired 179°, measured −179° → error −2°, not +358°.
    d = pid.update(math.radians(179.0), math.radians(-179.0), 0.0, 0.0)
    np.testing.assert_allclose(d, 0.65 * math.radians(2.0), rtol=1e-12)
    # Large error saturates at ±15°.
    assert pid.update(math.radians(90.0), 0.0, 0.0, 0.0) == pytest.approx(-math.radians(15.0))


def test_heading_derivative_on_measured_rate():
    pid = control.HeadingPID(A1_HEADING)
    # Zero error, yawing to port at 0.02 rad/s: damping pushes the rudder positive.
    np.testing.assert_allclose(pid.update(0.3, 0.3, 0.02, 0.0), 1.5 * 0.02, rtol=1e-12)
    # A step in the desired heading causes no derivative kick (same rate → same D part).
    a = control.HeadingPID(A1_HEADING).update(0.0, 0.0, 0.01, 0.0)
    b = control.HeadingPID(A1_HEADING).update(0.01, 0.0, 0.01, 0.0)
    np.testing.assert_allclose(b - a, -0.65 * 0.01, rtol=1e-12)


def test_heading_integral_limited_and_reset():
    pid = control.HeadingPID(A1_HEADING)
    e = math.radians(5.0)
    for _ in range(10000):
        pid.update(e, 0.0, 0.0, 0.1)
    assert pid.integral == pytest.approx(0.01)  # T10.1 A1 Ki limit, rad
    pid.reset()
    assert pid.integral == 0.0


def test_pitch_pd_sign_and_limit():
    pd = control.PitchPD(A1_PITCH)
    # Measured nose-down 2° beyond desired (θ > θ_d): pitch the nose up → positive elevator.
    d = pd.update(0.0, math.radians(2.0), 0.0)
    np.testing.assert_allclose(d, 0.8 * math.radians(2.0), rtol=1e-12)
    np.testing.assert_allclose(pd.update(0.0, 0.0, 0.1), 1.9 * 0.1, rtol=1e-12)
    assert pd.update(0.0, math.radians(60.0), 0.0) == pytest.approx(math.radians(15.0))


def test_depth_pi_sign_limit_and_integral():
    pi = control.DepthPI(A1_DEPTH, max_pitch=math.radians(10.0))
    # Too shallow by 1 m: nose down (positive θ_d) to dive.
    th = pi.update(5.0, 4.0, 0.0)
    np.testing.assert_allclose(th, 0.13, rtol=1e-12)
    assert pi.update(50.0, 0.0, 0.0) == pytest.approx(math.radians(10.0))
    pi.reset()
    for _ in range(1000):
        pi.update(5.0, 4.0, 1.0)
    assert pi.integral == pytest.approx(0.004)  # T10.1 A1 depth Ki limit, rad
    np.testing.assert_allclose(pi.update(5.0, 4.0, 0.0), 0.13 + 0.004, rtol=1e-12)
    kd = SimpleNamespace(kp=0.0, kd=0.5, ki=0.0, ki_limit=0.0)
    np.testing.assert_allclose(control.DepthPI(kd).update(1.0, 1.0, 0.0, depth_rate=0.2), -0.1)


def test_lowpass_step_exact_for_held_input_and_limits():
    # constant input from rest: y(t) = x (1 − e^{−t/τ}) at every step, whatever the steps
    tau, x, y, t = 0.6, 2.0, 0.0, 0.0
    for dt in (0.2, 0.2, 0.1, 0.5, 0.2):
        y = control.lowpass_step(y, x, dt, tau)
        t += dt
        assert y == pytest.approx(x * (1.0 - math.exp(-t / tau)), rel=1e-12)
    assert control.lowpass_step(0.3, 5.0, 0.2, 0.0) == 5.0         # τ = 0: no filter
    assert control.lowpass_step(0.3, 5.0, 0.0, 0.6) == 0.3         # no time: unchanged
    assert control.lowpass_step(0.3, 5.0, 1e9, 0.6) == pytest.approx(5.0)
