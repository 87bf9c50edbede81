"""Frames, rotations, Euler rates, angle wrapping, and THE conversion model state ↔ bus.

Model frame (caribou.md §1, thesis §2.4/§3.2)
    Body axes x forward, y to port, z up. World axes x east, y north, z up (ENU), so the
    right-handed z-y-x Euler angles have the usual formulas: φ roll (positive = starboard side
    down), θ pitch (positive = nose DOWN), ψ yaw, counter-clockwise from east seen from above
    (positive r = turn to port). State order: x, y, z, φ, θ, ψ, u, v, w, p, q, r.

Bus (MOOS conventions)
    ============== ===================================== =============================
    variable       meaning                               from the model
    ============== ===================================== =============================
    NAV_X, NAV_Y   m east / north of the datum           x, y
    NAV_DEPTH      m, positive down                      −z          (NAV_Z = z)
    NAV_HEADING    deg in [0, 360), clockwise from north wrap_360(90° − ψ)
    NAV_PITCH      deg, nose-up positive                 −θ
    NAV_ROLL       deg, starboard-down positive          φ
    NAV_YAW_RATE   deg/s, positive when heading grows    −r   (body rate)
    NAV_PITCH_RATE deg/s, positive when pitching nose up −q   (body rate)
    NAV_ROLL_RATE  deg/s                                 p    (body rate)
    NAV_U/V/W      m/s forward / starboard / down        u, −v, −w  (FRD body axes)
    NAV_SPEED      m/s through the water                 √(u² + v² + w²)
    ============== ===================================== =============================

    The rates are body-axis rates (as a gyro reports them), in the forward-starboard-down axes
    the bus uses, so the signs match the angles they drive at small roll and pitch.

Deflections
    ``DESIRED_RUDDER`` / ``DESIRED_ELEVATOR`` in degrees map to the model's δr / δe in radians
    with the SAME sign: positive rudder (N_δr < 0) turns the nose to starboard, so compass
    heading increases; positive elevator (M_δe < 0) pitches the nose up, so NAV_PITCH increases
    and the vehicle rises. With these signs MOOS's ``rudder = −PID(angle180(heading − desired))``
    and ``elevator = −PID(pitch − desired)`` close the loops with positive gains, as the thesis's
    deflection = −PID(desired − measured) does in model angles.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "wrap_pi", "wrap_2pi", "wrap_360_deg", "angle180", "heading_error_deg", "guard_cos",
    "rotation_body_to_world", "euler_rates", "heading_deg_from_psi", "psi_from_heading_deg",
    "rudder_to_model", "rudder_to_bus", "elevator_to_model", "elevator_to_bus",
    "state_to_nav", "nav_to_state", "initial_state", "NAV_KEYS", "STATE_NAMES",
]

#: Names of the 12 model states, in order.
STATE_NAMES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
#: Keys of :func:`state_to_nav`.
NAV_KEYS = ("NAV_X", "NAV_Y", "NAV_DEPTH", "NAV_Z", "NAV_HEADING", "NAV_PITCH", "NAV_ROLL",
            "NAV_SPEED", "NAV_YAW_RATE", "NAV_PITCH_RATE", "NAV_ROLL_RATE",
            "NAV_U", "NAV_V", "NAV_W")
_TWO_PI = 2.0 * math.pi


def wrap_pi(a):
    """Wrap angle(s) (rad) into [−π, π). Works on floats and arrays."""
    return wrap_2pi(a + math.pi) - math.pi


def wrap_2pi(a):
    """Wrap angle(s) (rad) into [0, 2π)."""
    if isinstance(a, np.ndarray):
        out = np.mod(a, _TWO_PI)
        return np.where(out >= _TWO_PI, 0.0, out)
    out = math.fmod(a, _TWO_PI)
    if out < 0.0:
        out += _TWO_PI
    return 0.0 if out >= _TWO_PI else out


def wrap_360_deg(deg):
    """Wrap angle(s) in degrees into [0, 360) (compass headings)."""
    if isinstance(deg, np.ndarray):
        out = np.mod(deg, 360.0)
        return np.where(out >= 360.0, 0.0, out)
    out = math.fmod(deg, 360.0)
    if out < 0.0:
        out += 360.0
    return 0.0 if out >= 360.0 else out


def angle180(deg):
    """Wrap angle(s) in degrees into [−180, 180) (MOOS ``angle180``, for heading errors)."""
    return wrap_360_deg(deg + 180.0) - 180.0


def heading_error_deg(nav_deg: float, desired_deg: float) -> float:
    """Heading error in degrees the way pMarinePID forms it: angle180(nav − desired)."""
    return angle180(nav_deg - desired_deg)


def guard_cos(c, c_min: float):
    """Keep |cos θ| ≥ ``c_min`` with its sign (θ = ±90° guard of the Euler kinematics).

    Zero maps to +``c_min``. Floats and arrays.
    """
    if isinstance(c, np.ndarray):
        return np.where(c < 0.0, -1.0, 1.0) * np.maximum(np.abs(c), c_min)
    mag = max(abs(c), c_min)
    return -mag if c < 0.0 else mag


def rotation_body_to_world(phi: float, theta: float, psi: float) -> np.ndarray:
    """R = Rz(ψ) Ry(θ) Rx(φ), shape (3, 3): world = R @ body (ENU world, FLU-like body)."""
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(psi), math.cos(psi)
    return np.array([
        [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
        [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
        [-st, ct * sf, ct * cf],
    ])


def euler_rates(phi: float, theta: float, p: float, q: float, r: float,
                c_min: float = 0.01) -> tuple[float, float, float]:
    """Euler angle rates (φ̇, θ̇, ψ̇) in rad/s from body rates, z-y-x convention.

    φ̇ = p + (q sinφ + r cosφ) tanθ, θ̇ = q cosφ − r sinφ, ψ̇ = (q sinφ + r cosφ)/cosθ,
    with cosθ passed through :func:`guard_cos` (finite at θ = ±90°).
    """
    sf, cf = math.sin(phi), math.cos(phi)
    ct = guard_cos(math.cos(theta), c_min)
    a = q * sf + r * cf
    return p + a * math.sin(theta) / ct, q * cf - r * sf, a / ct


def heading_deg_from_psi(psi: float) -> float:
    """Compass heading (deg, [0, 360), clockwise from north) of model yaw ψ (rad, ccw from east)."""
    return wrap_360_deg(90.0 - math.degrees(psi))


def psi_from_heading_deg(heading_deg: float) -> float:
    """Model yaw ψ (rad, in [−π, π)) of a compass heading in degrees."""
    return wrap_pi(math.radians(90.0 - heading_deg))


def rudder_to_model(deg: float) -> float:
    """Bus rudder (deg) → model δr (rad); same sign (positive: compass heading increases)."""
    return math.radians(deg)


def rudder_to_bus(rad: float) -> float:
    """Model δr (rad) → bus rudder (deg)."""
    return math.degrees(rad)


def elevator_to_model(deg: float) -> float:
    """Bus elevator (deg) → model δe (rad); same sign (positive: nose up, vehicle rises)."""
    return math.radians(deg)


def elevator_to_bus(rad: float) -> float:
    """Model δe (rad) → bus elevator (deg)."""
    return math.degrees(rad)


def state_to_nav(state) -> dict[str, float]:
    """Bus NAV_* values (MOOS units, see the module table) of a model state, shape (12,)."""
    x, y, z, phi, theta, psi, u, v, w, p, q, r = (float(s) for s in state)
    return {
        "NAV_X": x,
        "NAV_Y": y,
        "NAV_DEPTH": -z,
        "NAV_Z": z,
        "NAV_HEADING": heading_deg_from_psi(psi),
        "NAV_PITCH": -math.degrees(theta),
        "NAV_ROLL": math.degrees(wrap_pi(phi)),
        "NAV_SPEED": math.sqrt(u * u + v * v + w * w),
        "NAV_YAW_RATE": -math.degrees(r),
        "NAV_PITCH_RATE": -math.degrees(q),
        "NAV_ROLL_RATE": math.degrees(p),
        "NAV_U": u,
        "NAV_V": -v,
        "NAV_W": -w,
    }


def nav_to_state(nav: dict[str, float]) -> np.ndarray:
    """Model state, shape (12,), from NAV_* values (inverse of :func:`state_to_nav`).

    ψ comes back wrapped into [−π, π) and φ into [−π, π); NAV_SPEED and NAV_Z are not read.
    """
    return np.array([
        nav["NAV_X"], nav["NAV_Y"], -nav["NAV_DEPTH"],
        math.radians(nav["NAV_ROLL"]), -math.radians(nav["NAV_PITCH"]),
        psi_from_heading_deg(nav["NAV_HEADING"]),
        nav["NAV_U"], -nav["NAV_V"], -nav["NAV_W"],
        math.radians(nav["NAV_ROLL_RATE"]), -math.radians(nav["NAV_PITCH_RATE"]),
        -math.radians(nav["NAV_YAW_RATE"]),
    ], dtype=float)


def initial_state(depth: float = 0.0, heading_deg: float = 0.0, speed: float = 0.0,
                  x: float = 0.0, y: float = 0.0, pitch_deg: float = 0.0) -> np.ndarray:
    """A level model state from bus-style quantities.

    Parameters
    ----------
    depth : float
        Depth (m, positive down).
    heading_deg : float
        Compass heading (deg, clockwise from north).
    speed : float
        Forward speed u (m/s).
    x, y : float
        East / north position (m).
    pitch_deg : float
        Nose-up pitch (deg).

    Returns
    -------
    ndarray, shape (12,)
    """
    s = np.zeros(12)
    s[0], s[1], s[2] = x, y, -depth
    s[4] = -math.radians(pitch_deg)
    s[5] = psi_from_heading_deg(heading_deg)
    s[6] = speed
    return s
