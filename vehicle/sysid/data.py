"""What the fit needs of each window: a uniform grid, the measured rate, the modelled duct angle.

For every accepted window: a grid at the common sample period, the measured rate (and DVL
velocity) interpolated onto it, the duct angle the actuator model makes of the logged command
(or the logged ``ACTUAL_*`` referred to the command's zero, ``input="actual"``; the rudder
zero offset is the fit's), and the initial state from the samples before the step (the
details: docs/sysid.md, "The fit's data"). :func:`stack` pads the windows to one length for
the batched simulation, with a mask.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vehicle.model.frames import (
    deflection_to_model,
    pitch_to_model,
    rate_to_model,
    velocity_to_bus,
    velocity_to_model,
)
from vehicle.sim.actuator import Tailcone
from vehicle.sysid.signals import (
    ACTUAL_VAR,
    DESIRED_VAR,
    RATE_VAR,
    VELOCITY_VAR,
    Signal,
    hold_previous,
    interp,
    sample_period,
)

__all__ = ["WindowData", "Stacked", "common_period", "prepare_window", "stack",
           "actuator_response", "noise_level", "noise_levels", "velocity_weight", "PRE_S",
           "mean_thrust", "actual_departure", "operating_point"]

_FINE_STEP = 0.01  # s: largest actuator-model step
#: Seconds before a step whose samples give the initial state.
PRE_S = 1.0


@dataclass(frozen=True)
class WindowData:
    """Arrays of one window on its grid (N samples).

    Attributes
    ----------
    window : vehicle.sysid.windows.Window
    t : numpy.ndarray, shape (N,)
        Seconds since the window's start.
    rate : numpy.ndarray, shape (N,)
        Measured rate, bus deg/s (NAV_YAW_RATE or NAV_PITCH_RATE).
    velocity : numpy.ndarray or None, shape (N,)
        Measured NAV_V / NAV_W, m/s, when logged.
    deflection : numpy.ndarray, shape (N,)
        Modelled (or logged, with ``input="actual"``) duct angle, rad, model sign, no offset.
    command : numpy.ndarray, shape (N,)
        Commanded deflection held between posts, rad.
    x0 : numpy.ndarray, shape (n,)
        Initial model state ([v, r] or [w, q, θ]), SI.
    speed : float
        Mean forward speed in the window (NAV_U, else NAV_SPEED), m/s; NaN if not logged.
    deflection_rate, deflection_accel : numpy.ndarray or None, shape (N,)
        First and second time derivatives of ``deflection`` (rad/s, rad/s²), for a small
        shift of the input in time (the fitted latency ``delay`` of
        :class:`vehicle.sysid.fit.Problem`): ``δ(t − τ) ≈ δ − τ δ̇ + τ²/2 δ̈``.
    input : {"model", "actual"}
        Where ``deflection`` came from.
    readback_deg : float or None
        ``input="actual"``: the median of the logged angle minus the actuator model of the
        command (deg), taken off the logged angle; None without a command.
    rate_kernel : numpy.ndarray or None, shape (2m + 1,)
        The rate was differentiated from an angle (:mod:`vehicle.sysid.differentiate`): the
        smoothing it equals, which the model's rate goes through too.
    rate_noise : float or None
        That derivative's noise (deg/s).
    """

    window: object
    t: np.ndarray
    rate: np.ndarray
    velocity: np.ndarray | None
    deflection: np.ndarray
    command: np.ndarray
    x0: np.ndarray
    speed: float
    deflection_rate: np.ndarray | None = None
    deflection_accel: np.ndarray | None = None
    input: str = "model"
    readback_deg: float | None = None
    rate_kernel: np.ndarray | None = None
    rate_noise: float | None = None


@dataclass(frozen=True)
class Stacked:
    """Windows padded to one length N (the longest), shapes (W, N) unless noted.

    ``mask`` is True on real samples; padded samples repeat the last value and carry no weight.
    ``x0`` is (W, n). ``velocity`` is None unless every window has it; ``deflection_rate`` and
    ``deflection_accel`` (padded with zeros) unless every window has them. ``rate_kernel``
    (W, K) is None unless a window's rate was differentiated from an angle (the others get
    the identity); the mask then leaves out the ``m`` samples at each end of such a window.
    """

    h: float
    t: np.ndarray
    rate: np.ndarray
    velocity: np.ndarray | None
    deflection: np.ndarray
    x0: np.ndarray
    mask: np.ndarray
    windows: tuple
    deflection_rate: np.ndarray | None = None
    deflection_accel: np.ndarray | None = None
    rate_kernel: np.ndarray | None = None


def common_period(signals_list: list[dict[str, Signal]], windows: list) -> float:
    """Median sample period (s, to 1 ms) of the plane's rate inside the windows (one per log)."""
    periods = []
    for sig, w in zip(signals_list, windows, strict=True):
        rate = sig[RATE_VAR[w.plane]]
        sel = (rate.times >= w.t0 - 1.0) & (rate.times <= w.end + 1.0)
        if sel.sum() >= 2:
            periods.append(sample_period(rate.times[sel]))
    if not periods:
        raise ValueError("no rate samples in any window: cannot find a sample period")
    return max(round(float(np.median(periods)), 3), 1e-3)


