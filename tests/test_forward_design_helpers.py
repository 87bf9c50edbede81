"""Helpers of auv forward-design: moment rescale, tuning sets, log figures, options."""

import argparse
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from apps.commands import forward_design as fd
from apps.commands.forward_design import missions as fm
from apps.commands.forward_design.pipeline import GOALS, worst_a1
from apps.commands.forward_design.report import (
    format_table,
    legs,
    mission_figures,
    noise_floors,
)
from apps.errors import UsageError
from bus.logs.types import Log, series_from_lists
from vehicle.design import forward as vf
from vehicle.linear.plane import plane_summary
from vehicle.model.files import load_vehicle
from vehicle.sysid import speeds as sp


@pytest.fixture(scope="module")
def veh():
    return load_vehicle("caribou_extended")


def _tf(lin, mass, plane):
    s = plane_summary(lin, mass, plane)
    return np.sort_complex(s.tf.poles()), np.sort_complex(s.tf.zeros()), s.steady_state


@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_rescale_moment_keeps_the_response_and_alpha(veh, plane):
    mass = veh.linear_mass
    lin = veh.linear_sets["C1_3"]  # T9.3
    side, damp, ctrl, inert, added, arm = vf.MOMENT_TERMS[plane]
    p = getattr(lin, plane)
    # a fit that ended at 0.2 of the moment scale: inertia below zero
    k = 0.2
    mxu = mass.m * mass.xcm * lin.U
    bad = {side: k * getattr(p, side), ctrl: k * getattr(p, ctrl),
           damp: mxu - k * (mxu - getattr(p, damp)),
           inert: getattr(p, added) + k * (getattr(p, inert) - getattr(p, added))}
    if arm:
        bad[arm] = k * getattr(p, arm)
    shrunk = dataclasses.replace(lin, **{plane: dataclasses.replace(p, **bad)})
    assert vf.needs_rescale(shrunk, plane) and not vf.needs_rescale(lin, plane)
    back = vf.rescale_moment(shrunk, plane, mass, getattr(p, inert))
    for name in (side, damp, ctrl, inert) + ((arm,) if arm else ()):
        np.testing.assert_allclose(getattr(getattr(back, plane), name), getattr(p, name),
                                   rtol=1e-12, atol=1e-12)
    # the response is that of the shrunk set (only the ~0.2 kg·m cross added mass differs)
    p0, z0, ss0 = _tf(shrunk, mass, plane)
    p1, z1, ss1 = _tf(back, mass, plane)
    np.testing.assert_allclose(p1, p0, rtol=2e-3, atol=1e-4)
    np.testing.assert_allclose(z1, z0, rtol=2e-3, atol=1e-4)
    np.testing.assert_allclose(ss1, ss0, rtol=1e-9)
    # α = N_δ / (I − N_ṙ) is kept
    q = getattr(back, plane)
    np.testing.assert_allclose(getattr(q, ctrl) / (getattr(q, inert) - getattr(q, added)),
                               bad[ctrl] / (bad[inert] - getattr(p, added)), rtol=1e-12)
    other = "yaw" if plane == "pitch" else "pitch"
    assert getattr(back, other) == getattr(lin, other)


def test_rescale_moment_rejects_no_positive_scale(veh):
    lin = veh.linear_sets["A"]
    with pytest.raises(ValueError, match="must be positive"):
        vf.rescale_moment(lin, "yaw", veh.linear_mass, -1000.0)
    with pytest.raises(ValueError, match="unknown plane"):
        vf.rescale_moment(lin, "roll", veh.linear_mass, 469.0)


