"""Integral needs of the gain tuner: the integral term a trim must hold, and
the steady error left when the integral limit is below it.

Integral needs (``Ki limit`` bounds the integral *term* in output radians, see
:mod:`vehicle.control`): at a steady state with zero error the integral term alone must hold

- heading: the rudder bias ``b`` (rad): need ``= |b|``;
- depth: the desired pitch that makes the pitch PD command the trim elevator ``δe_t`` with the
  vehicle at its trim pitch ``θ_t``: ``θ_d = θ_t − δe_t/Kp_θ``; need ``= |θ_t| + |δe_t|/Kp_θ``
  (signs taken to add, the worst case).

If the limit is below the need, the proportional term makes up the rest and the loop sits at a
steady error ``(need − limit)/Kp`` (rad of heading, m of depth); with the limit at or above the
need the integral removes the error entirely (an integrator in the loop and a stable closed
loop give zero steady error to a constant input disturbance).
"""

from __future__ import annotations

__all__ = ["heading_integral_need", "depth_integral_need", "steady_error"]


def heading_integral_need(rudder_bias: float) -> float:
    """Integral term (rad of rudder) that trims a constant rudder bias (rad): ``|b|``."""
    return abs(rudder_bias)


def depth_integral_need(pitch_kp: float, elevator_trim: float, pitch_trim: float) -> float:
    """Integral term (rad of desired pitch) that holds the trim: ``|θ_t| + |δe_t|/Kp_θ``.

    Parameters
    ----------
    pitch_kp : float
        Pitch loop proportional gain (rad/rad), > 0.
    elevator_trim, pitch_trim : float
        Trim elevator and trim pitch at the slowest speed considered (rad).
    """
    if pitch_kp <= 0.0:
        raise ValueError(f"pitch Kp must be positive, got {pitch_kp}")
    return abs(pitch_trim) + abs(elevator_trim) / pitch_kp


def steady_error(need: float, limit: float, kp: float, ki: float) -> float:
    """Steady error left when the integral term is clamped: ``max(0, need − limit)/Kp``.

    With ``ki = 0`` the integral is absent and the whole need falls on Kp. Output units: rad
    of heading per rad of rudder, m of depth per rad of pitch. ``inf`` if ``kp = 0``.
    """
    held = limit if ki > 0.0 else 0.0
    rest = max(0.0, need - held)
    if rest == 0.0:
        return 0.0
    return float("inf") if kp <= 0.0 else rest / kp