def actuator_response(actuator, plane: str, cmd_times: np.ndarray, cmd_values_rad: np.ndarray,
                      t_start: float, grid: np.ndarray, derivatives: bool = False,
                      check_phase_s: float | None = None):
    """Duct angle (rad, no zero offset) at the ``grid`` times for a held command history.

    Parameters
    ----------
    actuator : vehicle.model.params.ActuatorParams
    plane : {"yaw", "pitch"}
        Rudder or elevator channel.
    cmd_times, cmd_values_rad : numpy.ndarray
        The posted commands (s, rad).
    t_start : float
        Where the actuator model starts, settled at the command held then (s).
    grid : numpy.ndarray
        Output times (s), increasing, all ≥ ``t_start``.

    derivatives : bool
        Also return the first and second time derivatives (rad/s, rad/s²) at ``grid``.
    check_phase_s : float, optional
        The rudder's stepper makes its position check (``actuator.position_check``: a swing
        every ``period_s``, §11.1) at log times ``check_phase_s + n · period_s`` (s); the
        command counts as moved before ``t_start`` (a loop at work). None: no check.

    Returns
    -------
    numpy.ndarray, shape like ``grid``
        Or a tuple of three such arrays (angle, rate, acceleration) with ``derivatives``.
    """
    span = float(grid[-1] - t_start)
    steps = max(1, int(math.ceil(span / _FINE_STEP - 1e-9)))
    dt = span / steps if span > 0 else _FINE_STEP
    check = check_phase_s is not None and plane == "yaw"
    act = Tailcone(actuator, dt, rudder_zero_offset_deg=0.0, position_check=check)
    tau = t_start + dt * np.arange(steps + 1)
    held = hold_previous(cmd_times, cmd_values_rad, tau)
    first = float(held[0])
    k0 = int(round((t_start - check_phase_s) / dt)) if check else 0
    act.reset(first if plane == "yaw" else 0.0, first if plane == "pitch" else 0.0,
              check_step=k0, moved=check)
    out = np.empty(steps + 1)
    out[0] = act.rudder if plane == "yaw" else act.elevator
    for j in range(steps):
        c = float(held[j])
        r, e = act.step(c, 0.0) if plane == "yaw" else act.step(0.0, c)
        out[j + 1] = r if plane == "yaw" else e
    angle = np.interp(grid, tau, out)
    if not derivatives:
        return angle
    rate = np.gradient(out, dt) if out.size > 1 else np.zeros_like(out)
    accel = np.gradient(rate, dt) if out.size > 1 else np.zeros_like(out)
    return angle, np.interp(grid, tau, rate), np.interp(grid, tau, accel)


def _pre_value(sig: Signal | None, t0: float, pre_s: float, convert, default: float) -> float:
    """Value at ``t0`` of a straight line fitted to the samples of the last ``pre_s`` seconds.

    A line rather than a mean: before a step the vehicle may still be turning or pitching
    back from the previous one, and a mean would lag. Fewer than 3 samples: interpolation.
    """
    if sig is None or len(sig) == 0:
        return default
    sel = (sig.times >= t0 - pre_s - 1e-9) & (sig.times <= t0 + 1e-9)
    if sel.sum() >= 3:
        tt = sig.times[sel] - t0
        yy = convert(sig.values[sel].astype(float))
        _, intercept = np.polyfit(tt, yy, 1)
        return float(intercept)
    return float(convert(interp(sig.times, sig.values.astype(float), np.array([t0]))[0]))


