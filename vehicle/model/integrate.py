"""Fixed-step classical Runge–Kutta (RK4) for the nonlinear model: one vehicle or a batch.

The RK4 step is compiled code, :func:`vehicle.model.kernels.rk4`; these are its wrappers:

* :func:`make_stepper` gives, for one model and step ``h``, a function
  ``advance(state, thrust, rudder, elevator, n_steps) -> state`` on 12 floats, inputs held
  over the ``n_steps`` (zero-order hold, as a 100 Hz simulator tick does);
* :func:`simulate` and :func:`simulate_batch` run a fixed input schedule and return the
  trajectory, each in one call of a compiled loop.

RK4 with a fixed step is deterministic: the same inputs give a bit-identical trajectory.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from vehicle.model import kernels
from vehicle.model.dynamics import Model, _rows

__all__ = ["make_stepper", "simulate", "simulate_batch"]


def _check_step(h: float) -> float:
    if not (h > 0.0 and math.isfinite(h)):
        raise ValueError(f"step h must be a positive number of seconds, got {h!r}")
    return float(h)


def make_stepper(model: Model, h: float) -> Callable:
    """A single-vehicle RK4 stepper with step ``h`` (s).

    Returns
    -------
    advance : callable
        ``advance(state, thrust, rudder, elevator, n_steps=1) -> tuple``: ``state`` is a
        sequence of 12 floats, thrust a fraction in [0, 1], rudder and elevator the actual
        duct angles (rad), held for the ``n_steps`` steps (at least one); returns the new
        state (12 floats).
    """
    h = _check_step(h)
    p, kernel = model.params, kernels.advance

    def advance(state, thrust, rudder, elevator, n_steps=1):
        out = np.empty(12)
        kernel(p, np.ascontiguousarray(state, dtype=float), float(thrust), float(rudder),
               float(elevator), h, max(1, int(n_steps)), out)
        return tuple(out.tolist())

    return advance


def _schedule(inputs, n: int) -> np.ndarray:
    arr = np.asarray(inputs, dtype=float)
    if arr.ndim == 1:
        arr = np.broadcast_to(arr, (n, 3))
    if arr.shape != (n, 3):
        raise ValueError(f"inputs must be (3,) or ({n}, 3) (thrust, rudder, elevator), "
                         f"got shape {arr.shape}")
    return arr


def simulate(state0: Sequence[float], inputs, model: Model, h: float,
             n_steps: int) -> np.ndarray:
    """Integrate one vehicle over an input schedule (one compiled loop).

    Parameters
    ----------
    state0 : sequence of 12 floats
    inputs : array_like, shape (3,) or (n_steps, 3)
        (thrust fraction, rudder rad, elevator rad), constant or one row per step.
    model : Model
    h : float
        Step (s).
    n_steps : int

    Returns
    -------
    ndarray, shape (n_steps + 1, 12)
        The state at t = 0, h, ..., n_steps·h.
    """
    sched = np.ascontiguousarray(_schedule(inputs, n_steps))
    out = np.empty((n_steps + 1, 12))
    kernels.simulate_schedule(model.params, np.ascontiguousarray(state0, dtype=float), sched,
                              _check_step(h), out)
    return out


def simulate_batch(states0, inputs, model: Model, h: float, n_steps: int,
                   record: bool = True) -> np.ndarray:
    """Integrate N vehicles (one compiled loop over the vehicles and steps).

    Parameters
    ----------
    states0 : array_like, shape (N, 12)
    inputs : tuple of three scalars or (N,) arrays
        Thrust fraction, rudder and elevator (rad), held for the whole run.
    model : Model
    h : float
    n_steps : int
    record : bool
        Keep every step (True) or only the final state.

    Returns
    -------
    ndarray, shape (n_steps + 1, N, 12) when ``record``, else (N, 12)
    """
    s = np.ascontiguousarray(states0, dtype=float)
    n = s.shape[0]
    out = np.empty((n_steps + 1 if record else 1, n, 12))
    thrust, rudder, elevator = inputs
    kernels.rk4_rows(model.params, s, _rows(thrust, n), _rows(rudder, n), _rows(elevator, n),
                     _check_step(h), int(n_steps), out)
    return out if record else out[0]
