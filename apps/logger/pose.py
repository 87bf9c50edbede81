"""The vehicle's pose in a recording's world frame, from MOOS navigation variables.

World frame **x east, y north, z up** (ENU): a NAV_X/NAV_Y/NAV_DEPTH position is drawn at
(NAV_X, NAV_Y, −NAV_DEPTH); body frame **x forward, y port, z up** (caribou.md §1). The pose
combines the latest NAV_X, NAV_Y, NAV_DEPTH, NAV_HEADING, NAV_PITCH, NAV_ROLL at every NAV_X or
NAV_Y update (MOOS units: heading deg clockwise from north, pitch deg nose-up positive, roll deg
starboard-down positive, depth m down); which updates make a pose is :mod:`apps.logger.derived`.
The body's orientation in the world frame is ``Rz(ψ) · Ry(θ) · Rx(φ)``, the model's Euler angles
of the navigation values (:mod:`vehicle.model.frames`).
"""

from __future__ import annotations

import numpy as np

from vehicle.model import frames

#: Variables that make the pose.
POSE_VARS = ("NAV_X", "NAV_Y", "NAV_DEPTH", "NAV_HEADING", "NAV_PITCH", "NAV_ROLL")


def nav_pose(
    x: np.ndarray | float,
    y: np.ndarray | float,
    depth: np.ndarray | float,
    heading_deg: np.ndarray | float,
    pitch_deg: np.ndarray | float,
    roll_deg: np.ndarray | float,
) -> tuple[np.ndarray, np.ndarray]:
    """World-frame pose of the vehicle from MOOS navigation variables.

    Parameters
    ----------
    x, y : array_like, shape (n,) or scalar
        NAV_X (m east), NAV_Y (m north).
    depth : array_like
        NAV_DEPTH (m, positive down).
    heading_deg, pitch_deg, roll_deg : array_like
        NAV_HEADING (deg clockwise from north), NAV_PITCH (deg, nose up positive), NAV_ROLL
        (deg, starboard down positive).

    Returns
    -------
    translation : numpy.ndarray, shape (n, 3)
        (east, north, up) in m.
    quaternion : numpy.ndarray, shape (n, 4)
        Body (x forward, y port, z up) to world rotation, ``xyzw``, unit norm.
    """
    x, y, depth, h, p, r = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in (x, y, depth, heading_deg,
                                                                     pitch_deg, roll_deg))
    )
    yaw = frames.psi_from_heading_deg(h)  # about world z (up), counter-clockwise from east
    theta = frames.pitch_to_model(p)  # about body y (port): positive is nose down
    phi = frames.roll_to_model(r)  # about body x (forward): positive lifts port, starboard down
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    cp, sp = np.cos(theta / 2), np.sin(theta / 2)
    cr, sr = np.cos(phi / 2), np.sin(phi / 2)
    q = np.stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ],
        axis=-1,
    )
    return np.stack([x, y, frames.depth_to_model(depth)], axis=-1), q
