"""Propeller law and calibration, duct forces against the linear build-up, roll compensation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from reference_physics import duct_forces, surge_rise_time

from vehicle.model import propulsion as P
from vehicle.model.files import load_vehicle

EXT = load_vehicle("caribou_extended")
SHORT = load_vehicle("caribou_short")


def test_thrust_law_and_clipping():
    rho, D = 1025.0, 0.375
    n = 500 / 60 * 0.6
    u = 1.2
    J = u * (1 - 0.1) / (n * D)
    kt = EXT.propeller.p1 - EXT.propeller.p2 * J  # §4.5.2
    np.testing.assert_allclose(P.propeller_thrust(u, 0.6, EXT), kt * rho * n * n * D**4,
                               rtol=1e-12)
    assert P.propeller_thrust(1.0, 0.0, EXT) == 0.0
    assert P.propeller_thrust(0.0, 1.7, EXT) == P.propeller_thrust(0.0, 1.0, EXT)
    assert P.propeller_thrust(0.0, -0.3, EXT) == 0.0


@pytest.mark.parametrize("veh", [EXT, SHORT], ids=["ext", "short"])
def test_calibration_reproduces_targets_and_the_file_values(veh):
    p1, p2 = P.calibrate_propeller(veh, speed=1.5, thrust=0.6, rise=10.0)
    cal = dataclasses.replace(veh, propeller=dataclasses.replace(veh.propeller, p1=p1, p2=p2))
    np.testing.assert_allclose(P.steady_speed(0.6, cal), 1.5, rtol=1e-10)
    np.testing.assert_allclose(surge_rise_time(0.6, cal), 10.0, rtol=1e-4)
    # quadratic drag: steady speed exactly proportional to n (T9.3 field speeds)
    np.testing.assert_allclose([P.steady_speed(t, cal) for t in (0.4, 0.8)], [1.0, 2.0],
                               rtol=1e-10)
    # the YAML carries these values to 4 digits
    np.testing.assert_allclose([veh.propeller.p1, veh.propeller.p2], [p1, p2], rtol=2e-4)
    for thrust, speed in ((0.4, 1.0), (0.6, 1.5), (0.8, 2.0)):
        np.testing.assert_allclose(P.steady_speed(thrust, veh), speed, rtol=1e-3)
    # the thesis's values give no thrust at the steady advance ratio (the reason to recalibrate)
    j = 1.5 * 0.9 / (500 / 60 * 0.6 * 0.375)
    assert 0.035 - 0.3 * j < 0


def test_rise_time_out_of_reach_is_refused():
    with pytest.raises(ValueError, match="not reachable"):
        P.calibrate_propeller(EXT, rise=60.0)


def test_duct_linear_parts_match_T5_3_and_T5_4():
    # tailcone parts at U = 1.5 m/s, extended (T5.3/T5.4): Y_v,t = -196, Y_r,t = 349,
    # Y_dr,t = 294, N_dr,t = -524 (from -0.5 rho A CLa U etc.)
    U, eps = 1.5, 1e-6

    def d(i, j, **kw):
        nu = np.array([U, 0, 0, 0, 0, 0], dtype=float)
        dr, de = kw.get("dr", 0.0), kw.get("de", 0.0)
        if j is not None:
            nu[j] += eps
        return duct_forces(nu, dr, de, EXT)[i]

    base = d(1, None)
    np.testing.assert_allclose((d(1, 1) - base) / eps, -196, rtol=0.01)
    np.testing.assert_allclose((d(1, 5) - base) / eps, 349, rtol=0.01)
    np.testing.assert_allclose((d(1, None, dr=eps) - base) / eps, 294, rtol=0.01)
    np.testing.assert_allclose((d(5, None, dr=eps) - d(5, None)) / eps, -524, rtol=0.01)
    # pitch plane mirrors yaw: Z_w,t = -196, Z_q,t = -349, Z_de,t = -294, M_de,t = -524
    np.testing.assert_allclose((d(2, 2) - d(2, None)) / eps, -196, rtol=0.01)
    np.testing.assert_allclose((d(2, 4) - d(2, None)) / eps, -349, rtol=0.01)
    np.testing.assert_allclose((d(2, None, de=eps) - d(2, None)) / eps, -294, rtol=0.01)
    np.testing.assert_allclose((d(4, None, de=eps) - d(4, None)) / eps, -524, rtol=0.01)
    # bounded at any flow angle, zero at rest
    assert np.all(duct_forces([0, 0, 0, 0, 0, 0], 0.2, 0.2, EXT) == 0)
    for ang in np.linspace(-math.pi, math.pi, 13):
        f = duct_forces([math.cos(ang), math.sin(ang), 0, 0, 0, 0], 0.26, 0.0, EXT)
        assert np.all(np.isfinite(f)) and abs(f[1]) < 0.5 * 1025 * 0.0498 * (5.1 / 2 + 0.81)


def test_thrust_direction_and_roll_compensation():
    ex, ey, ez = P.duct_direction(0.2, 0.1)
    np.testing.assert_allclose(ex * ex + ey * ey + ez * ez, 1.0, rtol=1e-15)
    assert ey > 0 and ez < 0  # +rudder pushes the tail to port (nose to starboard), +elevator down
    # eq. 3.40 asks for the level-frame angles of the thrust line: the pitch-plane angle
    # atan2(-e_z, e_x) and the yaw-plane ("imposed rudder") angle atan2(e_y, e_x) = atan(tan dr
    # / cos de); at zero roll only the gimbal's rudder changes.
    rng = np.random.default_rng(20)
    for phi in np.concatenate([[0.0], rng.uniform(-1.0, 1.0, 20)]):
        de_d, dr_d = rng.uniform(-0.26, 0.26, 2)
        de, dr = P.roll_compensate(de_d, dr_d, phi)
        e = np.array(P.duct_direction(dr, de))
        rot = np.array([[1, 0, 0], [0, math.cos(phi), -math.sin(phi)],
                        [0, math.sin(phi), math.cos(phi)]])  # body -> roll-levelled axes
        level = rot @ e
        np.testing.assert_allclose([math.atan2(-level[2], level[0]),
                                    math.atan2(level[1], level[0])], [de_d, dr_d], atol=1e-12)
    np.testing.assert_allclose(P.roll_compensate(0.1, 0.2, 0.0),
                               (0.1, math.atan(math.cos(0.1) * math.tan(0.2))), atol=1e-15)
    # rolled 90 deg (starboard down): the level-frame rudder is done by the elevator gimbal
    de, dr = P.roll_compensate(0.0, 0.1, math.pi / 2)
    np.testing.assert_allclose([de, dr], [0.1, 0.0], atol=1e-12)


def test_the_vehicle_files_roll_compensation_switch_reaches_the_plant():
    """``model.roll_compensation: true`` in a vehicle file does what the sim app's switch does."""
    from vehicle.model import frames
    from vehicle.sim.plant import NonlinearPlant

    on = dataclasses.replace(EXT, model=dataclasses.replace(EXT.model, roll_compensation=True))
    s0 = frames.initial_state(depth=10.0, speed=1.5)
    s0[3] = 0.5  # rolled 29° starboard down: eq. 3.40 changes the gimbal angles
    runs = {}
    for name, veh, switch in (("off", EXT, False), ("file", on, False), ("app", EXT, True)):
        plant = NonlinearPlant(veh, s0, h=0.01, roll_compensation=switch)
        plant.step(0.5, 0.6, 0.1, -0.05)
        runs[name] = plant.state.copy()
    np.testing.assert_array_equal(runs["file"], runs["app"])
    assert np.abs(runs["file"] - runs["off"]).max() > 1e-4
