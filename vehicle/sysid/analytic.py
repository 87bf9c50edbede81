"""The analytic linearisation on the same windows: how well §5's build-up tracks the steps.

Issue 6 asks of a fit to steps flown on the nonlinear vehicle that it track them better than the
analytic linearisation *at the steps' speed*. :func:`analytic_set` builds that model with
:func:`vehicle.linear.buildup.analytic_buildup` (T5.3/T5.4, crossflow linearised at
c_v = 0.12 m/s, c_r = 0.06 rad/s, as ``auv model linearize``) at the fit's speed U — the mean
logged forward speed of the windows, *not* the cruise speed before them: a rudder step at full
deflection slows the vehicle from 1.43 to about 0.94 m/s. The thrust T_p of the control
derivatives (the duct turns the propeller's thrust) is the propeller's at the logged thrust
setting and that speed (:func:`vehicle.linear.buildup.propeller_thrust`): a vehicle slowed by a
turn still runs its propeller at the commanded setting, so the trim thrust at U (surge drag
balance) would understate it; without a logged thrust setting the trim thrust is used.

:func:`compare_analytic` simulates that set on the fitted problem's windows with the *same*
input (the fit's deflection zero offset and latency, the measured initial states) and returns
its RMS rate error overall and per window, for the report's ``rms_analytic``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from vehicle.linear import buildup as lb
from vehicle.sysid import model as pm
from vehicle.sysid.problem import FitSettings, Problem

__all__ = ["AnalyticComparison", "analytic_set", "compare_analytic"]


@dataclass(frozen=True)
class AnalyticComparison:
    """The analytic linearisation's figures on the identification windows.

    Attributes
    ----------
    U : float
        Speed of the linearisation, m/s (the fit's).
    thrust_pct : float
        Thrust setting, %.
    thrust_N : float
        T_p in the control derivatives, N.
    thrust_source : str
        ``"propeller at the logged setting"`` or ``"trim (surge drag at U)"``.
    linear_set : vehicle.model.params.LinearSet
        The analytic set.
    params : dict
        Its plane parameters (SI).
    rms : float
        RMS rate error, deg/s.
    rms_windows : numpy.ndarray, shape (W,)
    """

    U: float
    thrust_pct: float
    thrust_N: float
    thrust_source: str
    linear_set: object
    params: dict
    rms: float
    rms_windows: np.ndarray

    def as_dict(self) -> dict:
        """JSON-ready (``overall`` and ``windows`` in deg/s, as ``rms_after``)."""
        return {"overall": self.rms, "windows": [float(v) for v in self.rms_windows],
                "U": self.U, "thrust_pct": self.thrust_pct, "thrust_N": self.thrust_N,
                "thrust_source": self.thrust_source, "method": "analytic build-up (T5.3/T5.4)",
                "params": dict(self.params)}


def analytic_set(vehicle, U: float, thrust_pct: float | None = None):
    """The analytic linear set at speed U (m/s) and thrust setting (%), see the module text.

    Returns
    -------
    (LinearSet, float, float, str)
        The set, the thrust setting (%), T_p (N) and where T_p came from.
    """
    if thrust_pct is None:
        T, pct = lb.trim_thrust(vehicle, U)
        source = "trim (surge drag at U)"
    else:
        pct = float(thrust_pct)
        T = lb.propeller_thrust(vehicle, pct, U)
        source = "propeller at the logged setting"
    b = lb.analytic_buildup(lb.inputs_from_vehicle(vehicle), U, T)
    return lb.linear_set_from_buildup(b, vehicle, pct), pct, float(T), source


def compare_analytic(problem: Problem, vehicle, offset: float, delay: float = 0.0,
                     thrust_pct: float | None = None,
                     U: float | None = None, force: float = 0.0) -> AnalyticComparison:
    """RMS rate error of the analytic linearisation on ``problem``'s windows.

    Parameters
    ----------
    problem : Problem
        The identification's problem (data, plane, speed, mass).
    vehicle : vehicle.model.params.Vehicle
    offset : float
        Deflection zero offset to drive it with, rad (the fit's).
    delay : float
        Input latency, s (the fit's).
    thrust_pct : float, optional
        Logged thrust setting (%); None: trim thrust.
    U : float, optional
        Speed of the linearisation (default: the problem's).
    force : float
        Constant heave force Z0, N (the fit's; pitch only).

    Returns
    -------
    AnalyticComparison
    """
    U = problem.U if U is None else float(U)
    lin, pct, T, source = analytic_set(vehicle, U, thrust_pct)
    plane = problem.plane
    params = {k: float(getattr(getattr(lin, plane), k)) for k in pm.PLANE_PARAMS[plane]}
    data = problem.data
    p = Problem(plane, dataclasses.replace(data), params, (), U, problem.mass,
                FitSettings(offset=offset, delay=delay, force=force))
    rms, rmsw = p.rms(np.zeros(0))
    return AnalyticComparison(U=U, thrust_pct=pct, thrust_N=T, thrust_source=source,
                              linear_set=lin, params=params, rms=rms, rms_windows=rmsw)