def test_tuning_sets_nominal_first_and_carried(veh):
    fit = veh.linear_sets["C1_3"]
    sets = vf.tuning_sets(fit, veh, 1.44, speeds=(1.0, 2.0, 1.42))
    assert list(sets) == ["fit_1_44", "fit_1_00", "fit_1_30", "fit_2_00"]  # 1.42 too close
    assert sets["fit_1_30"] is fit
    np.testing.assert_allclose([s.U for s in sets.values()], [1.44, 1.0, 1.3, 2.0])
    # T9.3: C1_3 carried to 1.0 and 2.0 m/s is C1_0 and C2_0 to about 1 %
    for name, ref in (("fit_1_00", "C1_0"), ("fit_2_00", "C2_0")):
        np.testing.assert_allclose(sets[name].yaw.Nr, veh.linear_sets[ref].yaw.Nr, rtol=0.015)
        np.testing.assert_allclose(sets[name].pitch.Mde, veh.linear_sets[ref].pitch.Mde,
                                   rtol=0.015)
    with pytest.raises(ValueError, match="positive"):
        vf.tuning_sets(fit, veh, 0.0)


def test_robustness_set_takes_the_start_plane(veh):
    fit, start = veh.linear_sets["C1_3"], veh.linear_sets["A"]
    r = vf.robustness_set(fit, start, veh, 1.44, ("yaw",))
    np.testing.assert_allclose(r.U, 1.44)
    assert r.yaw == sp.carry(start, veh, 1.44).yaw
    assert r.pitch == sp.carry(fit, veh, 1.44).pitch
    with pytest.raises(ValueError, match="unknown plane"):
        vf.robustness_set(fit, start, veh, 1.44, ("roll",))


def test_plane_key_numbers_model_a(veh):
    k = vf.plane_key_numbers(veh.linear_sets["A"], veh.linear_mass, "yaw")
    # §6.3 model A: poles 0, −1.2369, −0.2337; zero −0.6229 (with m = 632 kg, x_CM = 0.09 m
    # the slow pole comes out 1.2 % low, as in test_sysid_model)
    np.testing.assert_allclose(sorted(k["poles"]), [-1.2369, -0.2337, 0.0], rtol=0.015)
    np.testing.assert_allclose(k["zeros"], [-0.6229], rtol=0.01)
    assert k["stability_factor"] > 0
    kp = vf.plane_key_numbers(veh.linear_sets["A"], veh.linear_mass, "pitch")
    np.testing.assert_allclose(kp["steady_state"], -6.83, rtol=0.01)  # §6.3 DC gain


# ------------------------------------------------------------------------- logs
def _log(plan, t_end, heading_fn, depth_fn, dt=0.1):
    """A synthetic mission log: HELM_LEG markers, NAV_* at 1/dt Hz, MISSION_DONE."""
    names, times, values, sources = [], [], [], []
    for t0, kv in plan:
        names.append("HELM_LEG"), times.append(t0), sources.append("helm")
        values.append(",".join(f"{k}={v}" for k, v in kv.items()))
    for t in np.arange(0.0, t_end, dt):
        for n, v in (("NAV_HEADING", heading_fn(t) % 360.0), ("NAV_DEPTH", depth_fn(t)),
                     ("NAV_PITCH", -1.8 + 0.1 * np.sin(t))):
            names.append(n), times.append(float(t)), values.append(float(v))
            sources.append("sim")
    names.append("MISSION_DONE"), times.append(t_end), values.append("true")
    sources.append("helm")
    kinds = {"HELM_LEG": "string", "MISSION_DONE": "string", "NAV_HEADING": "double",
             "NAV_DEPTH": "double", "NAV_PITCH": "double"}
    return Log(Path("synthetic.alog"), "alog",
               series_from_lists(names, times, values, sources, kinds))


def _leg(i, h, d):
    return {"index": i, "leg": "hold", "heading_deg": h, "depth_m": d, "thrust_pct": 58}


