"""``auv sysid`` on missions flown in lockstep: issue 6's done criteria.

The missions fly in this process (:func:`apps.launch.inproc.launch_inproc`: the ``.alog`` the
launcher's processes write, line for line, tests/test_launch_inproc.py), without the start-up of
six processes per flight.

Recovery: ``rudder_steps`` and ``elevator_steps`` flown on the *linear* simulator with the
T9.3 C1_3 set as the truth, the field's −6° rudder zero offset (``field_faults``) and the
missions' own sensor noise (0.1 deg/s on the rates), fitted from set A. What the tool must and
can do with these records:

- the step windows alone (10 s, the thesis's) do not pin the poles to 5 %: the tool's own
  Cramér–Rao standard errors say so (yaw ≈ 4–8 %, the pitch real pole and zero 25–40 %);
- the closed-loop recovery after each step (``--after-s``: the heading or pitch loop swings the
  fin back hard, a second input the logs record exactly) brings them to 1–2 %, and the fitted
  poles and zeros then come back within 5 %;
- with ``--use-velocity`` and the mass terms held at truth the force and moment derivatives
  come back within 10 % (3 % here) from the step windows alone;
- the simulator's input latency relative to the tool's model (``--delay-s``) is measured here on
  the simulator's own plant (so that a change there is followed, not hard-coded): about zero
  since the plants hold the mean of the fin's end-of-step angles (−h/2 when they held the end
  value). ``--estimate-delay`` finds it within its standard error.

Nonlinear: the same missions on the nonlinear simulator (the mission vehicle with its field
faults; elevator_steps with shorter holds between the same steps). The linear set fitted to the
steps tracks them better than the analytic build-up (T5.3/T5.4) linearised at the steps' speed:
the mean logged forward speed over the windows, not the 1.43 m/s cruise (a full-rudder step
slows the vehicle to ~0.9 m/s).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from apps import cli
from apps.launch.inproc import launch_inproc
from apps.launch.mission import load_mission
from bus.logs import load_log
from vehicle.linear.plane import plane_tf
from vehicle.model.files import load_vehicle

pytestmark = pytest.mark.slow

VEH = load_vehicle("caribou_extended")
TRUTH = VEH.linear_sets["C1_3"]
LINEAR = ["apps.sim.model=linear", "apps.sim.set=C1_3"]
#: The nonlinear elevator_steps with its 60 s holds cut to 30 s (40 s before the first step):
#: the same four steps, the nonlinear comparison uses the 10 s windows only, half the run time.
SHORT_HOLDS = ["apps.helm.plan.0.duration_s=40", "apps.helm.plan.2.duration_s=30",
               "apps.helm.plan.4.duration_s=30", "apps.helm.plan.6.duration_s=30",
               "apps.helm.plan.8.duration_s=2"]
FLIGHTS = {"yaw_linear": ("rudder_steps", LINEAR), "pitch_linear": ("elevator_steps", LINEAR),
           "yaw_nonlinear": ("rudder_steps", []), "pitch_nonlinear": ("elevator_steps",
                                                                      SHORT_HOLDS)}
#: Recovery seconds after each step: the elevator_steps holds are 60 s; the rudder_steps holds
#: end sooner and cut the windows at the next step.
AFTER_S = "40"


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    """Fly the four missions once (one at a time); their .alog paths and the sim's lead."""
    root = tmp_path_factory.mktemp("sysid_missions")
    out = {}
    for key, (name, overrides) in FLIGHTS.items():
        mission = load_mission(name, overrides)
        res = launch_inproc(mission, root / key, progress=lambda line: None)
        assert res.ok, (key, res.ended, res.failures)
        print(f"\n{key}: {res.sim_time:.0f} s of {name} in {res.wall_time:.1f} s")
        out[key] = str(root / key / f"{mission.name}.alog")
    sim = next(a for a in load_mission("rudder_steps", LINEAR).apps if a.kind == "sim").config
    assert sim.faults == "field_faults" and sim.noise.rate_deg_s == pytest.approx(0.1)
    out["lead_s"] = _plant_latency(sim.physics_step)
    print(f"\nthe linear plant's latency at a {1e3 * sim.physics_step:g} ms physics step: "
          f"{1e3 * out['lead_s']:.2f} ms")
    assert abs(out["lead_s"]) <= sim.physics_step  # at most a physics step either way
    return out


