"""The vehicle's hull for the 3-D view: the Series 58 Gertler profile of
:mod:`vehicle.hull.geometry` turned about the body x axis, at true scale.

Body frame **x forward, y port, z up**, origin at the streamlined hull's mid-length (as the
vehicle files and the recording's ``/world/vehicle`` transform). The extended (field) hull is
3.56 m of streamlined body (3.63 m overall with the tailcone, caribou.md §2) and 0.533 m wide.
"""

from __future__ import annotations

import numpy as np

from vehicle.hull.geometry import EXTENDED_MIDBODY, Hull


def hull_mesh(midbody: float = EXTENDED_MIDBODY, stations: int = 48, sides: int = 24
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A closed triangle mesh of the hull of revolution.

    Parameters
    ----------
    midbody : float
        Cylindrical mid-body length, m (default the extended configuration's 1.427 m).
    stations : int
        Rings along the length (spaced closer at the nose and tail, where the profile bends).
    sides : int
        Vertices per ring.

    Returns
    -------
    vertices : numpy.ndarray, shape (n, 3)
        Body-frame points, m.
    triangles : numpy.ndarray, shape (m, 3), int
        Vertex indices, counter-clockwise seen from outside.
    normals : numpy.ndarray, shape (n, 3)
        Unit outward vertex normals.
    """
    hull = Hull(midbody=midbody)
    u = 0.5 * (1.0 - np.cos(np.linspace(0.0, np.pi, stations + 2)))  # 0 … 1, dense at ends
    x = hull.x_nose - u * hull.length
    r = hull.radius(x)
    r[0] = r[-1] = 0.0
    # slope of the profile dR/dx (finite differences: R' is infinite at the very nose)
    drdx = np.gradient(r, x)
    phi = np.linspace(0.0, 2.0 * np.pi, sides, endpoint=False)
    ring_x, ring_r, ring_s = x[1:-1], r[1:-1], drdx[1:-1]
    cos, sin = np.cos(phi), np.sin(phi)
    pts = np.stack([np.repeat(ring_x, sides), np.outer(ring_r, cos).ravel(),
                    np.outer(ring_r, sin).ravel()], axis=1)
    nrm = np.stack([np.repeat(-ring_s, sides), np.tile(cos, stations),
                    np.tile(sin, stations)], axis=1)
    nose, tail = len(pts), len(pts) + 1
    vertices = np.vstack([pts, [[x[0], 0.0, 0.0], [x[-1], 0.0, 0.0]]])
    normals = np.vstack([nrm, [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    tris = []
    j = np.arange(sides)
    k = (j + 1) % sides
    tris += [np.stack([np.full(sides, nose), j, k], axis=1)]  # nose cap
    for i in range(stations - 1):  # ring i (forward) to ring i + 1 (aft)
        a, b = i * sides, (i + 1) * sides
        tris += [np.stack([a + j, b + j, b + k], axis=1), np.stack([a + j, b + k, a + k], axis=1)]
    last = (stations - 1) * sides
    tris += [np.stack([np.full(sides, tail), last + k, last + j], axis=1)]  # tail cap
    return vertices, np.vstack(tris).astype(np.uint32), normals
