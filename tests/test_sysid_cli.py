"""``auv sysid`` end to end: synthetic step missions written as .alog files, fitted from set A.

The "truth" is T9.3 C1_3 at 1.3 m/s with the −6° rudder offset, flown through the actuator
model with closed-loop holds between the steps (rudder −10, +10, −15, +15°; elevator 3, 5, 10,
15°), rate noise 0.1 deg/s. What four 10 s windows at that noise can tell (the tool's own
standard errors, and the Cramér–Rao figures in the report) is ~3–12 % on the yaw poles and
zero and ~2–25 % on the pitch ones, so those are checked against the reported uncertainty.
The 5 % criterion on the missions as flown, through the launcher, with the closed-loop
recovery after each step, is tests/test_sysid_missions.py (docs/sysid.md has the figures).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from apps import cli
from bus.logs.alog.write import AlogWriter
from vehicle.linear.plane import plane_tf
from vehicle.model.files import load_vehicle
from vehicle.sysid.speeds import carry
from vehicle.sysid.synth import (
    ELEVATOR_STEPS,
    RUDDER_STEPS,
    Disturbance,
    messages,
    simulate_mission,
)

VEH = load_vehicle("caribou_extended")
TRUTH = VEH.linear_sets["C1_3"]
MASS_FIX = {"yaw": ["Yvdot=-616", "Izz=548"], "pitch": ["Zwdot=-652", "Iyy=659"]}  # T9.3 C1_3
COEFFS = {"yaw": ("Yv", "Nv", "Yr", "Nr", "Ydr", "Ndr"),
          "pitch": ("Zw", "Mw", "Zq", "Mq", "Zde", "Mde")}


def _write(path, signals):
    with AlogWriter(path, logstart=1.7e9) as w:
        for t, name, value, src in messages(signals):
            w.write(name, t, value, src)
    return str(path)


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("sysid")
    out = {}
    for plane, steps in (("yaw", RUDDER_STEPS), ("pitch", ELEVATOR_STEPS)):
        out[plane] = _write(d / f"{plane}.alog", simulate_mission(
            VEH, TRUTH, steps, rng=np.random.default_rng(3)))
    out["yaw_nomarkers"] = _write(d / "yaw_nomarkers.alog", simulate_mission(
        VEH, TRUTH, RUDDER_STEPS, rng=np.random.default_rng(5), markers=False))
    # an elevator kick during the second rudder step (it starts at t = 90 s)
    out["yaw_disturbed"] = _write(d / "yaw_disturbed.alog", simulate_mission(
        VEH, TRUTH, RUDDER_STEPS, rng=np.random.default_rng(6),
        disturbances=[Disturbance("pitch", 93.0, 96.0, 8.0)]))
    out["dir"] = d
    return out


def _run(capsys, argv):
    code = cli.main(["sysid", *argv, "--quiet"])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def _json(capsys, argv):
    code, out, err = _run(capsys, [*argv, "--json"])
    assert code == 0, err
    return json.loads(out)


def _truth_roots(plane):
    tf = plane_tf(TRUTH, VEH.linear_mass, plane)
    return tf.poles(), tf.zeros()


def _roots(pairs):
    return np.array([complex(re, im) for re, im in pairs])


def _rel_errors(d, plane):
    tp, tz = _truth_roots(plane)
    got_p, got_z = _roots(d["tf_fitted"]["poles"]), _roots(d["tf_fitted"]["zeros"])
    keep = np.abs(tp) > 1e-9  # the free integrator is exactly 0 in both
    assert np.all(np.abs(got_p[~keep]) < 1e-9)
    return (np.abs(got_p[keep] - tp[keep]) / np.abs(tp[keep]),
            np.abs(got_z - tz) / np.abs(tz), keep)


@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_rate_only_fit_from_set_a(capsys, logs, plane):
    # the thesis's procedure: four 10 s windows, the rate alone
    args = [logs[plane], "--plane", plane, "--initial", "caribou_extended:A", "--window-s", "10",
            "--after-s", "0", "--no-velocity", "--offset-deg", "-6" if plane == "yaw" else "0"]
    d = _json(capsys, args)
    assert d["U"] == pytest.approx(1.3) and d["initial_carried_from_U"] == 1.5
    assert len(d["windows"]) == 4 and all(w["accepted"] for w in d["windows"])
    assert d["rms_after"]["overall"] <= 0.5 * d["rms_before"]["overall"]
    assert d["rms_after"]["overall"] == pytest.approx(0.1, rel=0.1)  # down to the noise
    assert all(a < b for a, b in zip(d["rms_after"]["windows"], d["rms_before"]["windows"],
                                     strict=True))
    # T9.1 / T9.2: the initial acceleration per deflection, −0.51 / −0.46 in C1_3
    assert d["accel"]["alpha"] == pytest.approx(-0.51 if plane == "yaw" else -0.46, rel=0.03)
    # poles and zeros agree with the truth within 3 reported standard errors
    tp, tz = _truth_roots(plane)
    got_p, got_z = _roots(d["tf_fitted"]["poles"]), _roots(d["tf_fitted"]["zeros"])
    se_p = np.array([complex(*p) for p in d["tf_fitted"]["poles_stderr"]])
    se_z = np.array([complex(*p) for p in d["tf_fitted"]["zeros_stderr"]])
    for got, true, se in ((got_p, tp, se_p), (got_z, tz, se_z)):
        assert np.all(np.abs(got.real - true.real) <= 3 * se.real + 1e-9)
        assert np.all(np.abs(got.imag - true.imag) <= 3 * se.imag + 1e-9)
        # the fitted heave force Z0 (pitch) is one more unknown: on this neutral truth it
        # moves the zero's standard error from 0.101 to 0.127 (its error from 18 to 8 %)
        assert np.all(se.real <= 0.35 * np.abs(true) + 1e-9)
    if plane == "pitch":  # the truth is neutral: no constant heave force (0.8 N found)
        assert d["heave_force_estimated"] and abs(d["heave_force_N"]) < 2.0
        assert d["net_buoyancy_kg"] == pytest.approx(-d["heave_force_N"] / 9.81, rel=0.01)
    else:
        assert d["heave_force_N"] is None and "Z0" not in d["free"]
    p_err, z_err, _ = _rel_errors(d, plane)
    print(f"\n{plane} rate-only from A: pole errors {np.round(100 * p_err, 1)} %, zero errors "
          f"{np.round(100 * z_err, 1)} %; RMS {d['rms_before']['overall']:.3f} -> "
          f"{d['rms_after']['overall']:.3f} deg/s")
    # what the rate data cannot say, stated
    struct = [u for u in d["unidentifiable"] if u["kind"] == "structural"]
    assert len(struct) == 4
    assert "shows only its transfer function" in d["identifiability"]
    assert all(v is None for k, v in d["stderr"].items() if k in COEFFS[plane])
    # the inertia follows the control derivative through α (§9.3)
    inertia, ctrl, added = {"yaw": ("Izz", "Ndr", "Nrdot"),
                            "pitch": ("Iyy", "Mde", "Mqdot")}[plane]
    f = d["fitted"]
    assert f[inertia] - f[added] == pytest.approx(f[ctrl] / d["accel"]["alpha"], rel=1e-3)


@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_velocity_with_mass_terms_at_truth_recovers_the_coefficients(capsys, logs, plane):
    args = [logs[plane], "--plane", plane, "--use-velocity", "--fix", *MASS_FIX[plane],
            "--window-s", "10", "--after-s", "0", "--offset-deg", "-6" if plane == "yaw" else "0"]
    d = _json(capsys, args)
    truth = getattr(TRUTH, plane)
    errs = {k: d["fitted"][k] / getattr(truth, k) - 1.0 for k in COEFFS[plane]}
    print(f"\n{plane} with velocity: " + ", ".join(f"{k} {100 * e:+.1f}%"
                                                 for k, e in errs.items()))
    for k, e in errs.items():
        assert abs(e) < 0.10, (k, e)
        assert d["stderr"][k] is not None and d["stderr"][k] < 0.2 * abs(d["fitted"][k])
    p_err, z_err, _ = _rel_errors(d, plane)
    assert np.all(p_err < 0.05) and np.all(z_err < 0.05)
    assert d["fit"]["velocity_weight"] == pytest.approx(20.0, rel=0.15)  # 0.1 deg/s / 5 mm/s
    assert d["velocity_rms_after"] < d["velocity_rms_before"]


@pytest.mark.slow
def test_estimated_offset_comes_back(capsys, logs):
    d = _json(capsys, [logs["yaw"], "--estimate-offset"])
    assert d["offset_estimated"]
    assert d["offset_deg"] == pytest.approx(-6.0, abs=0.5)
    assert d["offset_stderr_deg"] is not None and d["offset_stderr_deg"] < 0.5
    assert d["rms_after"]["overall"] < 0.12
    # held at the vehicle file's 0° instead, the fit is visibly worse, and not trusted
    code, out, _ = _run(capsys, [logs["yaw"], "--offset-deg", "0", "--json"])
    d0 = json.loads(out)
    assert d0["rms_after"]["overall"] > 1.5 * d["rms_after"]["overall"]
    assert (code == 3) == (not d0["verdict"]["ok"])


def test_out_writes_the_set_and_the_speeds_into_a_copy(capsys, logs, tmp_path):
    out = tmp_path / "fitted.yaml"
    before = load_vehicle("caribou_extended")
    d = _json(capsys, [logs["yaw"], "--offset-deg", "-6", "--out", str(out), "--name", "C",
                       "--speeds", "1.0", "1.5", "2.0"])
    assert d["written_sets"] == ["C", "C_1_0", "C_1_5", "C_2_0"]
    veh = load_vehicle(out)
    c = veh.linear_sets["C"]
    assert abs(c.U - 1.3) < 1e-12
    for k, v in d["fitted"].items():
        assert getattr(c.yaw, k) == pytest.approx(v, rel=1e-12)
    # the pitch plane is the initial set carried to 1.3 m/s, untouched by a yaw fit
    assert c.pitch == carry(before.linear_sets["A"], before, 1.3).pitch
    for name, U in (("C_1_0", 1.0), ("C_1_5", 1.5), ("C_2_0", 2.0)):
        s = veh.linear_sets[name]
        assert s.U == U
        assert s.yaw.Izz == c.yaw.Izz and s.yaw.Yvdot == c.yaw.Yvdot
        assert s.yaw.Nr == pytest.approx(d["speeds"][f"{U:g}"]["yaw"]["Nr"], rel=1e-12)
    assert veh.linear_sets["C_2_0"].yaw.Nr / c.yaw.Nr == pytest.approx(-767 / -520, rel=0.01)
    assert set(before.linear_sets) <= set(veh.linear_sets)  # the rest of the file is kept
    assert load_vehicle("caribou_extended") == before  # the packaged file is not touched


def test_plot_writes_a_recording_and_pngs(capsys, logs, tmp_path):
    d = _json(capsys, [logs["yaw"], "--offset-deg", "-6", "--plot", str(tmp_path / "fig")])
    rrd = tmp_path / "fig" / "sysid_yaw.rrd"
    assert str(rrd) in d["plots"]
    assert rrd.read_bytes()[:4] == b"RRF2"
    pytest.importorskip("matplotlib")
    png = tmp_path / "fig" / "sysid_yaw.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_text_report_has_the_thesis_tables(capsys, logs):
    code, out, _ = _run(capsys, [logs["pitch"], "--plane", "pitch"])
    assert code == 0
    for text in ("initial angular acceleration per deflection (T9.2", "parameters (T9.3 style)",
                 "fitted: θ/δe = (", "RMS rate error per window (T9.10)", "sensitivity (T9.6)",
                 "identifiability:", "moment equation scaled", "follows M_δe"):
        assert text in out, text


def test_windows_fall_back_to_the_control_flags(capsys, logs):
    d = _json(capsys, [logs["yaw_nomarkers"], "--offset-deg", "-6"])
    assert [w["origin"] for w in d["windows"]] == ["flag"] * 4
    assert [round(w["deflection_deg"]) for w in d["windows"]] == [-10, 10, -15, 15]
    assert d["rms_after"]["overall"] <= 0.5 * d["rms_before"]["overall"]


def test_a_window_disturbed_in_pitch_is_rejected_with_its_reason(capsys, logs):
    code, out, _ = _run(capsys, [logs["yaw_disturbed"], "--offset-deg", "-6"])
    assert code == 0
    assert "yaw #2 (+10°)" in out and "REJECTED: disturbed in the pitch plane" in out
    d = _json(capsys, [logs["yaw_disturbed"], "--offset-deg", "-6"])
    assert [w["accepted"] for w in d["windows"]] == [True, False, True, True]
    assert len(d["rms_after"]["windows"]) == 3


def test_nelder_mead_with_an_iteration_limit(capsys, logs):
    d = _json(capsys, [logs["yaw"], "--offset-deg", "-6", "--method", "nelder-mead",
                       "--max-iter", "400"])
    assert d["fit"]["method"] == "nelder-mead" and d["fit"]["iterations"] <= 400
    assert d["rms_after"]["overall"] <= 0.5 * d["rms_before"]["overall"]


def test_progress_goes_to_stderr(capsys, logs):
    code = cli.main(["sysid", logs["yaw"], "--offset-deg", "-6", "--json"])
    cap = capsys.readouterr()
    assert code == 0
    json.loads(cap.out)  # stdout stays one JSON object
    assert "fit: iteration 1" in cap.err and "fit: done" in cap.err


@pytest.mark.parametrize("argv,message", [
    ([], "give at least one LOG"),
    (["X.alog", "--initial", "A"], "expected VEHICLE:SET"),
    (["X.alog", "--initial", "caribou_extended:Z9"], "no linear set 'Z9'"),
    (["X.alog"], "no such file"),
    (["{yaw}", "--free", "Zw"], "unknown yaw parameter(s) Zw"),
    (["{yaw}", "--fix", "Yv=abc"], "is not a number"),
    (["{yaw}", "--free", "Yv", "--fix", "Yv"], "both --free and --fix"),
    (["{yaw}", "--plane", "pitch"], "nothing to identify the pitch plane"),
    (["{yaw}", "--window-s", "0"], "--window-s"),
    (["{yaw}", "--pitch-from-yaw"], "use it with --plane pitch"),
])
def test_usage_errors(capsys, logs, tmp_path, argv, message):
    argv = [a.format(yaw=logs["yaw"]) if a.startswith("{") else a for a in argv]
    if argv and argv[0] == "X.alog":
        argv[0] = str(tmp_path / "X.alog")
    code, _, err = _run(capsys, argv)
    assert code == 2
    assert message in err, err


def test_free_inertia_unties_it(capsys, logs):
    d = _json(capsys, [logs["yaw"], "--offset-deg", "-6", "--free", "Izz"])
    assert "Izz" in d["free"] and not d["inertia_follows_initial_acceleration"]
    assert d["accel"] is None
    d2 = _json(capsys, [logs["yaw"], "--offset-deg", "-6", "--fix", "Izz=600"])
    assert d2["fitted"]["Izz"] == 600.0 and "Izz" not in d2["free"]


def test_synthetic_truth_is_what_the_files_hold(logs):
    """Guard for the fixtures: the written log replays the truth's rates."""
    from bus.logs import load_log

    log = load_log(logs["yaw"])
    steps = [v for v in log["SYSID_STEP"].values if v.startswith("event=start")]
    assert steps[0] == "event=start,plane=yaw,index=1,deflection_deg=-10,duration_s=10"
    rate = log["NAV_YAW_RATE"]
    assert rate.kind == "double" and np.median(np.diff(rate.times)) == pytest.approx(0.1)
    assert dataclasses.is_dataclass(TRUTH)


