"""Frames, rotations, angle wrapping, and THE conversion model state ↔ bus.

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

Every bus ↔ model conversion of the tree goes through the functions here (the controller apps,
the simulator, the logger's pose, sysid and its synthetic missions); the per-quantity ones take
floats or numpy arrays and give the same bits either way. Angles are wrapped here too:
:func:`angle180` for heading differences in degrees, :func:`wrap_pi` in radians.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "wrap_pi", "wrap_2pi", "wrap_360_deg", "angle180", "guard_cos", "rotation_body_to_world",
    "heading_deg_from_psi", "psi_from_heading_deg", "depth_to_model", "depth_to_bus",
    "roll_to_model", "roll_to_bus", "pitch_to_model", "pitch_to_bus",
    "rate_to_model", "rate_to_bus", "velocity_to_model", "velocity_to_bus",
    "deflection_to_model", "deflection_to_bus", "state_to_nav", "initial_state",
]

_TWO_PI = 2.0 * math.pi
#: Degrees → radians and back as factors: ``x * _RAD`` is ``math.radians(x)`` and
#: ``np.radians(x)`` to the last bit, for floats and arrays alike.
_RAD = math.pi / 180.0
_DEG = 180.0 / math.pi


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


def heading_deg_from_psi(psi):
    """Compass heading (deg, [0, 360), clockwise from north) of model yaw ψ (rad, ccw from east)."""
    return wrap_360_deg(90.0 - psi * _DEG)


def psi_from_heading_deg(heading_deg):
    """Model yaw ψ (rad, in [−π, π)) of a compass heading in degrees."""
    return wrap_pi((90.0 - heading_deg) * _RAD)


def depth_to_model(depth):
    """Bus NAV_DEPTH (m, positive down) → model z (m, up): ``−x``."""
    return -depth


def depth_to_bus(z):
    """Model z (m, up) → bus NAV_DEPTH (m, positive down): ``−x``."""
    return -z


def roll_to_model(deg):
    """Bus NAV_ROLL (deg, starboard down) → model φ (rad, starboard down), same sign."""
    return deg * _RAD


def roll_to_bus(rad):
    """Model φ (rad) → bus NAV_ROLL (deg), same sign."""
    return rad * _DEG


def pitch_to_model(deg):
    """Bus NAV_PITCH / DESIRED_PITCH (deg, nose up) → model θ (rad, nose down): ``−rad(x)``."""
    return -deg * _RAD


def pitch_to_bus(rad):
    """Model θ (rad, nose down) → bus pitch (deg, nose up): ``−deg(x)``."""
    return -rad * _DEG


def rate_to_model(deg_s):
    """Bus NAV_YAW_RATE / NAV_PITCH_RATE (deg/s) → model r / q (rad/s): ``−rad(x)``."""
    return -deg_s * _RAD


def rate_to_bus(rad_s):
    """Model r / q (rad/s) → bus NAV_YAW_RATE / NAV_PITCH_RATE (deg/s): ``−deg(x)``."""
    return -rad_s * _DEG


def velocity_to_model(mps):
    """Bus NAV_V / NAV_W (m/s, starboard / down) → model v / w (port / up): ``−x``."""
    return -mps


def velocity_to_bus(mps):
    """Model v / w (m/s, port / up) → bus NAV_V / NAV_W (starboard / down): ``−x``."""
    return -mps


def deflection_to_model(deg):
    """Bus rudder / elevator (deg) → model δr / δe (rad), same sign (positive rudder: compass
    heading increases; positive elevator: nose up, the vehicle rises)."""
    return deg * _RAD


def deflection_to_bus(rad):
    """Model δr / δe (rad) → bus rudder / elevator (deg), same sign."""
    return rad * _DEG


def state_to_nav(state) -> dict[str, float]:
    """Bus NAV_* values (MOOS units, see the module table) of a model state, shape (12,)."""
    x, y, z, phi, theta, psi, u, v, w, p, q, r = np.asarray(state, dtype=float).tolist()
    return {
        "NAV_X": x,
        "NAV_Y": y,
        "NAV_DEPTH": depth_to_bus(z),
        "NAV_Z": z,
        "NAV_HEADING": heading_deg_from_psi(psi),
        "NAV_PITCH": pitch_to_bus(theta),
        "NAV_ROLL": roll_to_bus(wrap_pi(phi)),
        "NAV_SPEED": math.sqrt(u * u + v * v + w * w),
        "NAV_YAW_RATE": rate_to_bus(r),
        "NAV_PITCH_RATE": rate_to_bus(q),
        "NAV_ROLL_RATE": roll_to_bus(p),
        "NAV_U": u,
        "NAV_V": velocity_to_bus(v),
        "NAV_W": velocity_to_bus(w),
    }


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
    s[0], s[1], s[2] = x, y, depth_to_model(depth)
    s[4] = pitch_to_model(pitch_deg)
    s[5] = psi_from_heading_deg(heading_deg)
    s[6] = speed
    return s
