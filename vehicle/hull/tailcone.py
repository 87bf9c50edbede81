"""The ducted tailcone ("ring fin") behind a Gertler hull: geometry, position, duct terms (§4.5).

The tailcone is the same unit on every payload configuration, so it is described relative to
the aft end of the streamlined hull:

- the ring fin reaches ``overhang`` = 2.58 − 2.511 = 0.069 m beyond the streamlined hull
  (short configuration: 2.511 m streamlined, 2.58 m with ring fin, §2);
- the duct is a ring wing of effective (projected) area A_eff = d_duct · c and aspect ratio
  AR = d_duct / c (§4.5.1: A_eff = 0.0498 m², AR = 3.458), hence d_duct = √(AR A_eff) ≈ 0.415 m
  (it houses the 0.375 m propeller) and chord c = √(A_eff / AR) ≈ 0.120 m;
- the duct force acts at its mid-chord, x_R = x_tail − overhang + c/2 (−1.2645 m short,
  −1.7895 m extended; the moment arms of T5.2/T5.4 are 1.27 and 1.79 m);
- the propeller plane is ``prop_ahead`` = 0.01 m ahead of x_R (T5.2/T5.4 arms 1.26/1.78 m vs
  1.27/1.79 m; a datum of the tailcone, not derivable from the hull).

The duct's lift slope, profile drag, span efficiency and crossflow drag coefficient are the
thesis's ring-wing data (§4.5.1, caribou.md §4) and are carried over unchanged.

Duct terms of the hull coefficients:

- crossflow drag: the duct's projected area A_eff with C_Dc (Hoerner) at x_R, added to the
  strip integrals of the hull (eq. 4.9–4.12);
- lateral added mass: a thin ring moving across its axis, each element a flat plate of chord c,
  m_duct = ρ π² (d/2) c² / 4 (≈ 7.6 kg), spread over the chord; not in the thesis's tables, so
  left out unless asked (``duct_added_mass=True``) and reported as a part. Why strip theory does
  not apply here: docs/model.md ("The ring's lateral added mass").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Tailcone"]


@dataclass(frozen=True)
class Tailcone:
    """Ducted vectored thruster at the aft end of the hull.

    Parameters
    ----------
    overhang : float
        Length of the ring fin beyond the streamlined hull, m.
    duct_area : float
        Effective (projected) duct area A_eff = d_duct · c, m².
    duct_aspect_ratio : float
        Ring-wing aspect ratio AR = d_duct / c.
    CL_alpha : float
        Duct lift slope, 1/rad (§4.5.1 datum).
    Cd0 : float
        Duct profile drag coefficient (on A_eff).
    oswald_e : float
        Span efficiency of the ring wing.
    CDc : float
        Duct crossflow drag coefficient (Hoerner), on A_eff.
    prop_ahead : float
        Propeller plane ahead of the duct's force point, m.
    """

    overhang: float = 2.58 - 2.511
    duct_area: float = 0.0498
    duct_aspect_ratio: float = 3.458
    CL_alpha: float = 5.1
    Cd0: float = 0.010
    oswald_e: float = 0.9
    CDc: float = 0.81
    prop_ahead: float = 0.01

    @property
    def duct_diameter(self) -> float:
        """d_duct = √(AR · A_eff), m."""
        return math.sqrt(self.duct_aspect_ratio * self.duct_area)

    @property
    def duct_chord(self) -> float:
        """c = √(A_eff / AR), m."""
        return math.sqrt(self.duct_area / self.duct_aspect_ratio)

    def x_duct(self, hull) -> float:
        """Duct force point x_R (mid-chord), m, behind a :class:`vehicle.hull.geometry.Hull`."""
        return hull.x_tail - self.overhang + 0.5 * self.duct_chord

    def x_prop(self, hull) -> float:
        """Propeller position x_p, m."""
        return self.x_duct(hull) + self.prop_ahead

    def overall_length(self, hull) -> float:
        """Length nose to ring-fin trailing edge, m (2.58 m short, 3.63 m extended)."""
        return hull.length + self.overhang

    def crossflow_drag(self, rho: float) -> float:
        """½ ρ A_eff C_Dc, kg/m: the duct's share of Y_v|v| (applied at x_R)."""
        return 0.5 * rho * self.duct_area * self.CDc

    def added_mass(self, rho: float) -> float:
        """Lateral added mass of the ring, ρ π² (d/2) c² / 4, kg (docs/model.md)."""
        a, c = 0.5 * self.duct_diameter, self.duct_chord
        return rho * math.pi**2 * a * c * c / 4.0

    def added_mass_moments(self, hull, rho: float) -> tuple[float, float, float]:
        """(∫ m, ∫ x m, ∫ x² m) of the ring's added mass spread evenly over its chord."""
        m, x, c = self.added_mass(rho), self.x_duct(hull), self.duct_chord
        return m, m * x, m * (x * x + c * c / 12.0)