def test_a_fit_the_data_cannot_pin_exits_3_and_says_so_last(capsys, logs, tmp_path):
    out = tmp_path / "fitted.yaml"
    code, text, _ = _run(capsys, [logs["yaw"], "--window", "40:43", "--window", "90:93",
                                  "--no-plot", "--out", str(out)])
    assert code == 3
    last = text.strip().splitlines()[-1]
    assert last.startswith("yaw fit NOT TRUSTED (exit 3): these data pin the poles only to")
    assert not out.exists() and f"{out} not written: the fit is not trusted" in text
    code, text, _ = _run(capsys, [logs["yaw"], "--window", "40:43", "--json"])
    d = json.loads(text)
    assert code == 3 and not d["verdict"]["ok"] and "NOT TRUSTED" in d["verdict"]["line"]


@pytest.mark.slow
def test_no_options_say_what_they_chose_and_draw_next_to_the_log(capsys, logs, tmp_path):
    log = tmp_path / "run" / "yaw.alog"
    log.parent.mkdir()
    log.write_bytes(Path(logs["yaw"]).read_bytes())
    code, text, _ = _run(capsys, [str(log)])
    assert code == 0
    lines = text.strip().splitlines()
    assert any(ln.startswith("defaults: zero offset estimated") for ln in lines)
    assert "recovery to the next step" in text and "[marker]" in text
    assert lines[-1].startswith("yaw fit trusted: physical")
    if importlib.util.find_spec("matplotlib") is not None:
        png = log.parent / "sysid_yaw.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and f"wrote {png}" in text
        png.unlink()
    code, text, _ = _run(capsys, [str(log), "--no-plot"])
    assert code == 0 and not (log.parent / "sysid_yaw.png").exists()
    # windows by hand: the held part, then the rest of the span as recovery
    d = _json(capsys, [str(log), "--window", "40:75", "--window", "140:175"])
    assert [(w["origin"], w["t0"], w["t1"], w["t_end"]) for w in d["windows"]] == [
        ("hand", 40.0, 50.0, 75.0), ("hand", 140.0, 150.0, 175.0)]
    code, _, err = _run(capsys, [str(log), "--window", "75:40"])
    assert code == 2 and "T1 after T0" in err
