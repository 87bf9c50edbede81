"""The default forward design no longer flies the straight run still trimming (issue 25 item 4).

The tuner's integral objective bounded the integral's size and maximised ``Ki`` but said
nothing of how long the trim takes: on the default nonlinear truth its heading loop took 480 s
to take a 6.5° rudder bias down to the 0.1° sensor noise, and the straight run's figures
(250–400 s) still held the tail. The trim-time requirement (``TuneGoals.trim_s``) asks for it
by a stated time. Fast checks here on the tuner's models; the whole default
``auv forward-design`` against A1 is the slow test at the end.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from vehicle.design import responses
from vehicle.design.forward import tuning_sets
from vehicle.design.goals import TuneGoals, trim_disturbance
from vehicle.design.objective import goal_delays, loop_polys, plant_polys, trim_time
from vehicle.design.search import START, tune_stage, with_values
from vehicle.model.files import load_vehicle

ROOT = Path(__file__).resolve().parents[1]
VEH = load_vehicle("caribou_extended")
#: The goals forward-design derives on the default truth (trims of the step missions'
#: approach legs at 1.44 m/s, the missions' noise, 0.8 × the 250 s settle).
GOALS = TuneGoals(rudder_bias_deg=6.5, elevator_trim_deg=0.61, pitch_trim_deg=1.78,
                  trim_speed=1.44, overshoot={"heading": 0.1, "depth": 0.1},
                  deflection_noise_deg=0.82, desired_rate_tau_s=0.6, noise_angle_deg=0.1,
                  noise_depth=0.01, trim_s=200.0)


def _plants(goals):
    sets = tuning_sets(VEH.linear_sets["A"], VEH, 1.44, (1.0, 2.0))
    return [plant_polys(lin, VEH.linear_mass, VEH.actuator, goal_delays(goals)[0])
            for lin in sets.values()]


def _heading_trim(gains, plants, goals=GOALS):
    lp = loop_polys("heading", plants[0], gains, goals.pitch_path, goals.ref_path)
    return trim_time("heading", lp, gains, plants[0]["yaw"].U, goals)


def test_trim_time_is_where_the_bias_response_enters_the_residual():
    plants = _plants(GOALS)
    g = with_values(START, {"heading": {"kp": 0.65, "kd": 1.4, "ki": 0.013}})
    t = _heading_trim(g, plants)
    d, residual = trim_disturbance("heading", g, GOALS, 1.44)
    assert d == pytest.approx(math.radians(6.5)) and residual == pytest.approx(math.radians(0.1))
    lp = loop_polys("heading", plants[0], g, GOALS.pitch_path, GOALS.ref_path)
    ref = responses.trim_figures(lp, d, residual, t_end=600.0, n=8192).trim_time
    assert t == pytest.approx(ref, abs=1.0)  # interpolated crossing vs a fine grid
    assert 100.0 < t < 400.0


def test_the_old_default_gains_were_still_trimming_in_the_straight_run_window():
    # the default design's heading gains before the requirement (stops.md, seed 1)
    old = with_values(START, {"heading": {"kp": 0.4521, "kd": 1.481, "ki": 0.004534}})
    assert _heading_trim(old, _plants(GOALS)) > 400.0  # past the 250 s settle of the run


@pytest.mark.slow
def test_the_tuner_meets_the_trim_requirement():
    plants = _plants(GOALS)
    st = tune_stage(("heading",), START, plants, GOALS, maxiter=8, popsize=5)
    tuned = with_values(START, st.values)
    assert _heading_trim(tuned, plants) <= 1.02 * GOALS.trim_s
    assert st.scores["heading"].trim_s == pytest.approx(_heading_trim(tuned, plants), rel=1e-6)


@pytest.mark.slow
@pytest.mark.process
def test_default_forward_design_beats_a1_on_every_figure(tmp_path):
    """The whole default command (~90 s on an idle machine): no figure worse than A1's; a
    straight-run band may tie at the sensor-noise floor (the report's own rule)."""
    out = tmp_path / "fd"
    p = subprocess.run([sys.executable, "-m", "apps.cli", "forward-design", "--out", str(out),
                        "--json", "--quiet"], cwd=ROOT, capture_output=True, text=True,
                       timeout=1800)
    assert p.returncode == 0, p.stderr[-3000:]
    doc = json.loads((out / "forward_design.json").read_text())
    from apps.commands.forward_design.report import FLOOR_BANDS, noise_floors
    from vehicle.design.performance import verdict

    assert set(doc["fits"]) == {"yaw", "pitch"}  # (test_forward_design_nonlinear_fit, seed 1)
    for plane, fit in doc["fits"].items():
        assert fit["windows"] >= 2 and fit["rms_after"] < 0.5 * fit["rms_before"], (plane, fit)
    floors = noise_floors(doc["details"], {"noise_angle_deg": 0.1, "noise_depth": 0.01})
    for mission, figs in doc["table"]["A1"].items():
        for metric, a1 in figs.items():
            new = doc["table"]["new"][mission][metric]
            fl = floors.get(metric) if mission == "straight_run" else None
            assert verdict(a1, new, fl) in ("yes", "tie"), (mission, metric, a1, new)
            if metric not in FLOOR_BANDS:
                assert new < a1, (mission, metric, a1, new)
    # the straight run no longer trims in its window: the heading error's RMS is at the noise
    assert doc["table"]["new"]["straight_run"]["heading_rms_deg"] < 0.3
    assert doc["table"]["new"]["straight_run"]["depth_rms_m"] < 0.02
