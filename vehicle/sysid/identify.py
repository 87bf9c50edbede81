"""The whole identification of one plane: windows → initial acceleration → fit → trust.

:func:`identify` strings the modules together the way §9.3 does it (the seven stages are
listed in docs/sysid.md, "The stages of identify"). What was left to the tool is chosen from
the vehicle file and the data (:mod:`vehicle.sysid.options`) and :attr:`Identification.defaults`
says what was chosen. Nothing is printed here except through the ``progress`` callback.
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
from vehicle.sysid.collect import gather, input_phrase
from vehicle.sysid.data import (
    PRE_S,
    Stacked,
    mean_thrust,
    noise_level,
    noise_levels,
    stack,
    velocity_weight,
)
from vehicle.sysid.fit import FitResult, fit
from vehicle.sysid.options import (
    Options,
    SysidError,
    force_choice,
    free_list,
    offset_choice,
    pitch_from_yaw,
    velocity_choice,
    window_phrase,
)
from vehicle.sysid.problem import (
    DELAY,
    DELAY_LIMIT,
    FORCE,
    OFFSET,
    FitSettings,
    Problem,
    is_input,
)
from vehicle.sysid.scan import find_timings
from vehicle.sysid.signals import VELOCITY_VAR, Signal
from vehicle.sysid.trust import Trust, assess, sensitivity, tf_stderr
from vehicle.sysid.verdict import Verdict, at_bounds, judge, pole_stderr

#: A fit leaving more than this many times the rate noise is fitted again with the prior
#: relative to its RMS.
PRIOR_REFIT = 1.5

__all__ = ["Identification", "identify"]


@dataclass
class Identification:
    """Everything :func:`identify` found (see :mod:`vehicle.sysid.report`); ``settings`` are
    those of the last fit (its offset and latency the starting ones, ``result`` the fitted)."""

    options: Options
    windows: list
    warnings: list
    data: list
    U: float
    initial_set: object
    initial_carried: bool
    initial_source_U: float
    base: dict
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
    settings: FitSettings
    analytic: AnalyticComparison | None = None
    defaults: list = dataclasses.field(default_factory=list)
    derivations: dict = dataclasses.field(default_factory=dict)
    verdict: Verdict | None = None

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


@dataclass
class _Setup:
    """What every fit of one identification shares (found by :func:`identify` before fitting).

    ``init`` is the initial set at the fit speed ``U`` (m/s), ``base`` its plane parameters
    with ``--fix`` values in (SI), ``free`` the unknowns and ``tied`` whether the inertia
    follows the initial acceleration; ``warnings`` and ``defaults`` grow as the fits go.
    """

    plane: str
    windows: list
    good: list
    data: list
    st: Stacked
    warnings: list
    defaults: list
    derivations: dict
    initial_set: object
    init: object
    carried: bool
    U: float
    mass: object
    base: dict
    free: tuple
    tied: bool


@dataclass
class _Run:
    """One fit of the plane (what :func:`_fit` returns)."""

    settings: FitSettings
    accel: AccelSummary | None
    problem: Problem
    result: FitResult


def _fit(o: Options, setup: _Setup, settings: FitSettings, say) -> _Run:
    accel = alpha = None
    if setup.tied:
        say("accel", {})
        accel = initial_acceleration(setup.plane, setup.data, setup.base, setup.U, setup.mass,
                                     settings, tuple(f for f in setup.free if is_input(f)))
        alpha = accel.alpha
    prob = Problem(setup.plane, setup.st, setup.base, setup.free, setup.U, setup.mass, settings,
                   tie_alpha=alpha)
    res = fit(prob, o.method, o.max_iter,
              progress=lambda it, nfev, rms: say("fit", {"iteration": it, "nfev": nfev,
                                                          "rms": rms}))
    return _Run(settings, accel, prob, res)


def _settings(o: Options, setup: _Setup, offset0: float, use_velocity: bool,
              noise: tuple) -> FitSettings:
    """The first fit's settings; ``noise`` is (rate deg/s, velocity m/s or None)."""
    rate_sigma, vel_sigma = noise
    delay0 = float(o.delay_s)
    if DELAY in o.fix and o.fix[DELAY] is not None:
        delay0 = float(o.fix[DELAY])
    if abs(delay0) > DELAY_LIMIT:
        raise SysidError(f"a latency of {delay0:g} s is outside ±{DELAY_LIMIT:g} s (the input "
                         "shift is modelled to second order)")
    vweight = o.velocity_weight if o.velocity_weight is not None else velocity_weight(setup.data)
    # the initial velocity is a line fitted to PRE_S seconds before the step: its standard
    # error at the end of the line is about 2σ/√n
    x0_sigma = None
    line = 2.0 / math.sqrt(PRE_S / setup.st.h + 1.0)
    if vel_sigma is not None and vel_sigma > 0:
        x0_sigma = line * vel_sigma
    free_x0 = o.fit_initial_velocity
    if o.fit_initial_state:
        free_x0 = "all"
        x0_sigma = [x0_sigma, None] + ([line * _angle_noise(setup.good)]
                                       if setup.plane == "pitch" else [])
    return FitSettings(offset=offset0, delay=delay0, use_velocity=use_velocity,
                       velocity_weight=vweight, prior_weight=o.prior_weight * rate_sigma,
                       free_x0=free_x0, x0_sigma=x0_sigma, rate_sigma=rate_sigma)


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
    o, timing = find_timings(identify, logs, vehicle, initial_set, o, say)
    windows, good, data, h, warnings, derivations = gather(logs, vehicle, o, say)
    st = stack(data, h)
    defaults = list(timing)
    estimate_offset, offset0, phrase = offset_choice(o, vehicle)
    estimate_force, force0, fphrase = force_choice(o)
    use_velocity, vphrase = velocity_choice(o, data)
    defaults += [p for p in (phrase, fphrase, window_phrase(o), input_phrase(o, data)) if p]
    for label_d in derivations.get(plane, {}).values():
        defaults.append(f"rate: {label_d.describe()}")
        break
    if use_velocity and st.velocity is None:
        raise SysidError(f"--use-velocity: {VELOCITY_VAR[plane]} is missing from a window")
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
    rate_sigma, vel_sigma = noise_levels(data)
    if not (math.isfinite(rate_sigma) and rate_sigma > 0):
        rate_sigma = 0.1
    free, tied = free_list(plane, o.free, tuple(o.fix), estimate_offset, o.estimate_delay,
                           estimate_force)
    base = _plane_dict(init, plane)
    for name, value in o.fix.items():
        if value is not None and name not in (OFFSET, DELAY, FORCE):
            base[name] = float(value)
    setup = _Setup(plane, windows, good, data, st, warnings, defaults, derivations, initial_set,
                   init, carried, U, vehicle.linear_mass, base, free, tied)
    run = _fit(o, setup, dataclasses.replace(
        _settings(o, setup, offset0, use_velocity, (rate_sigma, vel_sigma)), force=force0), say)
    if o.use_velocity is None and use_velocity:
        v_rms = run.problem.velocity_rms(run.result.x)
        if vel_sigma and v_rms is not None and v_rms > 2.0 * vel_sigma:
            warnings.append(f"the fit with the DVL velocity leaves {v_rms:.3g} m/s RMS on "
                            f"{VELOCITY_VAR[plane]} against its noise of {vel_sigma:.2g} m/s: "
                            "the plane model does not explain it (a lever arm, a "
                            "misalignment, a nonlinear record); fitted from the rate alone")
            vphrase = f"rate only ({VELOCITY_VAR[plane]} does not follow the model)"
            run = _fit(o, setup, dataclasses.replace(run.settings, use_velocity=False), say)
    level = run.result.rms_after
    if level > PRIOR_REFIT * rate_sigma and o.prior_weight > 0:
        # the prior holds what the data cannot see as firmly as the data hold the rest: on a
        # record the model leaves at ten times the noise, a prior scaled to the noise let the
        # mismatch drag the moment equation to I = 5 % of the start (the responses unchanged)
        warnings.append(f"the model leaves {level:.3g} deg/s RMS, {level / rate_sigma:.1f}× "
                        "the noise: the prior is taken relative to that RMS rather than the "
                        "noise, so that what the data cannot see stays at the initial model")
        run = _fit(o, setup, dataclasses.replace(run.settings,
                                                 prior_weight=o.prior_weight * level), say)
    if vphrase:
        defaults.append(vphrase)
    return _finish(o, vehicle, setup, run, say)