def test_heading_change_figures_from_a_log():
    plan = [(0.2, _leg(1, 280.0, 4.0)), (120.2, _leg(2, 300.0, 4.0)),
            (240.2, _leg(3, 280.0, 4.0))]

    def heading(t):  # first-order approach with 3° overshoot on the way up, none down
        if t < 120.2:
            return 280.0
        if t < 240.2:
            s = t - 120.2
            return 300.0 + 3.0 * np.exp(-s / 10.0) * np.sin(s / 4.0) * 1.0 - 20 * np.exp(-s)
        return 280.0 + 20.0 * np.exp(-(t - 240.2) / 4.0)

    log = _log(plan, 360.2, heading, lambda t: 4.0)
    lg = legs(log)
    assert [g["heading_deg"] for g in lg] == [280.0, 300.0, 280.0]
    assert lg[-1]["t1"] == pytest.approx(360.2)
    figs, det = mission_figures("heading_change", log, 0.0)
    assert set(figs) == {"overshoot_deg", "settling_s"}
    up, down = det["steps"]
    assert up["overshoot"] == pytest.approx(3.0 * np.exp(-2 * np.pi / 10) * 1.0, rel=0.05)
    assert down["overshoot"] == 0.0
    # down: 20 e^{−s/4} ≤ 2 from s = 4 ln 10 = 9.21 s → first sample after the last exit
    assert down["settling_s"] == pytest.approx(4 * np.log(10.0), abs=0.11)
    assert figs["overshoot_deg"] == pytest.approx(up["overshoot"])
    assert figs["settling_s"] == pytest.approx(max(up["settling_s"], down["settling_s"]))
    assert det["settled"]


def test_depth_change_unsettled_and_straight_run():
    plan = [(0.0, _leg(1, 280.0, 4.0)), (100.0, _leg(2, 280.0, 5.0)),
            (200.0, _leg(3, 280.0, 4.0))]
    # sits 0.15 m short of every goal: never settles within 0.1 m, overshoot 0 up, 0.15 down?
    # (short of 4 m from 5 m means deeper than 4: not past it; past it would be shallower)
    log = _log(plan, 300.0, lambda t: 280.0,
               lambda t: (4.0 if t < 100 else 5.0 if t < 200 else 4.0) - 0.15)
    figs, det = mission_figures("depth_change", log, 0.0)
    assert not det["settled"]
    assert figs["settling_s"] == pytest.approx(100.0)
    assert figs["overshoot_m"] == pytest.approx(0.15)   # 3.85 m is past 4 m coming up
    straight = _log([(0.0, _leg(1, 280.0, 4.0))], 300.0,
                    lambda t: 281.0 + 0.2 * np.sin(t), lambda t: 4.0 + 0.03 * np.sin(0.3 * t))
    f, d = mission_figures("straight_run", straight, 150.0)
    assert f["heading_band_deg"] == pytest.approx(0.2, abs=1e-3)
    assert f["heading_rms_deg"] == pytest.approx(np.sqrt(1 + 0.02), rel=0.01)
    assert f["depth_band_m"] == pytest.approx(0.03, abs=1e-4)
    assert d["window_s"] == [150.0, 300.0]
    with pytest.raises(ValueError, match="not longer than"):
        mission_figures("straight_run", straight, 400.0)


def _table(a1, new):
    return {"A1": {"heading_change": {"overshoot_deg": a1[0], "settling_s": a1[1]},
                   "straight_run": {"heading_rms_deg": a1[2]}},
            "new": {"heading_change": {"overshoot_deg": new[0], "settling_s": new[1]},
                    "straight_run": {"heading_rms_deg": new[2]}}}


def test_worst_a1_by_goal_and_table_text():
    t = _table((9.3, 120.0, 8.35), (2.9, 15.8, 0.12))
    w = worst_a1(t)
    # 9.3/2 = 4.65 beats 8.35/2 = 4.18 and 120/60 = 2
    assert (w["mission"], w["metric"]) == ("heading_change", "overshoot_deg")
    assert w["ratio_value"] == pytest.approx(9.3 / 2.9)
    assert w["relative_to_goal"] == pytest.approx(9.3 / GOALS["overshoot_deg"])
    det = {"A1": {"heading_change": {"settled": False}}, "new": {}}
    text = format_table(t, det)
    assert ">120" in text and "WORSE" not in text
    worse = format_table(_table((1.0, 10.0, 1.0), (2.0, 5.0, 1.0)), {})
    assert worse.count("WORSE") == 1


