"""Single-input single-output transfer functions as polynomial pairs (numpy only).

A :class:`TransferFunction` holds ``num`` and ``den`` in descending powers of ``s`` with the
denominator monic (``den[0] == 1``). It supports what the plane models and the loop analysis
need: poles, zeros, DC gain (with free integrators removed on request), frequency response,
series connection and unity negative feedback. Nothing here needs python-control.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Relative size below which a leading polynomial coefficient is treated as round-off.
TRIM_RTOL = 1e-9


def trim_poly(p: np.ndarray, rtol: float = TRIM_RTOL) -> np.ndarray:
    """Drop leading coefficients that are round-off relative to the largest one.

    Parameters
    ----------
    p : array_like, shape (n,)
        Polynomial coefficients, descending powers.
    rtol : float
        Leading coefficients with ``|c| <= rtol * max|p|`` are removed.

    Returns
    -------
    numpy.ndarray, shape (m,), m <= n
        The trimmed coefficients (``[0.0]`` for the zero polynomial).
    """
    p = np.atleast_1d(np.asarray(p, dtype=float))
    scale = float(np.max(np.abs(p))) if p.size else 0.0
    if scale == 0.0:
        return np.zeros(1)
    keep = np.nonzero(np.abs(p) > rtol * scale)[0]
    return p[keep[0] :].copy()


def count_origin_roots(p: np.ndarray, rtol: float = 1e-10) -> int:
    """Number of roots at ``s = 0`` (trailing coefficients that are round-off).

    Parameters
    ----------
    p : array_like, shape (n,)
        Polynomial coefficients, descending powers.
    rtol : float
        A trailing coefficient counts as zero when ``|c| <= rtol * max|p|``.
    """
    p = trim_poly(p)
    scale = float(np.max(np.abs(p)))
    k = 0
    while k < p.size - 1 and abs(p[p.size - 1 - k]) <= rtol * scale:
        k += 1
    return k


@dataclass(frozen=True)
class TransferFunction:
    """``G(s) = num(s) / den(s)``, coefficients in descending powers, ``den[0] == 1``.

    Attributes
    ----------
    num : numpy.ndarray, shape (m,)
        Numerator coefficients.
    den : numpy.ndarray, shape (n,)
        Monic denominator coefficients.
    """

    num: np.ndarray
    den: np.ndarray

    @classmethod
    def make(cls, num, den) -> TransferFunction:
        """Build from any coefficient sequences: trims round-off and makes ``den`` monic."""
        n = trim_poly(num)
        d = trim_poly(den)
        if d.size == 1 and d[0] == 0.0:
            raise ValueError("transfer function denominator is the zero polynomial")
        lead = d[0]
        return cls(num=n / lead, den=d / lead)

    @classmethod
    def from_state_space(cls, A, B, C, D: float = 0.0) -> TransferFunction:
        """SISO transfer function ``C (sI - A)^-1 B + D``.

        Uses ``C adj(sI - A) B = det(sI - A + B C) - det(sI - A)``.

        Parameters
        ----------
        A : array_like, shape (n, n)
        B : array_like, shape (n,)
        C : array_like, shape (n,)
        D : float
        """
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float).reshape(-1)
        C = np.asarray(C, dtype=float).reshape(-1)
        den = np.poly(A)
        num = np.poly(A - np.outer(B, C)) - den + D * den
        return cls.make(num, den)

    # ------------------------------------------------------------------ properties
    def poles(self) -> np.ndarray:
        """Roots of the denominator, complex, sorted by real part then imaginary part."""
        return _sorted_roots(self.den)

    def zeros(self) -> np.ndarray:
        """Roots of the numerator, complex, sorted like :meth:`poles`."""
        return _sorted_roots(self.num)

    def dc_gain(self, strip_integrators: int = 0) -> float:
        """Zero-frequency gain, optionally of ``s^k G(s)`` (k = ``strip_integrators``).

        Parameters
        ----------
        strip_integrators : int
            Number of factors ``1/s`` to remove first (e.g. 1 for ψ/δr → r/δr).

        Returns
        -------
        float
            ``lim_{s->0} s^k G(s)``; ``inf`` when a pole at the origin remains.
        """
        num = np.polymul(self.num, np.r_[1.0, np.zeros(strip_integrators)])
        n0 = _lowest_coeffs(num)
        d0 = _lowest_coeffs(self.den)
        if d0[0] > n0[0]:
            return float("inf")
        if d0[0] < n0[0]:
            return 0.0
        return float(n0[1] / d0[1])

    def __call__(self, s):
        """Evaluate ``G(s)`` at complex ``s`` (scalar or array)."""
        return np.polyval(self.num, s) / np.polyval(self.den, s)

    def freqresp(self, w) -> np.ndarray:
        """Complex frequency response ``G(jω)``; ``w`` in rad/s, any shape."""
        return self(1j * np.asarray(w, dtype=float))

    # ------------------------------------------------------------------ algebra
    def __mul__(self, other: TransferFunction | float) -> TransferFunction:
        if isinstance(other, TransferFunction):
            return TransferFunction.make(
                np.polymul(self.num, other.num), np.polymul(self.den, other.den)
            )
        return TransferFunction.make(float(other) * self.num, self.den)

    __rmul__ = __mul__

    def __neg__(self) -> TransferFunction:
        return TransferFunction(num=-self.num, den=self.den.copy())

    def characteristic(self) -> np.ndarray:
        """Closed-loop characteristic polynomial ``den + num`` of ``1 + G = 0``."""
        return np.polyadd(self.den, self.num)

    def as_dict(self) -> dict:
        """JSON-ready ``num``, ``den``, ``poles``, ``zeros`` (roots as ``[re, im]``)."""
        return {
            "num": [float(c) for c in self.num],
            "den": [float(c) for c in self.den],
            "poles": roots_as_pairs(self.poles()),
            "zeros": roots_as_pairs(self.zeros()),
        }


def roots_as_pairs(roots: np.ndarray) -> list[list[float]]:
    """Complex roots as ``[[re, im], ...]`` lists (JSON friendly)."""
    return [[float(np.real(r)), float(np.imag(r))] for r in np.atleast_1d(roots)]


def _sorted_roots(p: np.ndarray) -> np.ndarray:
    p = trim_poly(p)
    if p.size <= 1:
        return np.zeros(0, dtype=complex)
    r = np.roots(p).astype(complex)
    # Snap round-off: tiny imaginary parts to 0, and roots at the origin to exactly 0.
    scale = max(1.0, float(np.max(np.abs(r))))
    r = np.where(np.abs(r.imag) < 1e-9 * scale, r.real + 0j, r)
    n0 = count_origin_roots(p)
    if n0:
        idx = np.argsort(np.abs(r))[:n0]
        r[idx] = 0.0
    return r[np.lexsort((r.imag, r.real))]


def _lowest_coeffs(p: np.ndarray) -> tuple[int, float]:
    """(order of the lowest non-zero power, its coefficient)."""
    p = trim_poly(p)
    k = count_origin_roots(p)
    return k, float(p[p.size - 1 - k])


def format_poly(c, var: str = "s") -> str:
    """``[1, 1.47, 0.29, 0]`` → ``s³ + 1.47 s² + 0.29 s`` (4 significant figures)."""
    sup = str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹")
    n = len(c) - 1
    terms = []
    for i, a in enumerate(c):
        p = n - i
        if a == 0.0:
            continue
        mag = abs(a)
        coef = "" if (abs(mag - 1.0) < 1e-12 and p > 0) else f"{mag:.4g}"
        pw = "" if p == 0 else (var if p == 1 else var + str(p).translate(sup))
        body = (coef + (" " if coef and pw else "") + pw) or "1"
        sign = "-" if a < 0 else "+"
        terms.append((sign, body))
    if not terms:
        return "0"
    first = ("-" if terms[0][0] == "-" else "") + terms[0][1]
    return " ".join([first] + [f"{s} {b}" for s, b in terms[1:]])


def format_root(z: complex) -> str:
    """A root as text, ``-0.803`` or, for a complex pair, ``-0.1632 ± 0.1693i`` (4 significant
    figures; imaginary parts under 1e-12 count as zero)."""
    if abs(z.imag) < 1e-12:
        return f"{z.real:.4g}"
    return f"{z.real:.4g} ± {abs(z.imag):.4g}i"


def format_roots(roots, stderr=None) -> str:
    """Roots as text, each conjugate pair once (``-1 ± 2i, -3``; ``none`` for no roots).

    ``stderr``, optional, holds per root ``(se of the real part, se of the imaginary part)``
    (either None when unknown), shown as ``(±0.01, ±0.02i)``.
    """
    out = []
    for i, z in enumerate(roots):
        if z.imag < -1e-12:
            continue
        txt = format_root(z)
        if stderr is not None:
            sr, si = stderr[i]
            if sr is not None:
                txt += f" (±{sr:.2g}" + (f", ±{si:.2g}i)" if abs(z.imag) > 1e-12 else ")")
        out.append(txt)
    return ", ".join(out) if out else "none"