def _finish(o: Options, vehicle, setup: _Setup, run: _Run, say) -> Identification:
    """Trust, sensitivity, the fitted set, the warnings and the verdict of a fit."""
    plane, init, U, mass, good = o.plane, setup.init, setup.U, setup.mass, setup.good
    prob, res, accel, settings = run.problem, run.result, run.accel, run.settings
    warnings = setup.warnings
    st = prob.data
    # The initial model as it stands (its own inertia, no tie) for the "before" figures.
    init_params = _plane_dict(init, plane)
    before = Problem(plane, st, init_params, (), U, mass,
                     dataclasses.replace(settings, prior_weight=0.0, free_x0=False,
                                         x0_sigma=None))
    rms0, rmsw0 = before.rms(np.zeros(0))
    trust = assess(prob, res.x)
    sens = sensitivity(prob, res.params, res.offset, x0=res.x0, delay=res.delay,
                       force=res.force)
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
                "most of what the logs hold on the poles" if not o.after_s and not any(
                    w.t_end for w in st.windows) else
                "; longer recoveries or more steps would pin them better")
        warnings.append(f"these data pin the poles and zeros only to ±"
                        f"{100 * float(np.max(rel_se)):.0f} % (1σ, from the sensitivity of the "
                        f"fit: the Cramér–Rao bound at this noise){more}")
    summary_init = plane_summary(init, mass, plane)
    summary_fit = plane_summary(fitted, mass, plane)
    rate_sigma = settings.rate_sigma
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
                                    thrust_pct=mean_thrust(good, None), force=res.force)
    except (AttributeError, KeyError, ValueError):
        analytic = None  # a vehicle file without the nonlinear coefficients
    n_poles = len(summary_fit.tf.poles())
    longest = max(float(w.end - w.t0) for w in st.windows)
    floor, edge = at_bounds(prob, res.x, res.params)
    if edge:
        warnings.append("at a bound of the fit (5 % or 10× the initial model), held there: "
                        + ", ".join(edge))
    verdict = judge(plane, res.params, mass, roots[:n_poles], pole_stderr(
        {"real": pz_se[:n_roots], "imag": pz_se[n_roots:]}, n_poles), longest,
        at_bounds=floor)
    say("done", {"rms": res.rms_after})
    return Identification(
        options=o, windows=setup.windows, warnings=warnings, data=setup.data, U=U,
        initial_set=init, initial_carried=setup.carried,
        initial_source_U=float(setup.initial_set.U), base=setup.base,
        free=setup.free, tied=setup.tied, accel=accel, problem=prob, result=res, trust=trust,
        sensitivity=sens,
        fitted_set=fitted, speed_sets=speed_sets, rms_before=rms0, rms_windows_before=rmsw0,
        velocity_rms_before=before.velocity_rms(np.zeros(0)),
        velocity_rms_after=prob.velocity_rms(res.x), summary_initial=summary_init,
        summary_fitted=summary_fit,
        tf_poles_zeros_stderr={"real": pz_se[:n_roots], "imag": pz_se[n_roots:]},
        settings=settings, analytic=analytic, defaults=setup.defaults,
        derivations=setup.derivations, verdict=verdict)