def prepare_window(signals: dict[str, Signal], window, actuator, h: float,
                   warmup_s: float = 5.0, pre_s: float = PRE_S, input: str = "model",
                   derivation=None, check_phase_s: float | None = None,
                   latency_s: float = 0.0, trim: tuple | None = None) -> WindowData:
    """Arrays of one accepted window (see the module docstring).

    Parameters
    ----------
    signals : dict of str to Signal
        The log the window came from.
    window : vehicle.sysid.windows.Window
    actuator : vehicle.model.params.ActuatorParams
    h : float
        Grid step, s.
    warmup_s : float
        Seconds of command history run through the actuator model before the window.
    pre_s : float
        Span before the step of the line fitted for the initial state, s.
    input : {"model", "actual"}
        Duct angle from the actuator model of the command, or the logged ``ACTUAL_*``.
    derivation : vehicle.sysid.differentiate.Derivation, optional
        The plane's rate was differentiated from its angle.
    check_phase_s : float, optional
        The rudder's position check runs at these log times (:func:`actuator_response`);
        the warm-up then covers a period at least, so the check sees the command's history.
    latency_s : float
        The navigation data are this much later than the commands (s): the command history
        (and the checks) are moved later by it before the actuator model.
    trim : (float, float, float), optional
        Pitch plane: the operating point ``(w*, θ*, δe*)`` (m/s, rad, rad, model signs;
        :func:`operating_point`) taken off the initial state, the logged heave velocity and
        the duct angle, so that the linear model starts about its trim rather than about
        w = θ = δe = 0.
    """
    plane = window.plane
    n = int(math.floor((window.end - window.t0) / h + 1e-6)) + 1
    grid = window.t0 + h * np.arange(n)
    rate_sig = signals[RATE_VAR[plane]]
    rate = interp(rate_sig.times, rate_sig.values.astype(float), grid)
    vel_sig = signals.get(VELOCITY_VAR[plane])
    velocity = None if vel_sig is None or len(vel_sig) == 0 else interp(
        vel_sig.times, vel_sig.values.astype(float), grid)
    cmd_sig = signals.get(DESIRED_VAR[plane])
    if cmd_sig is not None and len(cmd_sig) == 0:
        cmd_sig = None
    modelled = None
    if cmd_sig is not None:
        cmd_rad = deflection_to_model(cmd_sig.values.astype(float))
        cmd_t = cmd_sig.times.astype(float) + latency_s
        command = hold_previous(cmd_t, cmd_rad, grid)
        if check_phase_s is not None:
            warmup_s = max(warmup_s, actuator.position_check.period + 1.0)
        modelled = actuator_response(actuator, plane, cmd_t, cmd_rad,
                                     window.t0 - warmup_s, grid, derivatives=True,
                                     check_phase_s=check_phase_s)
    readback = None
    if input == "actual":
        act_sig = signals.get(ACTUAL_VAR[plane])
        if act_sig is None or len(act_sig) == 0:
            raise ValueError(f"{ACTUAL_VAR[plane]} is not in the log (needed by input='actual')")
        deflection = deflection_to_model(interp(act_sig.times, act_sig.values.astype(float),
                                                grid))
        if modelled is not None:
            readback = float(np.degrees(np.median(deflection - modelled[0])))
            deflection = deflection - math.radians(readback)
        d_rate = np.gradient(deflection, h) if n > 1 else np.zeros(n)
        d_accel = np.gradient(d_rate, h) if n > 1 else np.zeros(n)
        if cmd_sig is None:
            command = deflection
    elif input == "model":
        if modelled is None:
            raise ValueError(f"{DESIRED_VAR[plane]} is not in the log (needed by input='model')")
        deflection, d_rate, d_accel = modelled
    else:
        raise ValueError(f"input must be 'model' or 'actual', got {input!r}")
    r0 = _pre_value(rate_sig, window.t0, pre_s, rate_to_model, 0.0)
    v0 = _pre_value(vel_sig, window.t0, pre_s, velocity_to_model, 0.0)
    if plane == "yaw":
        x0 = np.array([v0, r0])
    else:
        th0 = _pre_value(signals.get("NAV_PITCH"), window.t0, pre_s, pitch_to_model, 0.0)
        x0 = np.array([v0, r0, th0])
        if trim is not None:
            x0 = x0 - np.array([trim[0], 0.0, trim[1]])
            if velocity is not None:
                velocity = velocity - velocity_to_bus(trim[0])
            deflection, command = deflection - trim[2], command - trim[2]
    spd_sig = signals.get("NAV_U", signals.get("NAV_SPEED"))
    speed = float("nan")
    if spd_sig is not None and len(spd_sig):
        sel = (spd_sig.times >= window.t0) & (spd_sig.times <= window.end)
        if sel.any():
            speed = float(np.mean(spd_sig.values[sel].astype(float)))
    kernel = None if derivation is None else derivation.kernel
    noise = None if derivation is None else derivation.noise
    return WindowData(window, grid - window.t0, rate, velocity, deflection, command, x0, speed,
                      d_rate, d_accel, input, readback, kernel, noise)


