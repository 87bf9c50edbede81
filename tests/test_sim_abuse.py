"""The simulator under abuse (issue 8): an hour of full deflections and thrust, a dive to the
depth limit, pitch driven towards ±90°: no NaN, no blow-up, the state stays physical; with the
roll damping of issue 19 the roll stays within what the keel explains.

Kinematics: Euler angles with |cos θ| floored (vehicle.model.frames.guard_cos), not quaternions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apps.helm.app import HelmApp
from vehicle.model import frames
from vehicle.model.dynamics import build_model
from vehicle.model.files import load_vehicle
from vehicle.model.integrate import make_stepper
from vehicle.sim.plant import NonlinearPlant

VEH = load_vehicle("caribou_extended")
MAX = math.radians(15.0)


#: The fastest roll the keel can give the vehicle: falling from inverted to upright, the
#: potential energy 2 W |z_G| (z_CV = 0) turns into ½ I_xx p², p = √(4 W |z_G| / I_xx)
#: = 5.2 rad/s for caribou_extended (W |z_G| = 130 N·m, I_xx = 19 kg·m²).
P_KEEL = math.sqrt(4.0 * VEH.weight * abs(VEH.mass.z_cm) / VEH.mass.Ixx)


def physical(plant):
    s = plant.state
    assert np.all(np.isfinite(s))
    assert s[2] <= 0.0  # never above the surface
    assert abs(s[6]) < 4.0 and np.all(np.abs(s[7:9]) < 3.0)  # m/s
    # rad/s: roll within what the keel explains (test_an_hour_of_bang_bang_keeps_the_roll...),
    # pitch and yaw rates ≤ 0.4 when steady
    assert abs(s[9]) < 1.25 * P_KEEL and np.all(np.abs(s[10:12]) < 2.0)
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


@pytest.mark.slow
def test_an_hour_of_bang_bang_keeps_the_roll_within_what_the_keel_explains():
    # Full elevator at full thrust loops the vehicle (q ≈ 0.33 rad/s, a loop every ≈ 19 s), and
    # in every inverted pass its 2.1 cm keel rolls it upright, as fast as P_KEEL = 5.2 rad/s.
    # Without roll damping (T4.5's zero roll row) each loop added energy: |p| reached 7.7–13.6
    # rad/s (RMS 3.3–4.4) in this hour, 20.7 through the plant's actuator. With K_up (hull and
    # duct skin friction, ζ ≈ 0.01: a free roll decays by e in ≈ 40 s) the roll energy stays at
    # the keel's. Bound: |p| < 1.25 P_KEEL = 6.5 rad/s, i.e. ½ I_xx p² < 1.56 × 2 W|z_G|, the
    # 56 % for the work of the other roll moments (the heel moment of a full turn, m|z_G| u r ≈
    # 10 N·m over half a roll, is 13 % of 2 W|z_G|); RMS below half of P_KEEL. Measured (seeds
    # 3, 5, 7): max 5.2–5.3 rad/s, RMS 1.3–1.35. The duct jumps between ±15° here (no actuator):
    # harsher than the plant's 15°/s (max 4.7 there).
    model = build_model(VEH)
    advance = make_stepper(model, 0.01)
    rng = np.random.default_rng(3)
    s = tuple(frames.initial_state(depth=10.0, speed=1.5).tolist())  # no surface: z enters no force
    roll = []
    for _ in range(720):  # an hour, deflections changed every 5 s, full thrust
        r, e = rng.choice([-MAX, MAX], size=2)
        for _tick in range(50):
            s = advance(s, 1.0, r, e, 10)
            roll.append(s[9])
    assert np.all(np.isfinite(s))
    roll = np.abs(roll)
    np.testing.assert_allclose(P_KEEL, 5.24, rtol=0.01)
    assert roll.max() < 1.25 * P_KEEL
    assert np.sqrt(np.mean(roll**2)) < 0.5 * P_KEEL


def test_full_rudder_turns_heel_the_vehicle_no_more_than_the_turn_explains():
    # Rudder-only bang-bang (elevator 0, the field's rudder steps at full deflection): in a
    # steady turn the heel moment m|z_G| u r balances the keel W|z_G| φ, so φ_s = u r / g,
    # whatever z_G. A switch from +φ_s to −φ_s swings a lightly damped roll at most to 3 φ_s.
    # Measured over 10 min: |φ| ≤ 6.7° against 3 max(u r)/g = 15°; undamped it reached 12°.
    plant = NonlinearPlant(VEH, frames.initial_state(depth=30.0, speed=1.5), h=0.01)
    rng = np.random.default_rng(4)
    phi, ur = [], []
    for _ in range(120):
        r = rng.choice([-MAX, MAX])
        for _tick in range(10):
            plant.step(0.5, 1.0, r, 0.0)
            s = plant.state
            phi.append(abs(s[3]))
            ur.append(abs(s[6] * s[11]))
    bound = 3.0 * max(ur) / VEH.water.g
    assert 0.05 < bound < 0.35
    assert max(phi) < bound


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