def test_noise_floor_ties_only_for_straight_run_bands():
    t = {"A1": {"straight_run": {"heading_band_deg": 0.394, "depth_band_m": 0.0423,
                                 "heading_rms_deg": 8.35}},
         "new": {"straight_run": {"heading_band_deg": 0.398, "depth_band_m": 0.0500,
                                  "heading_rms_deg": 8.36}}}
    det = {k: {"straight_run": {"samples": {"heading": 1500, "pitch": 1500, "depth": 1400}}}
           for k in ("A1", "new")}
    floors = noise_floors(det, {"noise_angle_deg": 0.1, "noise_depth": 0.01})
    assert floors["depth_band_m"].n == 1400
    assert floors["heading_band_deg"].mean == pytest.approx(0.335, rel=0.03)
    text = format_table(t, det, floors)
    lines = {ln.split()[1]: ln for ln in text.splitlines()[1:4]}
    assert lines["heading_band_deg"].endswith("tie (noise floor)")
    assert lines["depth_band_m"].endswith("WORSE")          # +0.0077 m: beyond 2 spreads
    assert lines["heading_rms_deg"].endswith("WORSE")       # not a band: compared as it is
    assert "tie = both bands" in text


# ------------------------------------------------------------------------- options
def test_defines_per_mission_and_all():
    d = fm.defines(["seed=3", "straight_run:apps.helm.plan.0.duration_s=60",
                     "apps.sim.noise={rate_deg_s: 0.2}"])
    assert d["straight_run"] == ["seed=3", "apps.helm.plan.0.duration_s=60",
                                 "apps.sim.noise={rate_deg_s: 0.2}"]
    assert d["rudder_steps_long"] == ["seed=3", "apps.sim.noise={rate_deg_s: 0.2}"]
    with pytest.raises(UsageError, match="not one of"):
        fm.defines(["nosuch:seed=1"])


def test_truth_forms(veh):
    ns = argparse.Namespace
    over, desc = fm.truth_overrides(ns(truth="C1_3"), veh)
    assert "apps.sim.model=linear" in over and "apps.sim.set=C1_3" in over
    assert desc == "linear set C1_3 of caribou_extended"
    over, desc = fm.truth_overrides(ns(truth="caribou_extended"), veh)
    assert over == [f"apps.sim.vehicle={veh.path}"] and desc.startswith("nonlinear")
    over, _ = fm.truth_overrides(ns(truth="caribou_extended:B"), veh)
    assert "apps.sim.set=B" in over
    with pytest.raises(UsageError, match="no linear set"):
        fm.truth_overrides(ns(truth="caribou_extended:ZZ"), veh)


def test_bad_options_exit_2_before_flying(tmp_path, capsys):
    from apps.cli import main

    assert main(["forward-design", "--settle-s", "400", "--out", str(tmp_path / "x")]) == 2
    assert "--settle-s" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    assert main(["forward-design", "--truth", "nosuchvehicle", "--out",
                 str(tmp_path / "y")]) == 2
    assert not (tmp_path / "y").exists()
    assert main(["forward-design", "--desired-rate-tau-s", "11", "--out",
                 str(tmp_path / "z")]) == 2
    assert "--desired-rate-tau-s" in capsys.readouterr().err
    assert not (tmp_path / "z").exists()