def operating_point(signals: dict[str, Signal], windows, pre_s: float = PRE_S
                    ) -> tuple[float, float, float]:
    """The pitch plane's trim ``(w*, θ*, δe*)`` of one log (m/s, rad, rad; model signs): the
    mean over its windows of the heave velocity and pitch angle just before each step (the
    line of :func:`prepare_window`'s initial state) and of the elevator commanded over the
    second before (``ACTUAL_ELEVATOR`` when the command is not logged).

    The plane model (eq. 5.104) is linear about w = θ = δe = 0 with no constant force, while
    the vehicle trims at an angle of attack and a pitch angle its net buoyancy and the
    nonlinear crossflow set (the twin at 1.4 m/s: w 0.05 m/s, θ 4°). Started from that
    absolute state the linear model is not at rest: the one elevator offset cannot balance
    both its heave and its pitch equation (the twin's own linearisation then drifts 0.34
    deg/s in 2 s), and the fit bends the coefficients to cancel the drift. About a steady
    trim it starts at rest, as the vehicle does; for a linear vehicle the mean of steady
    states is itself one, so nothing is lost there.
    """
    w0, th0, d0 = [], [], []
    cmd = signals.get(DESIRED_VAR["pitch"])
    if cmd is None or len(cmd) == 0:
        cmd = signals.get(ACTUAL_VAR["pitch"])
    for w in windows:
        w0.append(_pre_value(signals.get(VELOCITY_VAR["pitch"]), w.t0, pre_s,
                             velocity_to_model, 0.0))
        th0.append(_pre_value(signals.get("NAV_PITCH"), w.t0, pre_s, pitch_to_model, 0.0))
        sel = None if cmd is None else (cmd.times >= w.t0 - pre_s) & (cmd.times < w.t0 - 0.05)
        if sel is not None and sel.any():
            d0.append(float(deflection_to_model(np.mean(cmd.values[sel].astype(float)))))
    if not w0:
        return 0.0, 0.0, 0.0
    return float(np.mean(w0)), float(np.mean(th0)), float(np.mean(d0)) if d0 else 0.0


