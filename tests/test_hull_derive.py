"""Derived vehicles (vehicle.hull.derive): mass, tailcone, propeller, stability."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from reference_physics import surge_rise_time

from vehicle.hull.derive import (
    LINEAR_SET_NAME,
    NET_BUOYANCY_KG,
    derive_vehicle,
    render_vehicle_file,
)
from vehicle.hull.geometry import EXTENDED_MIDBODY, SHORT_MIDBODY
from vehicle.linear.plane import plane_summary
from vehicle.model.files import load_vehicle
from vehicle.model.propulsion import steady_speed

PAYLOAD_05 = SHORT_MIDBODY + 0.5  # a 0.5 m payload section in the short hull


@pytest.fixture(scope="module")
def payload():
    return derive_vehicle(PAYLOAD_05)


@pytest.fixture(scope="module")
def extended():
    return derive_vehicle(EXTENDED_MIDBODY)


@pytest.fixture(scope="module")
def short():
    return derive_vehicle(SHORT_MIDBODY)


@pytest.fixture(scope="module")
def payload_file(payload, tmp_path_factory):
    path = tmp_path_factory.mktemp("derived") / "payload.yaml"
    path.write_text(render_vehicle_file(payload, "test"), encoding="utf-8")
    return path


def test_file_loads_back_to_the_same_vehicle(payload, payload_file):
    veh = load_vehicle(payload_file)
    assert dataclasses.replace(veh, path="") == dataclasses.replace(payload.vehicle, path="")
    text = payload_file.read_text(encoding="utf-8")
    # Every coefficient line carries its source and formula.
    lines = [ln for ln in text.splitlines() if ln.startswith("  ") and "# [" in ln]
    assert len(lines) == 41
    assert "Command: test" in text


def test_default_mass_properties(payload):
    v, g = payload.vehicle, payload.geometry
    np.testing.assert_allclose(v.mass.m, g["displaced_mass_kg"] - NET_BUOYANCY_KG, rtol=1e-12)
    np.testing.assert_allclose(v.hydrostatics.net_buoyancy, NET_BUOYANCY_KG, rtol=1e-9)
    np.testing.assert_allclose(v.buoyancy - v.weight, NET_BUOYANCY_KG * v.water.g, rtol=1e-9)
    np.testing.assert_allclose([v.mass.x_cm, v.hydrostatics.x_cv], g["x_cv"], rtol=1e-12)
    assert v.mass.z_cm == -0.021  # T2.2
    # Parallel-axis: inertia about the origin = about the centre (scaled) + m (x² + z²).
    scale = v.mass.m / g["displaced_mass_kg"]
    np.testing.assert_allclose(v.mass.Iyy, scale * g["Iyy_cv_kgm2"]
                               + v.mass.m * (v.mass.x_cm**2 + v.mass.z_cm**2), rtol=1e-12)
    assert v.mass.Iyy > v.mass.Izz > scale * g["Iyy_cv_kgm2"]


def test_given_mass_sets_the_net_buoyancy(extended):
    # §6.3's m = 632 kg in the extended hull that displaces ≈ 644 kg: 11.6 kg net buoyancy.
    dv = derive_vehicle(EXTENDED_MIDBODY, mass=632.0, x_cm=0.09, z_cm=-0.015)
    v = dv.vehicle
    np.testing.assert_allclose(v.hydrostatics.net_buoyancy,
                               extended.geometry["displaced_mass_kg"] - 632.0, rtol=1e-12)
    assert 10.0 < v.hydrostatics.net_buoyancy < 13.0
    assert (v.mass.m, v.mass.x_cm, v.mass.z_cm) == (632.0, 0.09, -0.015)
    assert v.linear_mass.m == 632.0 and v.linear_mass.xcm == 0.09
    with pytest.raises(ValueError, match="net buoyancy .* would exceed ±100 kg"):
        derive_vehicle(EXTENDED_MIDBODY, mass=500.0)
    with pytest.raises(ValueError, match="mass must be positive"):
        derive_vehicle(EXTENDED_MIDBODY, mass=-1.0)


def test_tailcone_positions_match_the_moment_arms(short, extended):
    # T5.2 / T5.4 moment arms: duct 1.27 / 1.79 m, propeller 1.26 / 1.78 m (caribou.md §4).
    np.testing.assert_allclose(short.vehicle.duct.x, -1.27, rtol=0.01)
    np.testing.assert_allclose(short.vehicle.propeller.x, -1.26, rtol=0.01)
    np.testing.assert_allclose(extended.vehicle.duct.x, -1.79, rtol=0.01)
    np.testing.assert_allclose(extended.vehicle.propeller.x, -1.78, rtol=0.01)
    np.testing.assert_allclose(extended.vehicle.geometry.length, 3.63, rtol=1e-9)  # §2


def test_one_propeller_for_every_payload(short, payload, extended):
    # Calibrated on the extended (field-test) hull: 1.5 m/s at 60 %, 10 s rise (§4.5.2).
    ext = extended.vehicle
    np.testing.assert_allclose(steady_speed(0.6, ext), 1.5, rtol=1e-9)
    np.testing.assert_allclose(surge_rise_time(0.6, ext), 10.0, rtol=1e-4)
    for dv in (short, payload):
        p, q = dv.vehicle.propeller, ext.propeller
        assert (p.p1, p.p2, p.D, p.n_max) == (q.p1, q.p2, q.D, q.n_max)
    # Same propeller, less drag: both shorter hulls are a little faster. With the thesis's one
    # c_sf the axial drag grows with the payload (T4.2 −13.8 → T4.4 −15.0 kg/m), and the
    # 0.5 m payload lies between.
    fast = [steady_speed(0.6, dv.vehicle) for dv in (short, payload)]
    assert 1.55 > fast[0] > fast[1] > 1.5
    xuu = [dv.derivation.coefficients["Xuu"] for dv in (short, payload, extended)]
    assert xuu[0] > xuu[1] > xuu[2]


def test_linear_set_and_linear_mass(payload):
    v = payload.vehicle
    lin = v.linear_sets[LINEAR_SET_NAME]
    c = v.coefficients
    assert lin.U == 1.5 and 55.0 < lin.thrust_pct < 65.0
    assert (lin.yaw.Yvdot, lin.yaw.Nrdot, lin.yaw.Izz) == (c.Yvdot, c.Nrdot, v.mass.Izz)
    assert (lin.pitch.Zwdot, lin.pitch.Mqdot, lin.pitch.Iyy) == (c.Zwdot, c.Mqdot, v.mass.Iyy)
    lm = v.linear_mass
    assert (lm.m, lm.xcm, lm.Yrdot, lm.Zqdot) == (v.mass.m, v.mass.x_cm, c.Yrdot, c.Zqdot)


@pytest.mark.parametrize("which", ["short", "payload", "extended"])
def test_linear_models_open_loop_stable_at_1_5(which, request):
    dv = request.getfixturevalue(which)
    v = dv.vehicle
    lin = v.linear_sets[LINEAR_SET_NAME]
    yaw = plane_summary(lin, v.linear_mass, "yaw")
    poles = np.sort_complex(yaw.tf.poles())
    # ψ/δr: one free integrator (heading) and two stable sway–yaw poles; C > 0 (§9.4).
    np.testing.assert_allclose(poles[-1], 0.0, atol=1e-9)
    assert np.all(poles[:-1].real < -0.1)
    assert yaw.stability_factor > 0.0
    pitch = plane_summary(lin, v.linear_mass, "pitch")
    assert np.all(pitch.tf.poles().real < -0.1)
    # Rudder and elevator signs as the linear tables give them (caribou.md §1).
    assert yaw.steady_state < 0.0 and pitch.steady_state < 0.0


def test_extended_buildup_against_T5_3(extended):
    # T5.3 (U = 1.5 m/s): Y_v −501, Y_r 308, Y_δr 294 + T_p, N_δr −524 − 1.78 T_p.
    lin = extended.vehicle.linear_sets[LINEAR_SET_NAME].yaw
    tp = extended.notes["trim_thrust_N"]
    np.testing.assert_allclose(lin.Yv, -501.0, rtol=0.03)
    np.testing.assert_allclose(lin.Yr, 308.0, rtol=0.03)
    np.testing.assert_allclose(lin.Ydr, 294.0 + tp, rtol=0.03)
    np.testing.assert_allclose(lin.Ndr, -524.0 - 1.78 * tp, rtol=0.03)
    # N_r: with the tables' sign of Y_rdot (the default) the added-mass part N_ur U = Y_rdot U
    # is T5.3's +86, and the whole of T5.3's N_r = −597 comes back: crossflow −62, tailcone
    # −621 (caribou.md §5). With the formula's sign (--cross-terms physical) it would be −86.
    parts = extended.notes["buildup_parts"]["Nr"]
    np.testing.assert_allclose(parts["added_mass"], 86.0, rtol=0.05)
    np.testing.assert_allclose(parts["crossflow"], -62.0, rtol=0.05)
    np.testing.assert_allclose(parts["tailcone"], -621.0, rtol=0.02)
    np.testing.assert_allclose(lin.Nr, -597.0, rtol=0.02)
    np.testing.assert_allclose(lin.Yv, -501.0, rtol=0.03)
    np.testing.assert_allclose(lin.Nv, -275.0, rtol=0.03)  # N_uv U = −615 (T5.3 −620)


def test_nonlinear_open_loop_straight_run(payload):
    # The derived 0.5 m-payload vehicle in the nonlinear model: 60 % thrust, duct centred,
    # from a disturbed start (sway, yaw rate, heave, pitch rate) — it settles to a straight run.
    from vehicle.model.dynamics import build_model
    from vehicle.model.integrate import simulate

    model = build_model(payload.vehicle)
    state0 = np.zeros(12)
    state0[6:] = [1.5, 0.1, 0.05, 0.0, 0.02, 0.05]
    traj = simulate(state0, (0.6, 0.0, 0.0), model, h=0.05, n_steps=3000)  # 150 s
    end = traj[-1]
    np.testing.assert_allclose(end[6], steady_speed(0.6, payload.vehicle), rtol=0.02)
    np.testing.assert_allclose(end[[7, 11]], 0.0, atol=1e-3)  # v, r decayed
    assert abs(end[10]) < 1e-3  # pitch rate settled
    assert np.all(np.isfinite(traj))
