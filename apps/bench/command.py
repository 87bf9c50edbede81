"""``auv bench WHAT [--json]``: the command's options, the dispatch and the printing.

One module of :mod:`apps.bench` per benchmark; what each measures, and the baseline printed
beside it, is the table of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json

from bus.argtypes import COUNT, number

NAME = "bench"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the ``bus`` and ``sim`` benchmark subcommands."""
    sub = p.add_subparsers(dest="what", metavar="WHAT", required=True)
    b = sub.add_parser("bus", help="latency (p50/p99), throughput and burst loss between processes")
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.add_argument("--round-trips", type=COUNT, default=5000, help="round trips for latency")
    b.add_argument("--burst", type=COUNT, default=100_000, help="messages in the burst")
    b.add_argument("--no-moos", action="store_true",
                   help="leave out the MOOS baseline (C++ libMOOS clients through a MOOSDB)")
    b.add_argument("--moos-bin", default=None, metavar="DIR",
                   help="folder of MOOSDB (default: PATH, else ../shared/tools/build-moosdb)")
    m = sub.add_parser("mission", help="lockstep real-time factor of a mission, all apps as "
                                       "processes")
    m.add_argument("name", nargs="?", default="rudder_steps")
    m.add_argument("--json", action="store_true", help="print one JSON object")
    m.add_argument("--inproc", action="store_true",
                   help="the in-process runner (whole run, running part, without the .rrd or "
                        "the logger) beside the simulator alone and the multi-process run")
    m.add_argument("--reps", type=COUNT, default=5, help="--inproc: runs of each variant")
    m.add_argument("--no-multiprocess", action="store_true",
                   help="--inproc: leave out the multi-process run")
    bb = sub.add_parser("batch", help="200 straight runs with two varied coefficients on 2 "
                                      "workers: wall time, runs/min, mission-s per wall-s")
    bb.add_argument("--json", action="store_true", help="print one JSON object")
    bb.add_argument("--runs", type=COUNT, default=200, help="runs (default 200)")
    bb.add_argument("--workers", type=COUNT, default=2, help="worker processes (default 2)")
    bb.add_argument("--out", default="runs/bench_batch",
                    help="batch folder (default runs/bench_batch; kept: a second run reuses "
                         "its table)")
    bb.add_argument("--fresh", action="store_true", help="remove the batch folder first")
    k = sub.add_parser("soak", help="a long lockstep mission: logged vs posted, memory growth")
    k.add_argument("--hours", type=number(0, 1000, above=True, units='h'),
                   default=2.0, help="mission time (h)")
    k.add_argument("--json", action="store_true", help="print one JSON object")
    o = sub.add_parser("moos", help="MOOS bridge latency and loss beside the MOOS baseline "
                                    "(a real MOOSDB)")
    o.add_argument("--json", action="store_true", help="print one JSON object")
    o.add_argument("--rate", type=number(0, 1e6, above=True, units='Hz'),
                   default=1000.0, help="messages per second (Hz)")
    o.add_argument("--count", type=COUNT, default=5000, help="messages at that rate")
    o.add_argument("--burst", type=COUNT, default=10_000, help="messages in the burst")
    o.add_argument("--moos-bin", default=None, metavar="DIR", help="folder of MOOSDB")
    lg = sub.add_parser("logs", help="MB/s of .alog read, .alog -> .rrd, .rrd read")
    lg.add_argument("--mb", type=number(0, 1e5, above=True, units='MB'),
                    default=100.0, help="size of the .alog made (MB)")
    lg.add_argument("--json", action="store_true", help="print one JSON object")
    w = sub.add_parser("view", help="a lockstep mission's wall time with no viewer, a live "
                                    "viewer, a viewer never there and one killed mid-mission")
    w.add_argument("name", nargs="?", default="rudder_steps")
    w.add_argument("--reps", type=COUNT, default=3, help="runs of each variant")
    w.add_argument("--kill-after", type=number(0, 3600, units='s'), default=3.0,
                   help="wall seconds into the mission the viewer is killed")
    w.add_argument("--json", action="store_true", help="print one JSON object")
    s = sub.add_parser("sim", help="real-time factor of the nonlinear simulator")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--seconds", type=number(0, 1e6, above=True, units='s'),
                   default=60.0, help="simulated seconds per run")


def run(args: argparse.Namespace) -> int:
    """Run the chosen benchmark and print its figures."""
    if args.what == "bus":
        from apps.bench.bus import run_bench

        res = run_bench(round_trips=args.round_trips, burst=args.burst, progress=not args.json,
                        moos=not args.no_moos, moos_bin=args.moos_bin)
    elif args.what == "mission" and args.inproc:
        from apps.bench.mission import bench_inproc, bench_mission

        res = bench_inproc(args.name, max(1, args.reps),
                           None if args.no_multiprocess else bench_mission)
    elif args.what == "mission":
        from apps.bench.mission import bench_mission

        res = bench_mission(args.name)
    elif args.what == "moos":
        from apps.bench.moos import run_bench as run_moos

        res = run_moos(args.rate, args.count, args.burst, args.moos_bin, progress=not args.json)
    elif args.what == "logs":
        from apps.bench.logs import print_result, run_bench

        print_result(run_bench(args.mb, progress=not args.json), args.json)
        return 0
    elif args.what == "view":
        from apps.bench.view import run_bench as run_view

        res = run_view(args.name, max(1, args.reps), args.kill_after, progress=not args.json)
    elif args.what == "batch":
        from apps.bench.batch import bench_batch

        res = bench_batch(args.runs, args.workers, args.out, args.fresh)
    elif args.what == "soak":
        from apps.bench.soak import run_soak

        res = run_soak(args.hours)
    else:
        from apps.bench.sim import run_bench

        res = run_bench(sim_seconds=args.seconds)
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k:>40s}  {v}")
    return 0
