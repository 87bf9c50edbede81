"""The gain tuner's objective (``auv design --tune``): loop models, scoring.

Structure kept (§8, T10.1): heading PID, pitch PD, depth PI around the pitch loop. The score
of one loop over a list of linear sets is ``cost = merit + 100 · penalty``: the merit is
``−ln`` of the integral action (or ``−ln σ``), the penalty the normalised violations of the
goals (:mod:`vehicle.design.goals`). The terms, the loop model and why not σ alone are in
docs/design.md ("The tuner's objective").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vehicle.design import polys as tm
from vehicle.design import responses
from vehicle.design.analysis import actuator_tf
from vehicle.design.goals import (
    BOUNDS,
    LOOP_ORDER,
    TuneGoals,
    deflection_noise,
    depth_saturation,
    integral_limits,
    trim_disturbance,
)
from vehicle.design.sampled import loop_delays, pade
from vehicle.linear.plane import pitch_state_space, yaw_state_space

__all__ = ["TuneGoals", "BOUNDS", "LOOP_ORDER", "plant_polys", "loop_polys", "SetFigures",
           "goal_delays", "trim_time", "trim_violation", "TRIM_WEIGHT", "depth_noise",
           "set_figures", "LoopScore", "loop_score", "merit", "integral_limits", "PENALTY"]

#: Weight of the constraint violations in the cost.
PENALTY = 100.0


# ---------------------------------------------------------------------------- models
@dataclass(frozen=True)
class _TF:
    num: np.ndarray
    den: np.ndarray


def _delayed(tf, delay: float) -> _TF:
    n, d = pade(delay)
    return _TF(np.convolve(tf.num, n), np.convolve(tf.den, d))


def goal_delays(goals: TuneGoals) -> tuple[float, float]:
    """(inner, depth) delays (s) the loops are modelled with: the sampled loop's averages
    (:func:`vehicle.design.sampled.loop_delays`) when ``goals.model_delay``, else (0, 0),
    the inner one with the navigation data's latency ``goals.nav_latency_s`` (modelled on
    the fin's path, it delays the depth the depth loop sees as much)."""
    if not goals.model_delay:
        return 0.0, 0.0
    inner, depth = loop_delays(goals.tick, goals.depth_tick)
    return inner + goals.nav_latency_s, depth


def plant_polys(lin, mass, actuator, delay: float = 0.0) -> dict[str, tm.PlantPolys]:
    """``{"yaw": ..., "pitch": ...}`` polynomial plants (actuator × plane) of one set.

    ``delay`` (s): the controllers' sample-to-deflection delay, as a first-order Padé factor
    in the actuator channel (so the loop, the reference and the disturbance paths all see it).
    """
    return {
        "yaw": tm.PlantPolys.build(yaw_state_space(lin, mass).tf(),
                                   _delayed(actuator_tf(actuator.rudder), delay), lin.U),
        "pitch": tm.PlantPolys.build(pitch_state_space(lin, mass).tf(),
                                     _delayed(actuator_tf(actuator.elevator), delay), lin.U),
    }


def loop_polys(name: str, plants: dict[str, tm.PlantPolys], gains,
               pitch_path: str = "error", ref_path: str = "measurement",
               depth_delay: float = 0.0, rate_tau: float = 0.0) -> tm.LoopPolys:
    """The ``name`` loop (heading/pitch/depth) of a ``GainSet``-like object on one set.

    ``pitch_path`` is the pitch PD's structure in the depth loop's feedback (it moves the
    depth poles); ``ref_path`` the path of a reference step (step figures only);
    ``depth_delay`` (s) the extra delay of the desired pitch at the pitch app (Padé);
    ``rate_tau`` (s) the pitch app's low-pass on the desired-pitch rate.
    """
    if name == "heading":
        g = gains.heading
        return tm.inner_loop(plants["yaw"], g.kp, g.kd, g.ki, ref_path)
    if name == "pitch":
        g = gains.pitch
        return tm.inner_loop(plants["pitch"], g.kp, g.kd, 0.0, pitch_path)
    if name == "depth":
        p, d = gains.pitch, gains.depth
        return tm.depth_loop(plants["pitch"], (p.kp, p.kd), d.kp, d.ki, d.kd, pitch_path,
                             ref_path, pade(depth_delay) if depth_delay > 0.0 else None,
                             rate_tau)
    raise ValueError(f"unknown loop {name!r}; expected one of {', '.join(LOOP_ORDER)}")


