"""Initial angular acceleration per deflection (T9.1, T9.2) and the inertia it implies (§9.3).

At the instant a step starts, the sway/heave velocity and the angular rate are still zero, so
the moment equation reduces to ``(I − N_ṙ) ṙ = N_δr δr``: the initial angular acceleration per
unit deflection ``α = (ṙ/δr)₀`` gives ``I − N_ṙ = N_δr / α`` (pitch likewise with q, δe,
``I_yy − M_q̇``, ``M_δe``). The thesis measured −0.51 (yaw) and −0.46 (pitch) deg/s² per deg.

α is the high-frequency gain of the rate transfer function of a per-window fit with the actuator
model (:data:`ALPHA_FREE` free), not a slope of the recorded rate (which reads it 15–25 % low);
the fit over all windows at once gives the value the identification uses. Why, and what the
relation does not resolve: docs/sysid.md ("Reading the initial angular acceleration").
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from vehicle.sysid import model as pm
from vehicle.sysid.data import WindowData, stack
from vehicle.sysid.fit import fit
from vehicle.sysid.problem import FitSettings, Problem
from vehicle.sysid.trust import covariance

__all__ = ["WindowAccel", "AccelSummary", "initial_acceleration", "model_alpha", "ALPHA_FREE"]


@dataclass(frozen=True)
class WindowAccel:
    """α of one window.

    Attributes
    ----------
    label : str
        The window's label.
    step_deg : float
        Change of the modelled duct angle over the step (to its end, not into the recovery),
        deg (model sign = bus sign).
    alpha : float
        Initial angular acceleration per deflection, rad/s² per rad (= deg/s² per deg), model
        signs (negative: N_δr < 0, M_δe < 0).
    alpha_stderr : float
        Its standard error (same units); inf when the window cannot tell.
    accel_dps2 : float
        ``alpha × step_deg``: the initial angular acceleration of that step, deg/s² (model sign).
    """

    label: str
    step_deg: float
    alpha: float
    alpha_stderr: float
    accel_dps2: float


@dataclass(frozen=True)
class AccelSummary:
    """Per-window values and their averages.

    Attributes
    ----------
    windows : tuple of WindowAccel
    alpha : float
        From all windows at once (rad/s² per rad): what the fit uses.
    alpha_stderr : float
    alpha_weighted : float
        Inverse-variance weighted mean of the per-window values.
    alpha_weighted_stderr : float
    alpha_mean : float
        Plain mean of the per-window values.
    """

    windows: tuple
    alpha: float
    alpha_stderr: float
    alpha_weighted: float
    alpha_weighted_stderr: float
    alpha_mean: float

    def implied_inertia(self, plane: str, params: dict) -> float:
        """``I = I_added + N_δ/α`` (kg·m², the thesis's form) with ``params``' N_δ / M_δe."""
        return float(pm.implied_inertia(params[pm.CONTROL[plane]], self.alpha,
                                        params[pm.ADDED_INERTIA[plane]]))

    def as_dict(self) -> dict:
        """JSON-ready: per window and averaged, deg/s² per deg."""
        return {
            "alpha": self.alpha, "alpha_stderr": self.alpha_stderr,
            "alpha_weighted": self.alpha_weighted,
            "alpha_weighted_stderr": self.alpha_weighted_stderr, "alpha_mean": self.alpha_mean,
            "units": "deg/s^2 per deg (model signs)",
            "windows": [{"window": w.label, "step_deg": w.step_deg, "alpha": w.alpha,
                         "alpha_stderr": w.alpha_stderr, "initial_accel_dps2": w.accel_dps2}
                        for w in self.windows],
        }


def model_alpha(plane: str, params: dict, U: float, mass) -> float:
    """``(M⁻¹ b)`` of the rate row (rad/s² per rad): the model's initial acceleration."""
    M, _, b = pm.plane_matrices(plane, {k: np.atleast_1d(v) for k, v in params.items()}, U, mass)
    return float(np.linalg.solve(M[0], b[0])[pm.RATE_INDEX])


#: Coefficients freed in the fits that measure α: every force and moment derivative, the mass
#: terms held. (A smaller set with as many members as the rate transfer function has
#: coefficients is locally identifiable but cannot, in general, reach every transfer function:
#: the sway/heave velocity scale and the velocity–rate mixing that leave the rate response
#: unchanged tie the held entries together.) The directions the rate cannot see are held by a
#: weak prior; α itself is always determined.
ALPHA_FREE = {"yaw": ("Yv", "Nv", "Yr", "Nr", "Ydr", "Ndr"),
              "pitch": ("Zw", "Mw", "Zq", "Mq", "Zde", "Mde", "zcm")}
#: Prior of the α fits, in units of the rate noise: just enough to hold the directions the rate
#: cannot see (α does not depend on them); at 0.3 × noise, as the main fit, it biased α by
#: 0.7 % on a stiff plane and the tied fit's fast pole by 2 %.
_ALPHA_PRIOR = 0.01
#: Evaluations of an α fit: with so weak a prior the fit wanders along the directions the rate
#: cannot see long after α has settled (to 1e-4 by 30 evaluations on the missions' records).
ALPHA_MAX_NFEV = 60


def _alpha_fit(plane: str, data: list[WindowData], base: dict, U: float, mass,
               settings: FitSettings, inputs: tuple = ()) -> tuple[float, float]:
    st = stack(data, data[0].t[1] - data[0].t[0])
    fitted = dataclasses.replace(
        settings, use_velocity=settings.use_velocity and st.velocity is not None,
        prior_weight=_ALPHA_PRIOR * settings.rate_sigma)
    prob = Problem(plane, st, base, ALPHA_FREE[plane] + tuple(inputs), U, mass, fitted)
    res = fit(prob, "lsq", max_iter=ALPHA_MAX_NFEV)
    alpha = model_alpha(plane, res.params, U, mass)
    cov, _ = covariance(prob, res.x)
    grad = np.empty(len(prob.free))
    for j in range(len(prob.free)):
        x = res.x.copy()
        x[j] += 1e-6
        grad[j] = (model_alpha(plane, prob.params(x)[0], U, mass) - alpha) / 1e-6
    var = float(grad @ cov @ grad)
    return alpha, math.sqrt(var) if var > 0 else math.inf


def initial_acceleration(plane: str, data: list[WindowData], base: dict, U: float, mass,
                         settings: FitSettings | None = None, inputs: tuple = ()
                         ) -> AccelSummary:
    """α per window (T9.1/T9.2), averaged, and from all windows at once.

    Parameters
    ----------
    plane : {"yaw", "pitch"}
    data : list of WindowData
    base : dict
        Starting plane parameters (the initial model), SI.
    U : float
        Speed, m/s.
    mass : LinearMass-like
    settings : FitSettings, optional
        The identification's (default ``FitSettings()``); its prior is replaced by the α fits'
        own (:data:`_ALPHA_PRIOR` × its rate noise), its velocity used where the windows
        have it.
    inputs : tuple of str
        Input parameters (:data:`~vehicle.sysid.problem.OFFSET`,
        :data:`~vehicle.sysid.problem.DELAY`) fitted along, in the all-windows fit only: one
        window cannot tell them from the rest.

    Returns
    -------
    AccelSummary
    """
    settings = FitSettings() if settings is None else settings
    out = []
    for d in data:
        alpha, se = _alpha_fit(plane, [d], base, U, mass, settings)
        # the step's own change, not the recovery's: up to the step's end t1
        k = int(np.searchsorted(d.t, d.window.t1 - d.window.t0 + 1e-9)) - 1
        step = math.degrees(float(d.deflection[max(k, 0)] - d.deflection[0]))
        out.append(WindowAccel(d.window.label, step, alpha, se, alpha * step))
    alphas = np.array([w.alpha for w in out])
    se = np.array([w.alpha_stderr for w in out])
    good = np.isfinite(se) & (se > 0)
    if good.any():
        wts = 1.0 / se[good] ** 2
        avg = float(np.sum(wts * alphas[good]) / wts.sum())
        avg_se = float(1.0 / math.sqrt(wts.sum()))
    else:
        avg, avg_se = float(alphas.mean()), math.inf
    joint, joint_se = _alpha_fit(plane, data, base, U, mass, settings, inputs)
    return AccelSummary(tuple(out), joint, joint_se, avg, avg_se, float(alphas.mean()))
