"""A whole batch: plan it, fly what its table lacks, summarise (``auv batch``, ``auv bench
batch``)."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

__all__ = ["run_batch"]


def run_batch(mission: str, runs: int, *, seed_start: int = 1, varies=(), overrides=(),
              workers: int | None = None, scheduler: str | None = None, out=None,
              fmt: str = "parquet", rrd: bool = False, keep_logs: bool = False,
              retry_errors: bool = False, quiet: bool = False, say=None) -> dict:
    """Plan, fly what the table lacks, summarise; returns a document of what happened."""
    from apps.batch import cluster, report
    from apps.batch.flight import Job
    from apps.batch.plan import flights, make_spec
    from apps.batch.table import open_batch

    say = say or (lambda text: None if quiet else print(text, file=sys.stderr, flush=True))
    rrd = bool(rrd)
    spec = make_spec(mission, list(overrides), list(varies), seed_start, rrd,
                     keep_logs or rrd)
    folder = Path(out) if out else Path("runs") / f"batch-{spec.name}-{spec.digest}"
    table = open_batch(folder, spec.doc(), fmt)
    every = flights(spec, runs)
    todo = table.missing(every, spec.factor_keys, retry_errors)
    reused = len(every) - len(todo)
    say(f"batch: {spec.name}, {len(every)} flights ({runs} runs"
        + (f" × {len(every) // runs} levels" if len(every) > runs else "")
        + f"), {reused} already in {table.path}, {len(todo)} to fly")
    t0 = time.monotonic()
    jobs = [Job(spec, f, str(folder / "flights" / f.name)) for f in todo]
    try:
        complete = cluster.run(jobs, lambda row: table.add(row, spec.factor_keys),
                               workers=workers, scheduler=scheduler, say=say,
                               progress=not quiet)
    finally:
        table.write()
    wall = time.monotonic() - t0
    ids = {f.ident for f in every}
    rows = [r for r in table.rows if table.ident(r, spec.factor_keys) in ids]
    drawn = [v.key for v in spec.varies if not v.factor]
    doc = report.summary(rows, spec.factor_keys, drawn)
    report.write(folder, doc)
    png = report.plot(rows, spec.factor_keys, drawn, folder / "distributions.png",
                      f"{spec.name}: {len(rows)} flights")
    flown = [r for r in rows if r.get("status") in ("ok", "failed")]
    new_rows = [r for r in rows if (r["run"], r.get("flight")) in
                {(j.flight.run, j.flight.name) for j in jobs}]
    mission_s = sum(float(r.get("sim_time_s", 0.0)) for r in new_rows)
    doc.update({"folder": str(folder), "table": str(table.path), "reused": reused,
                "flown": len(new_rows), "complete": complete, "wall_time_s": round(wall, 3),
                "mission_s_flown": round(mission_s, 1), "png": str(png) if png else None,
                "flown_ok_or_failed": len(flown)})
    (folder / "last_run.json").write_text(json.dumps(
        {k: doc[k] for k in ("reused", "flown", "complete", "wall_time_s",
                             "mission_s_flown")}, indent=1))
    return doc