# ---------------------------------------------------------------------------- scoring
@dataclass(frozen=True)
class SetFigures:
    """Fast figures of one loop at one set (grid margins; :mod:`vehicle.design.polys`).

    Attributes
    ----------
    poles : PoleFigures
    gain_margin : float
        Ratio (``inf`` without a phase crossover; 0 when unstable: not computed).
    phase_margin : float
        Degrees.
    step : LoopStepFigures or None
        Reference step (heading, depth; only when stable).
    """

    poles: tm.PoleFigures
    gain_margin: float
    phase_margin: float
    step: responses.LoopStepFigures | None

    @property
    def stable(self) -> bool:
        """All modes decay (structural origin roots excluded)."""
        return self.poles.sigma > 0.0


def set_figures(loop: tm.LoopPolys, goals: TuneGoals, with_step: bool) -> SetFigures:
    """:class:`SetFigures` of a loop (the step only if asked for and the loop is stable)."""
    pf = tm.pole_figures(tm.closed_loop_roots(loop), goals.slow_band)
    if pf.sigma <= 0.0:
        return SetFigures(pf, 0.0, 0.0, None)
    gm, pm = tm.grid_margins(loop.l_num, loop.l_den)
    step = responses.loop_step_figures(loop, t_end=200.0, n=512) if with_step else None
    return SetFigures(pf, gm, pm, step)


def violations(f: SetFigures, goals: TuneGoals, os_max: float | None) -> dict[str, float]:
    """Normalised violations (0 = met) of one loop at one set, by goal name."""
    if not f.stable:
        return {"stable": 10.0 + min(-f.poles.sigma, 10.0)}
    v = {
        "zeta_slow": (goals.zeta_slow - f.poles.zeta_slow) / goals.zeta_slow,
        "zeta_all": (goals.zeta_all - f.poles.zeta_all) / max(goals.zeta_all, 1e-3),
        "gain_margin": (math.log(goals.gain_margin / f.gain_margin) / math.log(2.0)
                        if f.gain_margin > 0.0 else 10.0),
        "phase_margin": ((goals.phase_margin_deg - f.phase_margin)
                         / max(goals.phase_margin_deg, 1.0)),
    }
    if os_max is not None and f.step is not None:
        v["overshoot"] = (f.step.overshoot - os_max) / os_max
    return {k: max(0.0, x) for k, x in v.items()}


#: Horizon of the trim-time response (s) when no ``trim_s`` requirement sets a longer one.
TRIM_HORIZON_S = 600.0


def trim_time(name: str, loop: tm.LoopPolys, gains, U: float, goals: TuneGoals) -> float:
    """Time (s) after which the error of loop ``name``'s bias (switched on at t = 0,
    :func:`vehicle.design.goals.trim_disturbance`) stays within its residual.

    Interpolated between samples; past the horizon ``T`` (``max(600 s, 3 trim_s)``) the
    error still left, ``e_T``, extends it as ``T (1 + ln(e_T/residual))`` so that the search
    sees which of two late trims is closer. Heading and depth only.
    """
    d, residual = trim_disturbance(name, gains, goals, U)
    t_end = max(TRIM_HORIZON_S, 3.0 * goals.trim_s)
    num, char = responses.cancel_origin(loop.d_num, loop.char, "disturbance")
    t, y = responses.step_response(num, char, t_end, 1024, loop.char_roots)
    e = np.abs(d * y)
    out = np.nonzero(e > residual)[0]
    if out.size == 0:
        return 0.0
    k = int(out[-1])
    if k == t.size - 1:
        return t_end * (1.0 + math.log(e[-1] / residual))
    # linear interpolation of the crossing between samples k and k + 1
    frac = (e[k] - residual) / max(e[k] - e[k + 1], 1e-300)
    return float(t[k] + min(max(frac, 0.0), 1.0) * (t[k + 1] - t[k]))


