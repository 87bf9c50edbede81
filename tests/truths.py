"""Hidden truths for the identification tests: a linear set with every coefficient moved."""

from __future__ import annotations

import dataclasses


def perturbed(lin, rng, lo: float = 0.2, hi: float = 0.3):
    """A "hidden truth": ``lin`` with every plane coefficient (mass terms and z_CM too) times
    ``1 ± U(lo, hi)``, the sign of each change drawn at random from ``rng``."""

    def move(p):
        return dataclasses.replace(p, **{
            f.name: float(getattr(p, f.name) * (1.0 + rng.choice((-1.0, 1.0))
                                                * rng.uniform(lo, hi)))
            for f in dataclasses.fields(p)})

    return dataclasses.replace(lin, yaw=move(lin.yaw), pitch=move(lin.pitch))
