"""Tailcone actuator (§7): limits, rate limit, 4th-order duct dynamics, field faults.

Each axis (rudder, elevator) runs, once per simulation step ``h``::

    command ─► clip to ±limit (15°) ─► rate limit (15°/s) ─► G(s) as discrete state space ─►
        (+ rudder zero offset) ─► actual duct angle

* Order: the rate limiter acts on the command *before* the linear model. The linear model is
  the low-amplitude bench fit of §7 (10° peak-to-peak, where the 15°/s limit is inactive for
  periods above ~2 s); placing the limiter first keeps G(s)'s DC gain, poles and all-pass
  "delay" intact and makes large steps ramp at 15°/s (slightly smoothed by G).
* G(s) = 1/(a s² + b s + 1) · (1 − a1 T s + a2 (Ts)²)/(1 + a1 T s + a2 (Ts)²): a lag times a
  2nd-order all-pass standing for the 0.3 s delay. Rudder a, b = 1/25, 0.3, a1 = 9/14,
  a2 = 9/50; elevator a, b = 0.03, 0.4, a1 = 1/2, a2 = 9/40 (T = 0.3 s). Discretised once with
  zero-order hold (:func:`vehicle.linear.lti.zoh`), which is exact for the held command.
* The deflection limit is applied to the command in the actuator's own frame: a mis-zeroed
  stepper (rudder zero offset −6° in the ``field_faults`` preset, §9.2) then spans −21…+9°.
  G's small overshoot is not clipped.
* Position check (§9.2, off by default): every ``period_s`` the stepper swings
  ``swing_deg`` (−10°) for ``duration_s`` and then corrects it, i.e. the swing is added to the
  rate limiter's input; skipped when the command has been held constant since the last check
  (the stepper is then idle — "not during constant deflection").

The actuator holds only its own state; time advances by one ``h`` per :meth:`Tailcone.step`
(compiled: numba, cached on disk; :meth:`Tailcone.run` steps ``n`` times in one call).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vehicle.linear.lti import tf2ss, zoh

__all__ = ["channel_tf", "Tailcone", "clip", "rate_limit",
           "actual_angles"]

_HELD = 1e-9  # rad: a command that moved less than this since the last check is "held"


def channel_tf(ch) -> tuple[np.ndarray, np.ndarray]:
    """Continuous transfer function (num, den), highest power first, of one duct axis."""
    a, b, c = ch.lag_den
    t = ch.delay
    allpass_num = np.array([ch.allpass_a2 * t * t, -ch.allpass_a1 * t, 1.0])
    allpass_den = np.array([ch.allpass_a2 * t * t, ch.allpass_a1 * t, 1.0])
    return allpass_num, np.polymul([a, b, c], allpass_den)


def clip(x: float, limit: float) -> float:
    """Clamp ``x`` to [−limit, limit]."""
    return -limit if x < -limit else (limit if x > limit else x)


def rate_limit(previous: float, target: float, max_step: float) -> float:
    """Move from ``previous`` towards ``target`` by at most ``max_step``."""
    return previous + clip(target - previous, max_step)


class _Axis:
    """One axis's discrete 4th-order model (A, B, C, D) at step ``h``, and its steady state."""

    def __init__(self, ch, h: float) -> None:
        num, den = channel_tf(ch)
        a, b, C, D = tf2ss(num, den)
        A, B = zoh(a, b, h)
        self.A, self.B, self.C, self.D = A, B[:, 0], C[0], float(D[0, 0])
        self._ss_gain = np.linalg.solve(np.eye(len(A)) - A, self.B)

    def settled(self, value: float) -> tuple[np.ndarray, float]:
        """The state (n,) and output at rest at ``value`` (rad)."""
        x = self._ss_gain * value
        return x, float(self.C @ x + self.D * value)

    def packed(self) -> list[float]:
        """A (row-major), B, C, D as one list."""
        return [*self.A.ravel().tolist(), *self.B.tolist(), *self.C.tolist(), self.D]


# Parameter vector of the kernels: limit, max step, rudder offset, check on (0/1), check
# period and duration (steps), swing (rad), then per axis n, A (n×n), B, C, D.
# State vector: step count k, swing steps left, last rudder command, moved (0/1), then per
# axis its rate limiter's output, its output angle and its model state x (n,).
_P_AXES = 7
_S_AXES = 4