def depth_noise(loop: tm.LoopPolys, gains, goals: TuneGoals) -> float:
    """RMS depth (m) that the elevator's sensor-noise jitter drives through the depth loop.

    The jitter (:func:`vehicle.design.goals.deflection_noise`, one independent sample per
    controller tick ``T``) is taken as white at the elevator, of spectral density ``σ² T``,
    entering where the trim bias does (after the actuator: the depth loop's input-disturbance
    path ``d_num/char``); the figure is ``σ √T ‖d_num/char‖₂``
    (:func:`vehicle.design.responses.h2_norm`). The actuator's lag is left out, so the figure
    is an upper bound, but the depth path is a low-pass far below the actuator's band: the
    ratio between two gain sets is what the goal uses. ``inf`` when the loop is unstable.
    """
    num, char = responses.cancel_origin(loop.d_num, loop.char, "disturbance")
    sigma = math.radians(deflection_noise("depth", gains, goals))
    return sigma * math.sqrt(goals.tick) * responses.h2_norm(num, char)


#: Weight of the trim requirement's violation against the other goals' (each 1 per unit of
#: normalised violation): ten times, so that a search that cannot meet both the trim time and
#: the overshoot goal gives up overshoot (a few % in the steps) before trim time (every figure
#: of a mission's first minutes).
TRIM_WEIGHT = 10.0


def trim_violation(trim: float, goals: TuneGoals) -> float:
    """Weighted lateness ``TRIM_WEIGHT · max(0, t_trim/trim_s − 1)`` of a trim time (s)
    against the ``trim_s`` requirement (0 = met or no requirement)."""
    if goals.trim_s <= 0.0 or not math.isfinite(trim):
        return 0.0
    return TRIM_WEIGHT * max(0.0, trim / goals.trim_s - 1.0)


#: Largest summed normalised violation still counted as every goal met: Nelder–Mead ends on
#: a constraint's edge, a hair (~1e-10) to either side of it.
FEASIBLE_TOL = 1e-9


@dataclass(frozen=True)
class LoopScore:
    """The tuner's measure of one loop of one gain set.

    Attributes
    ----------
    sigma : float
        Decay rate of the slowest mode at the nominal set (rad/s).
    penalty : float
        Sum of normalised violations (0 = every goal met at every set).
    merit : float
        What the objective minimises (:func:`merit`).
    figures : tuple of SetFigures
        One per set, nominal first.
    broken : tuple of str
        ``"<set index>:<goal>"`` for each violated goal (``"all:<goal>"`` for the per-gain-set
        ones).
    trim_s : float
        Trim time of the loop's bias at the nominal set (s, :func:`trim_time`; NaN for the
        pitch loop or an unstable one).
    """

    sigma: float
    penalty: float
    merit: float
    figures: tuple
    broken: tuple
    trim_s: float = math.nan

    @property
    def cost(self) -> float:
        """``merit + 100 · penalty`` (lower is better)."""
        return self.merit + PENALTY * self.penalty

    @property
    def feasible(self) -> bool:
        """Every goal met at every set (a summed violation below :data:`FEASIBLE_TOL` is the
        polish's round-off at a goal's edge, not a miss)."""
        return self.penalty <= FEASIBLE_TOL

    @property
    def min_zeta_slow(self) -> float:
        """Smallest slow-pole damping over the sets."""
        return min(f.poles.zeta_slow for f in self.figures)

    @property
    def min_sigma(self) -> float:
        """Smallest σ over the sets (rad/s)."""
        return min(f.poles.sigma for f in self.figures)