def stack(data: list[WindowData], h: float) -> Stacked:
    """Pad windows to the longest, with a mask (see :class:`Stacked`)."""
    if not data:
        raise ValueError("no windows to stack")
    N = max(len(d.t) for d in data)
    W = len(data)

    def pad(arrs):
        out = np.empty((W, N))
        for i, a in enumerate(arrs):
            out[i, :len(a)] = a
            out[i, len(a):] = a[-1]
        return out

    mask = np.zeros((W, N), dtype=bool)
    for i, d in enumerate(data):
        mask[i, :len(d.t)] = True
    real = mask.copy()
    kernel = None
    if any(d.rate_kernel is not None for d in data):
        K = max(len(d.rate_kernel) for d in data if d.rate_kernel is not None)
        kernel = np.zeros((W, K))
        for i, d in enumerate(data):
            c = np.array([1.0]) if d.rate_kernel is None else d.rate_kernel
            m = len(c) // 2
            kernel[i, K // 2 - m:K // 2 + m + 1] = c
            if m:  # the kernel would reach outside the window
                mask[i, :m] = False
                mask[i, len(d.t) - m:len(d.t)] = False
    vel = None
    if all(d.velocity is not None for d in data):
        vel = pad([d.velocity for d in data])
    d1 = d2 = None
    if all(d.deflection_rate is not None and d.deflection_accel is not None for d in data):
        d1 = np.where(real, pad([d.deflection_rate for d in data]), 0.0)
        d2 = np.where(real, pad([d.deflection_accel for d in data]), 0.0)
    return Stacked(h=h, t=h * np.arange(N), rate=pad([d.rate for d in data]), velocity=vel,
                   deflection=pad([d.deflection for d in data]),
                   x0=np.stack([d.x0 for d in data]), mask=mask,
                   windows=tuple(d.window for d in data), deflection_rate=d1,
                   deflection_accel=d2, rate_kernel=kernel)


def noise_level(values: np.ndarray) -> float:
    """Robust white-noise level of a smooth signal sampled fast enough (its own units).

    The third difference of white noise of standard deviation σ has standard deviation
    √20 σ, while a smooth signal adds only about ``x‴ h³``; the median absolute deviation keeps
    the few samples where the signal bends sharply (a step's start) from counting.
    """
    d3 = np.diff(np.asarray(values, dtype=float), 3)
    if d3.size < 3:
        return float("nan")
    mad = float(np.median(np.abs(d3 - np.median(d3))))
    return 1.4826 * mad / np.sqrt(20.0)


def noise_levels(data: list[WindowData]) -> tuple[float, float | None]:
    """Median noise level over the windows of the rate (deg/s) and the velocity (m/s)."""
    nr = [d.rate_noise if d.rate_noise is not None else noise_level(d.rate) for d in data]
    nv = [noise_level(d.velocity) for d in data if d.velocity is not None]
    rate = float(np.nanmedian(nr)) if nr else float("nan")
    vel = float(np.nanmedian(nv)) if nv else None
    return rate, vel


def velocity_weight(data: list[WindowData], lo: float = 1.0, hi: float = 1000.0) -> float:
    """Weight of the velocity residuals (deg/s per m/s) that makes both noises count alike:
    the median over windows of noise(rate)/noise(velocity), clipped to [lo, hi]."""
    nr, nv = noise_levels(data)
    if nv is None or not (np.isfinite(nr) and np.isfinite(nv) and nv > 0 and nr > 0):
        return 10.0
    return float(np.clip(nr / nv, lo, hi))


def mean_thrust(good, default: float | None) -> float | None:
    """Mean DESIRED_THRUST (%) at the middle of the accepted windows ``[(window, signals)]``,
    to 0.1 %; ``default`` (may be None) when the logs do not have it."""
    vals = []
    for w, s in good:
        sig = s.get("DESIRED_THRUST")
        if sig is None or len(sig) == 0:
            continue
        vals.append(float(hold_previous(sig.times, sig.values.astype(float),
                                        np.array([0.5 * (w.t0 + w.t1)]))[0]))
    if vals:
        return round(float(np.mean(vals)), 1)
    return None if default is None else float(default)


def actual_departure(signals: dict[str, Signal], d: WindowData, plane: str,
                     tol_deg: float = 3.0) -> str:
    """A warning when the logged duct angle departs from the actuator model of the command by
    more than ``tol_deg`` (a position-check swing, a stuck duct …), else ''. A constant
    difference (a zero offset in the readback) is ignored."""
    sig = signals.get(ACTUAL_VAR[plane])
    if sig is None or len(sig) < 2:
        return ""
    t = d.t + d.window.t0
    sel = (sig.times >= t[0]) & (sig.times <= t[-1])
    if sel.sum() < 2:
        return ""
    model_deg = np.degrees(np.interp(sig.times[sel], t, d.deflection))
    diff = sig.values[sel].astype(float) - model_deg
    dev = float(np.max(np.abs(diff - np.median(diff))))
    if dev > tol_deg:
        return (f"logged {ACTUAL_VAR[plane]} departs from the actuator model of the command by "
                f"up to {dev:.1f}° (a position-check swing?); --input actual fits to the logged "
                "angle instead")
    return ""

