"""Small linear-system helpers in plain numpy: state space of a transfer function, exact
zero-order-hold discretisation, and the matrix exponential they need.

The simulator builds its actuator and linear plant with these at start-up. They replace
``scipy.signal.tf2ss`` / ``cont2discrete`` (same conventions, tested against them), because
importing ``scipy.signal`` costs about 2 s of CPU per process here, which every app of a mission
paid at every launch.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["expm", "tf2ss", "zoh"]


def expm(M) -> np.ndarray:
    """Matrix exponential e^M of a square matrix (scaling and squaring with a Taylor series).

    Parameters
    ----------
    M : array_like, shape (n, n)

    Returns
    -------
    ndarray, shape (n, n)
        Accurate to a few ulps times the condition of the problem for the small, well-scaled
        matrices of this package (n ≤ ~10, ‖M‖ of order 1 after scaling).
    """
    A = np.asarray(M, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"expm needs a square matrix, got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise ValueError("expm: matrix has non-finite entries")
    norm = float(np.max(np.sum(np.abs(A), axis=1))) if A.size else 0.0
    s = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    X = A / (2.0 ** s)
    # Taylor series to 18 terms: for ‖X‖ ≤ 0.5 the remainder is below 1e-22
    term = np.eye(A.shape[0])
    out = term.copy()
    for k in range(1, 19):
        term = term @ X / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def tf2ss(num, den) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Controllable canonical state space of num(s)/den(s) (scipy.signal.tf2ss's convention).

    Parameters
    ----------
    num, den : sequence of float
        Polynomial coefficients, highest power first; ``len(num) <= len(den)`` (proper).

    Returns
    -------
    A (n, n), B (n, 1), C (1, n), D (1, 1)
    """
    num = np.atleast_1d(np.asarray(num, dtype=float))
    den = np.atleast_1d(np.asarray(den, dtype=float))
    den = np.trim_zeros(den, "f")
    if den.size == 0 or den[0] == 0.0:
        raise ValueError("tf2ss: the denominator is zero")
    if np.trim_zeros(num, "f").size > den.size:
        raise ValueError(f"tf2ss: improper transfer function (numerator degree "
                         f"{np.trim_zeros(num, 'f').size - 1} > denominator degree "
                         f"{den.size - 1})")
    n = den.size - 1
    num = np.concatenate([np.zeros(max(0, den.size - num.size)), num[-den.size:]])
    num, den = num / den[0], den / den[0]
    D = np.array([[num[0]]])
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), D
    A = np.zeros((n, n))
    A[0, :] = -den[1:]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C = (num[1:] - num[0] * den[1:]).reshape(1, n)
    return A, B, C, D


def zoh(A, B, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation: x[k+1] = Ad x[k] + Bd u[k] over a step ``h`` (s).

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    h : float
        Step (s), positive.

    Returns
    -------
    Ad (n, n), Bd (n, m)
        From e^{[[A, B], [0, 0]] h} (the C and D matrices are unchanged by the hold).
    """
    if not (h > 0.0 and math.isfinite(h)):
        raise ValueError(f"zoh: step must be a positive number of seconds, got {h!r}")
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * h)
    return E[:n, :n], E[:n, n:]
