"""What a derived coefficient is: its value with its formula and parts (:class:`Term`).

Kept apart from :mod:`vehicle.hull.coeffs` so that the modules of single formulas
(:mod:`vehicle.hull.body`) can return Terms without importing the whole derivation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from vehicle.model.params import COEFFICIENT_NAMES

__all__ = ["Term", "HullDerivation"]


@dataclass(frozen=True)
class Term:
    """One derived coefficient: value (SI), formula, kind and parts.

    ``source`` is ``"formula"`` (computed from the geometry), ``"relation"`` (an added-mass
    cross term, §4.3.4) or ``"zero"`` (identically zero for a body of revolution).
    """

    value: float
    formula: str
    source: str = "formula"
    parts: dict = field(default_factory=dict)


@dataclass(frozen=True)
class HullDerivation:
    """All coefficients of one hull: ``terms[key]`` (:class:`Term`) and helpers."""

    terms: dict
    info: dict

    @property
    def coefficients(self) -> dict:
        """``{key: value}`` in :data:`vehicle.model.params.COEFFICIENT_NAMES`."""
        return {k: self.terms[k].value for k in COEFFICIENT_NAMES}
