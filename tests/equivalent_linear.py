"""The §5 build-up at a step's own amplitude, about the nonlinear model's own straight-run trim.

The build-up (:mod:`vehicle.linear.buildup`) linearises the quadratic crossflow drag
``Y_v|v| v|v|`` at fixed characteristic speeds (c_v = 0.12 m/s, c_r = 0.06 rad/s, T5.3), and
about straight and level flight. The nonlinear model is neither: the drag has no slope at
v = 0, so its equivalent linear damping grows with the response, and the 2.2 kg of net
buoyancy trims the open-loop vehicle at an angle of attack (w ≈ 0.05 m/s, θ ≈ 5° nose down at
1.5 m/s), where ``Z_w|w| w|w|`` does have a slope. Comparing the two models for a step is only
fair with the crossflow linearised as the step sees it:

- :func:`straight_trim`: the nonlinear model's steady straight run at exactly U with the duct
  centred: thrust, w, θ (a three-equation root solve: u̇ = ẇ = q̇ = 0).
- :func:`crossflow_gain`: the least-squares slope of x|x| over the excursions x0 + Δx(t) of a
  response about an operating point x0 (statistical linearisation): ``c`` with
  ``(x0+Δx)|x0+Δx| − x0|x0| ≈ c Δx``, so that ``Y_v|v| c`` is the crossflow part of Y_v. For
  x0 = 0 and a response rising steadily to A it is ≈ ¾ A.
- :func:`equivalent_buildup`: the build-up whose c_v, c_r are the crossflow gains of its own
  response to the step (a fixed point, found by iteration from T5.3's values), about the trim's
  w (pitch) or v = 0 (yaw).

For ±2° steps at 1.0–2.0 m/s the nonlinear rates then agree with the linear model within
1–3 % RMS (tests/test_linear_equivalent.py); with T5.3's fixed c_v, c_r they are 3–12 % apart
(the worst at 1.0 m/s, where a 2° turn's 0.037 rad/s is below c_r), without any crossflow part
(the tangent at zero, :mod:`vehicle.linear.numeric`) 6–20 %.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vehicle.linear import buildup as lb
from vehicle.linear.lti import zoh
from vehicle.linear.plane import pitch_state_space, yaw_state_space

__all__ = ["Trim", "straight_trim", "crossflow_gain", "linear_step_response",
           "equivalent_buildup", "EquivalentBuildup", "linear_mass_of"]

#: Plane model and the index of its velocity (v, w) in the model state.
_PLANES = {"yaw": (yaw_state_space, 7), "pitch": (pitch_state_space, 8)}


@dataclass(frozen=True)
class Trim:
    """A steady straight run of the nonlinear model (duct centred).

    Attributes
    ----------
    thrust : float
        Thrust fraction of n_max.
    state : numpy.ndarray, shape (12,)
        Model state (u = U, w and θ at their trim values, everything else 0 but depth).
    """

    thrust: float
    state: np.ndarray

    @property
    def thrust_pct(self) -> float:
        """Thrust, % of n_max."""
        return 100.0 * self.thrust


def straight_trim(veh, U: float, model=None, depth: float = 50.0) -> Trim:
    """The nonlinear model's steady straight run at speed U with the duct centred.

    Parameters
    ----------
    veh : vehicle.model.params.Vehicle
    U : float
        Forward speed, m/s (> 0).
    model : vehicle.model.dynamics.Model, optional
        Prebuilt model of ``veh``.
    depth : float
        Depth of the returned state, m (no force depends on it).

    Returns
    -------
    Trim
    """
    from scipy.optimize import fsolve  # here: scipy.optimize costs ~0.7 s to import

    from vehicle.model.dynamics import build_model, derivative

    if not U > 0.0:
        raise ValueError(f"speed U must be positive, got {U}")
    model = build_model(veh) if model is None else model

    def state(x):
        s = np.zeros(12)
        s[2], s[4], s[6], s[8] = -depth, x[1], U, x[0]
        return s

    def residual(x):
        d = derivative(state(x), (x[2], 0.0, 0.0), model)
        return [d[6], d[8], d[10]]

    guess = [0.0, 0.0, lb.trim_thrust(veh, U)[1] / 100.0]
    x, info, ok, msg = fsolve(residual, guess, full_output=True, xtol=1e-12)
    if ok != 1 or not 0.0 < x[2] <= 1.0:
        raise ValueError(f"no straight trim at {U} m/s within full thrust ({msg})")
    return Trim(thrust=float(x[2]), state=state(x))


def crossflow_gain(x0: float, dx) -> float:
    """Least-squares slope c of x|x| over the excursions ``x0 + dx`` (same units as x).

    Parameters
    ----------
    x0 : float
        Operating point (m/s or rad/s).
    dx : array_like
        Excursions of a response about it.
    """
    dx = np.asarray(dx, dtype=float)
    den = float(np.dot(dx, dx))
    if den == 0.0:
        return 2.0 * abs(x0)  # the tangent slope
    x = x0 + dx
    return float(np.dot(x * np.abs(x) - x0 * abs(x0), dx) / den)


def linear_step_response(ss, deflection: float, n_steps: int, h: float) -> np.ndarray:
    """States (n_steps + 1, 3) of a plane model after a deflection step (rad) held from t = 0."""
    Ad, Bd = zoh(ss.A, ss.B.reshape(-1, 1), h)
    x = np.zeros(len(ss.states))
    out = [x]
    for _ in range(n_steps):
        x = Ad @ x + Bd[:, 0] * deflection
        out.append(x)
    return np.array(out)


def linear_mass_of(veh):
    """The :class:`vehicle.model.params.LinearMass` of a vehicle's own mass and added masses."""
    from vehicle.model.params import LinearMass

    c = veh.coefficients
    return LinearMass(m=veh.mass.m, xcm=veh.mass.x_cm, Yrdot=c.Yrdot, Nvdot=c.Nvdot,
                      Zqdot=c.Zqdot, Mwdot=c.Mwdot, g=veh.water.g)