def _plant_latency(h: float) -> float:
    """The linear simulator's input latency (s), measured on its own plant: a noise-free
    rudder doublet through :class:`vehicle.sim.plant.LinearPlant`, and the latency that makes the
    identification's model of the same commands (actuator model, first-order hold of the duct
    angle) reproduce its yaw rate at the truth."""
    from vehicle.model.frames import initial_state
    from vehicle.sim.plant import LinearPlant
    from vehicle.sysid import data as D
    from vehicle.sysid import model as pm
    from vehicle.sysid.fit import fit
    from vehicle.sysid.problem import DELAY, Problem

    plant = LinearPlant(VEH, "C1_3", initial_state(depth=8.0, speed=1.3), h=h)
    t = 0.1 * np.arange(151)
    cmd = np.radians(np.where(t < 1.0, 0.0, np.where(t < 6.0, 12.0, -8.0)))
    rate = [0.0]
    for c in cmd[:-1]:
        plant.step(0.1, 0.58, float(c), 0.0)
        rate.append(float(-np.degrees(plant.state[11])))  # bus NAV_YAW_RATE
    u, du, ddu = D.actuator_response(VEH.actuator, "yaw", t, cmd, -1.0, t, derivatives=True)
    st = D.Stacked(h=0.1, t=t, rate=np.array([rate]), velocity=None, deflection=u[None],
                   x0=np.zeros((1, 2)), mask=np.ones((1, t.size), dtype=bool), windows=(),
                   deflection_rate=du[None], deflection_accel=ddu[None])
    truth = {k: getattr(TRUTH.yaw, k) for k in pm.PLANE_PARAMS["yaw"]}
    res = fit(Problem("yaw", st, truth, (DELAY,), TRUTH.U, VEH.linear_mass))
    # a latency is all that separates them, but for the 0.1 s first-order hold (0.002 deg/s)
    assert res.rms_after < 0.003
    return res.delay


def _json(capsys, argv, status=(0,)):
    code = cli.main(["sysid", *argv, "--quiet", "--json"])
    cap = capsys.readouterr()
    assert code in status, cap.err
    d = json.loads(cap.out)
    assert (code == 3) == (not d["verdict"]["ok"])  # exit 3 exactly when not trusted
    return d


def _roots(pairs):
    return np.array([complex(re, im) for re, im in pairs])


def _errors(d, plane):
    """Relative errors of the fitted poles (free integrator left out) and zeros, and the
    tool's standard errors relative to the truth's magnitudes."""
    tf = plane_tf(TRUTH, VEH.linear_mass, plane)
    out = {}
    for kind, true in (("poles", tf.poles()), ("zeros", tf.zeros())):
        got = _roots(d["tf_fitted"][kind])
        se = _roots(d["tf_fitted"][f"{kind}_stderr"])
        keep = np.abs(true) > 1e-9
        true = np.sort_complex(true[keep])
        order = np.argsort(got[np.abs(got) > 1e-9].real + 1e-6 * got[np.abs(got) > 1e-9].imag)
        got, se = got[np.abs(got) > 1e-9][order], se[np.abs(got) > 1e-9][order]
        out[kind] = (np.abs(got - true) / np.abs(true), np.abs(se) / np.abs(true))
    return out


def _offset(plane):
    return ["--offset-deg", "-6" if plane == "yaw" else "0"]


#: The thesis's procedure, as issue 6 measured it: 10 s windows, the modelled duct angle, the
#: rate alone (the defaults of issue 16 choose otherwise; tests/test_sysid_perturbed.py).
THESIS_WINDOWS = ["--window-s", "10", "--after-s", "0", "--input", "model"]
THESIS = [*THESIS_WINDOWS, "--no-velocity"]


