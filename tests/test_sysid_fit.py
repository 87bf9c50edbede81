"""sysid fit, initial acceleration and trust on synthetic step missions (no files)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vehicle.linear.plane import plane_tf
from vehicle.model.files import load_vehicle
from vehicle.sysid import data as D
from vehicle.sysid import model as pm
from vehicle.sysid.accel import ALPHA_FREE, initial_acceleration, model_alpha
from vehicle.sysid.fit import fit
from vehicle.sysid.options import DEFAULT_FREE
from vehicle.sysid.problem import DELAY, OFFSET, FitSettings, Problem
from vehicle.sysid.synth import ELEVATOR_STEPS, RUDDER_STEPS, simulate_mission
from vehicle.sysid.trust import assess, sensitivity
from vehicle.sysid.windows import find_windows, screen_windows

VEH = load_vehicle("caribou_extended")
MASS = VEH.linear_mass
TRUTH, START = VEH.linear_sets["C1_3"], VEH.linear_sets["A"]
OFFSET_RAD = np.radians(-6.0)  # §9.2


def _stack(plane, **kw):
    sig = simulate_mission(VEH, TRUTH, RUDDER_STEPS if plane == "yaw" else ELEVATOR_STEPS,
                           rng=np.random.default_rng(2), **kw)
    wins = screen_windows(sig, find_windows(sig, plane))
    assert all(w.accepted for w in wins) and len(wins) == 4
    h = D.common_period([sig] * 4, wins)
    data = [D.prepare_window(sig, w, VEH.actuator, h) for w in wins]
    return data, D.stack(data, h)


@pytest.fixture(scope="module")
def noisy():
    return {p: _stack(p) for p in ("yaw", "pitch")}


@pytest.fixture(scope="module")
def clean():
    return {p: _stack(p, rate_noise_dps=0.0, velocity_noise_mps=0.0, angle_noise_deg=0.0)
            for p in ("yaw", "pitch")}


def _plane(lin, plane):
    return {k: float(getattr(getattr(lin, plane), k)) for k in pm.PLANE_PARAMS[plane]}


def _roots(plane, params):
    lin = dataclasses.replace(TRUTH, **{plane: dataclasses.replace(getattr(TRUTH, plane),
                                                                   **params)})
    tf = plane_tf(lin, MASS, plane)
    return tf.poles(), tf.zeros()


def _off(plane):
    return OFFSET_RAD if plane == "yaw" else 0.0


@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_truth_reproduces_noise_free_data(clean, plane):
    _, st = clean[plane]
    prob = Problem(plane, st, _plane(TRUTH, plane), (), TRUTH.U, MASS,
                   FitSettings(offset=_off(plane)))
    rms, per = prob.rms(np.zeros(0))
    # what is left is the FOH/actuator-substep discretisation and the initial-state line fit
    assert rms < 0.003 and per.max() < 0.004


@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_noise_free_fit_from_model_a_recovers_the_transfer_function(clean, plane):
    _, st = clean[plane]
    prob = Problem(plane, st, _plane(START, plane), ALPHA_FREE[plane], TRUTH.U, MASS,
                   FitSettings(offset=_off(plane), prior_weight=1e-4))
    res = fit(prob, "lsq", max_iter=400)
    assert res.rms_before > 0.5 and res.rms_after < 0.003
    poles, zeros = _roots(plane, res.params)
    tp, tz = _roots(plane, _plane(TRUTH, plane))
    # the systematic residual (~0.0013 deg/s, correlated) moves the zero by up to ~1 %
    np.testing.assert_allclose(poles, tp, rtol=0.015, atol=1e-9)
    np.testing.assert_allclose(zeros, tz, rtol=0.015)


def test_jacobian_matches_central_differences(noisy):
    _, st = noisy["yaw"]
    prob = Problem("yaw", st, _plane(START, "yaw"), DEFAULT_FREE["yaw"] + (OFFSET,), TRUTH.U,
                   MASS, FitSettings(offset=OFFSET_RAD, prior_weight=0.03), tie_alpha=-0.51)
    x = np.random.default_rng(1).normal(scale=0.1, size=len(prob.free))
    J = prob.jacobian(x)
    Jc = np.empty_like(J)
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = 1e-5
        Jc[:, j] = (prob.vector(x + e) - prob.vector(x - e)) / 2e-5
    np.testing.assert_allclose(J, Jc, atol=2e-4 * np.abs(Jc).max())


def test_lsq_and_nelder_mead_reach_the_same_cost(noisy):
    _, st = noisy["yaw"]
    prob = Problem("yaw", st, _plane(START, "yaw"), ALPHA_FREE["yaw"], TRUTH.U, MASS,
                   FitSettings(offset=OFFSET_RAD))
    a = fit(prob, "lsq")
    b = fit(prob, "nelder-mead", max_iter=1500)
    assert a.rms_after < 0.5 * a.rms_before
    # the simplex, bounded as in the thesis, gets close but not quite as low
    assert a.rms_after * 0.999 <= b.rms_after < 1.02 * a.rms_after
    assert b.iterations <= 1500 and len(b.history) == b.iterations
    short = fit(prob, "nelder-mead", max_iter=20)
    assert short.iterations <= 20 and short.rms_after > a.rms_after
    with pytest.raises(ValueError, match="unknown method"):
        fit(prob, "bfgs")


def test_problem_rejects_bad_settings(noisy):
    _, st = noisy["yaw"]
    base = _plane(START, "yaw")
    with pytest.raises(ValueError, match="unknown yaw parameter"):
        Problem("yaw", st, base, ("Zw",), 1.3, MASS)
    with pytest.raises(ValueError, match="cannot be free while it follows"):
        Problem("yaw", st, base, ("Izz",), 1.3, MASS, tie_alpha=-0.5)
    no_vel = dataclasses.replace(st, velocity=None)
    with pytest.raises(ValueError, match="use_velocity"):
        Problem("yaw", no_vel, base, ("Yv",), 1.3, MASS, FitSettings(use_velocity=True))


@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_initial_acceleration_matches_the_truth(noisy, plane):
    data, _ = noisy[plane]
    acc = initial_acceleration(plane, data, _plane(START, plane), TRUTH.U, MASS,
                               FitSettings(offset=_off(plane), free_x0=True))
    true = model_alpha(plane, _plane(TRUTH, plane), TRUTH.U, MASS)
    # T9.1 / T9.2 measured −0.51 and −0.46 deg/s² per deg; C1_3 encodes them
    assert true == pytest.approx(-0.51 if plane == "yaw" else -0.46, abs=0.002)
    assert acc.alpha == pytest.approx(true, rel=0.03)
    assert 0 < acc.alpha_stderr < 0.03
    assert abs(acc.alpha - true) < 4 * acc.alpha_stderr
    for w in acc.windows:
        assert w.alpha == pytest.approx(true, rel=0.25)
        assert w.accel_dps2 == pytest.approx(w.alpha * w.step_deg)


def test_rate_data_leave_four_yaw_combinations_undetermined(noisy):
    _, st = noisy["yaw"]
    prob = Problem("yaw", st, _plane(START, "yaw"), DEFAULT_FREE["yaw"], TRUTH.U, MASS,
                   FitSettings(offset=OFFSET_RAD, prior_weight=0.03), tie_alpha=-0.51)
    res = fit(prob, "lsq")
    tr = assess(prob, res.x)
    assert tr.observed == "r/δr" and tr.n_coefficients == 4
    assert tr.structural_rank == 3  # 4 coefficients, the first pinned by the tie
    struct = [u for u in tr.unidentifiable if u["kind"] == "structural"]
    assert len(struct) == 4
    names = {u["name"].split(" (")[0] for u in struct if u["name"]}
    assert names == {"moment equation scaled", "sway equation scaled"}
    assert all(v is None for v in tr.stderr.values())  # no coefficient is determined alone
    assert tr.s == pytest.approx(0.1, rel=0.1)  # the synthetic rate noise


def test_velocity_with_mass_terms_fixed_determines_every_coefficient(noisy):
    base = _plane(START, "yaw")
    base.update(Yvdot=TRUTH.yaw.Yvdot, Izz=TRUTH.yaw.Izz)
    free = ("Yv", "Nv", "Yr", "Nr", "Ydr", "Ndr")
    data, st = noisy["yaw"]
    weight = D.velocity_weight(data)
    assert weight == pytest.approx(0.1 / 0.005, rel=0.15)  # rate and DVL noise of the mission
    prob = Problem("yaw", st, base, free, TRUTH.U, MASS,
                   FitSettings(offset=OFFSET_RAD, use_velocity=True, velocity_weight=weight))
    res = fit(prob, "lsq")
    tr = assess(prob, res.x)
    assert tr.structural_rank == 6 and not tr.unidentifiable
    for k in free:
        assert tr.stderr[k] is not None and tr.stderr[k] < 0.15 * abs(res.params[k])
        assert abs(res.params[k] - getattr(TRUTH.yaw, k)) < 3 * tr.stderr[k], k
        assert res.params[k] == pytest.approx(getattr(TRUTH.yaw, k), rel=0.10), k


def test_sensitivity_ranks_nr_and_ndr_highest(noisy):
    _, st = noisy["yaw"]
    prob = Problem("yaw", st, _plane(TRUTH, "yaw"), (), TRUTH.U, MASS,
                   FitSettings(offset=OFFSET_RAD))
    sens = sensitivity(prob, _plane(TRUTH, "yaw"), OFFSET_RAD)
    assert [s["name"] for s in sens] == list(pm.PLANE_PARAMS["yaw"])
    top = sorted(sens, key=lambda s: -(s["d_plus"] + s["d_minus"]))[:2]
    assert {s["name"] for s in top} == {"Nr", "Ndr"}  # T9.6
    for s in sens:
        assert s["mse_plus"] >= s["mse"] * 0.99 and s["mse_minus"] >= s["mse"] * 0.99


def test_input_shift_to_second_order_matches_the_shifted_actuator(clean):
    data, _ = clean["yaw"]
    sig = simulate_mission(VEH, TRUTH, RUDDER_STEPS, rng=np.random.default_rng(2),
                           rate_noise_dps=0.0, velocity_noise_mps=0.0, angle_noise_deg=0.0)
    d = data[0]
    tau = 0.02
    cmd = sig["DESIRED_RUDDER"]
    late = D.actuator_response(VEH.actuator, "yaw", cmd.times + tau,
                               np.radians(cmd.values.astype(float)), d.window.t0 - 5.0,
                               d.t + d.window.t0)
    approx = d.deflection - tau * d.deflection_rate + 0.5 * tau ** 2 * d.deflection_accel
    assert np.abs(late - d.deflection).max() > np.radians(0.2)  # the shift matters
    np.testing.assert_allclose(approx, late, atol=np.radians(0.01))


def test_latency_and_offset_come_back_and_the_prior_leaves_them_alone(clean):
    _, st = clean["yaw"]
    truth = _plane(TRUTH, "yaw")
    shifted = Problem("yaw", st, truth, (), TRUTH.U, MASS,
                      FitSettings(offset=OFFSET_RAD, delay=0.02))
    rate, _ = shifted.simulate(np.zeros((1, 0)))
    st2 = dataclasses.replace(st, rate=rate[0])
    # a strong prior: it must hold the coefficients, not pull the input's parameters to zero
    prob = Problem("yaw", st2, truth, ("Nr", OFFSET, DELAY), TRUTH.U, MASS,
                   FitSettings(offset=0.0, prior_weight=1.0))
    res = fit(prob)
    assert res.delay == pytest.approx(0.02, abs=2e-4)
    assert res.offset == pytest.approx(OFFSET_RAD, abs=np.radians(0.02))
    assert res.params["Nr"] == pytest.approx(TRUTH.yaw.Nr, rel=1e-3)
    x = np.array([0.5, 1.0, 1.0])
    v = prob.vector(x)
    assert v.size == prob.n_data + 1  # one prior row: N_r's, none for offset and delay
    assert v[-1] == pytest.approx(1.0 * 0.5)
    with pytest.raises(ValueError, match="time derivatives"):
        Problem("yaw", dataclasses.replace(st, deflection_rate=None), truth, (DELAY,),
                TRUTH.U, MASS)


def test_whole_initial_state_unknowns_come_back(clean):
    _, st = clean["pitch"]
    truth = _plane(TRUTH, "pitch")
    W = st.x0.shape[0]
    prob = Problem("pitch", st, truth, (), TRUTH.U, MASS,
                   FitSettings(free_x0="all", x0_sigma=[0.002, None, 0.002]))
    assert prob.free[:3] == ("w0:1", "q0:1", "theta0:1") and len(prob.free) == 3 * W
    assert prob.n_tie_rows == 2 * W  # w and θ tied to their measurements, q left to the data
    x = np.zeros(len(prob.free))
    x[1] = 2.0  # q0 of window 1 up by 2 mrad/s
    np.testing.assert_allclose(prob.initial_states(x[None, :])[0, 0],
                               st.x0[0] + [0.0, 2e-3, 0.0])
    # the windows' states, disturbed, are found again from the rate (noise-free data)
    bad = st.x0 + np.array([0.004, 0.002, 0.003])
    prob = Problem("pitch", dataclasses.replace(st, x0=bad), truth, (), TRUTH.U, MASS,
                   FitSettings(free_x0="all"))
    res = fit(prob)
    assert res.rms_after < 0.1 * res.rms_before
    np.testing.assert_allclose(res.x0[:, 1], st.x0[:, 1], atol=3e-4)
    with pytest.raises(ValueError, match="free_x0"):
        Problem("pitch", st, truth, (), TRUTH.U, MASS, FitSettings(free_x0="some"))


def test_pole_errors_include_the_uncertainty_of_the_measured_alpha(noisy):
    from vehicle.sysid.trust import tf_stderr

    _, st = noisy["yaw"]
    prob = Problem("yaw", st, _plane(START, "yaw"), DEFAULT_FREE["yaw"], TRUTH.U, MASS,
                   FitSettings(offset=OFFSET_RAD, prior_weight=0.03), tie_alpha=-0.51)
    res = fit(prob)
    tr = assess(prob, res.x)

    def poles(params):
        p = _roots("yaw", params)[0]
        return np.r_[p.real, p.imag]

    base = tf_stderr(prob, res.x, tr, poles)
    more = tf_stderr(prob, res.x, tr, poles, alpha_stderr=0.01)
    assert np.all(more >= base - 1e-12) and np.any(more > 1.2 * base)
    # α known to 1 %: the extra part scales with it
    extra = lambda se: np.sqrt(np.maximum(tf_stderr(prob, res.x, tr, poles,  # noqa: E731
                                                    alpha_stderr=se) ** 2 - base ** 2, 0))
    np.testing.assert_allclose(extra(0.02), 2.0 * extra(0.01), rtol=1e-3, atol=1e-9)