def test_mission_derived_goals():
    from apps.commands.forward_design.missions import largest_step, noise_levels

    # missions/heading_change.yaml: 280 → 300 → 280; depth_change: 4 → 5 → 4 (§9)
    assert largest_step([], "heading_deg") == pytest.approx(20.0)
    assert largest_step([], "depth_m") == pytest.approx(1.0)
    assert largest_step(["apps.helm.plan.1.heading_deg=10"], "heading_deg") == \
        pytest.approx(90.0)  # 280 → 10 wraps: 90°, not 270°
    # missions/_base.yaml noise, its 0.1 s lockstep tick and the depth app's 5 Hz
    assert noise_levels([]) == {"noise_angle_deg": 0.1, "noise_rate_dps": 0.1,
                                 "noise_depth": 0.01, "tick": pytest.approx(0.1),
                                 "depth_tick": pytest.approx(0.2)}
    assert fd._goals(["overshoot={heading: 0.1}", "zeta_slow=0.6"]) == {
        "overshoot": {"heading": 0.1}, "zeta_slow": 0.6}
    with pytest.raises(UsageError, match="KEY=VALUE"):
        fd._goals(["zeta_slow"])


def test_agreement_columns_designed_to_flown(tmp_path):
    from apps.commands.forward_design.report import agreement
    from apps.launch.flights import StepCheck, fly, gain_overrides
    from apps.launch.mission import override
    from vehicle.design.goals import TuneGoals
    from vehicle.model.files import load_vehicle

    veh = load_vehicle("caribou_extended")
    lin = veh.linear_sets["A"]
    g = veh.gain_sets["A1"]
    table = {"A1": {"heading_change": {"overshoot_deg": 9.3}, "depth_change":
                    {"overshoot_m": 0.18}}}
    # "the heading change flown on the fitted set": here the check's own 20° step on A
    with StepCheck(veh, {"A": lin}, TuneGoals(), workdir=tmp_path) as chk:
        _res, log = fly(str(chk.mission), [override("apps.sim.set", "check_0"),
                                           override("apps.helm.plan.1.heading_deg", 300.0),
                                           *gain_overrides(g)], tmp_path / "heading")
    a = agreement(veh, lin, {"A1": g}, TuneGoals(), table, {"A1": {"heading_change": log}})
    h, d = a["A1"]["heading"], a["A1"]["depth"]
    assert h["flown"] == pytest.approx(9.3 / 20.0) and d["flown"] == pytest.approx(0.18)
    assert "mission" in h and "mission" not in d
    # the tick delays move a continuous figure little; the mission equals the step here
    assert h["pade"] == pytest.approx(h["polynomial"], abs=5e-3)
    assert h["mission"] == pytest.approx(h["sampled"], abs=1e-12)
    assert h["sampled"] == pytest.approx(h["pade"], abs=2e-3)


def test_speed_robustness_rows_are_the_loops_worst():
    from vehicle.design.forward import speed_robustness
    from vehicle.design.goals import TuneGoals
    from vehicle.design.robust import robustness
    from vehicle.model.files import load_vehicle

    veh = load_vehicle("caribou_extended")
    sets = {k: veh.linear_sets[k] for k in ("A", "C2_0")}
    gains = {"B": veh.gain_sets["B"], "A1": veh.gain_sets["A1"]}
    goals = {"B": TuneGoals(), "A1": TuneGoals(desired_rate_tau_s=0.6)}
    rows = speed_robustness(veh, sets, gains, goals)
    assert [(r["gains"], r["set"]) for r in rows] == [("B", "A"), ("B", "C2_0"), ("A1", "A"),
                                                       ("A1", "C2_0")]
    ref = robustness(veh, {"B": gains["B"]}, {"C2_0": sets["C2_0"]}, goals["B"])
    b = rows[1]
    assert b["stable"] and b["U"] == pytest.approx(2.0)
    assert b["sigma"] == pytest.approx(min(r.sigma for r in ref))
    assert b["phase_margin"] == pytest.approx(min(r.analysis.as_dict()["phase_margin"]
                                                  for r in ref))
    assert b["overshoot_depth"] == pytest.approx(next(r.step.overshoot for r in ref
                                                      if r.loop == "depth"))
