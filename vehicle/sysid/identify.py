"""The whole identification of one plane: windows → initial acceleration → fit → trust.

:func:`identify` strings the modules together the way §9.3 does it:

1. step windows of every log (:mod:`~vehicle.sysid.windows`), screened;
2. the speed of the fit: the mean forward speed of the accepted windows (§9.3 held U at the
   measured 1.3 m/s), and the initial set carried there with the T9.3 speed law
   (:mod:`~vehicle.sysid.speeds`) unless told not to;
3. the initial angular acceleration per deflection (:mod:`~vehicle.sysid.accel`);
4. the fit over all accepted windows (:mod:`~vehicle.sysid.fit`), the inertia following
   ``I − I_added = N_δ/α`` unless it is freed or fixed;
5. standard errors, undeterminable directions, ±10 % sensitivity (:mod:`~vehicle.sysid.trust`);
6. the fitted set, and the same carried to other speeds.

The result holds everything the report needs; nothing is printed here except through the
``progress`` callback.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from vehicle.linear.plane import plane_summary
from vehicle.sysid import model as pm
from vehicle.sysid import speeds as sp
from vehicle.sysid.accel import AccelSummary, initial_acceleration
from vehicle.sysid.analytic import AnalyticComparison, compare_analytic
from vehicle.sysid.data import (
    PRE_S,
    WindowData,
    actual_departure,
    common_period,
    mean_thrust,
    noise_level,
    noise_levels,
    prepare_window,
    stack,
    velocity_weight,
)
from vehicle.sysid.fit import DELAY, OFFSET, FitResult, Problem, fit
from vehicle.sysid.options import Options, SysidError, free_list, pitch_from_yaw
from vehicle.sysid.signals import Signal
from vehicle.sysid.trust import Trust, assess, sensitivity, tf_stderr
from vehicle.sysid.windows import find_windows, screen_windows
from vehicle.sysid.windows import warnings as window_warnings

__all__ = ["Options", "Identification", "identify", "free_list", "SysidError",
           "pitch_from_yaw"]


@dataclass
class Identification:
    """Everything :func:`identify` found (see :mod:`vehicle.sysid.report`)."""

    options: Options
    windows: list
    warnings: list
    data: list
    U: float
    initial_set: object
    initial_carried: bool
    initial_source_U: float
    base: dict
    offset0: float
    free: tuple
    tied: bool
    accel: AccelSummary | None
    problem: Problem
    result: FitResult
    trust: Trust
    sensitivity: list
    fitted_set: object
    speed_sets: dict
    rms_before: float
    rms_windows_before: np.ndarray
    velocity_rms_before: float | None
    velocity_rms_after: float | None
    summary_initial: object
    summary_fitted: object
    tf_poles_zeros_stderr: dict
    velocity_weight: float
    rate_noise: float
    analytic: AnalyticComparison | None = None

def _plane_dict(lin, plane: str) -> dict:
    p = getattr(lin, plane)
    return {k: float(getattr(p, k)) for k in pm.PLANE_PARAMS[plane]}


def _with_plane(lin, plane: str, params: dict, U: float, thrust_pct: float | None = None):
    sub = dataclasses.replace(getattr(lin, plane), **params)
    kw = {plane: sub, "U": float(U)}
    if thrust_pct is not None:
        kw["thrust_pct"] = float(thrust_pct)
    return dataclasses.replace(lin, **kw)


def _poles_zeros(plane: str, lin, params: dict, mass) -> np.ndarray:
    tf = plane_summary(_with_plane(lin, plane, params, lin.U), mass, plane).tf
    roots = np.r_[tf.poles(), tf.zeros()]
    return np.r_[roots.real, roots.imag]


def _angle_noise(good) -> float:
    """Noise of NAV_PITCH (rad) over the accepted windows ``[(window, signals)]``; 0.1° when
    the logs do not tell."""
    levels = []
    for w, s in good:
        sig = s.get("NAV_PITCH")
        if sig is None:
            continue
        sel = (sig.times >= w.t0) & (sig.times <= w.end)
        if sel.sum() > 10:
            levels.append(noise_level(sig.values[sel].astype(float)))
    level = float(np.nanmedian(levels)) if levels else float("nan")
    return math.radians(level if math.isfinite(level) and level > 0 else 0.1)


def identify(logs: list[tuple[str, dict[str, Signal]]], vehicle, initial_set,
             options: Options | None = None, progress=None) -> Identification:
    """Identify one plane from recorded step missions.

    Parameters
    ----------
    logs : list of (label, signals)
        Each log's variables as :class:`vehicle.sysid.signals.Signal`.
    vehicle : vehicle.model.params.Vehicle
        Mass, actuator and nominal model.
    initial_set : vehicle.model.params.LinearSet
        Starting parameters (e.g. T9.3 set A).
    options : Options, optional
        Default: ``Options()``.
    progress : callable, optional
        ``progress(stage: str, info: dict)``: stages ``"windows"``, ``"accel"``, ``"fit"``
        (once per iteration with ``iteration``, ``nfev``, ``rms``), ``"done"``.

    Returns
    -------
    Identification

    Raises
    ------
    SysidError
        No usable window, bad option combination.
    """
    o = Options() if options is None else options
    plane = o.plane
    if plane not in pm.PLANE_PARAMS:
        raise SysidError(f"unknown plane {plane!r}; expected yaw or pitch")
    say = progress or (lambda stage, info: None)
    windows, owners = [], []
    for label, signals in logs:
        ws = screen_windows(signals, find_windows(signals, plane, o.window_s, label,
                                                 o.after_s), o.window_s,
                            o.limits)
        windows.extend(ws)
        owners.extend([signals] * len(ws))
    say("windows", {"windows": windows})
    good = [(w, s) for w, s in zip(windows, owners, strict=True) if w.accepted]
    if not good:
        found = "no step windows were found" if not windows else \
            "every window was rejected: " + "; ".join(f"{w.label}: {w.rejected}"
                                                      for w in windows)
        raise SysidError(f"nothing to identify the {plane} plane from ({found})")
    h = common_period([s for _, s in good], [w for w, _ in good])
    data: list[WindowData] = []
    warnings: list[str] = []
    for w, s in good:
        try:
            d = prepare_window(s, w, vehicle.actuator, h, input=o.input)
        except (KeyError, ValueError) as exc:
            raise SysidError(f"{w.label}: cannot prepare the window ({exc})") from None
        data.append(d)
        notes = window_warnings(s, w, o.limits)
        if o.input == "model":
            notes.append(actual_departure(s, d, plane))
        warnings.extend(f"{w.label}: {n}" for n in notes if n)
    st = stack(data, h)
    if o.use_velocity and st.velocity is None:
        raise SysidError(f"--use-velocity: {('NAV_V' if plane == 'yaw' else 'NAV_W')} is "
                         "missing from a window")
    speeds_seen = [d.speed for d in data if math.isfinite(d.speed)]
    if o.fit_speed is not None:
        U = float(o.fit_speed)
    elif speeds_seen:
        U = round(float(np.mean(speeds_seen)), 2)
    else:
        U = float(initial_set.U)
    if o.pitch_from_yaw:
        if plane != "pitch":
            raise SysidError("--pitch-from-yaw seeds a pitch fit; use it with --plane pitch")
        initial_set = pitch_from_yaw(initial_set)
    carried = o.carry_initial and abs(U - initial_set.U) > 0.005
    init = sp.carry(initial_set, vehicle, U, o.speed_law, initial_set.thrust_pct) if carried \
        else dataclasses.replace(initial_set, U=U)
    mass = vehicle.linear_mass
    free, tied = free_list(plane, o.free, tuple(o.fix), o.estimate_offset, o.estimate_delay)
    base = _plane_dict(init, plane)
    offset_fix = None
    for name, value in o.fix.items():
        if value is None:
            continue
        if name == OFFSET:
            offset_fix = math.radians(value)
        elif name != DELAY:
            base[name] = float(value)
    if offset_fix is not None:
        offset0 = offset_fix
    elif o.offset_deg is not None:
        offset0 = math.radians(o.offset_deg)
    else:
        offset0 = math.radians(vehicle.actuator.rudder_zero_offset_deg) if plane == "yaw" \
            else 0.0
    delay0 = float(o.delay_s)
    if DELAY in o.fix and o.fix[DELAY] is not None:
        delay0 = float(o.fix[DELAY])
    if abs(delay0) > 0.05:
        raise SysidError(f"a latency of {delay0:g} s is outside ±0.05 s (the input shift is "
                         "modelled to second order)")
    vweight = o.velocity_weight if o.velocity_weight is not None else velocity_weight(data)
    rate_sigma, vel_sigma = noise_levels(data)
    if not (math.isfinite(rate_sigma) and rate_sigma > 0):
        rate_sigma = 0.1
    # the initial velocity is a line fitted to PRE_S seconds before the step: its standard
    # error at the end of the line is about 2σ/√n
    x0_sigma = None
    line = 2.0 / math.sqrt(PRE_S / h + 1.0)
    if vel_sigma is not None and vel_sigma > 0:
        x0_sigma = line * vel_sigma
    free_x0 = o.fit_initial_velocity
    if o.fit_initial_state:
        free_x0 = "all"
        x0_sigma = [x0_sigma, None] + ([line * _angle_noise(good)] if plane == "pitch" else [])
    accel = None
    alpha = None
    if tied:
        say("accel", {})
        accel = initial_acceleration(plane, data, base, U, mass, offset=offset0,
                                     use_velocity=o.use_velocity,
                                     estimate_offset=OFFSET in free, velocity_weight=vweight,
                                     free_x0=free_x0, x0_sigma=x0_sigma,
                                     rate_sigma=rate_sigma, delay=delay0,
                                     estimate_delay=DELAY in free)
        alpha = accel.alpha
    prob = Problem(plane, st, base, free, U, mass, offset=offset0, tie_alpha=alpha,
                   use_velocity=o.use_velocity, velocity_weight=vweight,
                   prior_weight=o.prior_weight * rate_sigma, free_x0=free_x0,
                   x0_sigma=x0_sigma, rate_sigma=rate_sigma, delay=delay0)
    res = fit(prob, o.method, o.max_iter,
              progress=lambda it, nfev, rms: say("fit", {"iteration": it, "nfev": nfev,
                                                          "rms": rms}))
    # The initial model as it stands (its own inertia, no tie) for the "before" figures.
    init_params = _plane_dict(init, plane)
    before = Problem(plane, st, init_params, (), U, mass, offset=offset0,
                     use_velocity=o.use_velocity, velocity_weight=vweight, delay=delay0)
    rms0, rmsw0 = before.rms(np.zeros(0))
    trust = assess(prob, res.x)
    sens = sensitivity(prob, res.params, res.offset, x0=res.x0, delay=res.delay)
    thrust = mean_thrust(good, init.thrust_pct)
    fitted = _with_plane(init, plane, res.params, U, thrust)
    speed_sets = {float(v): sp.carry(fitted, vehicle, float(v), o.speed_law) for v in o.speeds}
    pz = lambda params: _poles_zeros(plane, fitted, params, mass)  # noqa: E731
    pz_se = tf_stderr(prob, res.x, trust, pz,
                      alpha_stderr=accel.alpha_stderr if accel is not None else None)
    n_roots = pz_se.size // 2
    roots = pz(res.params)
    roots = roots[:n_roots] + 1j * roots[n_roots:]
    live = np.abs(roots) > 1e-9
    rel_se = np.hypot(pz_se[:n_roots], pz_se[n_roots:])[live] / np.abs(roots[live])
    if rel_se.size and float(np.max(rel_se)) > 0.05:
        more = ("; the closed-loop recovery after each step (--after-s 20 or more) carries "
                "most of what the logs hold on the poles" if o.after_s <= 0 else
                "; longer recoveries or more steps would pin them better")
        warnings.append(f"these data pin the poles and zeros only to ±"
                        f"{100 * float(np.max(rel_se)):.0f} % (1σ, from the sensitivity of the "
                        f"fit: the Cramér–Rao bound at this noise){more}")
    summary_init = plane_summary(init, mass, plane)
    summary_fit = plane_summary(fitted, mass, plane)
    if res.rms_after > 2.0 * rate_sigma:
        per = ", ".join(f"{v:.2f}" for v in res.rms_windows_after)
        warnings.append(
            f"the fitted model leaves an RMS rate error of {res.rms_after:.2f} deg/s against a "
            f"rate noise of {rate_sigma:.2f} deg/s (per window {per}): one linear model does "
            "not describe these windows — the response is not linear over these steps (speed "
            "loss, quadratic damping) or the windows differ; try shorter windows (--window-s 5) "
            "or fit small and large steps apart")
    try:
        analytic = compare_analytic(prob, vehicle, res.offset, res.delay, U=U,
                                    thrust_pct=mean_thrust(good, None))
    except (AttributeError, KeyError, ValueError):
        analytic = None  # a vehicle file without the nonlinear coefficients
    say("done", {"rms": res.rms_after})
    return Identification(
        options=o, windows=windows, warnings=warnings, data=data, U=U,
        initial_set=init, initial_carried=carried, initial_source_U=float(initial_set.U),
        base=base, offset0=offset0, free=free,
        tied=tied, accel=accel, problem=prob, result=res, trust=trust, sensitivity=sens,
        fitted_set=fitted, speed_sets=speed_sets, rms_before=rms0, rms_windows_before=rmsw0,
        velocity_rms_before=before.velocity_rms(np.zeros(0)),
        velocity_rms_after=prob.velocity_rms(res.x), summary_initial=summary_init,
        summary_fitted=summary_fit,
        tf_poles_zeros_stderr={"real": pz_se[:n_roots], "imag": pz_se[n_roots:]},
        velocity_weight=vweight, rate_noise=rate_sigma, analytic=analytic)
