"""The fit: the 3-DOF linear plane model driven by the logged deflections, all windows at once.

Unknowns are *relative* changes ``x_i = p_i / p0_i − 1`` of the free parameters (so every
column of the Jacobian is "per 100 % change", and the bounds −0.95 ≤ x ≤ 9 keep each parameter
on its side of zero), for the deflection zero offset an absolute change in degrees, and for the
input latency ``delay`` an absolute change in units of 10 ms. The
model of each window is simulated from its measured initial state with the input
``δ = duct angle (actuator model of the command) + offset`` (:mod:`vehicle.sysid.data`,
:mod:`vehicle.sysid.model`); the residuals are simulated − measured rate in bus deg/s over all
samples of all windows, so the cost ``√(mean residual²)`` is the RMS rate error of §9.3.

The residuals (:class:`vehicle.sysid.problem.Problem`, settings
:class:`vehicle.sysid.problem.FitSettings`) also hold the DVL body velocity, priors on the free
coefficients, the windows' initial states as nuisance unknowns and the input latency τ
(|τ| ≤ 50 ms); with ``tie_alpha`` the inertia follows N_δ / α (§9.3). Why each is there:
docs/sysid.md ("What the fit's residuals hold").

Methods: ``"lsq"`` (default, :func:`scipy.optimize.least_squares` with a batched
forward-difference Jacobian) or ``"nelder-mead"`` (the thesis's simplex on the same cost).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares, minimize

from vehicle.sysid.problem import Problem

__all__ = ["FitResult", "fit", "METHODS"]

#: Optimisers of :func:`fit`.
METHODS = ("lsq", "nelder-mead")


@dataclass
class FitResult:
    """Outcome of :func:`fit`.

    Attributes
    ----------
    x : numpy.ndarray
        Fitted unknowns.
    params : dict
        All plane parameters after the fit (SI).
    offset : float
        Deflection zero offset after the fit (rad).
    delay : float
        Input latency after the fit (s).
    force : float
        Constant heave force Z0 after the fit (N; 0 for yaw or when not fitted).
    rms_before, rms_after : float
        RMS rate error (deg/s) of the initial and the fitted model.
    rms_windows_before, rms_windows_after : numpy.ndarray, shape (W,)
    method : str
    nfev, iterations : int
    message : str
    seconds : float
        Wall time of the optimisation.
    x0 : numpy.ndarray, shape (W, n)
        Initial states of the windows after the fit (measured ones unless fitted).
    """

    x: np.ndarray
    params: dict
    offset: float
    rms_before: float
    rms_after: float
    rms_windows_before: np.ndarray
    rms_windows_after: np.ndarray
    method: str
    nfev: int
    iterations: int
    message: str
    seconds: float
    x0: np.ndarray | None = None
    history: list = field(default_factory=list)
    delay: float = 0.0
    force: float = 0.0


def fit(problem: Problem, method: str = "lsq", max_iter: int | None = None,
        progress: Callable[[int, int, float], None] | None = None,
        x0: np.ndarray | None = None) -> FitResult:
    """Fit the free parameters of ``problem``.

    Parameters
    ----------
    problem : Problem
    method : {"lsq", "nelder-mead"}
    max_iter : int, optional
        Iteration limit (default 200 for lsq — function evaluations — and 3000 for the simplex).
    progress : callable, optional
        ``progress(iteration, nfev, rms_deg_s)`` after each iteration.
    x0 : numpy.ndarray, optional
        Start (default: the initial model, zeros).

    Returns
    -------
    FitResult
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    n = len(problem.free)
    start = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
    rms0, rmsw0 = problem.rms(np.zeros(n))
    history: list[tuple[int, int, float]] = []
    counter = {"nfev": 0, "it": 0}

    def report(x):
        counter["it"] += 1
        r = problem.rms(x)[0]
        history.append((counter["it"], counter["nfev"], r))
        if progress is not None:
            progress(counter["it"], counter["nfev"], r)

    t_start = time.perf_counter()
    if n == 0:
        x, msg = start, "nothing to fit"
    elif method == "lsq":
        def fun(x):
            counter["nfev"] += 1
            return problem.vector(x)

        def jac(x):
            report(x)
            return problem.jacobian(x)

        lo, hi = problem.bounds
        res = least_squares(fun, np.clip(start, lo + 1e-9, hi - 1e-9), jac=jac,
                            bounds=(lo, hi), method="trf", x_scale=1.0,
                            ftol=1e-9, xtol=1e-9, gtol=1e-10,
                            max_nfev=200 if max_iter is None else max_iter)
        x, msg = res.x, res.message
    else:
        def cost(x):
            counter["nfev"] += 1
            return problem.cost(x)

        lo, hi = problem.bounds
        res = minimize(cost, np.clip(start, lo, hi), method="Nelder-Mead",
                       bounds=list(zip(lo, hi, strict=True)), callback=report,
                       options={"maxiter": 3000 if max_iter is None else max_iter,
                                "maxfev": 20 * (3000 if max_iter is None else max_iter),
                                "xatol": 1e-7, "fatol": 1e-12, "adaptive": True})
        x, msg = res.x, str(res.message)
    seconds = time.perf_counter() - t_start
    params, offset = problem.params(x)
    rms1, rmsw1 = problem.rms(x)
    return FitResult(x=np.asarray(x), params=params, offset=offset, rms_before=rms0,
                     rms_after=rms1, rms_windows_before=rmsw0, rms_windows_after=rmsw1,
                     method=method, nfev=counter["nfev"], iterations=counter["it"],
                     message=msg, seconds=seconds, x0=problem.initial_states(x)[0],
                     history=history, delay=problem.delay(x), force=problem.force(x))
