"""Tailcone actuator: §7 transfer functions, ZOH discretisation, limits, offset, swing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from vehicle.model.files import load_vehicle
from vehicle.sim.actuator import Tailcone, channel_tf, clip, rate_limit

VEH = load_vehicle("caribou_extended")
H = 0.01
DEG = math.pi / 180.0


def test_transfer_functions_match_section_7():
    num, den = channel_tf(VEH.actuator.rudder)
    k = 0.22222 / den[-1]  # §7 writes G with the constant term 0.22222
    np.testing.assert_allclose(num * k, [0.0036, -0.0429, 0.2222], atol=6e-5)
    np.testing.assert_allclose(den * k, [0.00014, 0.00279, 0.02535, 0.10950, 0.22222],
                               atol=3e-5)
    poles = np.sort_complex(np.roots(den))
    np.testing.assert_allclose(poles, np.sort_complex([-3.75 + 3.3072j, -3.75 - 3.3072j,
                                                       -5.9524 + 5.1281j, -5.9524 - 5.1281j]),
                               atol=1e-3)
    num, den = channel_tf(VEH.actuator.elevator)
    k = 0.22222 / den[-1]
    np.testing.assert_allclose(num * k, [0.0045, -0.0333, 0.2222], atol=6e-5)
    np.testing.assert_allclose(den * k, [0.00014, 0.00279, 0.02450, 0.12222, 0.22222],
                               atol=1.2e-5)  # §7 rounds 0.0001350 to 0.00014
    poles = np.sort_complex(np.roots(den))
    np.testing.assert_allclose(poles, np.sort_complex([-10, -10 / 3, -3.7037 + 5.9720j,
                                                       -3.7037 - 5.9720j]), atol=1e-3)
    for tf in (channel_tf(VEH.actuator.rudder), channel_tf(VEH.actuator.elevator)):
        np.testing.assert_allclose(np.polyval(tf[0], 0) / np.polyval(tf[1], 0), 1.0, rtol=1e-14)


def test_bandwidths_near_section_7():
    for ch, bw in ((VEH.actuator.rudder, 4.5), (VEH.actuator.elevator, 3.0)):
        tf = channel_tf(ch)
        w = np.linspace(0.5, 20, 4000)
        _, mag = signal.freqs(*tf, worN=w)
        w_bw = w[np.argmax(np.abs(mag) < 1 / math.sqrt(2))]
        assert abs(w_bw - bw) < 0.35 * bw, (w_bw, bw)


@pytest.mark.parametrize("axis", ["rudder", "elevator"])
def test_discrete_step_matches_continuous_step(axis):
    act = Tailcone(VEH.actuator, H)
    step = 0.1 * DEG  # below one step of the rate limit (0.15 deg): linear part only
    n = 300
    out = np.empty(n)
    for k in range(n):
        r, e = act.step(step if axis == "rudder" else 0.0, step if axis == "elevator" else 0.0)
        out[k] = r if axis == "rudder" else e
    tf = channel_tf(VEH.actuator.rudder) if axis == "rudder" else channel_tf(VEH.actuator.elevator)
    t = H * np.arange(1, n + 1)
    _, y = signal.step(tf, T=np.concatenate([[0.0], t]))
    np.testing.assert_allclose(out, step * y[1:], rtol=0, atol=1e-9 * step)
    assert out[29] < 0.5 * step  # the 0.3 s all-pass "delay": under half way at 0.3 s


def test_clip_and_rate_limit_functions():
    assert clip(0.3, 0.26) == 0.26 and clip(-0.3, 0.26) == -0.26 and clip(0.1, 0.26) == 0.1
    assert rate_limit(0.0, 1.0, 0.15) == 0.15
    assert rate_limit(0.0, -1.0, 0.15) == -0.15
    assert rate_limit(0.5, 0.55, 0.15) == 0.55


def test_rate_and_angle_limits_reproduced():
    act = Tailcone(VEH.actuator, H)
    act.reset(rudder=-15 * DEG, elevator=15 * DEG)
    out = np.array([act.step(30 * DEG, -30 * DEG) for _ in range(600)])
    t = H * np.arange(1, 601)
    rud = out[:, 0] / DEG
    # -15 -> +15 deg takes 2 s at 15 deg/s; mid-ramp, G (unit DC gain) passes the slope
    mid = (t > 1.0) & (t < 1.9)
    slope = np.polyfit(t[mid], rud[mid], 1)[0]
    np.testing.assert_allclose(slope, 15.0, rtol=0.03)
    np.testing.assert_allclose(rud[-1], 15.0, atol=1e-3)       # angle limit
    np.testing.assert_allclose(out[-1, 1] / DEG, -15.0, atol=1e-3)
    assert np.max(np.abs(np.diff(rud))) / H < 15.0 * 1.2        # never much faster


def test_zero_offset_preset_and_override():
    act = Tailcone(VEH.actuator, H, preset="field_faults", position_check=False)
    for _ in range(300):
        r, e = act.step(0.0, 0.0)
    np.testing.assert_allclose(r / DEG, -6.0, atol=1e-9)  # §9.2: true zero at -6 deg
    assert e == 0.0
    assert Tailcone(VEH.actuator, H).rudder == 0.0
    act = Tailcone(VEH.actuator, H, rudder_zero_offset_deg=2.5)
    np.testing.assert_allclose(act.rudder / DEG, 2.5, atol=1e-12)
    with pytest.raises(ValueError, match="unknown actuator preset 'nope'"):
        Tailcone(VEH.actuator, H, preset="nope")


def test_position_check_swing_only_while_the_command_moves():
    act = Tailcone(VEH.actuator, H, position_check=True)
    n = 2500
    t = H * np.arange(1, n + 1)
    cmd = 2 * DEG * np.sin(2 * math.pi * t / 20.0)
    out = np.array([act.step(c, 0.0)[0] for c in cmd])
    err = (out - cmd) / DEG
    for check_t in (10.0, 20.0):
        window = (t > check_t) & (t < check_t + 1.5)
        assert err[window].min() < -8.0      # swung about -10 deg ...
    quiet = (t > 12.5) & (t < 19.9)
    assert np.abs(err[quiet]).max() < 0.8    # ... and corrected (0.4 s lag on a slow sine)
    # held command: no swing at all
    act = Tailcone(VEH.actuator, H, position_check=True)
    act.reset(rudder=5 * DEG)
    held = np.array([act.step(5 * DEG, 0.0)[0] for _ in range(2500)])
    assert np.abs(held / DEG - 5.0).max() < 1e-9
    assert not Tailcone(VEH.actuator, H).check_enabled  # off by default


def test_reset_settles_at_a_deflection():
    act = Tailcone(VEH.actuator, H)
    act.reset(rudder=4 * DEG, elevator=-3 * DEG)
    r, e = act.step(4 * DEG, -3 * DEG)
    np.testing.assert_allclose([r / DEG, e / DEG], [4.0, -3.0], atol=1e-9)
