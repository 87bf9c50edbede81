"""6-DOF model: fast paths against a matrix-form reference, the added-mass Coriolis decision
(energy conservation, §4.3.4 relations, Munk moment left out), RK4, determinism, no NaN."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from reference_physics import duct_forces, euler_rates

from vehicle.model import frames as F
from vehicle.model import propulsion as P
from vehicle.model.dynamics import build_model, derivative, kinetic_energy, mass_matrix
from vehicle.model.files import load_vehicle
from vehicle.model.integrate import make_stepper, simulate, simulate_batch

EXT = load_vehicle("caribou_extended")
MODEL = build_model(EXT)


def _reference(state, thrust, rudder, elevator, veh):
    """Independent, slow, matrix-form statement of §6.1 (see vehicle/model/dynamics.py)."""
    x, y, z, phi, th, psi, u, v, w, p, q, r = state
    nu = np.array([u, v, w, p, q, r])
    lin, ang = nu[:3], nu[3:]
    pos_dot = F.rotation_body_to_world(phi, th, psi) @ lin
    eul = euler_rates(phi, th, p, q, r, veh.model.cos_theta_min)
    W, B = veh.weight, veh.buoyancy
    mp, hs, c = veh.mass, veh.hydrostatics, veh.coefficients
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th)
    hydro = np.array([  # eq. 4.4
        (W - B) * st, (B - W) * sf * ct, (B - W) * cf * ct,
        (-W * mp.y_cm + B * hs.y_cv) * cf * ct + (W * mp.z_cm - B * hs.z_cv) * sf * ct,
        (W * mp.x_cm - B * hs.x_cv) * cf * ct + (W * mp.z_cm - B * hs.z_cv) * st,
        (-W * mp.x_cm + B * hs.x_cv) * sf * ct + (-W * mp.y_cm + B * hs.y_cv) * st])
    hull = np.array([
        c.Xuu * u * abs(u),
        c.Yvv * v * abs(v) + c.Yrr * r * abs(r) + c.Yuv * u * v,
        c.Zww * w * abs(w) + c.Zqq * q * abs(q) + c.Zuw * u * w,
        c.Kpp * p * abs(p) + c.Kup * abs(u) * p,
        c.Mww * w * abs(w) + c.Mqq * q * abs(q) + c.Muw * u * w,
        c.Nvv * v * abs(v) + c.Nrr * r * abs(r) + c.Nuv * u * v])
    M = mass_matrix(veh)
    mom = M @ nu
    A = np.diag([-c.Xudot, -c.Yvdot, -c.Zwdot])
    cor = -np.concatenate([np.cross(ang, mom[:3]),
                           np.cross(ang, mom[3:]) + np.cross(lin, mom[:3] - A @ lin)])
    duct = duct_forces(nu, rudder, elevator, veh)
    T = P.propeller_thrust(u, thrust, veh)
    Fv = T * np.array(P.duct_direction(rudder, elevator))
    xp = veh.propeller.x
    thr = np.array([Fv[0], Fv[1], Fv[2], 0.0, -xp * Fv[2], xp * Fv[1]])
    nudot = np.linalg.solve(M, hydro + hull + cor + duct + thr)
    return np.concatenate([pos_dot, eul, nudot])


def _random_states(rng, n):
    return np.column_stack([rng.uniform(-50, 50, (n, 3)), rng.uniform(-0.6, 0.6, (n, 2)),
                            rng.uniform(-4, 4, n), rng.uniform(-0.5, 2.5, n),
                            rng.uniform(-0.4, 0.4, (n, 2)), rng.uniform(-0.5, 0.5, (n, 3))])


def test_fast_and_batched_rhs_match_the_reference():
    rng = np.random.default_rng(10)
    states = _random_states(rng, 40)
    inputs = np.column_stack([rng.uniform(0, 1, 40), rng.uniform(-0.26, 0.26, (40, 2))])
    ref = np.array([_reference(s, *i, EXT) for s, i in zip(states, inputs, strict=True)])
    single = np.array([derivative(s, tuple(i), MODEL) for s, i in zip(states, inputs,
                                                                       strict=True)])
    batch = derivative(states, tuple(inputs.T), MODEL)
    np.testing.assert_allclose(single, ref, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(batch, ref, rtol=1e-9, atol=1e-11)
    short = load_vehicle("caribou_short")
    s = states[0]
    np.testing.assert_allclose(derivative(s, (0.5, 0.1, -0.1), build_model(short)),
                               _reference(s, 0.5, 0.1, -0.1, short), rtol=1e-9, atol=1e-11)


def test_mass_matrix_symmetric_positive_and_couplings():
    M = MODEL.M
    np.testing.assert_allclose(M, M.T, atol=0)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    np.testing.assert_allclose(MODEL.Minv @ M, np.eye(6), atol=1e-12)
    # yaw plane entries of eq. 5.62: m - Yvdot, m xcm - Yrdot, Izz - Nrdot
    np.testing.assert_allclose([M[1, 1], M[1, 5], M[5, 5]],
                               [632 + 632, 632 * 0.09 - 57.1, 469 + 458], rtol=1e-12)
    # pitch plane (eq. 5.104): -(m xcm + Zqdot), and the m zcm surge-pitch coupling
    np.testing.assert_allclose([M[2, 4], M[0, 4]], [-(632 * 0.09 - 57.1), 632 * -0.021],
                               rtol=1e-12)
    bad = dataclasses.replace(EXT, coefficients=dataclasses.replace(EXT.coefficients,
                                                                    Nvdot=50.0))
    with pytest.raises(ValueError, match="must be symmetric"):
        build_model(bad)


def _conservative(veh, munk_in_lift: bool):
    """Vehicle with damping, lift, restoring and thrust removed (added masses kept)."""
    c = veh.coefficients
    zero = {f.name: 0.0 for f in dataclasses.fields(c)
            if not f.name.endswith("dot")}
    if munk_in_lift:  # body-lift moments equal to exactly the Munk moment C_A leaves out
        zero.update(Muw=c.Xudot - c.Zwdot, Nuv=c.Yvdot - c.Xudot)
    return dataclasses.replace(
        veh, coefficients=dataclasses.replace(c, **zero),
        hydrostatics=dataclasses.replace(veh.hydrostatics, net_buoyancy=0.0,
                                         x_cv=veh.mass.x_cm, y_cv=veh.mass.y_cm,
                                         z_cv=veh.mass.z_cm),
        duct=dataclasses.replace(veh.duct, area_eff=0.0))


def test_added_mass_coriolis_conserves_kinetic_energy():
    model = build_model(_conservative(EXT, munk_in_lift=True))
    rng = np.random.default_rng(11)
    # instantaneous: the power of the Coriolis-centripetal forces is zero
    for s in _random_states(rng, 20):
        nudot = derivative(s, (0.0, 0.1, -0.2), model)[6:]
        power = s[6:] @ (model.M @ nudot)
        assert abs(power) < 1e-9 * (1 + kinetic_energy(s, model))
    # integrated: 60 s of tumbling keeps 1/2 nu' M nu
    s0 = np.array([0, 0, 0, 0.1, 0.2, 0.3, 1.5, 0.3, -0.2, 0.4, 0.2, -0.3])
    traj = simulate(s0, (0.0, 0.0, 0.0), model, 0.01, 6000)
    e = np.array([kinetic_energy(s, model) for s in traj[::100]])
    np.testing.assert_allclose(e, e[0], rtol=1e-7)
    assert np.ptp(traj[:, 9]) > 0.1  # it did tumble


def test_munk_moment_is_left_out_and_body_lift_used_as_published():
    # Without the Munk moment in the lift, energy is NOT conserved: C_A really lacks it.
    model = build_model(_conservative(EXT, munk_in_lift=False))
    s = np.array([0, 0, 0, 0, 0, 0, 1.5, 0.0, 0.1, 0, 0, 0])
    tau = model.M @ derivative(s, (0.0, 0.0, 0.0), model)[6:]
    np.testing.assert_allclose(tau, 0.0, atol=1e-9)  # no u*w pitch moment from C_A
    full = build_model(EXT)
    s2 = s.copy()
    s2[8] = 0.0
    tau_w = full.M @ (derivative(s, (0, 0, 0), full)[6:] - derivative(s2, (0, 0, 0), full)[6:])
    # The pitch moment from w at speed u: M_uw·u·w + M_w|w|·w|w| + duct (T4.5, §4.5)
    duct = duct_forces([1.5, 0, 0.1, 0, 0, 0], 0, 0, EXT)[4]
    expect = 413.0 * 1.5 * 0.1 + 33.0 * 0.01 + duct
    np.testing.assert_allclose(tau_w[4], expect, rtol=1e-9)


def _coriolis_added(veh, nu):
    """Added-mass part of the model's Coriolis forces: total minus Fossen's explicit C_RB."""
    model = build_model(_conservative(veh, munk_in_lift=False))
    nu = np.asarray(nu, dtype=float)
    tau = model.M @ derivative(np.concatenate([np.zeros(6), nu]), (0, 0, 0), model)[6:]
    m, rg = veh.mass.m, np.array([veh.mass.x_cm, veh.mass.y_cm, veh.mass.z_cm])
    v, w = nu[:3], nu[3:]
    inertia = np.diag([veh.mass.Ixx, veh.mass.Iyy, veh.mass.Izz])
    crb = np.concatenate([m * (np.cross(w, v) + np.cross(w, np.cross(w, rg))),
                          np.cross(w, inertia @ w) + m * np.cross(rg, np.cross(w, v))])
    return tau + crb


@pytest.mark.parametrize("veh", [EXT, load_vehicle("caribou_short")], ids=["ext", "short"])
def test_added_mass_cross_terms_follow_section_4_3_4(veh):
    c = veh.coefficients
    idx = dict(zip("uvwpqr", range(6), strict=True))
    row = dict(zip("XYZKMN", range(6), strict=True))

    def coef(rw, a, b):
        def tau(**kw):
            nu = np.zeros(6)
            for k, val in kw.items():
                nu[idx[k]] = val
            return _coriolis_added(veh, nu)[row[rw]]
        if a == b:
            return tau(**{a: 1.0})
        return tau(**{a: 1.0, b: 1.0}) - tau(**{a: 1.0}) - tau(**{b: 1.0})

    relations = {  # §4.3.4
        ("X", "w", "q"): c.Zwdot, ("X", "q", "q"): c.Zqdot, ("X", "v", "r"): -c.Yvdot,
        ("X", "r", "r"): -c.Yrdot, ("Y", "u", "r"): c.Xudot, ("Y", "w", "p"): -c.Zwdot,
        ("Y", "p", "q"): -c.Zqdot, ("Z", "u", "q"): -c.Xudot, ("Z", "v", "p"): c.Yvdot,
        ("Z", "r", "p"): c.Yrdot, ("M", "u", "q"): -c.Zqdot, ("M", "v", "p"): -c.Yrdot,
        ("M", "r", "p"): c.Kpdot - c.Nrdot, ("N", "u", "r"): c.Yrdot, ("N", "w", "p"): c.Zqdot,
        # §4.3.4 prints N_pq = K_pdot - M_qdot; Euler's equations for the added inertia give the
        # opposite sign, (I_x,A - I_y,A) pq = (M_qdot - K_pdot) pq, as Prestero (2001) has it.
        ("N", "p", "q"): c.Mqdot - c.Kpdot,
        # Munk moment left out of C_A:
        ("M", "u", "w"): 0.0, ("N", "u", "v"): 0.0,
    }
    for (rw, a, b), expect in relations.items():
        np.testing.assert_allclose(coef(rw, a, b), expect, atol=1e-9, err_msg=f"{rw}_{a}{b}")
    # The table entries the model overrides (opposite sign to the relations, T4.3/T4.5):
    assert c.Xwq == pytest.approx(-c.Zwdot) and c.Xvr == pytest.approx(c.Yvdot)
    assert c.Ywp == pytest.approx(c.Zwdot) and c.Zvp == pytest.approx(-c.Yvdot)
    assert c.Npq == pytest.approx(c.Kpdot - c.Mqdot)


def test_compiled_stepper_matches_the_vectorised_rk4_and_converges():
    rng = np.random.default_rng(12)
    s = _random_states(rng, 1)[0]
    inp = (0.6, 0.1, -0.05)
    adv = make_stepper(MODEL, 0.01)
    fast = np.array(adv(tuple(s), *inp, 1))
    vectorised = simulate_batch(s[None, :], inp, MODEL, 0.01, 1, record=False)[0]
    np.testing.assert_allclose(fast, vectorised, rtol=1e-12, atol=1e-13)
    # fourth order: halving the step cuts the 2 s error by ~16
    def end(h):
        return simulate(s, inp, MODEL, h, round(2.0 / h))[-1]
    e1 = np.abs(end(0.1) - end(0.0125)).max()
    e2 = np.abs(end(0.05) - end(0.0125)).max()
    assert 10.0 < e1 / e2 < 22.0
    with pytest.raises(ValueError, match="positive"):
        make_stepper(MODEL, 0.0)


def test_batch_matches_single_vehicles():
    rng = np.random.default_rng(13)
    states = _random_states(rng, 5)
    thrust, rud = rng.uniform(0, 1, 5), rng.uniform(-0.2, 0.2, 5)
    out = simulate_batch(states, (thrust, rud, 0.05), MODEL, 0.01, 200, record=False)
    for i in range(5):
        one = simulate(states[i], (thrust[i], rud[i], 0.05), MODEL, 0.01, 200)[-1]
        np.testing.assert_allclose(out[i], one, rtol=1e-9, atol=1e-9)
    rec = simulate_batch(states, (0.5, 0.0, 0.0), MODEL, 0.01, 3)
    assert rec.shape == (4, 5, 12)


def test_deterministic_bit_identical():
    rng = np.random.default_rng(14)
    sched = np.column_stack([rng.uniform(0, 1, 500), rng.uniform(-0.26, 0.26, (500, 2))])
    s0 = F.initial_state(depth=4.0, heading_deg=-80.0, speed=1.3)
    a = simulate(s0, sched, MODEL, 0.01, 500)
    b = simulate(s0, sched, build_model(load_vehicle("caribou_extended")), 0.01, 500)
    assert np.array_equal(a, b)


def test_no_nan_over_ten_minutes_of_full_deflections():
    rng = np.random.default_rng(15)
    lim = math.radians(15.0)
    n = 60000  # 10 min at 100 Hz; the schedule changes every 5 s
    blocks = np.column_stack([rng.choice([0.0, 0.4, 1.0], 120), rng.choice([-lim, lim], 120),
                              rng.choice([-lim, lim], 120)])
    sched = np.repeat(blocks, 500, axis=0)
    traj = simulate(F.initial_state(depth=20.0, speed=0.5), sched, MODEL, 0.01, n)
    assert np.all(np.isfinite(traj))
    assert np.abs(traj[:, 6:]).max() < 10.0  # speeds and rates stay physical
    # start near the vertical, tumbling: finite too
    s = np.array([0, 0, 0, 0.5, math.pi / 2 - 1e-9, 0, 1.0, 0.5, 0.5, 1.0, 1.0, 1.0])
    traj = simulate(s, (1.0, lim, -lim), MODEL, 0.01, 3000)
    assert np.all(np.isfinite(traj))


def test_any_duct_angle_is_finite_and_matches_the_reference():
    s = np.array([0, 0, 0, 0.1, -0.1, 0, 1.5, 0.1, 0.1, 0.1, 0.1, 0.1])
    np.testing.assert_allclose(derivative(s, (0.5, 2.0, 0.3), MODEL),
                               _reference(s, 0.5, 2.0, 0.3, EXT), rtol=1e-9, atol=1e-11)
    for dr, de in ((math.pi / 2, 0.0), (0.0, math.pi / 2), (math.pi / 2, math.pi / 2)):
        assert np.all(np.isfinite(derivative(s, (0.5, dr, de), MODEL)))
        assert np.all(np.isfinite(derivative(np.stack([s, s]), (0.5, dr, de), MODEL)))


def test_duct_crossflow_drag_is_counted_once_in_the_hull_coefficients():
    # T4.5's Y_v|v| holds the ring fin's crossflow drag ½ρ A_eff C_Dc (= −20.7 kg/m of the
    # derived −933, vehicle.hull.coeffs.crossflow_drag); the duct force adds its lift only.
    f = EXT.duct
    half_cdc = 0.5 * EXT.water.rho * f.area_eff * f.CDc
    np.testing.assert_allclose(half_cdc, 20.67, rtol=0.01)
    # Pure sideslip broadside (u = 0, α = 90°: no lift, no body lift): Y = Y_v|v| v|v| exactly.
    s = np.zeros(12)
    s[7] = 0.5
    tau = MODEL.M @ derivative(s, (0.0, 0.0, 0.0), MODEL)[6:]
    np.testing.assert_allclose(tau[1], EXT.coefficients.Yvv * 0.25, rtol=1e-12)
    np.testing.assert_allclose(tau[5], EXT.coefficients.Nvv * 0.25, rtol=1e-12)
    # And at speed the duct's share is lift: C_Dc changes nothing in the model.
    rng = np.random.default_rng(16)
    no_cdc = build_model(dataclasses.replace(EXT, duct=dataclasses.replace(f, CDc=0.0)))
    for st in _random_states(rng, 10):
        inp = tuple(rng.uniform(-0.26, 0.26, 2))
        np.testing.assert_array_equal(derivative(st, (0.6, *inp), MODEL),
                                      derivative(st, (0.6, *inp), no_cdc))
    # The duct force's normal coefficient is C_Lα sinα cosα (no C_Dc sinα|sinα| term).
    a = 0.4
    fy = duct_forces([math.cos(a), -math.sin(a), 0, 0, 0, 0], 0.0, 0.0, EXT)[1]
    k = 0.5 * EXT.water.rho * f.area_eff * f.CL_alpha
    np.testing.assert_allclose(fy, k * math.sin(a) * math.cos(a), rtol=1e-12)


def test_roll_damping_is_K_up_times_speed():
    # K = K_up |u| p (the addition to T4.5, vehicle/hull/roll.py): at u = ±1.5 m/s, p = 0.3 the
    # roll moment is K_up · 1.5 · 0.3 whatever the sign of u; zero at u = 0.
    def with_kup(kup):
        return dataclasses.replace(EXT, coefficients=dataclasses.replace(EXT.coefficients,
                                                                         Kup=kup))

    veh = with_kup(-0.66)
    model, undamped = build_model(veh), build_model(with_kup(0.0))
    for u in (1.5, -1.5, 0.0):
        s = np.zeros(12)
        s[6], s[9] = u, 0.3
        np.testing.assert_allclose(derivative(s, (0.0, 0.0, 0.0), model),
                                   _reference(s, 0.0, 0.0, 0.0, veh), rtol=1e-9, atol=1e-12)
        tau = model.M @ derivative(s, (0.0, 0.0, 0.0), model)[6:]
        rest = undamped.M @ derivative(s, (0.0, 0.0, 0.0), undamped)[6:]
        np.testing.assert_allclose(tau[3] - rest[3], -0.66 * abs(u) * 0.3, atol=1e-12)
