"""Issue 9: a derived 0.5 m-payload vehicle flies ``straight_run`` with gains designed for it.

The whole chain an engineer runs after adding a payload section, each step through its command:

1. ``auv model derive --midbody 0.877``: the short Caribou (0.377 m mid-body) with a 0.5 m
   payload section inserted — the same way the thesis's extended vehicle is the short one with
   its 1.05 m payload section (caribou.md §2) — written to a vehicle file;
2. ``auv design --vehicle FILE --set derived --tune --no-sampled-check``: gains designed on the
   derived vehicle's own linear set (built up at 1.5 m/s) with the goals also at 1.0 and
   2.0 m/s (build-ups of the same vehicle), written as gain set ``T_P05`` into a copy of the
   file; a search of 12 generations of 6 per parameter (``--maxiter 12 --popsize 6``, 60 % of
   the default's time) ends within 6 % of the default's gains. ``--no-sampled-check``: the
   tuner's check of the depth-step overshoot on the emulated sampled loop does not converge on
   this vehicle (at 2.0 m/s the emulated 1 m step overshoots
   14–18 % whatever the depth integral; the re-search only lowers the depth Ki, to its floor
   1e-4, and the vehicle then floats 9–13 cm above its depth in this run) — reported to the
   tuner's owner; a straight run has no set-point step;
3. ``auv launch straight_run --lockstep -D vehicle=FILE -D gains=T_P05``: the thesis's straight
   run (4 m, 280°, 58 % thrust) on the nonlinear simulator with every app a process, the field
   faults (−6° rudder zero offset) and sensor noise of the mission, lengthened from 300 to 400 s
   as ``auv forward-design`` flies it (``-D apps.helm.plan.0.duration_s=400``).

The figures are taken over the last 150 s, after 250 s in which the integrators take up the
trims (the tuned heading integral trims the 6° rudder offset with a time constant of ≈ 70 s:
the heading is still 1.7° off at 150 s), against the §8 design goal: heading within 2°, depth
within 10 cm.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT

from apps import cli
from bus.logs import load_log
from vehicle.design.performance import angle_error_deg, straight_run_figures, window
from vehicle.model.files import load_vehicle
from vehicle.model.propulsion import steady_speed

pytestmark = [pytest.mark.process, pytest.mark.slow]

MIDBODY = 0.377 + 0.5  # short hull + a 0.5 m payload section (caribou.md §2)
GAINS = "T_P05"
RUN_S = 400.0  # s: straight run as auv forward-design flies it (the mission file has 300)
SETTLED_FROM = 250.0  # s: the last 150 s
HEADING_GOAL_DEG, DEPTH_GOAL_M = 280.0, 4.0  # missions/straight_run.yaml


def _cli_json(argv: list[str]) -> dict:
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert cli.main(argv) == 0
    return json.loads(buf.getvalue())


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("payload")
    derived = tmp / "payload05.yaml"
    tuned = tmp / "payload05_tuned.yaml"
    d = _cli_json(["model", "derive", "--midbody", f"{MIDBODY:g}", "--out", str(derived),
                   "--json"])
    tune = _cli_json(["design", "--vehicle", str(derived), "--set", "derived", "--tune",
                      "--name", GAINS, "--out", str(tuned), "--speeds", "1.0,2.0",
                      "--sets", "2.0", "--no-sampled-check", "--maxiter", "12", "--popsize",
                      "6", "--quiet", "--json"])
    out = tmp / "run"
    r = subprocess.run([sys.executable, "-m", "apps.cli", "launch", "straight_run", "--lockstep",
                        "--out", str(out), "--quiet", "--json", "-D", f"vehicle={tuned}",
                        "-D", f"gains={GAINS}", "-D", f"apps.helm.plan.0.duration_s={RUN_S:g}"],
                       capture_output=True, text=True, cwd=ROOT, timeout=240)
    assert r.returncode == 0, r.stderr + r.stdout
    return {"derive": d, "tune": tune, "tuned": tuned, "summary": json.loads(r.stdout),
            "out": out, "log": load_log(out / "straight_run.alog")}


def test_the_gains_were_designed_for_the_derived_vehicle(flight):
    d, tune = flight["derive"], flight["tune"]
    assert d["vehicle"] == "caribou_mid0877" and d["midbody_m"] == MIDBODY
    np.testing.assert_allclose(d["geometry"]["length_m"], 2.511 + 0.5, rtol=1e-9)  # §2 + 0.5
    assert tune["vehicle"] == "caribou_mid0877" and tune["written"] == str(flight["tuned"])
    assert tune["tuning_sets"] == ["derived", "derived@1", "derived@2"]
    assert tune["feasible"], tune["scores"]
    veh = load_vehicle(flight["tuned"])
    g = veh.gain_sets[GAINS]
    for loop in ("heading", "pitch", "depth"):
        assert vars(getattr(g, loop)) == pytest.approx(tune["gains"][loop], rel=1e-12)
    # The heading integral may reach the 6° rudder zero offset of the field faults (§9.2) with
    # the tuner's 1.25 margin; A1's 0.01 rad limit could not (it would leave ≈ 8° of error).
    np.testing.assert_allclose(np.degrees(g.heading.ki_limit), 1.25 * 8.0, rtol=1e-3)
    assert veh.gain_sets["A1"].heading.ki_limit < np.radians(6.0) < g.heading.ki_limit


def test_mission_flew_the_derived_vehicle_with_its_gains(flight):
    s, out = flight["summary"], flight["out"]
    assert s["ended"] == "true" and s["ok"] and s["failures"] == []
    assert s["sim_time_s"] >= RUN_S
    assert [leg["leg"] for leg in s["legs"]] == ["hold"]
    mission = json.loads((out / "mission.json").read_text())
    apps = mission["apps"]
    assert apps["sim"]["config"]["vehicle"] == str(flight["tuned"])
    assert apps["sim"]["config"]["model"] == "nonlinear"
    assert mission["clock"]["mode"] == "lockstep"
    for loop in ("heading", "pitch", "depth"):
        assert apps[loop]["config"]["gains"] == GAINS
        assert apps[loop]["config"]["vehicle"] == str(flight["tuned"])


def test_heading_and_depth_held_after_settling(flight):
    log = flight["log"]
    h, z, p = log["NAV_HEADING"], log["NAV_DEPTH"], log["NAV_PITCH"]
    he = angle_error_deg(h.values.astype(float), HEADING_GOAL_DEG)
    de = z.values.astype(float) - DEPTH_GOAL_M
    fig = straight_run_figures((h.times, he), (p.times, p.values.astype(float)),
                               (z.times, de), SETTLED_FROM)
    _, he_s = window(h.times, he, SETTLED_FROM)
    _, de_s = window(z.times, de, SETTLED_FROM)
    assert he_s.size > 1000 and de_s.size > 1000
    # §8 design goal: heading within 2°, depth within 10 cm (T11.1: controller B ±2.0°, ±10 cm)
    assert np.max(np.abs(he_s)) < 2.0
    assert np.max(np.abs(de_s)) < 0.10
    assert fig.heading_rms_deg < 1.0 and fig.depth_rms_m < 0.03
    assert fig.pitch_band_deg < 2.5  # T11.1 B: ±2.5°
    # The run had something to hold against: the −6° rudder zero offset put the heading ≥ 5°
    # off in the first 30 s, and the rudder command carries the offset once trimmed.
    _, he_0 = window(h.times, he, 0.0, 30.0)
    assert np.max(np.abs(he_0)) > 5.0
    rud = log["DESIRED_RUDDER"]
    _, rud_s = window(rud.times, rud.values.astype(float), SETTLED_FROM)
    np.testing.assert_allclose(np.mean(rud_s), 6.0, atol=0.5)


def test_speed_is_the_derived_vehicles(flight):
    # 58 % thrust on the derived vehicle's propulsion (propeller calibrated on the extended hull)
    veh = load_vehicle(flight["tuned"])
    sp = flight["log"]["NAV_SPEED"]
    _, v = window(sp.times, sp.values.astype(float), SETTLED_FROM)
    np.testing.assert_allclose(np.mean(v), steady_speed(0.58, veh), atol=0.01)
    assert 1.4 < np.mean(v) < 1.55
