"""Physical checks of the nonlinear model against the thesis's statements and linear models."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vehicle.model.dynamics import build_model
from vehicle.model.files import load_vehicle
from vehicle.model.frames import initial_state, state_to_nav
from vehicle.model.integrate import simulate

EXT = load_vehicle("caribou_extended")
MODEL = build_model(EXT)
H = 0.01
DEG = math.pi / 180


def _run(s0, inputs, seconds):
    return simulate(s0, inputs, MODEL, H, round(seconds / H))


@pytest.fixture(scope="module")
def cruise():
    """Steady straight run at 58 % thrust, zero deflections (the field tests' setting)."""
    return _run(initial_state(depth=30.0, heading_deg=-80.0, speed=1.45), (0.58, 0, 0), 80.0)[-1]


@pytest.mark.parametrize(("thrust", "speed"), [(0.4, 1.0), (0.6, 1.5), (0.8, 2.0)])
def test_steady_speeds(thrust, speed):
    # T9.3 field speeds; 6-DOF, from rest, zero deflections (the trim pitch adds a little drag)
    traj = _run(initial_state(depth=50.0), (thrust, 0.0, 0.0), 150.0)
    u = traj[:, 6]
    np.testing.assert_allclose(u[-1], speed, rtol=0.05)
    assert np.ptp(u[-2000:]) < 1e-3  # settled


def test_rise_time_from_rest_at_60_percent():
    traj = _run(initial_state(depth=50.0), (0.6, 0.0, 0.0), 80.0)
    t, u = np.arange(len(traj)) * H, traj[:, 6]
    final = u[-1]
    rise = t[np.argmax(u >= 0.9 * final)] - t[np.argmax(u >= 0.1 * final)]
    np.testing.assert_allclose(rise, 10.0, rtol=0.1)  # §4.5.2: "≈10 s rise time"


def test_positive_buoyancy_makes_an_unpowered_vehicle_rise():
    traj = _run(initial_state(depth=10.0), (0.0, 0.0, 0.0), 40.0)
    depth = -traj[:, 2]
    assert np.all(np.diff(depth[100:]) < 0)  # rising all the way
    # terminal rise speed: 2.2 kg × g against Z_w|w| (T4.5)
    w_term = math.sqrt(2.2 * 9.81 / 944.0)
    np.testing.assert_allclose(-np.diff(depth[-101:]).sum(), w_term, rtol=0.05)


def _steady_turn_rate_linear(ls, lm):
    """Steady r/δr of a T9.3 yaw set (rad/s per rad), solved from eq. 5.62 at ψ̇ = r."""
    y, U = ls.yaw, ls.U
    a = np.array([[-y.Yv, lm.m * U - y.Yr], [-y.Nv, lm.m * lm.xcm * U - y.Nr]])
    return np.linalg.solve(a, [y.Ydr, y.Ndr])[1]


@pytest.mark.parametrize("rudder_deg", [10.0, -5.0])
def test_rudder_step_gives_a_steady_turn_with_the_linear_sign(cruise, rudder_deg):
    r_per_dr = _steady_turn_rate_linear(EXT.linear_sets["A"], EXT.linear_mass)
    # model A heading TF (§6.3): r/δr = -0.4325/0.2891 = -1.50
    np.testing.assert_allclose(r_per_dr, -0.4325 / 0.2891, rtol=0.01)
    traj = _run(cruise, (0.58, rudder_deg * DEG, 0.0), 60.0)
    navs = [state_to_nav(s) for s in traj[-1000:]]
    rate = np.array([n["NAV_YAW_RATE"] for n in navs])
    assert np.ptp(rate) < 0.02 * abs(rate.mean())                 # steady
    expect_sign = -np.sign(r_per_dr * rudder_deg)  # NAV_YAW_RATE = -r
    assert np.sign(rate.mean()) == expect_sign
    # positive rudder: compass heading increases (N_δr < 0)
    h0, h1 = state_to_nav(cruise)["NAV_HEADING"], state_to_nav(traj[300])["NAV_HEADING"]
    assert np.sign(((h1 - h0 + 180) % 360) - 180) == np.sign(rudder_deg)
    # magnitude: within a factor 2 of model A at the speed reached in the turn
    speed = traj[-1, 6]
    linear = abs(r_per_dr * rudder_deg) * speed / EXT.linear_sets["A"].U
    assert 0.5 < abs(rate.mean()) / linear < 2.0
    # a turn costs speed (the added-mass Coriolis decision; the field saw 1.5 -> 1.3 m/s)
    assert traj[-1, 6] < cruise[6] - 0.02 * abs(rudder_deg)


def test_elevator_step_settles_to_a_pitch_of_the_linear_sign(cruise):
    ls = EXT.linear_sets["A"]
    pz, lm = ls.pitch, EXT.linear_mass
    W = lm.m * lm.g
    dc = (-pz.Zw * pz.Mde + pz.Mw * pz.Zde) / (pz.Zw * W * pz.zcm)  # θ/δe, caribou.md §6
    np.testing.assert_allclose(dc, -6.83, rtol=0.01)                 # §6.3
    traj = _run(cruise, (0.58, 0.0, 1.0 * DEG), 120.0)
    pitch = np.array([state_to_nav(s)["NAV_PITCH"] for s in traj[::10]])
    base = state_to_nav(cruise)["NAV_PITCH"]
    assert np.ptp(pitch[-200:]) < 0.05                               # settled
    delta = pitch[-1] - base
    assert np.sign(delta) == -np.sign(dc)      # NAV_PITCH = -θ: positive elevator, nose up
    assert 0.3 < abs(delta) / abs(dc) < 3.0    # degrees per degree, same order as model A
    assert -traj[-1, 2] < -cruise[2]           # and the vehicle rises


def test_free_roll_decays_at_the_damping_ratio_of_K_up(cruise):
    # Released at 10° of roll in the straight run: period 2π √(I_xx / W|z_G|) = 2.40 s and
    # damping ratio ζ = −K_up U / (2 √(W|z_G| I_xx)) ≈ 0.010 (vehicle/hull/roll.py; T4.5 has
    # no roll damping, ζ = 0). Measured 0.0106: the sway–roll coupling of z_G adds a little.
    s = cruise.copy()
    s[3] = math.radians(10.0)
    phi = _run(s, (0.58, 0.0, 0.0), 120.0)[:, 3]
    t = np.arange(len(phi)) * H
    peaks = [i for i in range(1, len(phi) - 1) if phi[i - 1] < phi[i] >= phi[i + 1] > 0.0]
    slope = np.polyfit(t[peaks], np.log(phi[peaks]), 1)[0]
    period = np.mean(np.diff(t[peaks]))
    zeta = -slope / math.hypot(slope, 2 * math.pi / period)
    keel = -EXT.weight * EXT.mass.z_cm
    np.testing.assert_allclose(period, 2 * math.pi * math.sqrt(EXT.mass.Ixx / keel), rtol=0.01)
    expect = -EXT.coefficients.Kup * cruise[6] / (2.0 * math.sqrt(keel * EXT.mass.Ixx))
    np.testing.assert_allclose(expect, 0.0097, rtol=0.03)
    np.testing.assert_allclose(zeta, expect, rtol=0.15)