@njit(cache=True)
def _axis_update(ap, a0, st, s0, u):
    """x ← A x + B u and the output C x + D u of the axis whose parameters start at ``ap[a0]``
    (n, A, B, C, D) and state at ``st[s0]`` (limited, out, x); returns the output."""
    n = int(ap[a0])
    A0, B0 = a0 + 1, a0 + 1 + n * n
    C0, D0 = B0 + n, B0 + 2 * n
    x0 = s0 + 2
    # Sums left to right over the non-zero terms of A (the same floating-point operations,
    # down to the sign of a zero, as writing out the sparse products)
    new = np.empty(n)
    for i in range(n):
        acc, started = 0.0, False
        for j in range(n):
            a = ap[A0 + n * i + j]
            if a != 0.0:
                acc = acc + a * st[x0 + j] if started else a * st[x0 + j]
                started = True
        new[i] = acc + ap[B0 + i] * u if started else ap[B0 + i] * u
    y = ap[C0] * new[0]
    for i in range(1, n):
        y = y + ap[C0 + i] * new[i]
    y = y + ap[D0] * u
    for i in range(n):
        st[x0 + i] = new[i]
    st[s0 + 1] = y
    return y


@njit(cache=True)
def _limited(ap, st, s0, target):
    """The rate limiter of the axis at ``st[s0]`` moved towards ``target`` (rad)."""
    ms = ap[1]
    d = target - st[s0]
    st[s0] = st[s0] + (-ms if d < -ms else (ms if d > ms else d))
    return st[s0]


@njit(cache=True)
def _step(ap, st, rudder_cmd, elevator_cmd):
    """One step ``h`` of both axes with the commanded angles (rad): (rudder, elevator) actual."""
    if abs(rudder_cmd - st[2]) > _HELD:
        st[3] = 1.0
    st[2] = rudder_cmd
    st[0] += 1.0
    if ap[3] != 0.0 and st[0] % ap[4] == 0.0:
        if st[3] != 0.0:
            st[1] = ap[5]
        st[3] = 0.0
    # each command clipped to the limit, then rate-limited from the last limited value
    lim = ap[0]
    target = -lim if rudder_cmd < -lim else (lim if rudder_cmd > lim else rudder_cmd)
    if st[1] > 0.0:
        target += ap[6]
        st[1] -= 1.0
    ru = _limited(ap, st, _S_AXES, target)
    e0 = _S_AXES + 2 + int(ap[_P_AXES])
    target = -lim if elevator_cmd < -lim else (lim if elevator_cmd > lim else elevator_cmd)
    eu = _limited(ap, st, e0, target)
    # x_{k+1} = A x_k + B u_k with the held input u_k; the output is y = C x_{k+1} + D u_k,
    # the angle at the end of the step (D = 0 for these strictly proper models).
    r = _axis_update(ap, _P_AXES, st, _S_AXES, ru)
    nr = int(ap[_P_AXES])
    e = _axis_update(ap, _P_AXES + 1 + nr * nr + 2 * nr + 1, st, e0, eu)
    return r + ap[2], e


@njit(cache=True)
def _run(ap, st, rudder_cmd, elevator_cmd, out):
    """``out.shape[1] - 1`` steps with the commands held; ``out`` (2, n + 1) receives the
    actual angles, column 0 the current ones."""
    nr = int(ap[_P_AXES])
    out[0, 0] = st[_S_AXES + 1] + ap[2]
    out[1, 0] = st[_S_AXES + 2 + nr + 1]
    for k in range(1, out.shape[1]):
        out[0, k], out[1, k] = _step(ap, st, rudder_cmd, elevator_cmd)


