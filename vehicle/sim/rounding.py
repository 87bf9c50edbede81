"""Rounding to 6 decimals, equal to Python's ``round(x, 6)`` bit for bit, at compiled speed.

The simulator posts each value rounded to 6 decimals, and the rounded values are what the
controllers fly on and the ``.alog`` holds. CPython's ``round(x, 6)`` rounds through a decimal
conversion (dtoa: the exact ``x`` correctly rounded to 6 decimals, ties to even; then the
nearest double to that decimal), about 0.5 µs a value. :func:`round6` gives the same doubles
from one compiled pass over a tick's values:

- ``p = x * 1e6`` (one rounding: ``|p - X| <= ulp(p) / 2`` for the exact ``X = x * 10**6``),
  ``k = rint(p)``, ``y = k / 1e6``. With ``|k| < 2**53`` both ``k`` and ``1e6`` are exact, so
  ``y`` is the double nearest ``k / 10**6``: what ``round`` gives when ``k`` is the integer
  nearest ``X``.
- That holds whenever ``p`` is farther than ``ulp(p)`` from a half-integer
  (``0.5 - |p - k| > ulp(p)``; ``p - k`` is exact, Sterbenz): ``X`` is then strictly inside
  ``(k - 0.5, k + 0.5)``, no tie. ``|p| * 2**-52 >= ulp(p)`` for every normal ``p`` (a
  subnormal one is nowhere near a half-integer).
- Otherwise — near or at a tie, ``|p| >= 2**51``, NaN or infinity — the value is left to
  Python's ``round`` itself (:func:`round6_fast` counts them; :func:`round6` then rounds the
  whole vector with ``round``). A value of magnitude ``|x|`` is left with a probability of
  about ``|x| * 4.4e-10`` (a heading near 300°: about 1 in 10**7).

Signs of zero follow: ``rint`` keeps the sign (``-1e-9`` gives ``-0.0``, as ``round`` does).
``tests/test_sim_rounding.py`` checks equality on millions of values, ties and their
neighbours.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["round6", "round6_fast"]

_LIMIT = 2.0**51  # |x * 1e6| below this: k exact, 0.5 - |p - k| exact enough (ulp < 2**-1)
_ULP = 2.0**-52  # |p| * _ULP >= ulp(p) for a normal p


@njit(cache=True)
def round6_fast(x: np.ndarray, out: np.ndarray) -> int:
    """Round ``x`` (float64, shape (n,)) to 6 decimals into ``out`` (float64, shape (n,)),
    except the values left to Python's ``round`` (see the module docstring), which are copied
    unrounded and counted.

    Returns
    -------
    int
        How many values were left (0: ``out`` is ``round(v, 6)`` of each).
    """
    left = 0
    for i in range(x.shape[0]):
        p = x[i] * 1e6
        k = np.rint(p)
        if abs(p) < _LIMIT and 0.5 - abs(p - k) > abs(p) * _ULP:
            out[i] = k / 1e6
        else:  # within ulp(p) of a half-integer (the exact product may round apart), too
            out[i] = x[i]  # large, NaN or infinite
            left += 1
    return left


def round6(values: list[float]) -> list[float]:
    """``[round(v, 6) for v in values]``, the same doubles, in one compiled pass.

    Parameters
    ----------
    values : list of float
        The values (any magnitude; NaN and infinities allowed).

    Returns
    -------
    list of float
        Each value rounded to 6 decimals, bit for bit as ``round(v, 6)``.
    """
    a = np.array(values, dtype=np.float64)
    if round6_fast(a, a):
        return [round(v, 6) for v in values]
    return a.tolist()
