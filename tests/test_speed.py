"""The speed loop: DESIRED_SPEED (m/s) → DESIRED_THRUST (%), and the helm's speed legs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fakebus import make_app, msg

from apps.helm.app import HelmApp
from apps.helm.plan import parse_plan
from apps.speed.app import SpeedApp
from bus.config import ConfigError
from vehicle.control import SpeedPI
from vehicle.model.files import load_vehicle
from vehicle.model.propulsion import (
    steady_speed,
    surge_drag_coefficient,
    thrust_for_speed,
    thrust_terms,
)

VEH = load_vehicle("caribou_extended")


@pytest.mark.parametrize("speed", [0.3, 1.0, 1.45, 2.2])
def test_thrust_for_speed_inverts_the_propeller_model(speed):
    f = thrust_for_speed(speed, VEH)
    np.testing.assert_allclose(steady_speed(f, VEH), speed, rtol=1e-9)
    # the thesis's calibration point: 60 % thrust -> 1.5 m/s (§4.5.2, vehicle file p1, p2)
    np.testing.assert_allclose(thrust_for_speed(1.5, VEH), 0.6, rtol=1e-3)


def _fly(law, goal, drag_factor, seconds=120.0, dt=0.1):
    """Straight-line surge (m − X_u̇) u̇ = a_T − b_T u − k c u², the law every 0.1 s."""
    mass = VEH.mass.m - VEH.coefficients.Xudot
    c = drag_factor * surge_drag_coefficient(VEH)
    u, out = 0.5, []
    for _ in range(int(seconds / dt)):
        f = law.update(goal, u, dt)
        for _ in range(10):
            a, b = thrust_terms(f, VEH)
            u += dt / 10 * (a - b * u - c * u * abs(u)) / mass
        out.append(u)
    return np.array(out)


def test_speed_pi_trims_what_the_model_misses():
    g = VEH.speed_loop
    # a vehicle with 40 % more drag than its file: feed-forward alone stays short ...
    none = type(g)(kp=0.0, ki=0.0, ki_limit=0.0)
    ff = _fly(SpeedPI(none, lambda u: thrust_for_speed(u, VEH)), 1.5, 1.4)
    assert ff[-1] < 1.43
    # ... the PI of the vehicle file brings it to the goal within 0.01 m/s
    u = _fly(SpeedPI(g, lambda u: thrust_for_speed(u, VEH)), 1.5, 1.4)
    np.testing.assert_allclose(u[-100:], 1.5, atol=0.01)
    # on the model itself it holds the goal without overshoot worth the name
    u = _fly(SpeedPI(g, lambda u: thrust_for_speed(u, VEH)), 1.2, 1.0)
    np.testing.assert_allclose(u[-300:], 1.2, atol=0.005)
    assert u.max() < 1.2 + 0.05


def test_speed_pi_saturates_without_wind_up_and_stops_at_zero():
    law = SpeedPI(VEH.speed_loop, lambda u: thrust_for_speed(u, VEH))
    for _ in range(1000):
        assert law.update(5.0, 0.0, 0.1) == 1.0  # beyond full thrust: clamped
    assert abs(law.integral) < VEH.speed_loop.ki_limit + 1e-12
    assert law.update(0.0, 1.0, 0.1) == 0.0 and law.integral == 0.0


def test_speed_app_posts_thrust_only_when_enabled_and_fresh():
    app, com = make_app(SpeedApp)
    app.step(0.0, [msg("DESIRED_SPEED", 1.5, 0.0), msg("NAV_SPEED", 1.5, 0.0)])
    assert "DESIRED_THRUST" not in com.names_since(0)  # SPEED_CONTROL not on yet
    app.step(0.1, [msg("SPEED_CONTROL", "true", 0.1), msg("NAV_SPEED", 1.5, 0.1)])
    np.testing.assert_allclose(com.last("DESIRED_THRUST"), 100 * thrust_for_speed(1.5, VEH),
                               atol=0.01)
    n = len(com.posts)
    app.step(5.0, [msg("NAV_SPEED", 1.5, 5.0)])  # DESIRED_SPEED 5 s old: stale
    assert "DESIRED_THRUST" not in com.names_since(n)
    assert "DESIRED_SPEED" in app.run_warnings["PID_STALE"]
    with pytest.raises(ValueError, match="kd: the speed loop is a PI"):
        make_app(SpeedApp, kd=0.1)


def test_speed_legs_post_speed_and_enable_the_loop():
    plan = [{"leg": "hold", "heading_deg": 280, "depth_m": 4, "speed_mps": 1.2,
             "duration_s": 5},
            {"leg": "thrust", "thrust_pct": 40, "duration_s": 5}]
    app, com = make_app(HelmApp, plan=plan, speed_app="speed")
    app.step(0.0, [msg("NAV_DEPTH", 4.0, 0.0)])
    assert com.last("DESIRED_SPEED") == 1.2 and com.last("SPEED_CONTROL") == "true"
    assert "DESIRED_THRUST" not in com.names_since(0)
    assert "speed_mps=1.2" in com.last("HELM_LEG")
    app.step(5.0, [msg("NAV_DEPTH", 4.0, 5.0)])
    assert com.last("DESIRED_THRUST") == 40 and com.last("SPEED_CONTROL") == "false"
    with pytest.raises(ConfigError, match=r"plan\[0\]: give thrust_pct \(%\) or speed_mps"):
        parse_plan([{"leg": "rudder_step", "thrust_pct": 50, "speed_mps": 1.0}], "plan")


def test_plans_without_speed_post_no_speed_control():
    plan = [{"leg": "hold", "heading_deg": 280, "depth_m": 4, "thrust_pct": 58,
             "duration_s": 5}]
    app, com = make_app(HelmApp, plan=plan)
    for t in (0.0, 1.0, 6.0):
        app.step(t, [msg("NAV_DEPTH", 4.0, t)])
    assert not {"SPEED_CONTROL", "DESIRED_SPEED"} & set(com.names_since(0))
    assert com.last("MISSION_DONE") == "true"
    assert math.isclose(com.last("DESIRED_THRUST"), 0.0)
