"""sysid numerics: batched plane matrices, matrix exponential, FOH discretisation, scan
simulation, the inertia relation of §9.3 and the T9.3 speed law."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy import signal
from scipy.linalg import expm

from vehicle.linear.plane import pitch_state_space, yaw_state_space
from vehicle.model.files import load_vehicle
from vehicle.sysid import model as pm
from vehicle.sysid.accel import model_alpha
from vehicle.sysid.speeds import SPEED_DEPENDENT, carry, nominal

VEH = load_vehicle("caribou_extended")
MASS = VEH.linear_mass


def _params(lin, plane):
    p = getattr(lin, plane)
    return {k: np.array([getattr(p, k)]) for k in pm.PLANE_PARAMS[plane]}


@pytest.mark.parametrize("set_name", ["A", "C1_3", "B"])
def test_matrices_agree_with_vehicle_linear(set_name):
    lin = VEH.linear_sets[set_name]
    A, B = pm.continuous("yaw", _params(lin, "yaw"), lin.U, MASS)
    ref = yaw_state_space(lin, MASS)  # [v, r, psi]: psi feeds nothing back
    np.testing.assert_allclose(A[0], ref.A[:2, :2], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(B[0], ref.B[:2], rtol=1e-12)
    A, B = pm.continuous("pitch", _params(lin, "pitch"), lin.U, MASS)
    ref = pitch_state_space(lin, MASS)
    np.testing.assert_allclose(A[0], ref.A, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(B[0], ref.B, rtol=1e-12)


def test_model_a_yaw_poles_match_section_6_3():
    lin = VEH.linear_sets["A"]
    A, _ = pm.continuous("yaw", _params(lin, "yaw"), lin.U, MASS)
    poles = np.sort(np.linalg.eigvals(A[0]).real)
    # §6.3: −1.2369, −0.2337; with m = 632 kg, x_CM = 0.09 m the product comes out 1.1 % low
    np.testing.assert_allclose(poles, [-1.2369, -0.2337], rtol=0.015)


def test_singular_mass_matrix_gives_nan_not_an_exception():
    p = _params(VEH.linear_sets["A"], "yaw")
    p["Izz"] = p["Nrdot"].copy()  # Izz − N_ṙ = 0 and no cross added mass: M singular
    mass = dataclasses.replace(MASS, Yrdot=MASS.m * MASS.xcm, Nvdot=MASS.m * MASS.xcm)
    A, B = pm.continuous("yaw", p, 1.5, mass)
    assert np.isnan(A).all() and np.isnan(B).all()
    Phi, G0, G1 = pm.discretize(A, B, 0.1)
    assert np.isnan(Phi).all() and np.isnan(G0).all() and np.isnan(G1).all()


def test_expm_batch_matches_scipy_including_scaling():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(6, 4, 4)) * np.array([0.05, 0.3, 1.0, 3.0, 10.0, 30.0])[:, None, None]
    got = pm.expm_batch(X)
    for x, g in zip(X, got, strict=True):
        ref = expm(x)
        np.testing.assert_allclose(g, ref, rtol=1e-11, atol=1e-12 * np.abs(ref).max())


def test_foh_discretisation_is_exact_for_a_ramp_input():
    lin = VEH.linear_sets["C1_3"]
    A, B = pm.continuous("pitch", _params(lin, "pitch"), lin.U, MASS)
    h = 0.1
    Phi, G0, G1 = pm.discretize(A, B, h)
    # ZOH part against scipy
    _, Bd, *_ = signal.cont2discrete((A[0], B[0][:, None], np.eye(3), np.zeros((3, 1))), h)
    np.testing.assert_allclose(Phi[0], expm(A[0] * h), rtol=1e-13)
    np.testing.assert_allclose(G0[0], Bd[:, 0], rtol=1e-12)
    # a piecewise-linear input: FOH recursion equals a fine continuous simulation at the samples
    t = h * np.arange(60)
    u = np.interp(t, [0.0, 1.0, 2.5, 6.0], [0.0, 0.2, 0.2, -0.1])
    X = pm.simulate(Phi, G0, G1, np.zeros((1, 3)), u[None, :])[0, 0]
    tf = np.linspace(0.0, t[-1], 59 * 200 + 1)
    _, _, xf = signal.lsim((A[0], B[0][:, None], np.eye(3), np.zeros((3, 1))),
                           np.interp(tf, t, u), tf)
    np.testing.assert_allclose(X, xf[::200], atol=2e-6 * np.abs(xf).max())


def test_scan_simulation_equals_step_by_step_recursion():
    rng = np.random.default_rng(7)
    P, W, N, n = 3, 5, 77, 3
    A = rng.normal(size=(P, n, n)) - 1.5 * np.eye(n)
    B = rng.normal(size=(P, n))
    Phi, G0, G1 = pm.discretize(A, B, 0.1)
    x0 = rng.normal(size=(W, n))
    u = rng.normal(size=(P, W, N))
    X = pm.simulate(Phi, G0, G1, x0, u)
    ref = np.empty_like(X)
    for p in range(P):
        for w in range(W):
            x = x0[w].copy()
            ref[p, w, 0] = x
            for k in range(N - 1):
                x = Phi[p] @ x + G0[p] * u[p, w, k] + G1[p] * (u[p, w, k + 1] - u[p, w, k])
                ref[p, w, k + 1] = x
    np.testing.assert_allclose(X, ref, rtol=1e-12, atol=1e-12)


def test_thesis_inertia_relation_reproduces_c1_3():
    c = VEH.linear_sets["C1_3"]
    # §9.3 / T9.1-T9.2: (Izz − N_ṙ) = N_δr / (−0.51), (Iyy − M_q̇) = M_δe / (−0.46)
    assert pm.implied_inertia(c.yaw.Ndr, -0.51, c.yaw.Nrdot) == pytest.approx(548.0, abs=1.0)
    assert pm.implied_inertia(c.pitch.Mde, -0.46, c.pitch.Mqdot) == pytest.approx(659.0, abs=1.0)


@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_tied_inertia_makes_the_initial_acceleration_exact(plane):
    p = _params(VEH.linear_sets["A"], plane)
    for alpha in (-0.3, -0.51, -0.8):
        q = dict(p)
        q[pm.INERTIA[plane]] = pm.tied_inertia(plane, p, alpha, MASS)
        got = model_alpha(plane, {k: float(v[0]) for k, v in q.items()}, 1.3, MASS)
        assert got == pytest.approx(alpha, rel=1e-12)
        thesis = pm.implied_inertia(p[pm.CONTROL[plane]], alpha, p[pm.ADDED_INERTIA[plane]])
        np.testing.assert_allclose(q[pm.INERTIA[plane]], thesis, rtol=5e-4)


@pytest.mark.parametrize("name,U", [("C1_0", 1.0), ("C1_5", 1.5), ("C2_0", 2.0)])
def test_speed_law_reproduces_t9_3_extrapolated_sets(name, U):
    got = carry(VEH.linear_sets["C1_3"], VEH, U)
    ref = VEH.linear_sets[name]
    for plane in ("yaw", "pitch"):
        for k in pm.PLANE_PARAMS[plane]:
            g, r = getattr(getattr(got, plane), k), getattr(getattr(ref, plane), k)
            tol = 0.01 if k in SPEED_DEPENDENT[plane] else 1e-12  # T9.3 rounds to 3 digits
            assert g == pytest.approx(r, rel=tol), (plane, k, g, r)
    # T9.3: 40 / 58 / 80 %; the propeller is calibrated to 1.5 m/s at 60 % (§4.5.2)
    assert got.thrust_pct == pytest.approx(ref.thrust_pct, abs=2.5)
    assert got.U == U


def test_speed_law_is_a_ratio_of_the_nominal_model():
    c = VEH.linear_sets["C1_3"]
    same = carry(c, VEH, 1.3)
    for k in SPEED_DEPENDENT["yaw"]:
        assert getattr(same.yaw, k) == pytest.approx(getattr(c.yaw, k), rel=1e-12)
    there = carry(c, VEH, 2.0)
    nom2, nom13 = nominal(VEH, 2.0, 1.3), nominal(VEH, 1.3, 1.3)
    for k in SPEED_DEPENDENT["pitch"]:
        assert getattr(there.pitch, k) == pytest.approx(
            getattr(c.pitch, k) * nom2[k] / nom13[k], rel=1e-12)
    # the nominal model at its own speed is the build-up (C1_3_nominal, T9.3)
    nom = nominal(VEH, 1.3, 1.3)
    assert nom["Yv"] == pytest.approx(-449.0, rel=0.01)
    assert nom["Nr"] == pytest.approx(-525.0, rel=0.01)
    # the full build-up law scales the duct's control force with U², unlike T9.3
    b = carry(c, VEH, 2.0, law="buildup")
    assert b.yaw.Ydr / c.yaw.Ydr > 1.55 * (there.yaw.Ydr / c.yaw.Ydr) - 0.9
    with pytest.raises(ValueError, match="unknown speed law"):
        nominal(VEH, 1.0, 1.3, law="linear")


def test_carry_keeps_mass_terms():
    c = dataclasses.replace(VEH.linear_sets["C1_3"])
    got = carry(c, VEH, 1.0)
    for plane, keys in (("yaw", ("Yvdot", "Izz", "Nrdot")),
                        ("pitch", ("Zwdot", "zcm", "Iyy", "Mqdot"))):
        for k in keys:
            assert getattr(getattr(got, plane), k) == getattr(getattr(c, plane), k)


def test_pitch_from_yaw_mirrors_set_a():
    from vehicle.sysid.options import pitch_from_yaw

    a = VEH.linear_sets["A"]
    m = pitch_from_yaw(a)
    assert m.pitch == a.pitch  # T9.3 set A is axisymmetric
    assert m.yaw == a.yaw
    c = pitch_from_yaw(VEH.linear_sets["C1_3"])
    assert (c.pitch.Zw, c.pitch.Mw, c.pitch.Mde) == (-445.0, 159.0, -513.0)
    assert c.pitch.zcm == VEH.linear_sets["C1_3"].pitch.zcm


@pytest.mark.parametrize("thrust", [58.0, None])
def test_analytic_set_is_auv_model_linearize_at_that_speed(capsys, thrust):
    import json

    from apps import cli
    from vehicle.sysid.analytic import analytic_set

    veh = load_vehicle("caribou_extended")
    argv = ["model", "linearize", "--speed", "1.27", "--json"]
    if thrust is not None:
        argv += ["--thrust", "58"]
    assert cli.main(argv) == 0
    ref = json.loads(capsys.readouterr().out)
    lin, pct, tp_n, source = analytic_set(veh, 1.27, thrust)
    assert lin.U == 1.27 and tp_n == pytest.approx(ref["thrust"], rel=1e-12)
    assert pct == pytest.approx(ref["thrust_pct"], rel=1e-12)
    assert source.startswith("propeller" if thrust else "trim")
    for k in ("Yv", "Nv", "Yr", "Nr", "Ydr", "Ndr"):
        assert getattr(lin.yaw, k) == pytest.approx(ref[k], rel=1e-12), k
    for k in ("Zw", "Mw", "Zq", "Mq", "Zde", "Mde"):
        assert getattr(lin.pitch, k) == pytest.approx(ref[k], rel=1e-12), k
    # at 58 % a propeller turning at the setting pushes harder than the drag at 1.27 m/s
    trim = analytic_set(veh, 1.27, None)[2]
    assert (tp_n > trim) if thrust else (tp_n == trim)
