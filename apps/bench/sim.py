"""``auv bench sim``: how much faster than real time the nonlinear simulator runs.

Figures (wall clock, :func:`time.perf_counter`, best of 5–15 runs so that a busy machine
disturbs them less):

* ``realtime_factor``: one vehicle, RK4 at 100 Hz through the compiled stepper, one call per
  step with new (slowly varying) inputs each step, as the simulator app drives it;
* ``realtime_factor_with_actuator``: the same plus the tailcone actuator step each tick;
* ``realtime_factor_held_inputs``: one call advancing all steps with inputs held (the RK4
  arithmetic alone, without the per-call input terms);
* ``batch_realtime_factor_per_vehicle``: 100 vehicles advanced together by the numpy RK4,
  simulated seconds per wall second per vehicle;
* ``us_per_step``, ``us_per_derivative``: the single-vehicle costs behind the first figure.
"""

from __future__ import annotations

import math
import time

import numpy as np

from vehicle.model.dynamics import build_model, prepare_inputs
from vehicle.model.files import load_vehicle
from vehicle.model.frames import initial_state
from vehicle.model.integrate import make_stepper, simulate_batch
from vehicle.sim.actuator import Tailcone

__all__ = ["run_bench"]

H = 0.01  # s, the 100 Hz simulation step


def best_of(fn, repeats: int = 5) -> float:
    """The shortest wall time (s) of ``repeats`` calls of ``fn()``."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run_bench(sim_seconds: float = 60.0, vehicle: str = "caribou_extended",
              batch: int = 100) -> dict:
    """Measure the simulator's speed.

    Parameters
    ----------
    sim_seconds : float
        Simulated time per single-vehicle run (s); the batch runs a tenth of it (at least 1 s).
    vehicle : str
        Vehicle name or path.
    batch : int
        Number of vehicles in the batch.

    Returns
    -------
    dict
        ``realtime_factor``, ``realtime_factor_with_actuator``, ``realtime_factor_held_inputs``,
        ``batch_realtime_factor_per_vehicle``, ``us_per_step``, ``us_per_derivative``,
        ``step_s``, ``sim_seconds``, ``batch_size``, ``vehicle``.
    """
    if not sim_seconds > 0:
        raise ValueError(f"sim_seconds must be positive, got {sim_seconds!r}")
    veh = load_vehicle(vehicle)
    model = build_model(veh)
    advance = make_stepper(model, H)
    n = max(1, round(sim_seconds / H))
    t = np.arange(n) * H
    rudder = (0.1 * np.sin(2 * math.pi * t / 20.0)).tolist()
    elevator = (0.03 * np.sin(2 * math.pi * t / 15.0)).tolist()
    s0 = tuple(initial_state(depth=4.0, heading_deg=-80.0, speed=1.5).tolist())

    def single():
        s = s0
        for dr, de in zip(rudder, elevator, strict=True):
            s = advance(s, 0.58, dr, de)

    def with_actuator():
        act = Tailcone(veh.actuator, H)
        s = s0
        for r_cmd, e_cmd in zip(rudder, elevator, strict=True):
            dr, de = act.step(r_cmd, e_cmd)
            s = advance(s, 0.58, dr, de)

    # the host's speed drifts by up to 30 % over seconds here: the single-vehicle figures take
    # the best of more, short runs (as timeit does), spread over about two seconds
    wall = best_of(single, repeats=15)
    wall_act = best_of(with_actuator, repeats=10)
    wall_held = best_of(lambda: advance(s0, 0.58, 0.05, 0.01, n))
    rhs, ip = model.rhs_float, prepare_inputs(0.58, 0.05, 0.01, model)
    m = 20000
    wall_rhs = best_of(lambda: [rhs(s0, ip) for _ in range(m)])

    nb = max(100, round(0.1 * n))
    states = np.tile(np.array(s0), (batch, 1))
    states[:, 5] += np.linspace(0.0, 1.0, batch)
    wall_batch = best_of(lambda: simulate_batch(states, (0.58, 0.05, 0.01), model, H, nb,
                                              record=False), repeats=2)
    return {
        "realtime_factor": round(n * H / wall, 1),
        "realtime_factor_with_actuator": round(n * H / wall_act, 1),
        "realtime_factor_held_inputs": round(n * H / wall_held, 1),
        "batch_realtime_factor_per_vehicle": round(batch * nb * H / wall_batch, 1),
        "us_per_step": round(wall / n * 1e6, 3),
        "us_per_derivative": round(wall_rhs / m * 1e6, 3),
        "step_s": H,
        "sim_seconds": n * H,
        "batch_size": batch,
        "vehicle": veh.name,
    }
