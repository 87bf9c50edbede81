"""Fixed-step classical Runge–Kutta (RK4) for the nonlinear model: one vehicle or a batch.

* :func:`make_stepper` compiles, for one model and step ``h``, a function
  ``advance(state, prepared_inputs, n_steps) -> state`` on plain tuples of 12 floats: the
  model's right-hand side is inlined four times per step and the stage arithmetic is unrolled,
  so a 10 ms step costs a few µs of wall time (``auv bench sim``). Inputs are held constant over
  the ``n_steps`` (zero-order hold, as a 100 Hz simulator tick does).
* :func:`simulate` runs one vehicle with it on a fixed input schedule, and
  :func:`simulate_batch` N vehicles at once with a numpy-vectorised RK4 of the same
  right-hand side; both return the trajectory.

Both paths evaluate the same right-hand side source and agree to rounding (tested). RK4 with
a fixed step is deterministic: the same inputs give a bit-identical trajectory.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence

import numpy as np

from vehicle.model.dynamics import _DERIVS, _STATE, Model, compile_function

__all__ = ["make_stepper", "simulate", "simulate_batch"]


def make_stepper(model: Model, h: float) -> Callable:
    """Compile a single-vehicle RK4 stepper with step ``h`` (s).

    Returns
    -------
    advance : callable
        ``advance(state, thrust, rudder, elevator, n_steps=1) -> tuple``: ``state`` is a
        sequence of 12 floats, thrust a fraction in [0, 1], rudder and elevator the actual
        duct angles (rad), held for the ``n_steps`` steps (at least one); returns the new
        state (12 floats).
    """
    if not (h > 0.0 and math.isfinite(h)):
        raise ValueError(f"step h must be a positive number of seconds, got {h!r}")
    base = [f"b_{n}" for n in _STATE]
    # sin, cos, sqrt as default arguments: fast locals instead of global look-ups.
    lines = ["def advance(state, thrust, rudder, elevator, n_steps=1, sin=sin, cos=cos, "
             "sqrt=sqrt):",
             f"    {', '.join(base)} = state"]
    lines += ["    " + ln for ln in model.prep_float.splitlines()]
    lines.append("    while True:")  # at least one step; no range object per call
    pad = " " * 8
    # The body never reads x, y, z (no depth-dependent forces), so stage positions are skipped.
    moving = [i for i, n in enumerate(_STATE) if n not in ("x", "y", "z")]
    for stage in (1, 2, 3, 4):
        # Stage k's derivatives are named dx_k ...; stage 1 reads the base state b_phi ...
        names = {d: f"{d}_{stage}" for d in _DERIVS}
        if stage == 1:
            names.update({_STATE[i]: base[i] for i in moving})
        body = _rename(model.body_float, names)
        lines += [pad + ln for ln in body.splitlines()]
        if stage < 4:
            frac = h if stage == 3 else 0.5 * h
            lines += [f"{pad}{_STATE[i]} = {base[i]} + {frac!r} * {_DERIVS[i]}_{stage}"
                      for i in moving]
    # b += h/6 (k1 + k4) + h/3 (k2 + k3)
    lines += [f"{pad}{b} += {h / 6.0!r} * ({d}_1 + {d}_4) + {h / 3.0!r} * ({d}_2 + {d}_3)"
              for b, d in zip(base, _DERIVS, strict=True)]
    lines += [f"{pad}n_steps -= 1", f"{pad}if n_steps <= 0:", f"{pad}    break"]
    lines.append(f"    return ({', '.join(base)})")
    return compile_function(lines, "float", f"<rk4 of {model.vehicle.name}, h={h}>", "advance")


def _rename(src: str, names: dict[str, str]) -> str:
    """Rename whole-word identifiers of generated source."""
    pattern = re.compile(r"\b(" + "|".join(map(re.escape, names)) + r")\b")
    return pattern.sub(lambda m: names[m.group(1)], src)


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
    """Integrate one vehicle with the compiled stepper.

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
    sched = _schedule(inputs, n_steps)
    advance = make_stepper(model, h)
    out = np.empty((n_steps + 1, 12))
    out[0] = state0
    s = tuple(float(v) for v in state0)
    for k, (thrust, rudder, elevator) in enumerate(sched.tolist()):
        s = advance(s, thrust, rudder, elevator, 1)
        out[k + 1] = s
    return out


def simulate_batch(states0, inputs, model: Model, h: float, n_steps: int,
                   record: bool = True) -> np.ndarray:
    """Integrate N vehicles together (numpy-vectorised RK4).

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
    s = np.array(states0, dtype=float)
    n = s.shape[:1]
    ip = model.prepare_array(*(np.broadcast_to(np.asarray(a, dtype=float), n) for a in inputs))
    traj = [s] if record else None
    rhs = model.rhs_array

    def f(x):
        return np.stack(np.broadcast_arrays(*rhs(x.T, ip)), axis=-1)

    for _ in range(n_steps):
        k1 = f(s)
        k2 = f(s + 0.5 * h * k1)
        k3 = f(s + 0.5 * h * k2)
        k4 = f(s + h * k3)
        s = s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if record:
            traj.append(s)
    return np.stack(traj) if record else s