@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_recovery_on_the_linear_truth_within_5_percent(capsys, flights, plane):
    d = _json(capsys, [flights[f"{plane}_linear"], "--plane", plane, *_offset(plane), *THESIS,
                       "--after-s", AFTER_S, "--delay-s", str(flights["lead_s"])])
    assert d["U"] == pytest.approx(1.3) and d["initial_set"] == "A"
    assert len(d["windows"]) == 4 and all(w["accepted"] for w in d["windows"])
    assert all(w["t_end"] > w["t1"] + 10.0 for w in d["windows"])  # the recovery is used
    # T9.1/T9.2 over the step, not into the recovery: the duct's change (the yaw steps start
    # from the +6° that trims the −6° offset) and the truth's initial acceleration per degree
    steps = {"yaw": [-16.0, 4.0, -21.0, 9.0], "pitch": [3.0, 5.0, 10.0, 15.0]}[plane]
    np.testing.assert_allclose([w["step_deg"] for w in d["accel"]["windows"]], steps, atol=0.5)
    alpha = {"yaw": -0.51, "pitch": -0.46}[plane]  # C1_3: N_δr/(Izz − N_ṙ), M_δe/(Iyy − M_q̇)
    assert d["accel"]["alpha"] == pytest.approx(alpha, rel=0.02)
    err = _errors(d, plane)
    print(f"\n{plane} linear truth, recovery {AFTER_S} s, delay {1e3 * d['delay_s']:.1f} ms: "
          f"pole errors {np.round(100 * err['poles'][0], 1)} % (± "
          f"{np.round(100 * err['poles'][1], 1)}), zero errors "
          f"{np.round(100 * err['zeros'][0], 1)} % (± {np.round(100 * err['zeros'][1], 1)}); "
          f"RMS {d['rms_before']['overall']:.3f} -> {d['rms_after']['overall']:.4f} deg/s")
    for rel, se in err.values():
        assert np.all(rel < 0.05)
        assert np.all(rel <= 3.0 * se + 1e-3)  # and within the tool's own uncertainty
    assert d["rms_after"]["overall"] <= 0.5 * d["rms_before"]["overall"]
    assert d["rms_after"]["overall"] == pytest.approx(d["rate_noise_dps"], rel=0.1)


def test_the_steps_alone_cannot_pin_the_poles_the_report_says_so(capsys, flights):
    """10 s windows, no recovery: the RMS still falls by more than half, but the tool's own
    standard errors on the poles exceed 5 % (the Cramér–Rao bound of these data), and it warns."""
    worst = {}
    for plane in ("yaw", "pitch"):
        d = _json(capsys, [flights[f"{plane}_linear"], "--plane", plane, *_offset(plane),
                           *THESIS, "--delay-s", str(flights["lead_s"])], status=(0, 3))
        assert d["rms_after"]["overall"] <= 0.5 * d["rms_before"]["overall"]
        err = _errors(d, plane)
        worst[plane] = max(float(np.max(se)) for _, se in err.values())
        assert any("--after-s" in w for w in d["warnings"])
    print("\nsteps only, largest pole/zero standard error: "
          + ", ".join(f"{k} {100 * v:.1f} %" for k, v in worst.items()))
    assert all(v > 0.05 for v in worst.values())


def test_estimated_latency_agrees_with_the_simulators_lead(capsys, flights):
    d = _json(capsys, [flights["yaw_linear"], "--offset-deg", "-6", *THESIS, "--after-s",
                       AFTER_S, "--estimate-delay"])
    assert d["delay_estimated"] and d["delay_stderr_s"] < 0.003
    assert abs(d["delay_s"] - flights["lead_s"]) < 3.0 * d["delay_stderr_s"]
    err = _errors(d, "yaw")
    assert all(np.all(rel < 0.05) for rel, _ in err.values())


def _mean_speed(path, windows):
    u = load_log(path)["NAV_U"]
    vals = [u.values[(u.times >= w["t0"]) & (u.times <= w["t1"])].astype(float).mean()
            for w in windows if w["accepted"]]
    return float(np.mean(vals))


