"""What each closed-loop pole of a loop is: an ordinary mode, a pole cancelled by a zero, or an
integrator at the origin (for reports that must not leave a pole at 0 beside "stable").

A pole of ``1 + L = 0`` (:class:`vehicle.design.analysis.Loop`) is *cancelled in the loop*
(a root of L's numerator and denominator), *cancelled by a zero of the reference path*, *an
integrator* (at the origin, uncancelled) or an ordinary mode; roots are matched within
``tol · max(1, |p|)``. Each kind and where it comes from: docs/design.md ("Kinds of pole").
"""

from __future__ import annotations

import numpy as np

#: The kinds :func:`pole_kinds` gives.
ORDINARY, CANCELLED, REFERENCE_ZERO, INTEGRATOR = "", "cancelled", "reference zero", "integrator"


def _near(p: complex, roots: np.ndarray, tol: float) -> bool:
    return bool(roots.size) and bool(np.min(np.abs(roots - p)) <= tol * max(1.0, abs(p)))


def pole_kinds(loop, poles: np.ndarray, tol: float = 1e-6) -> list[str]:
    """The kind of every closed-loop pole (module docstring), in the order of ``poles``.

    Parameters
    ----------
    loop : vehicle.design.analysis.Loop
        ``open_loop`` L(s) and ``closed_loop()`` T(s).
    poles : numpy.ndarray, complex, shape (n,)
        The roots of ``1 + L``.
    tol : float
        Relative matching tolerance of roots.

    Returns
    -------
    list of str
        :data:`ORDINARY`, :data:`CANCELLED`, :data:`REFERENCE_ZERO` or :data:`INTEGRATOR`.
    """
    L = loop.open_loop
    l_zeros, l_poles = L.zeros(), L.poles()
    t_zeros = loop.closed_loop().zeros()
    out = []
    for p in np.asarray(poles, dtype=complex):
        if _near(p, l_zeros, tol) and _near(p, l_poles, tol):
            out.append(CANCELLED)
        elif _near(p, t_zeros, tol):
            out.append(REFERENCE_ZERO)
        elif abs(p) <= tol:
            out.append(INTEGRATOR)
        else:
            out.append(ORDINARY)
    return out


def at_origin(p: complex, tol: float = 1e-6) -> bool:
    """True for a pole at s = 0 (within ``tol``)."""
    return abs(p) <= tol


def slowest_mode(poles: np.ndarray, kinds: list[str], tol: float = 1e-6) -> float | None:
    """Smallest ``|p|`` (rad/s) among the poles that are modes of the loop (not cancelled in it),
    an integrator at 0 included; None if there is none."""
    mags = [abs(p) for p, k in zip(poles, kinds, strict=True) if k != CANCELLED]
    return float(min(mags)) if mags else None


def verdict(poles: np.ndarray, kinds: list[str], tol: float = 1e-9) -> str:
    """``"yes"`` (every mode decays), ``"marginal"`` (an uncancelled pole on the imaginary
    axis, e.g. an integrator at 0) or ``"NO"`` (a mode grows; a cancelled unstable pole too:
    the loop is then internally unstable)."""
    re = np.array([p.real for p in poles])
    if np.any(re > tol):
        return "NO"
    live = [p for p, k in zip(poles, kinds, strict=True) if k != CANCELLED]
    if any(abs(p.real) <= tol for p in live):
        return "marginal"
    return "yes"


def dipoles(loop, poles: np.ndarray, kinds: list[str], rel: float = 0.1
            ) -> list[tuple[complex, complex]]:
    """Real-axis or complex poles (upper members) lying within ``rel · |p|`` of a zero of the
    reference path T without matching it: (pole, zero) pairs whose step-response term is small
    (a slow tail of small amplitude)."""
    t_zeros = loop.closed_loop().zeros()
    out = []
    for p, k in zip(poles, kinds, strict=True):
        if k != ORDINARY or p.imag < 0 or not t_zeros.size or abs(p) == 0.0:
            continue
        z = t_zeros[int(np.argmin(np.abs(t_zeros - p)))]
        if abs(z - p) <= rel * abs(p):
            out.append((complex(p), complex(z)))
    return out
