"""``auv bench mission --inproc``: the in-process runner's real-time factor, beside its baselines.

In one sitting (the machine's speed drifts; every figure here is of the same minutes):

- the in-process run of the mission (the default logger: ``.alog`` and ``.rrd``), ``reps``
  times after one warm-up run: the **whole run** (``launch_inproc`` from the validated mission
  to the closed files: run folder, apps' start-up, the ticks, the last relay, the stop) and its
  running part, best and median; the first run of the process separately (``cold``: it
  loads the vehicle and the compiled kernels);
- a fresh process's whole ``auv launch NAME --inproc`` (interpreter start and imports
  included) with an empty compile cache (numba compiles the kernels and writes the cache),
  then with that cache: wall seconds;
- the same without the ``.rrd`` and without the logger at all (what ``auv batch`` flies);
- the simulator's physics alone over the same mission time: RK4 at 100 Hz (``auv bench
  sim``'s figure) and the plant with its tailcone (what the sim app's tick cannot go below);
- the multi-process lockstep run of the same mission (:func:`bench_mission`), the faithful
  deployment test.

Every figure is simulated seconds per wall second.
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["bench_mission", "bench_inproc"]


def _plant_alone(seconds: float) -> tuple[float, float]:
    """(RK4 alone, plant with tailcone) wall seconds for ``seconds`` of mission, best of 3."""
    from vehicle.model import frames
    from vehicle.model.files import load_vehicle
    from vehicle.model.integrate import simulate
    from vehicle.sim.plant import make_plant

    veh = load_vehicle("caribou_extended")
    s0 = frames.initial_state(depth=4.0, heading_deg=280.0, speed=1.4)
    ticks = max(1, round(seconds / 0.1))
    steps = np.arange(10 * ticks)
    sched = np.column_stack([np.full(steps.size, 0.58), 0.01 * ((steps // 500) % 2),
                             np.full(steps.size, 0.001)])
    best_rk4 = best_plant = float("inf")
    for _ in range(3):
        p = make_plant(veh, "nonlinear", state0=s0, h=0.01, preset="field_faults")
        t0 = time.perf_counter()
        simulate(s0, sched, p.model, 0.01, steps.size)  # the compiled RK4 loop
        best_rk4 = min(best_rk4, time.perf_counter() - t0)
        t0 = time.perf_counter()
        for i in range(ticks):
            p.step(0.1, 0.58, 0.01 * ((i // 50) % 2), 0.001)
        best_plant = min(best_plant, time.perf_counter() - t0)
    return best_rk4, best_plant


def _fresh_process_runs(name: str, folder: Path) -> tuple[float, float]:
    """Wall seconds of ``auv launch NAME --inproc`` in a fresh process with an empty compile
    cache (it compiles the kernels and writes the cache), then with that cache (warm)."""
    import os
    import subprocess

    walls = []
    env = dict(os.environ, NUMBA_CACHE_DIR=str(folder / "numba-cache"))
    for tag in ("cold", "warm"):
        cmd = [sys.executable, "-c", "import sys; from apps.cli import main; sys.exit(main())",
               "launch", name, "--inproc", "--quiet", "--out", str(folder / f"fresh-{tag}")]
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL)
        walls.append(time.perf_counter() - t0)
    return walls[0], walls[1]


def bench_inproc(name: str, reps: int = 5, multi=None) -> dict:
    """The figures of the module docstring for mission ``name``; ``multi(name)`` (if given)
    runs the multi-process bench and returns its figures (``realtime_factor``,
    ``run_realtime_factor``)."""
    from apps.launch.inproc import launch_inproc
    from apps.launch.mission import load_mission

    mission = load_mission(name, ["clock.mode=lockstep"])
    quiet = lambda _line: None  # noqa: E731
    out: dict = {"mission": name}
    with tempfile.TemporaryDirectory(prefix="auv-bench-") as d:
        t0 = time.perf_counter()
        res = launch_inproc(mission, Path(d) / "cold", progress=quiet)
        cold = time.perf_counter() - t0
        T = res.sim_time
        out.update({"sim_time_s": round(T, 1), "ended": res.ended,
                    "inproc_cold_first_run_factor": round(T / cold, 1)})
        variants = {"": (mission, None),
                    "_no_rrd": (mission, False),
                    "_no_logger": (dataclasses.replace(mission, apps=tuple(
                        a for a in mission.apps if a.kind != "logger")), None)}
        for tag, (m, rrd) in variants.items():
            whole, running = [], []
            for i in range(reps if not tag else max(2, reps // 2)):
                t0 = time.perf_counter()
                r = launch_inproc(m, Path(d) / f"run{tag}{i}", progress=quiet, rrd=rrd)
                whole.append(time.perf_counter() - t0)
                running.append(r.run_wall_time)
            out[f"inproc{tag}_whole_run_factor_best"] = round(T / min(whole), 1)
            out[f"inproc{tag}_whole_run_factor_median"] = round(T / statistics.median(whole), 1)
            out[f"inproc{tag}_running_part_factor_best"] = round(T / min(running), 1)
            if not tag:
                out["inproc_us_per_tick_best"] = round(1e6 * min(running) / (T / 0.1), 1)
        cold_s, warm_s = _fresh_process_runs(name, Path(d))
        out["fresh_process_first_run_cache_cold_s"] = round(cold_s, 2)
        out["fresh_process_first_run_cache_warm_s"] = round(warm_s, 2)
    rk4, plant = _plant_alone(T)
    out["rk4_alone_factor"] = round(T / rk4, 1)
    out["plant_with_tailcone_alone_factor"] = round(T / plant, 1)
    out["inproc_running_part_over_plant_alone"] = round(
        out["plant_with_tailcone_alone_factor"] / out["inproc_running_part_factor_best"], 2)
    if multi is not None:
        print("bench: the multi-process lockstep run of the same mission ...", file=sys.stderr)
        mp = multi(name)
        out["multiprocess_whole_run_factor"] = mp["realtime_factor"]
        out["multiprocess_running_part_factor"] = mp["run_realtime_factor"]
        out["inproc_over_multiprocess_whole_run"] = round(
            out["inproc_whole_run_factor_best"] / max(mp["realtime_factor"], 1e-9), 1)
    return out


def bench_mission(name: str) -> dict:
    """``auv bench mission NAME``: the lockstep run of ``name`` with every app a process:
    real-time factor and CPU per tick, whole run and running part."""
    from apps.launch.launcher import launch
    from apps.launch.mission import load_mission

    mission = load_mission(name, ["clock.mode=lockstep"])
    cpu0 = _cpu_s()
    with tempfile.TemporaryDirectory(prefix="auv-bench-") as d:
        res = launch(mission, Path(d) / "run", progress=lambda s: print(s, file=sys.stderr))
    cpu = _cpu_s()
    ticks = max(1, round(res.sim_time / mission.clock.tick))
    return {
        "mission": name, "ended": res.ended, "sim_time_s": round(res.sim_time, 1),
        "wall_time_s": round(res.wall_time, 2),
        "realtime_factor": round(res.sim_time / res.wall_time, 1),
        "run_wall_time_s": round(res.run_wall_time, 2),
        "run_realtime_factor": round(res.sim_time / max(res.run_wall_time, 1e-9), 1),
        "tick_ms": res.tick_ms,
        # CPU of the launcher and all apps per tick: over the whole run (start-up and shutdown
        # included) and over the running part alone
        "cpu_ms_per_tick": round(1e3 * (cpu[0] + cpu[1] - cpu0[0] - cpu0[1]) / ticks, 3),
        "run_cpu_ms_per_tick": round(1e3 * sum(res.run_cpu.values()) / ticks, 3),
        "run_cpu_ms_per_tick_by_app": {a: round(1e3 * v / ticks, 3)
                                       for a, v in sorted(res.run_cpu.items())},
    }


def _cpu_s() -> tuple[float, float]:
    """(this process, its waited-for children) user + system CPU seconds."""
    import resource

    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime, kids.ru_utime + kids.ru_stime
