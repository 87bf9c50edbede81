"""Goals, search ranges and requirements of the gain tuner.

:class:`TuneGoals` holds every number the tuner is asked to meet; the functions here turn the
physical requirements that are not pole figures into numbers: :func:`integral_limits` (the
integral-term bounds that trim the stated biases, §9.2), :func:`trim_disturbance` (the bias
each integral must take up within ``trim_s``), :func:`deflection_noise` (the RMS deflection
sensor noise causes) and :func:`depth_saturation` (whether the §9 depth change saturates the
desired pitch). The reasoning behind each is in docs/design.md ("The tuner's goals").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from vehicle.design import polys as tm
from vehicle.design import trim

__all__ = ["LOOP_ORDER", "BOUNDS", "OBJECTIVES", "DEFAULT_OBJECTIVE", "DEFAULT_OVERSHOOT",
           "TuneGoals", "integral_limits", "trim_disturbance", "deflection_noise",
           "depth_saturation", "rate_filter_factor"]

LOOP_ORDER = ("heading", "pitch", "depth")
#: Search ranges (radian gains as in T10.1): loop → ((gain, lo, hi), ...); Ki searched in
#: log10. They bracket T10.1 (A1, A2, B) by a factor of 3 or more either side.
BOUNDS = {
    "heading": (("kp", 0.1, 2.0), ("kd", 0.1, 4.0), ("ki", 1e-4, 0.1)),
    "pitch": (("kp", 0.1, 3.0), ("kd", 0.1, 4.0)),
    "depth": (("kp", 0.02, 0.5), ("ki", 1e-4, 0.05)),
}
OBJECTIVES = ("trim", "integral", "sigma")
DEFAULT_OBJECTIVE = {"heading": "integral", "pitch": "sigma", "depth": "integral"}
DEFAULT_OVERSHOOT = {"heading": 0.07, "depth": 0.05}


@dataclass(frozen=True)
class TuneGoals:
    """Design goals and trim requirements of the tuner.

    Attributes
    ----------
    zeta_slow : float
        Minimum damping ratio of every oscillatory closed-loop pole slower than ``slow_band``.
    zeta_all : float
        Minimum damping ratio of every oscillatory pole (the actuator-region ones too).
    slow_band : float
        rad/s; 1 rad/s keeps the vehicle's own modes (0.16 … 1.2 rad/s for model A) and the
        integral poles in, the actuator modes (3 … 10 rad/s) out.
    gain_margin : float
        Minimum gain margin (ratio; 2 = 6 dB).
    phase_margin_deg : float
        Minimum phase margin, degrees.
    overshoot : dict
        Maximum overshoot (fraction of the final value) of a reference step through the
        path the apps fly, per loop (heading, depth). Defaults 7 % and 5 %, inside the §8
        bands over the §9 steps (2° of 20°, 10 cm of 1 m). They trade the speed of the trim
        (a larger Ki/Kp) against the overshoot of the PI zero ``−Ki/Kp``, and were chosen with
        the nonlinear simulator (field faults, missions/_base.yaml noise; an in-process
        approximation of the missions): heading 7 % gave 3.1 % in flight against A1's 4.9 %
        (10 % gave 9.6 %), depth 5 % gave 3.8 % against A1's 3.6 % (1 cm depth noise alone
        puts ~3 % on the peak of a 1 m step).
    rudder_bias_deg, elevator_trim_deg, pitch_trim_deg : float
        Biases the integrals must trim, degrees (see the module docstring).
    trim_speed : float
        Speed (m/s) at which ``elevator_trim_deg`` and ``pitch_trim_deg`` hold.
    integral_margin : float
        Integral limit = margin × need (≥ 1).
    pitch_path : {"error", "measurement"}
        How the pitch PD sees the desired pitch in the depth loop's feedback: ``"error"``
        (apps/pitch default: derivative of θ_d − θ; the thesis's structure).
    ref_path : {"measurement", "error"}
        How a *reference step* reaches the deflection: ``"measurement"`` — the heading app
        differentiates only the measured rate, and in the depth loop the stepped desired
        pitch would need an elevator impulse, which the ±15° limit removes.
    heading_band_deg, depth_band : float
        Error bands of the trim-time figures (§8 goals: 2°, 0.1 m).
    depth_step, max_pitch_deg : float
        The §9 depth change (m) and the depth app's desired-pitch bound (deg):
        ``Kp_d·step + need ≤ max pitch`` (:func:`depth_saturation`).
    heading_step_deg : float
        The §9 heading change (deg), flown by the sampled-loop check of the overshoot goal.
    tick : float
        The controllers' period (s, the community tick: heading and pitch run every tick).
    model_delay : bool
        Model the sampled loop's delays (one tick of transport plus the hold: 1.5 ticks from
        a measurement to the deflection; the depth loop's desired pitch a further
        ``(depth_tick + tick)/2``) as first-order Padé factors
        (:func:`vehicle.design.sampled.loop_delays`). False: the continuous loop of the thesis.
    nav_latency_s : float
        Age of the navigation data at the controllers beyond the community's tick (s; the
        2003 MOOS posting delays, §12, found by the fit: :mod:`vehicle.sysid.scan`), added to
        the modelled delay from a measurement to the deflection when ``model_delay``.
    desired_rate_tau_s : float
        Time constant (s) of the pitch app's low-pass on the desired-pitch rate the gains are
        flown with (apps/pitch ``desired_rate_tau_s``; 0 = none, the thesis's structure).
    noise_angle_deg, noise_rate_dps, noise_depth, depth_tick, deflection_noise_deg : float
        Sensor noise of the simulator (missions/_base.yaml: 0.1°, 0.1°/s, 0.01 m), the depth
        app's period (s) and the bound on the RMS deflection noise (deg,
        :func:`deflection_noise`; A1 causes 1.0°).
    heading_noise_deg : float
        Bound on the rudder's RMS deflection from sensor noise (deg; :func:`deflection_noise`),
        when it is to be held apart from the elevator's; 0 (default): ``deflection_noise_deg``
        for both fins. The rudder's jitter is a sixth of the elevator's (A1: 0.16° vs 1.02°), so
        one bound for both leaves the heading loop free to pass more noise than the gains it
        replaces — and at the noise floor that is the straight run's heading band.
    depth_noise_m : float
        Bound on the RMS depth (m) the elevator's sensor-noise jitter drives through the closed
        depth loop at the nominal set (:func:`vehicle.design.objective.depth_noise`); 0
        (default): none. The fin-jitter bound alone leaves the loop free to trade a little
        less jitter for a much softer depth hold (a pitch loop at its search floor): at the
        noise floor that softness is the straight run's depth band.
    trim_s : float
        Trim-time requirement (s) at the nominal set (the mission speed, where a mission
        starts with its biases untrimmed): the heading and depth errors that the biases above
        cause, switched on at t = 0, stay within the residual after this time
        (:func:`trim_disturbance`). It outweighs the other goals
        (:data:`vehicle.design.objective.TRIM_WEIGHT`): a slow trim is seen in every flown
        figure of a mission's first minutes, a few % more overshoot only in its steps. 0
        (default): no requirement.
    objective : dict
        What each loop maximises: ``"trim"`` — minimise the time
        after which the error the loop's bias causes (switched on at t = 0) stays within the
        residual of :func:`trim_disturbance`, at the nominal set; ``"integral"`` (heading and
        depth default) — the integral action, i.e. minimise the integrated error of a constant input
        disturbance (heading: ``d/Ki``; depth: ``d/(Kp_θ Ki_d)``), or ``"sigma"`` — the
        decay rate σ of the slowest closed-loop mode at the nominal set.
        Pitch (no integral): ``"sigma"``.
    """

    zeta_slow: float = 0.7
    zeta_all: float = 0.35
    slow_band: float = 1.0
    gain_margin: float = 2.0
    phase_margin_deg: float = 45.0
    overshoot: dict = field(default_factory=lambda: dict(DEFAULT_OVERSHOOT))
    rudder_bias_deg: float = 8.0
    elevator_trim_deg: float = 0.9
    pitch_trim_deg: float = 0.0
    trim_speed: float = 1.5
    integral_margin: float = 1.25
    pitch_path: str = "error"
    ref_path: str = "measurement"
    heading_band_deg: float = 2.0
    depth_band: float = 0.1
    depth_step: float = 1.0
    heading_step_deg: float = 20.0
    max_pitch_deg: float = 15.0
    noise_angle_deg: float = 0.1
    noise_rate_dps: float = 0.1
    noise_depth: float = 0.01
    depth_tick: float = 0.2
    tick: float = 0.1
    model_delay: bool = True
    nav_latency_s: float = 0.0
    desired_rate_tau_s: float = 0.0
    deflection_noise_deg: float = 1.0
    heading_noise_deg: float = 0.0
    depth_noise_m: float = 0.0
    trim_s: float = 0.0
    objective: dict = field(default_factory=lambda: dict(DEFAULT_OBJECTIVE))

    def __post_init__(self) -> None:
        checks = (
            (0.0 < self.zeta_slow < 1.0, "zeta_slow must be in (0, 1)"),
            (0.0 <= self.zeta_all < 1.0, "zeta_all must be in [0, 1)"),
            (self.slow_band > 0.0, "slow_band must be positive (rad/s)"),
            (self.gain_margin >= 1.0, "gain_margin must be >= 1 (a ratio)"),
            (0.0 <= self.phase_margin_deg < 90.0, "phase_margin_deg must be in [0, 90)"),
            (all(k in ("heading", "depth") and 0.0 < v < 10.0
                 for k, v in self.overshoot.items()),
             "overshoot: fractions in (0, 10) for heading and/or depth"),
            (self.integral_margin >= 1.0, "integral_margin must be >= 1"),
            (self.trim_speed > 0.0, "trim_speed must be positive (m/s)"),
            (abs(self.rudder_bias_deg) * self.integral_margin < 15.0,
             "rudder_bias_deg × integral_margin must stay below the 15° rudder limit"),
            (self.pitch_path in tm.PATHS and self.ref_path in tm.PATHS,
             f"pitch_path and ref_path: one of {', '.join(tm.PATHS)}"),
            (min(self.depth_step, self.max_pitch_deg, self.depth_tick, self.heading_step_deg,
                 self.deflection_noise_deg) > 0.0,
             "depth_step, max_pitch_deg, depth_tick, heading_step_deg, deflection_noise_deg "
             "must be positive"),
            (self.heading_noise_deg >= 0.0, "heading_noise_deg must be >= 0 (0: none)"),
            (self.depth_noise_m >= 0.0, "depth_noise_m must be >= 0 (m; 0: none)"),
            (0.0 <= self.nav_latency_s <= 5.0, "nav_latency_s must be in [0, 5] s"),
            (0.0 <= self.trim_s <= 3600.0, "trim_s must be in [0, 3600] s (0: off)"),
            (0.0 <= self.desired_rate_tau_s <= 10.0,
             "desired_rate_tau_s must be in [0, 10] s"),
            (0.0 < self.tick <= self.depth_tick,
             "tick must be positive and not above depth_tick (s)"),
            (min(self.noise_angle_deg, self.noise_rate_dps, self.noise_depth) >= 0.0,
             "noise levels must be >= 0"),
            (set(self.objective) == set(LOOP_ORDER)
             and all(v in OBJECTIVES for v in self.objective.values())
             and self.objective["pitch"] == "sigma",
             f"objective: one of {', '.join(OBJECTIVES)} per loop (pitch: sigma)"),
        )
        for ok, msg in checks:
            if not ok:
                raise ValueError(f"tune goals: {msg}")


def integral_limits(goals: TuneGoals, pitch_kp: float, speeds) -> tuple[float, float]:
    """(heading, depth) integral-term bounds (rad) = margin × need (module docstring).

    Parameters
    ----------
    goals : TuneGoals
    pitch_kp : float
        Pitch loop Kp (rad/rad).
    speeds : iterable of float
        Speeds of the sets (m/s); the depth need is taken at the slowest.
    """
    h = goals.integral_margin * trim.heading_integral_need(math.radians(goals.rudder_bias_deg))
    scale = (goals.trim_speed / min(speeds)) ** 2
    need = trim.depth_integral_need(pitch_kp, math.radians(goals.elevator_trim_deg) * scale,
                                  math.radians(goals.pitch_trim_deg) * scale)
    return h, goals.integral_margin * need


def trim_disturbance(name: str, gains, goals: TuneGoals, U: float) -> tuple[float, float]:
    """``(d, residual)`` of the trim-time goal for loop ``name`` at speed ``U`` (m/s).

    ``d`` is the constant bias after the actuator (rad) the loop's integral must take up:
    heading, the rudder bias ``rudder_bias_deg`` (a zero offset: the same angle at every
    speed); depth, the trim elevator and the trim pitch as one elevator bias
    ``|δe_t| + |θ_t|`` (the pitch trim converted at a unit pitch gain, so that the figure does
    not depend on the pitch gains being tuned), scaled as ``(trim_speed/U)²``. ``residual``
    (output units: rad of heading, m of depth) is the sensor's noise (``noise_angle_deg``,
    ``noise_depth``): a trim left below it cannot be told from the noise in any flown figure;
    at least 5 % of the §8 band so that a noiseless simulator still has a finite goal.
    """
    if name == "heading":
        d = math.radians(goals.rudder_bias_deg)
        return d, math.radians(max(goals.noise_angle_deg, 0.05 * goals.heading_band_deg))
    if name != "depth":
        raise ValueError(f"trim of loop {name!r}: expected heading or depth")
    scale = (goals.trim_speed / U) ** 2
    d = (abs(math.radians(goals.elevator_trim_deg)) + abs(math.radians(goals.pitch_trim_deg)))
    return d * scale, max(goals.noise_depth, 0.05 * goals.depth_band)


def deflection_noise(name: str, gains, goals: TuneGoals) -> float:
    """RMS deflection (deg) caused by white sensor noise, one sample per controller tick.

    Heading (rudder): ``Kp ψ̃`` and ``Kd r̃``. Depth (elevator, pitch PD inside the depth
    loop): ``Kp_θ θ̃``, ``Kd_θ q̃``, ``Kp_θ Kp_d d̃`` and the pitch app's desired-pitch rate — a
    finite difference of θ_d over one depth tick, ``Kd_θ Kp_d √2 d̃ / T_d``, by far the largest
    term. Independent terms add in quadrature. With the pitch app's low-pass on that rate
    (``desired_rate_tau_s`` τ > 0; :func:`rate_filter_factor`) the last term is multiplied by
    ``√((1 − a)²/(1 + a))``, ``a = e^{−T_d/τ}``.

    Returns
    -------
    float
        Degrees RMS. A1: 0.16° (rudder), 1.02° (elevator); B: 0.15°, 0.60°.
    """
    a = math.radians(goals.noise_angle_deg)
    r = math.radians(goals.noise_rate_dps)
    if name == "heading":
        g = gains.heading
        return math.degrees(math.hypot(g.kp * a, g.kd * r))
    if name != "depth":
        raise ValueError(f"deflection noise of loop {name!r}: expected heading or depth")
    p, d = gains.pitch, gains.depth
    n = goals.noise_depth
    terms = (p.kp * a, p.kd * r, p.kp * d.kp * n,
             p.kd * d.kp * math.sqrt(2.0) * n / goals.depth_tick
             * rate_filter_factor(goals.depth_tick, goals.desired_rate_tau_s))
    return math.degrees(math.sqrt(sum(x * x for x in terms)))


def rate_filter_factor(period: float, tau: float) -> float:
    """RMS gain of the low-pass ``y_k = a y_{k−1} + (1 − a) x_k`` (``a = e^{−P/τ}``,
    :func:`vehicle.control.lowpass_step`) on the finite difference ``x_k ∝ n_k − n_{k−1}`` of
    white noise: ``√((1 − a)²/(1 + a))`` (the difference's lag-one covariance is −½ its
    variance, so ``Σ a^{i+j} cov = 2/(1 + a)`` against 2 unfiltered). 1 for ``τ = 0``.

    Parameters
    ----------
    period : float
        Sample period P of the differenced signal (the depth tick), s, > 0.
    tau : float
        Filter time constant, s (≥ 0).
    """
    if not period > 0.0 or tau < 0.0:
        raise ValueError(f"rate_filter_factor: period must be > 0 and tau >= 0 (got {period}, "
                         f"{tau})")
    if tau == 0.0:
        return 1.0
    a = math.exp(-period / tau)
    return math.sqrt((1.0 - a) ** 2 / (1.0 + a))


def depth_saturation(gains, goals: TuneGoals) -> float:
    """Desired pitch at the start of the §9 depth step over its bound (≤ 1: not saturated).

    ``(Kp_d·depth_step + need)/max_pitch`` with the trim need of the module docstring at
    ``trim_speed``. Past 1 the depth app clamps θ_d, the integral winds up and the linear
    figures no longer describe the step.
    """
    need = trim.depth_integral_need(gains.pitch.kp, math.radians(goals.elevator_trim_deg),
                                  math.radians(goals.pitch_trim_deg))
    return (gains.depth.kp * goals.depth_step + need) / math.radians(goals.max_pitch_deg)
