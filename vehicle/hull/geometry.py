"""Hull geometry of the Caribou: a Series 58 Gertler body with a cylindrical mid-body (§2).

The Gertler model 4154 profile (caribou.md §2) is

    R(X) = D · sqrt(a1 ξ + a2 ξ² + … + a6 ξ⁶),   ξ = X / L from the nose,

with its maximum radius D/2 at ξ = 0.4. A cylindrical mid-body (payload section) of length
``midbody`` is inserted at ξ = 0.4, so the streamlined length is ``L + midbody``. The base
length is L = 2.134 m: the short configuration's 2.511 m streamlined length less its 0.377 m
mid-body (the thesis rounds it to 2.13 m).

Body axes as in the vehicle files: x forward, origin at the streamlined hull's mid-length, so
the nose is at ``+length/2`` and the tail at ``−length/2``. Every integral is done by adaptive
quadrature over the three smooth pieces (nose, mid-body, tail): the profile's √ξ behaviour at
the nose is integrable and handled by ``scipy.integrate.quad``.

The inertia follows the thesis (eq. 3.20–3.21): the vehicle is approximated by a homogeneous
solid of revolution of the hull's shape with the density of water, i.e. discs of mass
ρ π R² dx with Ixx = ∫ ½ ρ π R⁴ dx and Iyy = Izz = ∫ ρ π R² (x² + R²/4) dx.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad

__all__ = ["GERTLER_4154", "BASE_LENGTH", "MAX_DIAMETER", "Hull", "HullInertia", "SHORT_MIDBODY",
           "EXTENDED_MIDBODY"]

#: Series 58 Gertler model 4154 offsets a1 … a6 (caribou.md §2).
GERTLER_4154 = (1.0, 2.1496653, -17.773496, 36.716580, -33.511285, 11.418548)
#: Base (no mid-body) length, m: 2.511 m streamlined − 0.377 m mid-body of the short hull (§2).
BASE_LENGTH = 2.134
#: Maximum diameter, m (§2).
MAX_DIAMETER = 0.533
#: Mid-body of the short configuration, m (§2).
SHORT_MIDBODY = 0.377
#: Mid-body of the extended configuration, m: short + the 1.05 m payload section (§2).
EXTENDED_MIDBODY = 0.377 + 1.05
#: ξ of the maximum radius, where mid-bodies are inserted.
XI_MAX = 0.4

_QUAD = {"limit": 200, "epsabs": 1e-13, "epsrel": 1e-11}


@dataclass(frozen=True)
class HullInertia:
    """Homogeneous solid of revolution of water density (eq. 3.20–3.21).

    Attributes
    ----------
    mass : float
        ρ V, kg.
    Ixx : float
        Roll inertia about the axis, kg·m².
    Iyy_origin, Iyy_cv : float
        Pitch (= yaw) inertia about the body origin and about the centre of volume, kg·m².
    """

    mass: float
    Ixx: float
    Iyy_origin: float
    Iyy_cv: float


@dataclass(frozen=True)
class Hull:
    """A Gertler body with a cylindrical mid-body inserted at its maximum radius.

    Parameters
    ----------
    midbody : float
        Length of the cylindrical mid-body, m (0.377 short, 1.427 extended).
    base_length : float
        Length L of the Gertler body without mid-body, m.
    diameter : float
        Maximum diameter D, m.
    offsets : tuple of float
        Polynomial coefficients a1 … a6 of R²/D² in ξ.
    """

    midbody: float = SHORT_MIDBODY
    base_length: float = BASE_LENGTH
    diameter: float = MAX_DIAMETER
    offsets: tuple = GERTLER_4154

    def __post_init__(self) -> None:
        if not (math.isfinite(self.midbody) and self.midbody >= 0.0):
            raise ValueError(f"mid-body length must be a finite number >= 0 m, got {self.midbody}")
        if not (self.base_length > 0.0 and self.diameter > 0.0):
            raise ValueError("base length and diameter must be positive")
        peak = self._poly(XI_MAX)
        if abs(peak - 0.25) > 1e-3:
            raise ValueError(f"offsets must give R = D/2 at xi = {XI_MAX} (R²/D² = {peak:.5f})")

    # ------------------------------------------------------------------ profile
    def _poly(self, xi):
        xi = np.asarray(xi, dtype=float)
        return sum(a * xi ** (i + 1) for i, a in enumerate(self.offsets))

    def _dpoly(self, xi):
        xi = np.asarray(xi, dtype=float)
        return sum((i + 1) * a * xi**i for i, a in enumerate(self.offsets))

    @property
    def length(self) -> float:
        """Streamlined length L + mid-body, m."""
        return self.base_length + self.midbody

    @property
    def x_nose(self) -> float:
        """Body x of the nose, m."""
        return 0.5 * self.length

    @property
    def x_tail(self) -> float:
        """Body x of the tail (aft end of the streamlined hull), m."""
        return -0.5 * self.length

    @property
    def x_midbody(self) -> tuple[float, float]:
        """Body x of the aft and forward ends of the cylindrical mid-body, m."""
        fwd = self.x_nose - XI_MAX * self.base_length
        return fwd - self.midbody, fwd

    def _xi(self, x):
        """ξ of the Gertler profile at body x (mid-body points map to ξ = 0.4)."""
        s = self.x_nose - np.asarray(x, dtype=float)  # distance from the nose
        cut = XI_MAX * self.base_length
        s_base = np.where(s <= cut, s, np.where(s <= cut + self.midbody, cut, s - self.midbody))
        return np.clip(s_base / self.base_length, 0.0, 1.0)

    def radius_squared(self, x):
        """R(x)², m², at body x (array-like); zero outside the hull."""
        x = np.asarray(x, dtype=float)
        r2 = self.diameter**2 * np.clip(self._poly(self._xi(x)), 0.0, None)
        inside = (x >= self.x_tail) & (x <= self.x_nose)
        return np.where(inside, r2, 0.0)

    def radius(self, x):
        """Hull radius R(x), m, at body x (array-like); zero outside the hull."""
        return np.sqrt(self.radius_squared(x))

    def radius_slope_product(self, x):
        """R dR/dx, m, at body x: smooth everywhere (finite at the nose)."""
        x = np.asarray(x, dtype=float)
        xi = self._xi(x)
        s = self.x_nose - x
        cut = XI_MAX * self.base_length
        on_mid = (s > cut) & (s <= cut + self.midbody)
        # d/dx = −d/ds = −(1/L) d/dξ; R² = D² P(ξ)  ⇒  R R' = −D² P'(ξ) / (2 L)
        val = -self.diameter**2 * self._dpoly(xi) / (2.0 * self.base_length)
        return np.where(on_mid, 0.0, val)

    def section_area(self, x):
        """Cross-section area S(x) = π R², m²."""
        return math.pi * self.radius_squared(x)

    # ------------------------------------------------------------------ integrals
    def pieces(self) -> list[tuple[float, float]]:
        """Smooth pieces (x_lo, x_hi) of the profile: tail, mid-body (if any), nose."""
        aft, fwd = self.x_midbody
        out = [(self.x_tail, aft)]
        if self.midbody > 0.0:
            out.append((aft, fwd))
        out.append((fwd, self.x_nose))
        return out

    def integrate(self, f: Callable[[float], float], lo: float | None = None,
                  hi: float | None = None) -> float:
        """∫ f(x) dx over the hull (or over [lo, hi] ∩ hull), piecewise adaptive quadrature."""
        lo = self.x_tail if lo is None else max(lo, self.x_tail)
        hi = self.x_nose if hi is None else min(hi, self.x_nose)
        total = 0.0
        for a, b in self.pieces():
            a, b = max(a, lo), min(b, hi)
            if b > a:
                total += quad(f, a, b, **_QUAD)[0]
        return float(total)

    def moment(self, k: int, of: str = "area") -> float:
        """∫ x^k q(x) dx with q = π R² (``"area"``) or 2R (``"width"``), SI units."""
        if of == "area":
            return self.integrate(lambda x: x**k * math.pi * float(self.radius_squared(x)))
        if of == "width":
            return self.integrate(lambda x: x**k * 2.0 * float(self.radius(x)))
        raise ValueError(f"moment of {of!r}: expected 'area' or 'width'")

    @property
    def volume(self) -> float:
        """Displaced volume V = ∫ π R² dx, m³."""
        return self.moment(0, "area")

    @property
    def x_cv(self) -> float:
        """Centre of volume (buoyancy) ∫ x π R² dx / V, m (positive: forward of mid-length)."""
        return self.moment(1, "area") / self.volume

    @property
    def frontal_area(self) -> float:
        """Frontal area A_f = π D² / 4, m²."""
        return 0.25 * math.pi * self.diameter**2

    @property
    def planform_area(self) -> float:
        """Planform area as the thesis takes it, A_p = l · d, m² (1.34 m² short, §2)."""
        return self.length * self.diameter

    @property
    def projected_planform_area(self) -> float:
        """True projected planform ∫ 2R dx, m² (the crossflow-drag area)."""
        return self.moment(0, "width")

    @property
    def wetted_area(self) -> float:
        """Surface area of the solid of revolution ∫ 2π R √(1 + R'²) dx, m²."""
        return self.integrate(lambda x: 2.0 * math.pi * math.hypot(
            float(self.radius(x)), float(self.radius_slope_product(x))))

    @property
    def wetted_area_strip(self) -> float:
        """∫ 2π R dx = π × projected planform, m² (slope neglected; the thesis's 3.378 m²)."""
        return math.pi * self.projected_planform_area

    def inertia(self, rho: float) -> HullInertia:
        """Homogeneous water-density solid of the hull's shape (eq. 3.20–3.21).

        Parameters
        ----------
        rho : float
            Density, kg/m³.

        Returns
        -------
        HullInertia
        """
        mass = rho * self.volume
        r4 = self.integrate(lambda x: float(self.radius_squared(x)) ** 2)
        ixx = 0.5 * rho * math.pi * r4
        iyy_o = rho * self.moment(2, "area") + 0.25 * rho * math.pi * r4
        xc = self.x_cv
        iyy_cv = iyy_o - mass * xc * xc
        return HullInertia(mass=float(mass), Ixx=float(ixx), Iyy_origin=float(iyy_o),
                           Iyy_cv=float(iyy_cv))

    def steepest_tail_station(self) -> float:
        """Body x where dS/dx is most negative (the aft body's steepest area decrease), m."""
        aft, _ = self.x_midbody
        # With s = x_nose − x (from the nose aft), dS/ds = −2π R dR/dx: most negative where
        # R R' (x forward) is largest on the tail piece. A fine grid, then a parabola fit.
        xs = np.linspace(self.x_tail, aft, 20001)
        rr = self.radius_slope_product(xs)
        i = int(np.clip(np.argmax(rr), 1, len(xs) - 2))
        y0, y1, y2 = rr[i - 1], rr[i], rr[i + 1]
        den = y0 - 2.0 * y1 + y2
        shift = 0.5 * (y0 - y2) / den if den != 0.0 else 0.0
        return float(xs[i] + shift * (xs[1] - xs[0]))

    def summary(self, rho: float) -> dict:
        """Geometry figures as plain floats (SI): the ``geometry`` block of ``auv model derive``."""
        inert = self.inertia(rho)
        return {
            "midbody_m": float(self.midbody),
            "base_length_m": float(self.base_length),
            "length_m": float(self.length),
            "diameter_m": float(self.diameter),
            "length_to_diameter": float(self.length / self.diameter),
            "volume_m3": float(self.volume),
            "x_cv": float(self.x_cv),
            "frontal_area_m2": float(self.frontal_area),
            "planform_area_m2": float(self.planform_area),
            "projected_planform_area_m2": float(self.projected_planform_area),
            "wetted_area_m2": float(self.wetted_area),
            "wetted_area_strip_m2": float(self.wetted_area_strip),
            "displaced_mass_kg": inert.mass,
            "Ixx_kgm2": inert.Ixx,
            "Iyy_origin_kgm2": inert.Iyy_origin,
            "Iyy_cv_kgm2": inert.Iyy_cv,
        }
