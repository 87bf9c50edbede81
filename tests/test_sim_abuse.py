"""The simulator under abuse (issue 8): an hour of full deflections and thrust, a dive to the
depth limit, pitch driven towards ±90°: no NaN, no blow-up, the state stays physical.

Kinematics: Euler angles with |cos θ| floored (vehicle.model.frames.guard_cos), not quaternions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apps.helm.app import HelmApp
from vehicle.model import frames
from vehicle.model.files import load_vehicle
from vehicle.sim.plant import NonlinearPlant

VEH = load_vehicle("caribou_extended")
MAX = math.radians(15.0)


def physical(plant):
    s = plant.state
    assert np.all(np.isfinite(s))
    assert s[2] <= 0.0  # never above the surface
    assert abs(s[6]) < 4.0 and np.all(np.abs(s[7:9]) < 3.0)  # m/s
    # rad/s; roll has no damping in T4.5 (K_p|p| = 0): an hour of bang-bang deflections
    # tumbles it at up to about 20 rad/s, bounded (not growing) but not gentle
    assert np.all(np.abs(s[9:12]) < 40.0)
    nav = plant.nav()
    assert all(math.isfinite(v) for v in nav.values())
    assert 0.0 <= nav["NAV_HEADING"] < 360.0


@pytest.mark.slow
def test_an_hour_of_full_deflections_and_thrust():
    plant = NonlinearPlant(VEH, frames.initial_state(depth=10.0, speed=1.5), h=0.01,
                           preset="field_faults")
    rng = np.random.default_rng(3)
    for _minute in range(60):
        # bang-bang deflections that change every 5 s, full thrust
        for _ in range(12):
            r, e = rng.choice([-MAX, MAX], size=2)
            plant.step(5.0, 1.0, r, e)
        physical(plant)
    assert plant.t == pytest.approx(3600.0)


@pytest.mark.parametrize("elevator", [MAX, -MAX])
def test_pitch_driven_towards_90_degrees_stays_finite(elevator):
    # start pitched 85° nose up / down with full thrust and the elevator pushing further
    s0 = frames.initial_state(depth=50.0, speed=2.0, pitch_deg=math.copysign(85.0, elevator))
    plant = NonlinearPlant(VEH, s0, h=0.01)
    for _ in range(120):
        plant.step(1.0, 1.0, MAX, elevator)
        physical(plant)


def test_the_helm_stops_a_dive_at_the_depth_limit():
    from fakebus import make_app, msg

    plan = [{"leg": "elevator_step", "elevator_deg": -15, "thrust_pct": 80, "duration_s": 600}]
    helm, com = make_app(HelmApp, plan=plan, max_depth_m=20.0)
    plant = NonlinearPlant(VEH, frames.initial_state(depth=5.0, speed=1.5), h=0.01)
    t, deepest = 0.0, 0.0
    cmd = {"DESIRED_RUDDER": 0.0, "DESIRED_ELEVATOR": 0.0, "DESIRED_THRUST": 80.0}
    while t < 300.0:
        nav = plant.nav()
        deepest = max(deepest, nav["NAV_DEPTH"])
        n0 = len(com.posts)
        helm.step(t, [msg("NAV_DEPTH", nav["NAV_DEPTH"], t),
                      msg("NAV_HEADING", nav["NAV_HEADING"], t)])
        for name, value, _t in com.posts[n0:]:
            if name in cmd:
                cmd[name] = value
        plant.step(0.1, cmd["DESIRED_THRUST"] / 100, math.radians(cmd["DESIRED_RUDDER"]),
                   math.radians(cmd["DESIRED_ELEVATOR"]))
        physical(plant)
        t += 0.1
    assert helm.allstop and "beyond max_depth_m 20" in helm.allstop
    # a full-thrust nose-down dive carries on about 10 m after the all-stop (thrust 0,
    # deflections 0): the limit must be set that far above the real floor
    assert deepest < 20.0 + 15.0
    assert plant.nav()["NAV_DEPTH"] < deepest - 2.0  # positive buoyancy brings it up
