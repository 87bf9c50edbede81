"""``auv bench batch``: the batch runner's throughput on a fixed batch.

200 runs of ``straight_run`` (300 s of mission each, 60,000 s in all) with two hydrodynamic
coefficients drawn per run (``vehicle.coefficients.Nrr`` and ``Mqq``, each
``normal:0:10%``), on a local Dask cluster of 2 worker processes, no logs. Printed: the wall
time of the whole command (cluster start and stop included), flights per minute, mission
seconds per wall second (= mission minutes per wall minute), the mean worker-side figure of a
flight (its mission seconds over its own wall time: vehicle copy, the run, figures), the mean
per-flight overhead (its wall time besides the ticks) in seconds and as a share of the flight,
and, run again with the same folder, how many flights the table already held.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

__all__ = ["bench_batch", "VARY"]

MISSION = "straight_run"
VARY = ("vehicle.coefficients.Nrr=normal:0:10%", "vehicle.coefficients.Mqq=normal:0:10%")


def bench_batch(runs: int = 200, workers: int = 2, out: str = "runs/bench_batch",
                fresh: bool = False) -> dict:
    """Run the bench batch (see the module docstring); returns its figures."""
    from apps.batch.runner import run_batch

    folder = Path(out)
    if fresh and folder.exists():
        shutil.rmtree(folder)
    t0 = time.monotonic()
    doc = run_batch(MISSION, runs, varies=VARY, workers=workers, out=folder)
    wall = time.monotonic() - t0
    from apps.batch.table import Table

    rows = Table(Path(doc["table"]), "parquet").rows
    flown = [r for r in rows if r.get("status") in ("ok", "failed")]
    per = [r["sim_time_s"] / r["wall_time_s"] for r in flown
           if r.get("wall_time_s") and r.get("sim_time_s")]
    # what a flight costs besides its ticks (its vehicle copy and mission, the apps' start-up
    # and stop, its figures), per flight and as a share of its whole worker-side wall time
    over = [r["wall_time_s"] - r["run_wall_time_s"] for r in flown
            if r.get("wall_time_s") and r.get("run_wall_time_s")]
    walls = [r["wall_time_s"] for r in flown if r.get("wall_time_s")]
    mission_s = doc["mission_s_flown"]
    return {
        "mission": MISSION, "runs": runs, "workers": workers, "vary": " ".join(VARY),
        "folder": str(folder), "flights_in_table": doc["flights"],
        "reused_from_table": doc["reused"], "flown_now": doc["flown"],
        "ok": doc["ok"], "failed": doc["failed"], "error": doc["error"],
        "wall_time_s": round(wall, 2),
        "flights_per_min": round(60.0 * doc["flown"] / wall, 1) if doc["flown"] else 0.0,
        "mission_s_per_wall_s": round(mission_s / wall, 1) if doc["flown"] else 0.0,
        "worker_flight_factor_mean": round(sum(per) / len(per), 1) if per else 0.0,
        "per_flight_overhead_s_mean": round(sum(over) / len(over), 4) if over else 0.0,
        "per_flight_overhead_pct_of_flight": (round(100.0 * sum(over) / sum(walls), 2)
                                              if over and walls else 0.0),
    }