@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_nonlinear_steps_fit_beats_the_analytic_linearisation(capsys, flights, plane):
    path = flights[f"{plane}_nonlinear"]
    d = _json(capsys, [path, "--plane", plane, *_offset(plane), *THESIS], status=(0, 3))
    an = d["rms_analytic"]
    U = _mean_speed(path, d["windows"])
    print(f"\n{plane} nonlinear steps: fitted set RMS {d['rms_after']['overall']:.3f} deg/s, "
          f"analytic linearisation at U {an['U']:.2f} m/s (T_p {an['thrust_N']:.1f} N) RMS "
          f"{an['overall']:.3f} deg/s; initial set A {d['rms_before']['overall']:.3f}")
    assert d["U"] == pytest.approx(U, abs=0.006) and an["U"] == d["U"]
    assert d["rms_after"]["overall"] < 0.5 * an["overall"]
    assert len(an["windows"]) == len(d["rms_after"]["windows"]) == 4
    # the analytic set is the build-up's at that speed (auv model linearize, same thrust)
    from vehicle.sysid.analytic import analytic_set

    lin, _, _, _ = analytic_set(VEH, d["U"], an["thrust_pct"])
    key = "Nr" if plane == "yaw" else "Mq"
    assert an["params"][key] == pytest.approx(getattr(getattr(lin, plane), key), rel=1e-12)
    if plane == "yaw":  # the full-rudder steps slow the vehicle: fitted below the cruise speed
        assert 0.9 < d["U"] < 1.35
        assert any("speed changed" in w and "→ 0.9" in w for w in d["warnings"])
    assert math.isfinite(an["thrust_N"]) and an["thrust_source"].startswith("propeller")


@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_velocity_with_mass_terms_at_truth_within_10_percent(capsys, flights, plane):
    fix = {"yaw": ["Yvdot=-616", "Izz=548"], "pitch": ["Zwdot=-652", "Iyy=659"]}[plane]  # T9.3
    d = _json(capsys, [flights[f"{plane}_linear"], "--plane", plane, *_offset(plane),
                       *THESIS_WINDOWS, "--use-velocity", "--fix", *fix])
    names = {"yaw": ("Yv", "Nv", "Yr", "Nr", "Ydr", "Ndr"),
             "pitch": ("Zw", "Mw", "Zq", "Mq", "Zde", "Mde")}[plane]
    truth = getattr(TRUTH, plane)
    errs = {k: d["fitted"][k] / getattr(truth, k) - 1.0 for k in names}
    print(f"\n{plane} with DVL velocity, mass terms at truth: "
          + ", ".join(f"{k} {100 * e:+.1f}%" for k, e in errs.items()))
    assert all(abs(e) < 0.10 for e in errs.values()), errs


@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_nonlinear_steps_with_no_options(capsys, flights, plane):
    """The newcomer's command on the nonlinear simulator: what it chose, the offset it found
    (the truth is −6° on the rudder, none on the elevator), and a verdict it stands by."""
    d = _json(capsys, [flights[f"{plane}_nonlinear"], "--plane", plane], status=(0, 3))
    print(f"\n{plane} nonlinear, no options: offset {d['offset_deg']:.2f}°; windows "
          + "; ".join(f"{w['t0']:.1f}-{w['t_end'] or w['t1']:.1f} s ({w['note']})"
                      for w in d["windows"])
          + f"; RMS per window {np.round(d['rms_after']['windows'], 3)}; "
          + d["verdict"]["line"])
    assert d["offset_estimated"] and any("zero offset estimated" in p for p in d["defaults"])
    assert d["offset_deg"] == pytest.approx(-6.0 if plane == "yaw" else 0.0, abs=2.0)
    assert all(w["note"] for w in d["windows"])  # each says why it ends where it does
    assert d["rms_after"]["overall"] < d["rms_before"]["overall"]
    assert d["verdict"]["ok"] or d["verdict"]["problems"]
