"""The vehicle's pose in a recording's world frame, from MOOS navigation variables.

World frame **x east, y north, z up** (ENU): a NAV_X/NAV_Y/NAV_DEPTH position is drawn at
(NAV_X, NAV_Y, −NAV_DEPTH); body frame **x forward, y port, z up** (caribou.md §1). The pose
combines the latest NAV_X, NAV_Y, NAV_DEPTH, NAV_HEADING, NAV_PITCH, NAV_ROLL at every NAV_X or
NAV_Y update (MOOS units: heading deg clockwise from north, pitch deg nose-up positive, roll deg
starboard-down positive, depth m down; missing angles/depth count as 0). The body's orientation
in the world frame is ``Rz(90° − heading) · Ry(−pitch) · Rx(roll)``.
"""

from __future__ import annotations

import numpy as np

from bus.logs.types import Log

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
    yaw = np.pi / 2 - np.radians(h)  # about world z (up), counter-clockwise from east
    theta = -np.radians(p)  # about body y (port): positive is nose down
    phi = np.radians(r)  # about body x (forward): positive lifts port, starboard down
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
    return np.stack([x, y, -depth], axis=-1), q


def pose_nav(log: Log) -> tuple[np.ndarray, np.ndarray]:
    """Navigation values at every NAV_X/NAV_Y update of a log (latest of each, message order).

    Returns
    -------
    times : numpy.ndarray, shape (n,)
        Seconds since the log's start (updates before both NAV_X and NAV_Y exist are skipped).
    nav : numpy.ndarray, shape (n, 6)
        Columns in :data:`POSE_VARS` order; depth and angles not yet posted count as 0.
    """
    have = {v: log.series[v] for v in POSE_VARS if v in log and log.series[v].numeric}
    if "NAV_X" not in have or "NAV_Y" not in have:
        return np.zeros(0), np.zeros((0, 6))
    upd_seq = np.concatenate([have["NAV_X"].seq, have["NAV_Y"].seq])
    upd_t = np.concatenate([have["NAV_X"].times, have["NAV_Y"].times])
    order = np.argsort(upd_seq, kind="stable")
    upd_seq, upd_t = upd_seq[order], upd_t[order]
    cols = []
    for v in POSE_VARS:
        s = have.get(v)
        if s is None:
            cols.append(np.zeros(len(upd_seq)))
            continue
        k = np.searchsorted(s.seq, upd_seq, side="right") - 1
        cols.append(np.where(k >= 0, s.values[np.maximum(k, 0)], np.nan))
    nav = np.stack(cols, axis=1)
    ok = np.isfinite(nav[:, 0]) & np.isfinite(nav[:, 1])
    return upd_t[ok], np.nan_to_num(nav[ok], nan=0.0)


def pose_arrays(log: Log) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses at every NAV_X/NAV_Y update of a log (see :func:`pose_nav`).

    Returns
    -------
    times : numpy.ndarray, shape (n,)
    translation : numpy.ndarray, shape (n, 3)
    quaternion : numpy.ndarray, shape (n, 4), xyzw
    """
    t, nav = pose_nav(log)
    if not len(t):
        return t, np.zeros((0, 3)), np.zeros((0, 4))
    tr, q = nav_pose(*nav.T)
    return t, tr, q
