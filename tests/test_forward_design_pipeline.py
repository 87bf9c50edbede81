"""End to end: a shortened ``auv forward-design`` on the linear C1_3 truth (about 40 s)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from vehicle.model.files import load_vehicle

ROOT = Path(__file__).resolve().parents[1]

RUDDER = ("rudder_steps_long:apps.helm.plan=[{leg: hold, heading_deg: 280, depth_m: 4.0, "
          "thrust_pct: 58, duration_s: 10}, {leg: rudder_step, rudder_deg: -10, duration_s: 5},"
          " {leg: hold, duration_s: 15}, {leg: rudder_step, rudder_deg: 10, duration_s: 5}, "
          "{leg: hold, duration_s: 3}]")
ELEVATOR = ("elevator_steps:apps.helm.plan=[{leg: hold, heading_deg: 280, depth_m: 8.0, "
            "thrust_pct: 58, duration_s: 10}, {leg: elevator_step, elevator_deg: 5, "
            "duration_s: 10}, {leg: hold, duration_s: 15}, {leg: elevator_step, "
            "elevator_deg: 10, duration_s: 10}, {leg: hold, duration_s: 3}]")
METRICS = {
    "straight_run": {"heading_band_deg", "heading_rms_deg", "pitch_band_deg", "pitch_rms_deg",
                     "depth_band_m", "depth_rms_m"},
    "heading_change": {"overshoot_deg", "settling_s"},
    "depth_change": {"overshoot_m", "settling_s"},
}


@pytest.mark.slow
@pytest.mark.process
def test_short_pipeline_on_linear_truth(tmp_path):
    out = tmp_path / "fd"
    cmd = [sys.executable, "-m", "apps.cli", "forward-design", "--truth", "C1_3",
           "--out", str(out), "--json", "--straight-s", "40", "--settle-s", "15",
           "--leg-s", "25", "--tune-maxiter", "5", "--tune-popsize", "5", "--tune-speeds",
           "-D", RUDDER, "-D", ELEVATOR]
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert p.returncode == 0, p.stderr[-3000:]
    doc = json.loads(p.stdout)
    # the table's shape: {"A1": {MISSION: {METRIC: value}}, "new": {...}, "gains_new": {...}}
    for key in ("A1", "new"):
        assert set(doc[key]) == set(METRICS)
        for mission, names in METRICS.items():
            assert set(doc[key][mission]) == names
            for v in doc[key][mission].values():
                assert math.isfinite(v) and v >= 0.0
        # settling times are bounded by the 25 s legs (censored there)
        assert doc[key]["heading_change"]["settling_s"] <= 25.0 + 1e-9
    assert set(doc["gains_new"]) == {"heading", "pitch", "depth"}
    assert doc["gains_new"]["pitch"]["ki"] == 0.0 and doc["gains_new"]["depth"]["kd"] == 0.0
    assert doc["gains_new"]["heading"]["ki_limit"] > math.radians(6.0)  # trims the −6° offset
    # A1 with the −6° rudder offset holds the heading ~8° off; the new integral trims it (a
    # search of 3 × 4 could stop at a heading integral too slow to trim within the 40 s run)
    assert doc["A1"]["straight_run"]["heading_rms_deg"] > 5.0
    assert doc["new"]["straight_run"]["heading_rms_deg"] < doc["A1"]["straight_run"][
        "heading_rms_deg"]
    assert "heading_change" in doc["unsettled"]["A1"]
    # designed vs flown overshoot, noise floors of the bands, the new gains' pitch filter
    full = json.loads((out / "forward_design.json").read_text())
    for key in ("A1", "new"):
        for loop in ("heading", "depth"):
            row = full["agreement"][key][loop]
            assert set(row) == {"polynomial", "pade", "sampled", "mission", "flown"}
            assert all(math.isfinite(v) and v >= 0.0 for v in row.values())
    assert set(full["floors"]) == {"heading_band_deg", "pitch_band_deg", "depth_band_m"}
    assert full["desired_rate_tau_s"] == pytest.approx(0.6)
    assert "Designed vs flown overshoot" in (out / "summary.md").read_text()
    # the report folder
    assert Path(doc["report"]) == out
    for name in ("summary.md", "forward_design.json", "fit_yaw.json", "fit_pitch.json",
                 "caribou_extended_forward.yaml"):
        assert (out / name).is_file(), name
    for run in ("steps/rudder_steps_long/rudder_steps_long", "steps/elevator_steps/elevator_steps",
                *(f"{k}/{m}/{m}" for k in ("A1", "new") for m in METRICS)):
        assert (out / f"{run}.alog").stat().st_size > 0, run
        assert (out / f"{run}.rrd").is_file(), run
    veh = load_vehicle(out / "caribou_extended_forward.yaml")
    g = veh.gain_sets["new"]
    assert g.heading.kp == pytest.approx(doc["gains_new"]["heading"]["kp"])
    assert g.depth.ki_limit == pytest.approx(doc["gains_new"]["depth"]["ki_limit"])
    assert "fit" in veh.linear_sets and "A1" in veh.gain_sets
    full = json.loads((out / "forward_design.json").read_text())
    assert full["table"]["new"] == doc["new"]
    assert full["fits"]["yaw"]["windows"] == 2 and full["fits"]["pitch"]["windows"] == 2
    md = (out / "summary.md").read_text()
    assert md.count("| straight_run |") == 6 and "| depth_change | settling_s |" in md
    # progress went to stderr throughout
    for stage in ("flying rudder_steps", "fit: yaw", "fit: pitch", "tune:", "new depth_change",
                  "done: report"):
        assert stage in p.stderr, stage
