"""The sampled loop the apps fly (issue 7): tick delays for the tuner, and an exact emulation.

What runs (``clock: lockstep``, :mod:`bus.clock`; apps/control_base.py, apps/heading, apps/pitch,
apps/depth; :mod:`vehicle.sim.plant`): at tick ``k`` (``t_k = k T``, ``T`` = 0.1 s) every app sees
only the mail posted at ``t_{k−1}`` or before, runs, and posts at ``t_k``; the simulator holds
the commands it received over ``[t_k, t_{k+1}]`` (its physics steps inside the tick, actuator
clip, rate limit and duct dynamics included). So

- heading and pitch: the deflection applied over ``[t_k, t_{k+1}]`` was computed from the state
  at ``t_{k−1}`` — a transport delay of one tick plus the zero-order hold, on average
  ``1.5 T`` (:func:`loop_delays`);
- depth (every ``P`` = 0.2 s): the desired pitch the pitch app uses at ``t_j`` comes from the
  depth sampled ``2T … (P/T + 1)T`` earlier, on average ``(P + T)/2`` more than the pitch app's
  own measurements; the pitch app differentiates successive desired pitches over ``P``.

The tuner models these delays with a first-order Padé approximation (:func:`pade`) in the loop
polynomials; :func:`fly` emulates the community exactly on a linear set (the simulator's own
:class:`vehicle.sim.plant.LinearPlant` and the apps' control laws, :mod:`vehicle.control`) so that
the designed figures can be checked against what the missions will do: :func:`step_overshoot`.
On the nonlinear truth the same emulation (``model="nonlinear"``) reproduces the flown
heading-change overshoots of ``auv forward-design`` to 0.01° (A1 9.33° vs 9.32° flown).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from vehicle.control import DepthPI, HeadingPID, PitchPD, lowpass_step
from vehicle.model import frames
from vehicle.sim.plant import Noise, make_plant

__all__ = ["pade", "loop_delays", "Leg", "fly", "step_overshoot", "plan_overshoot"]


def pade(tau: float) -> tuple[np.ndarray, np.ndarray]:
    """First-order Padé approximation of ``e^{−sτ}``: ``(1 − sτ/2)/(1 + sτ/2)``.

    Parameters
    ----------
    tau : float
        Delay, s (≥ 0; 0 gives ``1/1``).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Numerator and denominator, descending powers of s.
    """
    if not (tau >= 0.0 and math.isfinite(tau)):
        raise ValueError(f"delay must be a finite number >= 0 s, got {tau}")
    if tau == 0.0:
        return np.array([1.0]), np.array([1.0])
    return np.array([-0.5 * tau, 1.0]), np.array([0.5 * tau, 1.0])


def loop_delays(tick: float, depth_tick: float) -> tuple[float, float]:
    """Average delays (s) of the flown loops (module docstring).

    Returns
    -------
    (float, float)
        ``1.5 T`` from a measurement to the deflection it causes (heading, pitch), and
        ``(P + T)/2``, the depth loop's extra delay of the desired pitch at the pitch app.
    """
    if not (tick > 0.0 and depth_tick >= tick):
        raise ValueError(f"tick {tick} s must be positive and the depth tick {depth_tick} s "
                         "at least one tick")
    return 1.5 * tick, 0.5 * (depth_tick + tick)


@dataclasses.dataclass(frozen=True)
class Leg:
    """One leg of an emulated plan: heading goal (deg, compass), depth goal (m), length (s)."""

    heading_deg: float
    depth_m: float
    duration_s: float


def fly(vehicle, lin, gains, legs, *, model: str = "linear", tick: float = 0.1,
        depth_period: int = 2, physics_step: float = 0.01, noise: Noise | None = None,
        seed: int = 0, preset: str | None = None, position_check: bool = False,
        thrust: float = 0.58, max_deflection_deg: float = 15.0, max_pitch_deg: float = 15.0,
        desired_rate: bool = True, desired_rate_tau: float = 0.0,
        start_speed: float | None = None) -> dict:
    """Emulate the lockstep community (simulator + heading, pitch, depth apps + the helm's goals).

    Parameters
    ----------
    vehicle : vehicle.model.params.Vehicle
        Actuator, mass and (``model="nonlinear"``) the vehicle flown.
    lin : vehicle.model.params.LinearSet or None
        The linear set flown (``model="linear"``).
    gains : GainSet-like
    legs : sequence of Leg
        The plan; the first leg's goals are also the start state.
    model : {"linear", "nonlinear"}
    tick, depth_period, physics_step : float, int, float
        Community tick (s), the depth app's period in ticks, the simulator's physics step (s).
    noise, seed : Noise, int
        Sensor noise (None: none) and its seed.
    preset, position_check : str or None, bool
        Actuator faults (:class:`vehicle.sim.actuator.Tailcone`).
    thrust : float
        Thrust fraction (nonlinear model; the linear set fixes its speed).
    max_deflection_deg, max_pitch_deg : float
        The apps' deflection and desired-pitch bounds.
    desired_rate, desired_rate_tau : bool, float
        The pitch app's ``desired_rate`` and ``desired_rate_tau_s`` (s) options.
    start_speed : float, optional
        Nonlinear start speed (m/s); default the steady speed at ``thrust``.

    Returns
    -------
    dict of numpy.ndarray
        ``t`` (s), ``heading_deg``, ``depth_m``, ``pitch_deg`` (bus values as published, noisy
        if ``noise``), ``heading_goal_deg``, ``depth_goal_m``, ``rudder``, ``elevator``
        (commands, rad), one sample per tick.
    """
    legs = [Leg(*leg) if not isinstance(leg, Leg) else leg for leg in legs]
    if not legs or depth_period < 1:
        raise ValueError("fly: needs at least one leg and depth_period >= 1")
    if model == "linear":
        veh = dataclasses.replace(vehicle, linear_sets={"_emulated": lin})
        speed = lin.U
    elif model == "nonlinear":
        from vehicle.model.propulsion import steady_speed

        veh = vehicle
        speed = steady_speed(thrust, vehicle) if start_speed is None else start_speed
    else:
        raise ValueError(f"fly: model {model!r}: expected linear or nonlinear")
    s0 = frames.initial_state(depth=legs[0].depth_m, heading_deg=legs[0].heading_deg,
                              speed=speed)
    plant = make_plant(veh, model, set_name="_emulated" if model == "linear" else None,
                       state0=s0, h=physics_step, preset=preset, position_check=position_check,
                       noise=noise or Noise())
    rng = np.random.default_rng(seed) if noise is not None else None
    lim = math.radians(max_deflection_deg)
    hp, pp = HeadingPID(gains.heading, lim), PitchPD(gains.pitch, lim)
    dp = DepthPI(gains.depth, math.radians(max_pitch_deg))
    ends = np.cumsum([leg.duration_s for leg in legs])
    n = int(round(ends[-1] / tick))
    nav = plant.nav(rng)          # posted at t_0, seen by the controllers at t_1
    rud = elev = 0.0              # commands posted at the previous tick
    theta_d = None                # desired pitch the pitch app holds (rad, model frame)
    theta_d_rate = 0.0
    prev_d: tuple[float, float] | None = None
    last_depth_t: float | None = None
    cols = {k: np.empty(n) for k in ("t", "heading_deg", "depth_m", "pitch_deg",
                                     "heading_goal_deg", "depth_goal_m", "rudder", "elevator")}
    for k in range(1, n + 1):
        t = k * tick
        plant.step(tick, thrust, rud, elev)       # the simulator: last tick's commands
        leg = legs[min(int(np.searchsorted(ends, t - tick, side="right")), len(legs) - 1)]
        # controllers: NAV posted at t_{k-1}
        psi_d = frames.psi_from_heading_deg(leg.heading_deg)
        psi = frames.psi_from_heading_deg(nav["NAV_HEADING"])
        new_rud = hp.update(psi_d, psi, -math.radians(nav["NAV_YAW_RATE"]), tick)
        new_elev = 0.0
        if theta_d is not None:
            new_elev = pp.update(theta_d, -math.radians(nav["NAV_PITCH"]),
                                 -math.radians(nav["NAV_PITCH_RATE"]),
                                 theta_d_rate if desired_rate else 0.0)
        posted_d = None
        if k % depth_period == 0:
            dt = 0.0 if last_depth_t is None else t - last_depth_t
            last_depth_t = t
            posted_d = dp.update(leg.depth_m, nav["NAV_DEPTH"], dt)
        rud, elev = new_rud, new_elev
        if posted_d is not None:   # the pitch app receives it at the next tick
            if prev_d is not None:
                theta_d_rate = lowpass_step(theta_d_rate, (posted_d - prev_d[0]) / (t - prev_d[1]),
                                            t - prev_d[1], desired_rate_tau)
            prev_d = (posted_d, t)
            theta_d = posted_d
        nav = plant.nav(rng)
        i = k - 1
        cols["t"][i] = t
        cols["heading_deg"][i] = nav["NAV_HEADING"]
        cols["depth_m"][i] = nav["NAV_DEPTH"]
        cols["pitch_deg"][i] = nav["NAV_PITCH"]
        cols["heading_goal_deg"][i] = leg.heading_deg
        cols["depth_goal_m"][i] = leg.depth_m
        cols["rudder"][i] = rud
        cols["elevator"][i] = elev
    return cols


def step_overshoot(vehicle, lin, gains, loop: str, step: float, *, hold_s: float = 120.0,
                   lead_s: float = 10.0, **kw) -> float:
    """Overshoot (fraction of ``step``) of a heading or depth step flown by :func:`fly`.

    Noise-free, no faults, from the trimmed start of the linear set: the sampled counterpart of
    :func:`vehicle.design.polys.step_figures` (clip, rate limit and tick delays included).

    Parameters
    ----------
    loop : {"heading", "depth"}
    step : float
        Step size, deg (heading) or m (depth), > 0.
    hold_s, lead_s : float
        Seconds flown after and before the step.
    **kw
        Passed to :func:`fly` (``tick``, ``depth_period``, …).
    """
    if not step > 0.0:
        raise ValueError(f"step must be positive, got {step}")
    h0, d0 = 280.0, 4.0
    if loop == "heading":
        legs = [Leg(h0, d0, lead_s), Leg(h0 + step, d0, hold_s)]
    elif loop == "depth":
        legs = [Leg(h0, d0, lead_s), Leg(h0, d0 + step, hold_s)]
    else:
        raise ValueError(f"step_overshoot: loop {loop!r}: expected heading or depth")
    r = fly(vehicle, lin, gains, legs, **kw)
    m = r["t"] > lead_s
    if loop == "heading":
        err = frames.angle180(r["heading_deg"][m] - (h0 + step))
    else:
        err = r["depth_m"][m] - (d0 + step)
    return max(0.0, float(np.max(err)) / step)


def plan_overshoot(vehicle, lin, gains, legs, loop: str, **kw) -> float:
    """Largest overshoot past a changed goal of ``loop`` over a whole plan flown by :func:`fly`
    (deg of heading or m of depth, the figure of
    :func:`vehicle.design.performance.step_figures`; noise,
    faults and seed as given in ``kw``): the emulated counterpart of a flown mission."""
    from vehicle.design.performance import step_figures

    legs = [Leg(*leg) if not isinstance(leg, Leg) else leg for leg in legs]
    if loop not in ("heading", "depth"):
        raise ValueError(f"plan_overshoot: loop {loop!r}: expected heading or depth")
    r = fly(vehicle, lin, gains, legs, **kw)
    key = "heading_deg" if loop == "heading" else "depth_m"
    ends = np.cumsum([leg.duration_s for leg in legs])
    worst = 0.0
    for i in range(1, len(legs)):
        a, b = getattr(legs[i - 1], key), getattr(legs[i], key)
        if a == b:
            continue
        err = (frames.angle180(r["heading_deg"] - b) if loop == "heading"
               else r["depth_m"] - b)
        f = step_figures(r["t"], err, float(frames.angle180(b - a)) if loop == "heading"
                         else b - a, float(ends[i - 1]), float(ends[i]), 1.0)
        worst = max(worst, f.overshoot)
    return worst
