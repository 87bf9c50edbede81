"""Whether a fit is a success: no silent garbage.

:func:`judge` rejects a fit that is **unphysical** (a rigid-body inertia or mass, or an added
mass of the wrong sign), **unstable where the data do not show it**, has **a mass term driven
to zero** (at the fit's lower bound), or is **not pinned** (a pole's standard error above
``limit``, 25 %); other coefficients at a bound are warned of (:func:`at_bounds`). Each rule
in full: docs/sysid.md ("The verdict"). The command line exits with status 3 on a refusal;
``auv forward-design`` stops before tuning on it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vehicle.sysid import model as pm
from vehicle.sysid.problem import is_input

__all__ = ["Verdict", "judge", "pole_stderr", "at_bounds", "PIN_LIMIT", "EXIT_UNTRUSTED"]

#: Largest relative standard error of a pole for a trusted fit.
PIN_LIMIT = 0.25
#: Exit status of ``auv sysid`` for a fit that is not trusted.
EXIT_UNTRUSTED = 3

_MASS_TERMS = {"yaw": ("Izz", "Nrdot", "Yvdot"), "pitch": ("Iyy", "Mqdot", "Zwdot")}
_SYM = {"Izz": "Izz", "Iyy": "Iyy", "Nrdot": "N_ṙ", "Mqdot": "M_q̇", "Yvdot": "Y_v̇",
        "Zwdot": "Z_ẇ"}


@dataclass(frozen=True)
class Verdict:
    """Outcome of :func:`judge`.

    Attributes
    ----------
    ok : bool
    problems : tuple of str
        Why not (empty when ok).
    worst_pole_stderr : float
        Largest relative standard error of a pole (NaN when none could be computed).
    """

    ok: bool
    problems: tuple
    worst_pole_stderr: float

    def line(self, plane: str) -> str:
        """The report's last line."""
        if self.ok:
            return (f"{plane} fit trusted: physical, stable as the data show, poles pinned to "
                    f"±{100 * self.worst_pole_stderr:.1f} % (1σ; limit "
                    f"{100 * PIN_LIMIT:g} %)")
        return f"{plane} fit NOT TRUSTED (exit {EXIT_UNTRUSTED}): " + "; ".join(self.problems)

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {"ok": self.ok, "problems": list(self.problems),
                "worst_pole_stderr": (self.worst_pole_stderr
                                      if math.isfinite(self.worst_pole_stderr) else None)}


def _physical(plane: str, params: dict, mass) -> list[str]:
    inertia, added, added_mass = _MASS_TERMS[plane]
    out = []
    inert, inert_added, mass_added = params[inertia], params[added], params[added_mass]
    if not inert > 0:
        out.append(f"negative inertia: {_SYM[inertia]} = {inert:.4g} kg·m²")
    elif not inert - inert_added > 0:
        out.append(f"{_SYM[inertia]} − {_SYM[added]} = {inert - inert_added:.4g} kg·m² is not "
                   "positive")
    if not mass.m - mass_added > 0:
        out.append(f"m − {_SYM[added_mass]} = {mass.m - mass_added:.4g} kg is not positive")
    for name in (added, added_mass):
        if params[name] > 0:
            out.append(f"added mass of the wrong sign: {_SYM[name]} = {params[name]:.4g} "
                       "(must be ≤ 0)")
    return out


def judge(plane: str, params: dict, mass, poles: np.ndarray, pole_stderr: np.ndarray,
          longest_s: float, limit: float = PIN_LIMIT, at_bounds=()) -> Verdict:
    """Judge a fit (see the module docstring).

    Parameters
    ----------
    plane : {"yaw", "pitch"}
    params : dict
        The fitted plane parameters (SI).
    mass : LinearMass-like
    poles : numpy.ndarray, complex
        Poles of the fitted plane's transfer function (a free integrator included or not).
    pole_stderr : numpy.ndarray
        Their standard errors (magnitude, same units), same order.
    longest_s : float
        Length of the longest window (s).
    limit : float
        Largest relative standard error of a pole.
    at_bounds : sequence of str
        Mass terms the fit left at their lower bound, described (see :func:`at_bounds`).
    """
    problems = _physical(plane, params, mass)
    if at_bounds:
        problems.append("mass terms driven to the fit's floor of 5 % of the initial model "
                        "(it wanted them smaller, toward zero): " + ", ".join(at_bounds))
    poles = np.asarray(poles, dtype=complex)
    se = np.asarray(pole_stderr, dtype=float)
    live = np.abs(poles) > 1e-9
    rel = np.full(poles.shape, np.nan)
    rel[live] = se[live] / np.abs(poles[live])
    for p, s in zip(poles[live], se[live], strict=True):
        if p.real > 0.0:
            shown = p.real - 2.0 * s > 0.0 and p.real * longest_s >= math.log(2.0)
            if not shown:
                pair = "" if abs(p.imag) < 1e-12 else f" ± {abs(p.imag):.3g}i"
                problems.append(f"unstable pole {p.real:+.3g}{pair} (±{s:.2g}) the data do "
                                "not show")
    worst = float(np.nanmax(rel)) if np.any(live) and np.any(np.isfinite(rel[live])) \
        else float("nan")
    if not math.isfinite(worst) or worst > limit:
        shown = "not at all" if not math.isfinite(worst) else f"only to ±{100 * worst:.0f} %"
        problems.append(f"these data pin the poles {shown} (1σ, the Cramér–Rao bound at this "
                        f"noise; limit ±{100 * limit:g} %)")
    return Verdict(not problems, tuple(problems), worst)


def pole_stderr(roots_re_im_se: dict, n_poles: int) -> np.ndarray:
    """Magnitudes of the standard errors of the first ``n_poles`` roots from the identification's
    ``tf_poles_zeros_stderr`` (real and imaginary parts)."""
    re = np.asarray(roots_re_im_se["real"][:n_poles], dtype=float)
    im = np.asarray(roots_re_im_se["imag"][:n_poles], dtype=float)
    return np.hypot(re, im)



def at_bounds(prob, x: np.ndarray, params: dict) -> tuple[list[str], list[str]]:
    """Free coefficients of ``prob`` at a bound at ``x``: ``(mass terms at their floor, the
    rest)``, each described like ``"Z_ẇ −31.6"``; a control derivative held by its tied
    inertia's bound is given as the inertia."""
    lo, hi = prob.bounds
    inertia, added, added_mass = _MASS_TERMS[prob.plane]
    floor, other = [], []
    for j, name in enumerate(prob.physical):
        low, high = x[j] <= lo[j] + 1e-5, x[j] >= hi[j] - 1e-5
        if is_input(name) or not (low or high):
            continue
        if prob.tie_alpha is not None and name == pm.CONTROL[prob.plane]:
            # the inertia's floor or ceiling, whichever this end of N_δ is
            i_value = params[inertia]
            text = f"{inertia} {i_value:.4g} kg·m² (follows {name})"
            at_floor = i_value <= 0.06 * abs(prob.base[inertia])
            (floor if at_floor else other).append(text)
            continue
        text = f"{_SYM.get(name, name)} {params[name]:.4g}"
        (floor if low and name in (inertia, added, added_mass) else other).append(text)
    return floor, other
