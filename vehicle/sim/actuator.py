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

The actuator holds only its own state; time advances by one ``h`` per :meth:`Tailcone.step`.
"""

from __future__ import annotations

import math

import numpy as np

from vehicle.linear.lti import tf2ss, zoh
from vehicle.model.dynamics import compile_function

__all__ = ["channel_tf", "Tailcone", "clip", "rate_limit"]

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
    """The state of one axis: its rate limiter's output and its discrete 4th-order model."""

    def __init__(self, ch, h: float) -> None:
        num, den = channel_tf(ch)
        a, b, C, D = tf2ss(num, den)
        A, B = zoh(a, b, h)
        self.A, self.B, self.C, self.D = A, B[:, 0], C[0], float(D[0, 0])
        self._ss_gain = np.linalg.solve(np.eye(len(A)) - A, self.B)
        self.reset(0.0)

    def reset(self, value: float) -> None:
        self.limited = value
        self.x = tuple(float(v) for v in self._ss_gain * value)  # steady state for ``value``
        self.out = float(self.C @ np.array(self.x) + self.D * value)


def _affine_lines(ax: _Axis, tag: str) -> tuple[list[str], str]:
    """Source lines of ``n = A x + B u`` for axis ``ax`` (names ``<tag>x``, ``<tag>u``,
    ``<tag>n0`` …) and the expression of its output ``C n + D u``."""
    A, B, C, D = ax.A, ax.B, ax.C, ax.D
    n = len(A)
    xs = [f"{tag}x{i}" for i in range(n)]
    lines = [f"    {', '.join(xs)}{',' if n == 1 else ''} = {tag}x"]
    for i in range(n):
        terms = [f"{float(A[i, j])!r} * {tag}x{j}" for j in range(n) if A[i, j] != 0.0]
        lines.append(f"    {tag}n{i} = " + " + ".join(terms + [f"{float(B[i])!r} * {tag}u"]))
    out = " + ".join([f"{float(C[i])!r} * {tag}n{i}" for i in range(n)] + [f"{D!r} * {tag}u"])
    return lines, out


def _pair_update(rudder: _Axis, elevator: _Axis):
    """Compile ``f(rx, ru, ex, eu) -> (rn, ry, en, ey)``: both axes' ``n = A x + B u`` and
    output ``y = C n + D u`` on float tuples (one call per physics step)."""
    lines = ["def update(rx, ru, ex, eu):"]
    outs = []
    for tag, ax in (("r", rudder), ("e", elevator)):
        body, out = _affine_lines(ax, tag)
        lines += body
        n = len(ax.A)
        outs += [f"({', '.join(f'{tag}n{i}' for i in range(n))},)", out]
    lines.append(f"    return {', '.join(outs)}")
    return compile_function(lines, "float", "<tailcone axes>", "update")


class Tailcone:
    """Rudder and elevator duct actuator, advanced in steps of ``h`` seconds.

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
        self._update = _pair_update(self._rudder, self._elevator)
        self.reset()

    def reset(self, rudder: float = 0.0, elevator: float = 0.0) -> None:
        """Settle both axes at commanded angles (rad) and restart the position-check clock."""
        self._rudder.reset(clip(rudder, self.limit))
        self._elevator.reset(clip(elevator, self.limit))
        self._k = 0
        self._swing_left = 0
        self._last_cmd = rudder
        self._moved = False

    @property
    def rudder(self) -> float:
        """Actual rudder duct angle (rad), zero offset included."""
        return self._rudder.out + self.rudder_offset

    @property
    def elevator(self) -> float:
        """Actual elevator duct angle (rad)."""
        return self._elevator.out

    @property
    def swinging(self) -> bool:
        """True while a position-check swing is under way."""
        return self._swing_left > 0

    def step(self, rudder_cmd: float, elevator_cmd: float) -> tuple[float, float]:
        """Advance ``h`` with the commanded angles (rad); returns the actual (rudder, elevator)."""
        if abs(rudder_cmd - self._last_cmd) > _HELD:
            self._moved = True
        self._last_cmd = rudder_cmd
        self._k += 1
        if self.check_enabled and self._k % self.check_every == 0:
            if self._moved:
                self._swing_left = self.check_steps
            self._moved = False
        # each command clipped to the limit, then rate-limited from the last limited value
        # (clip and rate_limit inlined: this runs every physics step)
        lim, ms, r, e = self.limit, self.max_step, self._rudder, self._elevator
        target = -lim if rudder_cmd < -lim else (lim if rudder_cmd > lim else rudder_cmd)
        if self._swing_left > 0:
            target += self.swing
            self._swing_left -= 1
        d = target - r.limited
        ru = r.limited = r.limited + (-ms if d < -ms else (ms if d > ms else d))
        target = -lim if elevator_cmd < -lim else (lim if elevator_cmd > lim else elevator_cmd)
        d = target - e.limited
        eu = e.limited = e.limited + (-ms if d < -ms else (ms if d > ms else d))
        # x_{k+1} = A x_k + B u_k with the held input u_k; the output is y = C x_{k+1} + D u_k,
        # the angle at the end of the step (D = 0 for these strictly proper models).
        r.x, r.out, e.x, e.out = self._update(r.x, ru, e.x, eu)
        return r.out + self.rudder_offset, e.out
