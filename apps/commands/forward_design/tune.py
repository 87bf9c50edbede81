"""The tuning stage of ``auv forward-design``: the gain tuner on the fitted sets.

:func:`tune_gains` runs the tuner with its overshoot goals checked on steps flown by the apps;
:func:`nominal_depth_noise` is the depth wander the start and new gains drive (the depth-noise
goal's figure); :func:`tune_doc` is the tuning's part of the report.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from apps.commands.forward_design.missions import PipelineError


def tune_gains(sets: dict, veh, goals, seed: int, maxiter: int, popsize: int, say,
               workdir: Path | None = None):
    """The tuning step: H6's tuner, :func:`vehicle.design.search.tune`, on ``sets``, its
    overshoot goals checked on the steps flown by the apps in this process
    (:class:`apps.launch.flights.StepCheck`; its files in ``workdir``, default a temporary
    folder).

    Stages that do not read each other's gains are searched at once, one in a forked
    second process (the same gains). Generation lines of the search go to ``say`` at most
    every 2 s. Returns its
    ``TuneResult`` (``.gains``, ``.score(loop)``, ``.feasible``, ``.seconds``).
    """
    from apps.launch.flights import StepCheck

    try:
        from vehicle.design.search import tune
    except ImportError as exc:  # pragma: no cover - the tuner ships with the package
        raise PipelineError(f"the gain tuner (vehicle.design.search) is not available: "
                            f"{exc}") from None
    last = [0.0]

    def progress(line: str) -> None:
        now = time.monotonic()
        if "generation" in line and now - last[0] < 2.0:
            return
        last[0] = now
        say(f"tune: {line.strip()}")

    with StepCheck(veh, sets, goals, workdir=workdir) as check, _second_process() as pool:
        return tune(sets, veh.linear_mass, veh.actuator, goals, seed=seed, maxiter=maxiter,
                    popsize=popsize, progress=progress, sampled=check,
                    submit=None if pool is None else pool.submit)


@contextlib.contextmanager
def _second_process():
    """A forked worker process for the stages the tuner can search at once (None on one
    core or where processes cannot fork)."""
    if (os.cpu_count() or 1) < 2 or "fork" not in multiprocessing.get_all_start_methods():
        yield None
        return
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool:
        yield pool


def nominal_depth_noise(gains, lin, veh, goals) -> float:
    """RMS depth (m) the sensor-noise elevator jitter of ``gains`` drives at the set ``lin``
    (:func:`vehicle.design.objective.depth_noise`, the loop as the tuner models it)."""
    from vehicle.design.objective import depth_noise, goal_delays, loop_polys, plant_polys

    inner, depth = goal_delays(goals)
    plants = plant_polys(lin, veh.linear_mass, veh.actuator, inner)
    loop = loop_polys("depth", plants, gains, goals.pitch_path, goals.ref_path, depth,
                      goals.desired_rate_tau_s)
    return depth_noise(loop, gains, goals)


def tune_doc(tuned, goals) -> dict:
    """The tuning's part of the report: goals, time, feasibility, each loop's score."""
    loops = {}
    for name in ("heading", "pitch", "depth"):
        sc = tuned.score(name)
        loops[name] = {"sigma": sc.sigma, "penalty": sc.penalty, "feasible": sc.feasible}
    return {"goals": dict(vars(goals)), "seconds": tuned.seconds, "feasible": tuned.feasible,
            "cascade": getattr(tuned, "cascade", None), "loops": loops,
            "calibration": list(getattr(tuned, "calibration", ()))}
