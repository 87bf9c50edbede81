"""``auv bench sim``: how much faster than real time the nonlinear simulator runs.

Figures (wall clock, :func:`time.perf_counter`, best of 5–15 runs so that a busy machine
disturbs them less); every loop is compiled code (numba), the model's own kernels:

* ``realtime_factor``: one vehicle, RK4 at 100 Hz (:func:`vehicle.model.integrate.simulate`),
  new (slowly varying) inputs every step;
* ``floor_linear_realtime_factor``: the floor beside it, measured in the same run: the same
  RK4 loop, compiled the same way, on the 12-state linear system x' = A x + b (A the model's
  Jacobian at the start state, b its affine term), new b every step;
* ``realtime_factor_over_floor``: the first over the second (1.0 = the 6-DOF model costs
  no more than a 12 × 12 matrix-vector product per stage);
* ``realtime_factor_with_actuator``: the simulator app's path, the plant's ``step`` of one
  0.1 s tick (tailcone and ten RK4 steps, one Python call each);
* ``realtime_factor_held_inputs``: all steps with inputs held (the input terms once);
* ``realtime_factor_python_call_per_step``: one Python call of the stepper per step;
* ``batch_realtime_factor_per_vehicle``: 100 vehicles, simulated seconds per wall second per
  vehicle;
* ``us_per_step``, ``us_per_derivative``: the single-vehicle costs behind the first figure.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from vehicle.model import kernels
from vehicle.model.dynamics import build_model, derivative
from vehicle.model.files import load_vehicle
from vehicle.model.frames import initial_state
from vehicle.model.integrate import make_stepper, simulate, simulate_batch
from vehicle.sim.plant import NonlinearPlant

__all__ = ["run_bench"]

H = 0.01  # s, the 100 Hz simulation step


@njit(cache=True)
def _linear_rk4(A, b_steps, x0, h, out):
    """RK4 of x' = A x + b_k over the rows b_k of ``b_steps`` (n, 12), as
    :func:`vehicle.model.kernels.rk4` is for the model; ``out`` (12,) gets the last state."""
    n = x0.shape[0]
    x = x0.copy()
    k = np.empty((4, n))
    y = np.empty(n)
    for step in range(b_steps.shape[0]):
        b = b_steps[step]
        for stage in range(4):
            z = x if stage == 0 else y
            for i in range(n):
                acc = b[i]
                for j in range(n):
                    acc += A[i, j] * z[j]
                k[stage, i] = acc
            f = h if stage == 2 else 0.5 * h
            if stage < 3:
                for i in range(n):
                    y[i] = x[i] + f * k[stage, i]
        for i in range(n):
            x[i] += h / 6.0 * (k[0, i] + k[3, i]) + h / 3.0 * (k[1, i] + k[2, i])
    out[:] = x


@njit(cache=True)
def _derivatives(p, s, ip, m):
    """``m`` evaluations of the model's right-hand side (the sum keeps them all alive)."""
    acc = 0.0
    for _ in range(m):
        acc += kernels.rhs(p, s, ip)[6]
    return acc


def best_of(fn, repeats: int = 5) -> float:
    """The shortest wall time (s) of ``repeats`` calls of ``fn()``."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _jacobian(model, s0: np.ndarray, u: tuple) -> np.ndarray:
    """∂f/∂x (12, 12) of the model at ``s0`` by central differences."""
    A = np.empty((12, 12))
    for j in range(12):
        d = np.zeros(12)
        d[j] = 1e-6 * max(1.0, abs(s0[j]))
        A[:, j] = (derivative(s0 + d, u, model) - derivative(s0 - d, u, model)) / (2 * d[j])
    return A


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
        The figures of the module docstring, and ``step_s``, ``sim_seconds``, ``batch_size``,
        ``vehicle``.
    """
    if not sim_seconds > 0:
        raise ValueError(f"sim_seconds must be positive, got {sim_seconds!r}")
    veh = load_vehicle(vehicle)
    model = build_model(veh)
    advance = make_stepper(model, H)
    n = max(1, round(sim_seconds / H))
    t = np.arange(n) * H
    rudder = 0.1 * np.sin(2 * math.pi * t / 20.0)
    elevator = 0.03 * np.sin(2 * math.pi * t / 15.0)
    sched = np.column_stack([np.full(n, 0.58), rudder, elevator])
    s0 = initial_state(depth=4.0, heading_deg=-80.0, speed=1.5)
    s0t = tuple(s0.tolist())

    # the floor: x' = A x + b about s0 with the schedule's inputs, b_k = f(s0, u_k) - A s0
    A = np.ascontiguousarray(_jacobian(model, s0, (0.58, 0.0, 0.0)))
    b_steps = np.ascontiguousarray(derivative(np.tile(s0, (n, 1)), tuple(sched.T), model)
                                   - A @ s0)
    lin_out = np.empty(12)
    simulate(s0, sched[:2], model, H, 2)          # load the compiled code before timing
    _linear_rk4(A, b_steps[:2], s0, H, lin_out)

    def per_call():
        s = s0t
        for dr, de in zip(rudder.tolist(), elevator.tolist(), strict=True):
            s = advance(s, 0.58, dr, de)

    def with_actuator():
        plant = NonlinearPlant(veh, s0, h=H)
        for k in range(0, n, 10):
            plant.step(10 * H, 0.58, rudder[k], elevator[k])

    # the host's speed drifts by up to 30 % over seconds here: the single-vehicle figures take
    # the best of more, short runs (as timeit does), floor and model interleaved
    wall = wall_lin = math.inf
    for _ in range(15):
        wall = min(wall, best_of(lambda: simulate(s0, sched, model, H, n), repeats=1))
        wall_lin = min(wall_lin, best_of(lambda: _linear_rk4(A, b_steps, s0, H, lin_out), 1))
    wall_act = best_of(with_actuator, repeats=10)
    wall_held = best_of(lambda: advance(s0t, 0.58, 0.05, 0.01, n), repeats=10)
    wall_call = best_of(per_call, repeats=5)
    ip = kernels.prepare(model.params, 0.58, 0.05, 0.01)
    m = 200000
    _derivatives(model.params, s0t, ip, 2)
    wall_rhs = best_of(lambda: _derivatives(model.params, s0t, ip, m))

    nb = max(100, round(0.1 * n))
    states = np.tile(s0, (batch, 1))
    states[:, 5] += np.linspace(0.0, 1.0, batch)
    wall_batch = best_of(lambda: simulate_batch(states, (0.58, 0.05, 0.01), model, H, nb,
                                              record=False), repeats=3)
    return {
        "realtime_factor": round(n * H / wall, 1),
        "floor_linear_realtime_factor": round(n * H / wall_lin, 1),
        "realtime_factor_over_floor": round(wall_lin / wall, 2),
        "realtime_factor_with_actuator": round(n * H / wall_act, 1),
        "realtime_factor_held_inputs": round(n * H / wall_held, 1),
        "realtime_factor_python_call_per_step": round(n * H / wall_call, 1),
        "batch_realtime_factor_per_vehicle": round(batch * nb * H / wall_batch, 1),
        "us_per_step": round(wall / n * 1e6, 3),
        "us_per_derivative": round(wall_rhs / m * 1e6, 3),
        "step_s": H,
        "sim_seconds": n * H,
        "batch_size": batch,
        "vehicle": veh.name,
    }