def twin_pitch_at_trim(U: float = 1.4):
    """The field twin's pitch plane, linearised by the build-up (T5.3/T5.4) at ``U`` (m/s,
    trim thrust), and its absolute open-loop straight trim.

    Returns
    -------
    x : numpy.ndarray, shape (3,)
        The trim's (w m/s, q rad/s, θ rad).
    params : dict
        The pitch-plane coefficients (:data:`vehicle.sysid.model.PLANE_PARAMS`).
    mass : vehicle.model.params.LinearMass
    """
    from vehicle.model.dynamics import build_model
    from vehicle.model.files import load_vehicle
    from vehicle.sysid import model as pm

    twin = load_vehicle("caribou_field")
    trim = straight_trim(twin, U, build_model(twin))
    T, pct = lb.trim_thrust(twin, U)
    lin = lb.linear_set_from_buildup(
        lb.analytic_buildup(lb.inputs_from_vehicle(twin), U, T), twin, pct)
    params = {k: getattr(lin.pitch, k) for k in pm.PLANE_PARAMS["pitch"]}
    return np.array([trim.state[8], 0.0, trim.state[4]]), params, linear_mass_of(twin)


@dataclass(frozen=True)
class EquivalentBuildup:
    """The build-up at a step's amplitude and its response.

    Attributes
    ----------
    buildup : vehicle.linear.buildup.Buildup
        With ``c_v``, ``c_r`` the crossflow gains of ``response``.
    linear_set : vehicle.model.params.LinearSet
    response : numpy.ndarray, shape (n + 1, 3)
        Plane states (v, r, ψ or w, q, θ) after the step, every ``h`` s.
    iterations : int
        Fixed-point iterations used.
    """

    buildup: object
    linear_set: object
    response: np.ndarray
    iterations: int


def equivalent_buildup(veh, trim: Trim, plane: str, deflection: float, duration: float = 10.0,
                       h: float = 0.01, tol: float = 1e-4,
                       max_iter: int = 30) -> EquivalentBuildup:
    """The §5 build-up with its crossflow linearised at its own response to a step.

    Parameters
    ----------
    veh : vehicle.model.params.Vehicle
    trim : Trim
        Operating point (:func:`straight_trim`): its speed, thrust and (pitch) w.
    plane : str
        ``"yaw"`` (rudder step) or ``"pitch"`` (elevator step).
    deflection : float
        Step, rad.
    duration, h : float
        Length of the response and its step, s.
    tol : float
        Convergence of c_v (m/s) and c_r (rad/s).
    max_iter : int

    Returns
    -------
    EquivalentBuildup
    """
    if plane not in _PLANES:
        raise ValueError(f"plane must be 'yaw' or 'pitch', got {plane!r}")
    ss_of, i_vel = _PLANES[plane]
    U = float(trim.state[6])
    thrust_N = lb.propeller_thrust(veh, trim.thrust_pct, U)
    x0 = float(trim.state[i_vel])  # v (yaw) or w (pitch) at trim
    mass = linear_mass_of(veh)
    inputs = lb.inputs_from_vehicle(veh)
    n = round(duration / h)
    c_v, c_r, iterations, done = lb.C_V, lb.C_R, 0, False
    while not done:
        iterations += 1
        if iterations > max_iter:
            raise ValueError(f"crossflow gains did not converge in {max_iter} iterations")
        b = lb.analytic_buildup(inputs, U, thrust_N, c_v=c_v, c_r=c_r)
        lin = lb.linear_set_from_buildup(b, veh, trim.thrust_pct)
        resp = linear_step_response(ss_of(lin, mass), deflection, n, h)
        new_v, new_r = crossflow_gain(x0, resp[:, 0]), crossflow_gain(0.0, resp[:, 1])
        done = abs(new_v - c_v) < tol and abs(new_r - c_r) < tol
        c_v, c_r = new_v, new_r
    b = lb.analytic_buildup(inputs, U, thrust_N, c_v=c_v, c_r=c_r)
    lin = lb.linear_set_from_buildup(b, veh, trim.thrust_pct)
    return EquivalentBuildup(b, lin, linear_step_response(ss_of(lin, mass), deflection, n, h),
                             iterations)
