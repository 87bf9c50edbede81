"""The gain tuner's objective (``auv design --tune``): loop models, scoring.

Structure kept (§8, T10.1): heading PID (Kp, Kd, Ki); pitch PD (Kp, Kd, no integral); depth
PI (Kp, Ki, no derivative) closed around the pitch loop with depth ≈ U/s·θ. Loops as in
:mod:`vehicle.design.analysis`; fast polynomial versions in :mod:`vehicle.design.polys`; goals
and requirements in :mod:`vehicle.design.goals`; the search in
:mod:`vehicle.design.search`; the robustness report in :mod:`vehicle.design.robust`.

Score of one loop of a gain set over a list of linear sets (nominal first, then the speed
sets; default C1_0, C1_5, C2_0 and the nominal set carried to 1.0 and 2.0 m/s):

- **merit** (minimised): ``−ln`` of the integral action (heading ``Ki``, depth
  ``Kp_θ·Ki_d``: the integrated error of a constant input disturbance d is d/Ki — the trim
  of the rudder bias and of the buoyancy/pitch trim), or, with ``objective="sigma"``,
  ``−ln σ`` where ``σ = −max Re p`` is the decay rate of the slowest closed-loop mode at the
  nominal set. The pitch loop (no integral) always uses σ.
- **penalty**: the sum over all sets of the normalised violations of: stable; damping
  ``ζ ≥ zeta_slow`` for oscillatory poles slower than ``slow_band`` and ``ζ ≥ zeta_all`` for
  all; gain and phase margins; reference-step overshoot (heading, depth); and, once per gain
  set, the deflection noise bound and the no-saturation condition of the §9 depth step.
- **cost** = merit + 100 · penalty. A design meeting every goal has penalty 0.

Loop model: the thesis's continuous loops with the apps' tick delays as first-order Padé
factors (``TuneGoals.model_delay``, :mod:`vehicle.design.sampled`).
:func:`vehicle.design.search.tune` can further check the overshoot goals on the
sampled loop the apps fly (``sampled=check``, the steps flown by the apps in one process),
which adds the ±15° clip and 15°/s rate limit of the §9 steps and the pitch app's
finite-difference desired-pitch rate.

Why not σ alone (the literal "fast slow poles")? With the PI zero ``−Ki/Kp`` in the flown
reference path, σ can be raised by *lowering* Kp at fixed Ki (σ ≈ Ki/Kp). On model A the
σ-optimal heading loop has a smaller Kp than the integral objective's: a larger heading error
while a rudder bias is taken up, a slower settling of a heading step, and the bias trimmed no
sooner. σ is still reported. The depth loop is held back by its overshoot and
deflection-noise goals, and gets its steady accuracy from an integral limit that holds the trim
rather than from a faster trim mode.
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
)
from vehicle.design.sampled import loop_delays, pade
from vehicle.linear.plane import pitch_state_space, yaw_state_space

__all__ = ["TuneGoals", "BOUNDS", "LOOP_ORDER", "plant_polys", "loop_polys", "SetFigures",
           "goal_delays",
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
    (:func:`vehicle.design.sampled.loop_delays`) when ``goals.model_delay``, else (0, 0)."""
    return loop_delays(goals.tick, goals.depth_tick) if goals.model_delay else (0.0, 0.0)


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
    """

    sigma: float
    penalty: float
    merit: float
    figures: tuple
    broken: tuple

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
    for i, pl in enumerate(plants):
        lp = loop_polys(name, pl, gains, goals.pitch_path, goals.ref_path, depth_delay,
                        goals.desired_rate_tau_s)
        f = set_figures(lp, goals, os_max is not None)
        figs.append(f)
        for k, x in violations(f, goals, os_max).items():
            if x > 0.0:
                pen += x
                broken.append(f"{i}:{k}")
    extra = {}
    if name == "depth":
        extra["saturation"] = max(0.0, depth_saturation(gains, goals) - 1.0)
    if name in ("heading", "depth"):
        extra["noise"] = max(0.0, deflection_noise(name, gains, goals)
                             / goals.deflection_noise_deg - 1.0)
    for k, x in extra.items():
        if x > 0.0:
            pen += x
            broken.append(f"all:{k}")
    sigma = figs[0].poles.sigma
    return LoopScore(float(sigma), float(pen), merit(name, gains, sigma, goals), tuple(figs),
                     tuple(broken))


def merit(name: str, gains, sigma: float, goals: TuneGoals) -> float:
    """The figure the tuner minimises for loop ``name`` (without the penalty).

    ``"sigma"``: ``−ln σ`` (nominal set, rad/s). ``"integral"``: ``ln ∫e dt`` per unit
    constant input disturbance: heading ``−ln Ki`` (the term ``Ki ∫e`` must reach d); depth
    ``−ln(Kp_θ Ki_d)`` (the depth integral must reach the desired pitch ``d/Kp_θ`` at which
    the pitch PD commands the trim elevator), so softening the pitch loop earns nothing.
    ``inf`` where undefined (unstable, or no integral).
    """
    if goals.objective[name] == "integral" and name != "pitch":
        k = gains.heading.ki if name == "heading" else gains.depth.ki * gains.pitch.kp
        return -math.log(k) if k > 0.0 else math.inf
    return -math.log(sigma) if sigma > 0.0 else math.inf