class Tailcone:
    """Rudder and elevator duct actuator, advanced in steps of ``h`` seconds.

    The step is compiled (:func:`_step`, numba, cached on disk) over a parameter vector and
    a state vector built here; the interface is plain Python, so a fault or a sensor model
    can wrap :meth:`step`.

    Parameters
    ----------
    params : vehicle.model.params.ActuatorParams
        ``vehicle.actuator``.
    h : float
        Step (s), the simulation step.
    preset : str, optional
        Name of a fault preset in ``params.presets`` (e.g. ``"field_faults"``).
    rudder_zero_offset_deg : float, optional
        Overrides the file / preset value (deg).
    position_check : bool, optional
        Overrides whether the periodic position check runs.
    """

    def __init__(self, params, h: float, preset: str | None = None,
                 rudder_zero_offset_deg: float | None = None,
                 position_check: bool | None = None) -> None:
        if not (h > 0.0 and math.isfinite(h)):
            raise ValueError(f"actuator step h must be positive, got {h!r}")
        offset, check = params.rudder_zero_offset_deg, params.position_check.enabled
        if preset is not None:
            if preset not in params.presets:
                known = ", ".join(params.presets) or "none"
                raise ValueError(f"unknown actuator preset {preset!r} (known: {known})")
            offset = params.presets[preset].rudder_zero_offset_deg
            check = params.presets[preset].position_check
        if rudder_zero_offset_deg is not None:
            offset = rudder_zero_offset_deg
        if position_check is not None:
            check = position_check
        self.h = h
        self.limit = params.limit
        self.max_step = params.rate_limit * h
        self.rudder_offset = math.radians(offset)
        self.check_enabled = bool(check)
        pc = params.position_check
        self.check_every = max(1, round(pc.period / h))
        self.check_steps = round(pc.duration / h)
        self.swing = pc.swing
        self._rudder = _Axis(params.rudder, h)
        self._elevator = _Axis(params.elevator, h)
        axes = [len(self._rudder.A), *self._rudder.packed(),
                len(self._elevator.A), *self._elevator.packed()]
        self._p = np.array([self.limit, self.max_step, self.rudder_offset,
                            float(self.check_enabled), float(self.check_every),
                            float(self.check_steps), self.swing, *axes])
        self._e0 = _S_AXES + 2 + len(self._rudder.A)  # where the elevator's state starts
        self._s = np.zeros(self._e0 + 2 + len(self._elevator.A))
        self.reset()

    def reset(self, rudder: float = 0.0, elevator: float = 0.0, check_step: int = 0,
              moved: bool = False) -> None:
        """Settle both axes at commanded angles (rad) and restart the position-check clock.

        ``check_step``: steps already counted on that clock (the first check comes after
        ``period − check_step`` steps); ``moved``: whether the command counts as moved since
        the last check (a loop at work).
        """
        s, e0 = self._s, self._e0
        for at, ax, value in ((_S_AXES, self._rudder, rudder), (e0, self._elevator, elevator)):
            value = clip(value, self.limit)
            x, out = ax.settled(value)
            s[at], s[at + 1], s[at + 2:at + 2 + len(x)] = value, out, x
        s[0] = float(check_step % self.check_every)  # step count
        s[1] = 0.0                # swing left
        s[3] = 1.0 if moved else 0.0
        s[2] = rudder             # the last command

    @property
    def rudder(self) -> float:
        """Actual rudder duct angle (rad), zero offset included."""
        return float(self._s[_S_AXES + 1]) + self.rudder_offset

    @property
    def elevator(self) -> float:
        """Actual elevator duct angle (rad)."""
        return float(self._s[self._e0 + 1])

    @property
    def swinging(self) -> bool:
        """True while a position-check swing is under way."""
        return self._s[1] > 0.0

    def step(self, rudder_cmd: float, elevator_cmd: float) -> tuple[float, float]:
        """Advance ``h`` with the commanded angles (rad); returns the actual (rudder, elevator)."""
        return _step(self._p, self._s, float(rudder_cmd), float(elevator_cmd))

    def run(self, n: int, rudder_cmd: float, elevator_cmd: float) -> np.ndarray:
        """:meth:`step` ``n`` times with the commands held (one compiled call).

        Returns
        -------
        ndarray, shape (2, n + 1)
            Actual rudder and elevator angles (rad): column 0 before the first step, column
            k after step k.
        """
        out = np.empty((2, n + 1))
        _run(self._p, self._s, float(rudder_cmd), float(elevator_cmd), out)
        return out


def actual_angles(tailcone, n: int, rudder_cmd: float, elevator_cmd: float) -> np.ndarray:
    """The (2, n + 1) angles of :meth:`Tailcone.run` for any actuator with ``step``,
    ``rudder`` and ``elevator`` (one compiled call for a plain :class:`Tailcone`; a wrapper,
    such as a fault, is stepped through its own :meth:`step`)."""
    if type(tailcone) is Tailcone:
        return tailcone.run(n, rudder_cmd, elevator_cmd)
    out = np.empty((2, n + 1))
    out[0, 0], out[1, 0] = tailcone.rudder, tailcone.elevator
    for k in range(1, n + 1):
        out[0, k], out[1, k] = tailcone.step(rudder_cmd, elevator_cmd)
    return out
