"""The field twin ``caribou_field`` (issue 25): its linearisation against T9.3's day-2 sets, the
tailcone's position-check swing, the 2003 sensor model's rate delay and noise, and the §11
straight run flown on it with A1 and B."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from equivalent_linear import linear_mass_of

from apps.commands.reproduce import THESIS, compare, mission_bands
from apps.launch.mission import load_mission
from vehicle.linear import buildup as lb
from vehicle.linear.plane import plane_tf
from vehicle.model import frames
from vehicle.model.files import load_vehicle
from vehicle.model.params import Sensors
from vehicle.sim.plant import NonlinearPlant
from vehicle.sim.sensors import NavSensors, make_sensors

TWIN = load_vehicle("caribou_field")
EXT = load_vehicle("caribou_extended")
DEG = math.pi / 180.0
#: T9.3's day-2 sets and their speeds (m/s); the sets are in the vehicle files as published.
C_SETS = {"C1_0": 1.0, "C1_3": 1.3, "C1_5": 1.5, "C2_0": 2.0}


def _linearised(veh, U):
    """What `auv model linearize --speed U` gives, as a linear set (trim thrust)."""
    T, pct = lb.trim_thrust(veh, U)
    b = lb.analytic_buildup(lb.inputs_from_vehicle(veh), U, T)
    return lb.linear_set_from_buildup(b, veh, pct)


def _root_errors(got, want):
    got, want = np.sort_complex(got), np.sort_complex(want)
    assert got.size == want.size
    return [abs(g - w) / abs(w) if abs(w) > 1e-9 else abs(g) for g, w in
            zip(got, want, strict=True)]


@pytest.mark.parametrize("name", list(C_SETS))
@pytest.mark.parametrize("plane", ["yaw", "pitch", "depth"])
def test_linearisation_gives_the_day2_sets_poles_and_zeros_within_10pct(name, plane):
    lin = _linearised(TWIN, C_SETS[name])
    got = plane_tf(lin, linear_mass_of(TWIN), plane)
    want = plane_tf(TWIN.linear_sets[name], TWIN.linear_mass, plane)  # T9.3
    errs = _root_errors(got.poles(), want.poles()) + _root_errors(got.zeros(), want.zeros())
    assert max(errs) < 0.10, (name, plane, got.poles(), want.poles(), got.zeros(), want.zeros())


def test_the_nonlinear_model_has_the_twins_coefficients():
    # the build-up's non-crossflow parts are the slopes of the nonlinear model itself
    # (`auv model linearize --numeric`): the changed coefficients act in the simulator
    from vehicle.linear.numeric import numeric_coefficients

    T, pct = lb.trim_thrust(TWIN, 1.5)
    b = lb.analytic_buildup(lb.inputs_from_vehicle(TWIN), 1.5, T).totals(crossflow=False)
    n = numeric_coefficients(TWIN, 1.5, pct)
    for k, v in b.items():
        np.testing.assert_allclose(n[k], v, rtol=0.005, err_msg=k)
    # N_v without crossflow = (N_uv − x_R k) U, k = ½ ρ A_eff C_Lα ≈ 130.2 (§4.5)
    np.testing.assert_allclose(b["Nv"], (-335.0 - (-1.79) * 130.2) * 1.5, rtol=0.01)


def test_the_design_model_does_not_give_the_day2_sets():
    # the premise: caribou_extended (T4.4/T4.5, model A's vehicle) misses C1_5's pitch pair by
    # far more than 10 %, so the twin's changes are what brings it there
    lin = _linearised(EXT, 1.5)
    got = plane_tf(lin, linear_mass_of(EXT), "pitch").poles()
    want = plane_tf(EXT.linear_sets["C1_5"], EXT.linear_mass, "pitch").poles()
    assert max(_root_errors(got, want)) > 0.3


def test_the_twin_changes_only_the_documented_coefficients():
    diff = {k for k in type(EXT.coefficients).__dataclass_fields__
            if getattr(EXT.coefficients, k) != getattr(TWIN.coefficients, k)}
    assert diff == {"Muw", "Nuv"}
    assert TWIN.coefficients.Muw == -TWIN.coefficients.Nuv  # one body-lift moment
    mass = {k for k in ("m", "x_cm", "z_cm", "Ixx", "Iyy", "Izz")
            if getattr(EXT.mass, k) != getattr(TWIN.mass, k)}
    assert mass == {"z_cm", "Iyy", "Izz"}
    assert TWIN.mass.Izz == 548.0  # T9.3 day 2


def _mission_plant(overrides):
    """The plant the simulator app builds for straight_run with ``overrides`` (its faults)."""
    sim = next(a for a in load_mission("straight_run", overrides).apps if a.kind == "sim").config
    veh = load_vehicle(sim.vehicle)
    state0 = frames.initial_state(depth=4.0, heading_deg=280.0, speed=1.4)
    return NonlinearPlant(veh, state0, h=sim.physics_step,
                          preset=None if sim.faults == "none" else sim.faults,
                          rudder_offset_deg=sim.rudder_offset_deg,
                          position_check=sim.position_check, sensors=sim.sensors == "vehicle")


def test_position_check_swing_period_and_amplitude_on_the_twin():
    plant = _mission_plant(["vehicle=caribou_field"])
    tc = plant.tailcone
    assert tc.check_enabled and tc.rudder_offset == pytest.approx(-6.0 * DEG)
    t, swing = [], []
    for k in range(1, 451):  # 45 s at the 10 Hz loop; a command that keeps moving a little
        cmd = 6.0 * DEG + 1.0 * DEG * math.sin(2.0 * math.pi * 0.1 * k / 7.0)
        plant.step(0.1, 0.58, cmd, 0.0)
        t.append(plant.t)
        swing.append((tc.rudder - tc.rudder_offset - cmd) / DEG)
    t, swing = np.array(t), np.array(swing)
    starts = t[1:][(swing[1:] < -5.0) & (swing[:-1] >= -5.0)]
    np.testing.assert_allclose(np.diff(starts), 10.0, atol=0.11)  # §11.1: every 10 s
    for s in starts:
        dip = swing[(t >= s - 0.5) & (t < s + 2.0)].min()
        assert -11.5 < dip < -8.5  # "about −10°" (§11.1), through the §7 duct dynamics
    between = (t > starts[0] + 2.5) & (t < starts[1] - 0.5)
    assert np.abs(swing[between]).max() < 1.0  # corrected in between


def test_a_mission_turns_a_single_fault_off_and_the_design_vehicle_has_no_swing():
    assert not _mission_plant(["vehicle=caribou_field", "apps.sim.position_check=false"]
                              ).tailcone.check_enabled
    no_offset = _mission_plant(["vehicle=caribou_field", "apps.sim.rudder_offset_deg=0"])
    assert no_offset.tailcone.rudder_offset == 0.0 and no_offset.tailcone.check_enabled
    assert _mission_plant(["vehicle=caribou_field", "apps.sim.sensors=ideal"]).sensors is None
    ext = _mission_plant([]).tailcone  # caribou_extended: the −6° offset only, as before
    assert not ext.check_enabled and ext.rudder_offset == pytest.approx(-6.0 * DEG)


def _feed(sensors, heading, pitch, dt=0.1):
    out = []
    for k, (h, p) in enumerate(zip(heading, pitch, strict=True)):
        out.append(sensors.publish(k * dt, {"NAV_HEADING": h % 360.0, "NAV_PITCH": p,
                                            "NAV_YAW_RATE": 99.0, "NAV_PITCH_RATE": 99.0,
                                            "NAV_DEPTH": 4.0, "ACTUAL_RUDDER": 1.0,
                                            "ACTUAL_ELEVATOR": 2.0}))
    return out


def test_differenced_rate_lags_by_the_posting_delay_plus_half_a_sample():
    s = make_sensors(TWIN.sensors)
    assert isinstance(s, NavSensors) and TWIN.sensors.delay == pytest.approx(0.2)
    t = 0.1 * np.arange(1200)
    w = 2.0 * math.pi / 20.0
    heading = 355.0 + 8.0 * np.sin(w * t)  # crosses north: the difference is wrapped
    pitch = 3.0 * np.cos(w * t)
    out = _feed(s, heading, pitch)
    yaw = np.array([o["NAV_YAW_RATE"] for o in out])
    prate = np.array([o["NAV_PITCH_RATE"] for o in out])
    assert all("ACTUAL_RUDDER" not in o and "ACTUAL_ELEVATOR" not in o for o in out)
    lags = np.arange(0.0, 0.6, 0.005)
    sel = t > 5.0

    def best_lag(measured, rate_of):
        err = [np.mean((measured[sel] - rate_of(t[sel] - lag)) ** 2) for lag in lags]
        return lags[int(np.argmin(err))]

    lag_y = best_lag(yaw, lambda tt: 8.0 * w * np.cos(w * tt))
    lag_p = best_lag(prate, lambda tt: -3.0 * w * np.sin(w * tt))
    np.testing.assert_allclose([lag_y, lag_p], 0.25, atol=0.011)  # 0.2 s + 0.05 s
    # and the heading itself is 0.2 s old
    hd = np.array([o["NAV_HEADING"] for o in out])
    np.testing.assert_allclose(hd[sel], (355.0 + 8.0 * np.sin(w * (t[sel] - 0.2))) % 360.0,
                               atol=1e-9)


def test_differenced_rate_noise_is_the_angle_noise_times_sqrt2_over_dt():
    rng = np.random.default_rng(7)
    s = NavSensors(Sensors(rates="differenced", sample_hz=10.0))
    sigma = 0.1  # deg
    out = _feed(s, 280.0 + sigma * rng.standard_normal(4000), sigma * rng.standard_normal(4000))
    yaw = np.array([o["NAV_YAW_RATE"] for o in out[1:]])
    np.testing.assert_allclose(np.std(yaw), math.sqrt(2.0) * sigma / 0.1, rtol=0.05)
    assert all("ACTUAL_RUDDER" in o for o in out)  # duct angle measured by default


def test_ideal_sensors_change_nothing():
    assert make_sensors(Sensors()) is None and EXT.sensors.ideal
    plant = NonlinearPlant(TWIN, frames.initial_state(depth=4.0, speed=1.4), sensors=False)
    assert "ACTUAL_RUDDER" in plant.nav()
    assert "ACTUAL_RUDDER" not in NonlinearPlant(TWIN, frames.initial_state(depth=4.0)).nav()


def test_compare_against_the_thesis():
    table = {g: {"straight_run": dict(THESIS[g])} for g in ("A1", "B")}
    doc = compare(table)
    assert all(ok for _text, ok in doc["checks"])
    np.testing.assert_allclose(doc["a1_over_b"]["depth_m"], (5.0, 5.0))  # T11.1: 50 / 10 cm
    table["B"]["heading_change"] = {"heading_deg": 4.0, "pitch_deg": 1.0, "depth_m": 0.5}
    doc = compare(table)
    assert doc["t11"]["B"]["depth_m"] == 0.5  # the worst mission
    assert [text.split(":")[0] for text, ok in doc["checks"] if not ok] == [
        "B heading_deg", "B depth_m", "A1/B depth_m"]


@pytest.mark.slow
@pytest.mark.parametrize("gains", ["A1", "B"])
def test_straight_run_flies_to_the_end_on_the_twin(gains, tmp_path):
    from apps.commands.reproduce import RECORD
    from apps.launch.flights import fly

    res, log = fly("straight_run", ["vehicle=caribou_field", f"gains={gains}"], tmp_path,
                   record=RECORD)
    assert res.ok and log["MISSION_DONE"].values[-1] in (True, "true")
    assert "ACTUAL_RUDDER" not in log  # §12: no duct-angle measurement
    h = log["NAV_HEADING"]
    assert h.times[-1] > 299.0
    bands = mission_bands(log, 30.0)
    assert all(np.isfinite(v) and v > 0 for v in bands.values())
    # the published yaw rate is the difference of the published headings (10 Hz)
    yr = log["NAV_YAW_RATE"]
    hv = np.asarray(h.values, float)
    diff = ((np.diff(hv) + 180.0) % 360.0 - 180.0) / np.diff(h.times)
    np.testing.assert_allclose(np.asarray(yr.values, float)[-100:], diff[-100:], atol=1e-3)


@pytest.mark.parametrize("argv, msg", [
    (["--gains", "A1", "Z9"], r"no gain set 'Z9' \(available: A1, A2, B\)"),
    (["--settle-s", "400"], r"--settle-s 400: expected seconds in \[0, 300\)"),
    (["--vehicle", "no_such_boat"], r"no such vehicle file"),
    (["--design", "/nonexistent/fd"], r"--design /nonexistent/fd: no forward-design report"),
])
def test_reproduce_usage_errors(capsys, tmp_path, argv, msg):
    from apps import cli

    assert cli.main(["reproduce", "t11", "--out", str(tmp_path), *argv]) == 2
    assert re.search(msg, capsys.readouterr().err)


def test_design_gains_fly_the_reports_vehicle_file_and_low_pass(tmp_path):
    import json

    from apps.commands.reproduce import design_gains

    (tmp_path / "caribou_extended_forward.yaml").write_text("name: x\n")
    (tmp_path / "forward_design.json").write_text(json.dumps({
        "gains_name": "new", "desired_rate_tau_s": 0.6, "truth": "nonlinear caribou_field",
        "files": ["fit_yaw.json", "caribou_extended_forward.yaml"]}))
    name, over, truth = design_gains(tmp_path)
    vfile = (tmp_path / "caribou_extended_forward.yaml").resolve()
    assert name == "new" and truth == "nonlinear caribou_field"
    assert over == [f"apps.heading.vehicle={vfile}", f"apps.pitch.vehicle={vfile}",
                    f"apps.depth.vehicle={vfile}", "apps.pitch.desired_rate_tau_s=0.6"]
