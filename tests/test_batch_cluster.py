"""``auv batch`` on a local Dask cluster (2 worker processes): a small batch of short runs, its
table, a flight that fails and one that cannot fly, and the same command continued.

Three runs of a 10 s straight run, each flown at max_depth_m 100 and 3.5 (the vehicle starts
at 4 m: an all-stop at once, MISSION_DONE aborted), with the vehicle's Nrr, the rudder offset
and the water density drawn per run — run 2's density is not physical, so its two flights are
errors and the batch goes on. Then two more flights (run 3) by the same command with
``--runs 4``: eight in all."""

from __future__ import annotations

import json
import math

import pytest

from apps import cli
from apps.batch.table import Table
from apps.batch.vary import draw, parse_vary
from vehicle.model.files import load_vehicle

RHO = "vehicle.water.rho_kgpm3=choice:1025.0,-5.0"


def _seed_start() -> int:
    """A seed start whose runs 0, 1, 3 draw 1025 kg/m³ and run 2 an impossible −5."""
    v = parse_vary(RHO)
    return next(s for s in range(1, 1000)
                if [draw(v, s + i) for i in range(4)] == [1025.0, 1025.0, -5.0, 1025.0])


@pytest.mark.slow
def test_a_small_batch_on_a_local_dask_cluster(tmp_path, capsys):
    out = tmp_path / "batch"
    s0 = _seed_start()
    argv = ["batch", "straight_run", "--runs", "3", "--seed-start", str(s0), "--workers", "2",
            "--out", str(out), "--quiet", "--json", "-D", "apps.helm.plan.0.duration_s=10",
            "--vary", "vehicle.coefficients.Nrr=normal:0:10%",
            "--vary", "apps.sim.rudder_offset_deg=uniform:-8:-4",
            "--vary", RHO, "--vary", "apps.helm.max_depth_m=100,3.5"]
    assert cli.main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert (doc["flights"], doc["ok"], doc["failed"], doc["error"]) == (6, 2, 2, 2)
    assert doc["reused"] == 0 and doc["flown"] == 6
    rows = {(r["run"], r["apps.helm.max_depth_m"]): r
            for r in Table(out / "flights.parquet", "parquet").rows}
    assert len(rows) == 6
    nrr, off = parse_vary("vehicle.coefficients.Nrr=normal:0:10%"), \
        parse_vary("apps.sim.rudder_offset_deg=uniform:-8:-4")
    for run in range(3):
        a, b = rows[(run, "100")], rows[(run, "3.5")]
        assert a["seed"] == b["seed"] == s0 + run
        # the drawn values are the draws of the run's seed, the same for both levels
        assert a["vehicle.coefficients.Nrr"] == b["vehicle.coefficients.Nrr"] == \
            pytest.approx(draw(nrr, s0 + run, -1027.0), rel=1e-12)
        assert a["apps.sim.rudder_offset_deg"] == pytest.approx(draw(off, s0 + run), rel=1e-12)
        if run == 2:  # not a physical vehicle: recorded with its error, the others flew
            for r in (a, b):
                assert r["status"] == "error" and "rho_kgpm3" in r["error"]
                assert "expected a finite number in [900, 1100]" in r["error"]
            continue
        assert a["status"] == "ok" and a["mission_done"] == "true" and a["allstops"] == 0
        assert a["sim_time_s"] == pytest.approx(10.3)
        # A1 holds the offset's heading error: several degrees, and the depth within 0.2 m
        assert 2.0 < a["leg1_heading_rms_deg"] < 20.0 and a["leg1_depth_rms_m"] < 0.3
        assert math.isfinite(a["leg1_pitch_band_deg"]) and a["error"] == ""
        assert b["status"] == "failed" and b["mission_done"].startswith("aborted: depth")
        assert b["allstops"] == 1 and "max_depth_m 3.5" in b["allstop_reasons"]
        copy = out / "flights" / a["flight"] / "vehicle.yaml"
        assert load_vehicle(copy).coefficients.Nrr == a["vehicle.coefficients.Nrr"]
        assert not (out / "flights" / a["flight"] / "straight_run.alog").exists()  # no logs
    summary = json.loads((out / "summary.json").read_text())
    assert [g["levels"] for g in summary["groups"]] == [
        {"apps.helm.max_depth_m": "100"}, {"apps.helm.max_depth_m": "3.5"}]
    st = summary["groups"][0]["stats"]["leg1_heading_rms_deg"]
    assert st["n"] == 2 and st["p5"] <= st["p50"] <= st["p95"] <= st["max"]
    assert (out / "distributions.png").read_bytes()[:4] == b"\x89PNG"
    # the same command with one more run: the table's six flights are not flown again
    argv[argv.index("--runs") + 1] = "4"
    assert cli.main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["reused"] == 6 and doc["flown"] == 2 and doc["flights"] == 8
    assert len(Table(out / "flights.parquet", "parquet").rows) == 8
    # another batch in the same folder is refused
    assert cli.main([*argv[:-2], "--vary", "apps.helm.max_depth_m=100,4.5"]) == 2
    assert "holds another batch (differing in vary)" in capsys.readouterr().err