def loop_score(name: str, gains, plants: list[dict], goals: TuneGoals) -> LoopScore:
    """Score loop ``name`` of ``gains`` over ``plants`` (one :func:`plant_polys` per set,
    nominal first): the tuner's objective, usable on any gain set (A1, B, a tuned one)."""
    os_max = goals.overshoot.get(name)
    figs, pen, broken = [], 0.0, []
    depth_delay = goal_delays(goals)[1]
    trim_nominal = math.nan
    for i, pl in enumerate(plants):
        lp = loop_polys(name, pl, gains, goals.pitch_path, goals.ref_path, depth_delay,
                        goals.desired_rate_tau_s)
        f = set_figures(lp, goals, os_max is not None)
        figs.append(f)
        v = violations(f, goals, os_max)
        if i == 0 and f.stable and name in ("heading", "depth"):
            trim_nominal = trim_time(name, lp, gains, pl["yaw"].U, goals)
            v["trim"] = trim_violation(trim_nominal, goals)
        if i == 0 and f.stable and name == "depth" and goals.depth_noise_m > 0.0:
            v["noise_depth"] = max(0.0, depth_noise(lp, gains, goals) / goals.depth_noise_m
                                   - 1.0)
        for k, x in v.items():
            if x > 0.0:
                pen += x
                broken.append(f"{i}:{k}")
    extra = {}
    if name == "depth":
        extra["saturation"] = max(0.0, depth_saturation(gains, goals) - 1.0)
    if name in ("heading", "depth"):
        extra["noise"] = max(0.0, deflection_noise(name, gains, goals)
                             / _noise_bound(name, goals) - 1.0)
    for k, x in extra.items():
        if x > 0.0:
            pen += x
            broken.append(f"all:{k}")
    sigma = figs[0].poles.sigma
    return LoopScore(float(sigma), float(pen), merit(name, gains, sigma, goals, trim_nominal),
                     tuple(figs), tuple(broken), float(trim_nominal))


def _noise_bound(name: str, goals: TuneGoals) -> float:
    """The fin-jitter bound of loop ``name`` (deg): ``heading_noise_deg`` for the rudder when
    set, else ``deflection_noise_deg``."""
    if name == "heading" and goals.heading_noise_deg > 0.0:
        return goals.heading_noise_deg
    return goals.deflection_noise_deg


def merit(name: str, gains, sigma: float, goals: TuneGoals, trim_s: float = math.nan
          ) -> float:
    """The figure the tuner minimises for loop ``name`` (without the penalty).

    ``"trim"``: ``ln t_trim`` (s, :func:`trim_time` at the nominal set, given as ``trim_s``;
    ``inf`` when unstable). ``"sigma"``: ``−ln σ`` (nominal set, rad/s). ``"integral"``:
    ``ln ∫e dt`` per unit constant input disturbance: heading ``−ln Ki`` (the term
    ``Ki ∫e`` must reach d); depth
    ``−ln(Kp_θ Ki_d)`` (the depth integral must reach the desired pitch ``d/Kp_θ`` at which
    the pitch PD commands the trim elevator), so softening the pitch loop earns nothing.
    ``inf`` where undefined (unstable, or no integral).
    """
    if goals.objective[name] == "trim" and name != "pitch":
        return math.log(max(trim_s, 1.0)) if math.isfinite(trim_s) else math.inf
    if goals.objective[name] == "integral" and name != "pitch":
        k = gains.heading.ki if name == "heading" else gains.depth.ki * gains.pitch.kp
        return -math.log(k) if k > 0.0 else math.inf
    return -math.log(sigma) if sigma > 0.0 else math.inf
