"""``auv batch MISSION --runs N``: a Monte Carlo batch of in-process missions on Dask.

Each run flies the mission in one process with seed ``S + run`` and its draws of every
``--vary`` (:mod:`apps.batch.vary`); the table of figures (:mod:`apps.batch.figures`), the
percentiles and the distributions go to ``DIR``, and the same command again continues the
batch. The options and the files: docs/batch.md ("auv batch").
"""

from __future__ import annotations

import argparse

from bus.argtypes import COUNT, SEED

NAME = "batch"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``auv batch``."""
    p.add_argument("mission", help="mission file, or a name in missions/ (straight_run)")
    p.add_argument("--runs", type=COUNT, required=True, help="number of runs (seeds)")
    p.add_argument("--seed-start", type=SEED, default=1, help="seed of run 0 (default 1)")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=DIST",
                   help="a value drawn per run: vehicle.<file key> or a mission key, "
                        "normal:MEAN:SD, uniform:LO:HI (numbers or %% of the nominal), "
                        "choice:A,B, or a list A,B flown for every run")
    p.add_argument("-D", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a mission value for every run, as auv launch -D")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, default=None,
                   help="worker processes of the local Dask cluster (default: the CPU count)")
    g.add_argument("--scheduler", default=None, metavar="tcp://HOST:8786",
                   help="a running Dask scheduler (dask scheduler / dask worker)")
    p.add_argument("--out", default=None, help="batch folder (default runs/batch-<mission>-"
                                               "<spec hash>)")
    p.add_argument("--format", choices=("parquet", "csv"), default="parquet",
                   help="table format (default parquet)")
    p.add_argument("--rrd", action="store_true", help="also write each flight's .rrd")
    p.add_argument("--keep-logs", action="store_true", help="keep each flight's .alog")
    p.add_argument("--retry-errors", action="store_true",
                   help="fly again the flights the table holds as errors (could not fly)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def run(args: argparse.Namespace) -> int:
    """``auv batch``."""
    import json

    from apps.batch.report import format_summary
    from apps.batch.runner import run_batch
    from apps.errors import UsageError

    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers {args.workers}: expected at least 1")
    doc = run_batch(args.mission, args.runs, seed_start=args.seed_start, varies=args.vary,
                    overrides=args.overrides, workers=args.workers, scheduler=args.scheduler,
                    out=args.out, fmt=args.format, rrd=args.rrd, keep_logs=args.keep_logs,
                    retry_errors=args.retry_errors, quiet=args.quiet)
    if args.json:
        print(json.dumps(doc))
    else:
        print(format_summary(doc))
        print(f"table: {doc['table']} ({doc['reused']} flights reused, {doc['flown']} flown "
              f"in {doc['wall_time_s']:.1f} s)" + (f"; figure: {doc['png']}" if doc["png"]
                                                   else ""))
    return 0 if doc["complete"] else 1
