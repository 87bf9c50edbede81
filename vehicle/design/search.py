"""The gain search of ``auv design --tune``: stages, differential evolution,
Nelder–Mead polish. Objective and constraints: :mod:`vehicle.design.objective`.

Stages (``cascade``): ``"joint"`` (default: heading, then pitch and depth together, the pitch loop's
goals as constraints) or ``"sequential"`` (heading, pitch, then depth: the literal order; why it
fails on the Caribou sets is in docs/design.md, "The tuner's stages"). Each stage:
``scipy.optimize.differential_evolution`` (Sobol population, fixed seed: the same gains on every
run) over :data:`vehicle.design.objective.BOUNDS`, Ki in log10, then a bounded Nelder–Mead polish.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import differential_evolution, minimize

from vehicle.design.goals import BOUNDS, LOOP_ORDER, TuneGoals, integral_limits
from vehicle.design.objective import PENALTY, LoopScore, goal_delays, loop_score, plant_polys
from vehicle.model.params import GainSet, PIDGains

__all__ = ["CASCADES", "StageResult", "TuneResult", "tune", "tune_stage", "with_values",
           "START"]

CASCADES = {
    "joint": (("heading",), ("pitch", "depth")),
    "sequential": (("heading",), ("pitch",), ("depth",)),
}
#: Gains the other loops hold before their own stage (mid-range, structure of T10.1).
START = GainSet(PIDGains(0.5, 1.0, 0.001, 0.0), PIDGains(0.5, 1.0, 0.0, 0.0),
                PIDGains(0.1, 0.0, 0.001, 0.0))


def _keys(loops: tuple) -> list[tuple[str, str, float, float]]:
    return [(name, k, lo, hi) for name in loops for k, lo, hi in BOUNDS[name]]


def _decode(loops: tuple, x: np.ndarray) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {name: {} for name in loops}
    for (name, k, _lo, _hi), xi in zip(_keys(loops), x, strict=True):
        out[name][k] = float(10.0 ** xi) if k == "ki" else float(xi)
    return out


def _bounds(loops: tuple) -> list[tuple[float, float]]:
    return [(math.log10(lo), math.log10(hi)) if k == "ki" else (lo, hi)
            for _n, k, lo, hi in _keys(loops)]


def with_values(gains: GainSet, values: dict[str, dict[str, float]]) -> GainSet:
    """``gains`` with some loops' gains replaced; keeps pitch ``ki = 0`` and depth ``kd = 0``."""
    for name, vals in values.items():
        if name == "heading":
            gains = replace(gains, heading=replace(gains.heading, **vals))
        elif name == "pitch":
            gains = replace(gains, pitch=replace(gains.pitch, **vals, ki=0.0))
        elif name == "depth":
            gains = replace(gains, depth=replace(gains.depth, **vals, kd=0.0))
        else:
            raise ValueError(f"unknown loop {name!r}; expected one of {', '.join(LOOP_ORDER)}")
    return gains


def stage_cost(loops: tuple, gains: GainSet, plants: list[dict], goals: TuneGoals
               ) -> tuple[float, dict[str, LoopScore]]:
    """Cost of a stage: merit of its last loop + 100 × the penalties of all its loops."""
    scores = {name: loop_score(name, gains, plants, goals) for name in loops}
    pen = sum(s.penalty for s in scores.values())
    return scores[loops[-1]].merit + PENALTY * pen, scores


@dataclass(frozen=True)
class StageResult:
    """One stage: loops tuned, values found, their scores, evaluations and wall time (s)."""

    loops: tuple
    values: dict
    scores: dict
    nfev: int
    seconds: float

    @property
    def feasible(self) -> bool:
        """Every goal met by every loop of the stage at every set."""
        return all(s.feasible for s in self.scores.values())


def tune_stage(loops: tuple, base: GainSet, plants: list[dict], goals: TuneGoals,
               seed: int = 0, maxiter: int = 30, popsize: int = 8,
               progress: Callable[[str], None] | None = None) -> StageResult:
    """Search the gains of ``loops`` with the other loops of ``base`` held.

    Parameters
    ----------
    loops : tuple of str
        E.g. ``("heading",)`` or ``("pitch", "depth")``.
    base : GainSet
    plants : list of dict
        :func:`vehicle.design.objective.plant_polys` per set, nominal first.
    goals : TuneGoals
    seed, maxiter, popsize : int
        ``differential_evolution`` settings (population ``popsize × parameters``).
    progress : callable, optional
        Receives one line per generation and one at the end.
    """
    t0 = time.perf_counter()
    nfev = 0
    label = "+".join(loops)

    def cost(x: np.ndarray) -> float:
        nonlocal nfev
        nfev += 1
        return stage_cost(loops, with_values(base, _decode(loops, np.asarray(x))), plants,
                          goals)[0]

    gen = 0

    def fmt(values: dict) -> str:
        return "; ".join(f"{n} " + ", ".join(f"{k} {v:.4g}" for k, v in vals.items())
                         for n, vals in values.items())

    def callback(intermediate_result) -> None:
        nonlocal gen
        gen += 1
        if progress is not None and (gen % 5 == 0 or gen == 1):
            progress(f"  {label}: generation {gen}: cost {intermediate_result.fun:.4f} "
                     f"({fmt(_decode(loops, intermediate_result.x))})")

    bounds = _bounds(loops)
    res = differential_evolution(cost, bounds, seed=seed, maxiter=maxiter, popsize=popsize,
                                 tol=1e-6, polish=False, callback=callback, init="sobol")
    pol = minimize(cost, res.x, method="Nelder-Mead", bounds=bounds,
                   options={"xatol": 1e-5, "fatol": 1e-7, "maxiter": 150 * len(bounds)})
    x = pol.x if pol.fun <= res.fun else res.x
    values = _decode(loops, x)
    _, scores = stage_cost(loops, with_values(base, values), plants, goals)
    out = StageResult(loops, values, scores, nfev, time.perf_counter() - t0)
    if progress is not None:
        progress(_stage_line(out))
    return out


def _stage_line(st: StageResult) -> str:
    """The line :func:`tune_stage` ends with: gains, σ, goals met, evaluations, time."""
    vals = "; ".join(f"{n} " + ", ".join(f"{k} {v:.4g}" for k, v in vs.items())
                     for n, vs in st.values.items())
    sig = ", ".join(f"{n} sigma {s.sigma:.4g} rad/s" for n, s in st.scores.items())
    ok = ("all goals met" if st.feasible else "goals NOT met: penalty " +
          ", ".join(f"{n} {s.penalty:.3g}" for n, s in st.scores.items()))
    return (f"  {'+'.join(st.loops)}: {vals}; {sig}; {ok}; {st.nfev} evaluations, "
            f"{st.seconds:.1f} s")


#: The loops whose gains each loop's score reads besides its own (the depth loop closes
#: around the pitch loop; heading is alone): a stage searches the same whatever the gains of
#: the other loops held, so stages that do not read each other's can be searched at once.
READS = {"heading": (), "pitch": (), "depth": ("pitch",)}


def _waves(stages: list[tuple]) -> list[list[tuple]]:
    """``stages`` (in cascade order) grouped into runs none of whose stages reads a loop
    tuned by an earlier stage of the same run."""
    waves: list[list[tuple]] = []
    for loops in stages:
        tuned = {n for st in (waves[-1] if waves else ()) for n in st}
        if waves and not any(r in tuned for n in loops for r in READS[n]):
            waves[-1].append(loops)
        else:
            waves.append([loops])
    return waves


def _search(stages: list[tuple], base: GainSet, plants: list[dict], goals: TuneGoals, seed,
            maxiter, popsize, progress, submit) -> tuple[GainSet, dict]:
    """Search ``stages`` in cascade order from ``base``; returns the new base and
    ``{loops: StageResult}``. With ``submit`` (``concurrent.futures.Executor.submit``-like),
    all but the last stage of each :func:`_waves` run go to it while this process searches
    the last: the same results (the stages do not read each other's gains); a stage searched
    elsewhere reports only its final line."""
    results: dict = {}
    for wave in _waves(stages) if submit is not None else [[st] for st in stages]:
        pending = [(loops, submit(tune_stage, loops, base, plants, goals, seed, maxiter,
                                  popsize, None)) for loops in wave[:-1]]
        here = tune_stage(wave[-1], base, plants, goals, seed, maxiter, popsize, progress)
        for loops, fut in pending:
            results[loops] = fut.result()
            if progress is not None:
                progress(_stage_line(results[loops]))
        results[wave[-1]] = here
        for loops in wave:
            base = with_values(base, results[loops].values)
    return base, {loops: results[loops] for loops in stages}


@dataclass(frozen=True)
class TuneResult:
    """A tuned gain set with the outcome of each stage.

    Attributes
    ----------
    gains : GainSet
        Pitch ``ki = 0``, depth ``kd = 0``; integral limits from
        :func:`vehicle.design.objective.integral_limits`.
    stages : tuple of StageResult
    set_names : tuple of str
        Sets the goals were checked at (nominal first).
    goals : TuneGoals
    cascade : str
    seconds : float
        Wall time of the whole search.
    calibration : tuple of dict
        The sampled-loop check (``tune(sampled=...)``): per round the polynomial overshoot
        bounds in force and the flown overshoots of the gains then held (the last entry is
        the result's).
    """

    gains: GainSet
    stages: tuple
    set_names: tuple
    goals: TuneGoals
    cascade: str
    seconds: float
    calibration: tuple = ()

    @property
    def feasible(self) -> bool:
        """All goals met in every stage."""
        return all(s.feasible for s in self.stages)

    def score(self, name: str) -> LoopScore:
        """The final :class:`LoopScore` of loop ``name`` (from the stage that tuned it)."""
        for st in self.stages:
            if name in st.scores:
                return st.scores[name]
        raise KeyError(name)


def _finish(base: GainSet, goals: TuneGoals, sets: dict) -> GainSet:
    h_lim, d_lim = integral_limits(goals, base.pitch.kp, [lin.U for lin in sets.values()])
    return replace(base, heading=replace(base.heading, ki_limit=h_lim),
                   pitch=replace(base.pitch, ki=0.0, ki_limit=0.0),
                   depth=replace(base.depth, kd=0.0, ki_limit=d_lim))


def _stage_values(loops: tuple, gains: GainSet) -> dict:
    return {n: {k: getattr(getattr(gains, n), k) for k, _lo, _hi in BOUNDS[n]} for n in loops}


def _sampled_rounds(check, sets, plants, goals, cascade, seed, maxiter, popsize, progress,
                    rounds, gains, base, stages, submit=None):
    """The sampled-loop check of :func:`tune`: re-search the loops whose flown step
    overshoots, with the polynomial bound scaled by goal/flown. A re-search that does not
    at least halve a loop's excess over its goal is undone and that loop left alone: its
    overshoot comes from what the polynomial bound does not reach (e.g. the clip of the §9
    step or the desired-pitch rate kick of a small one), and chasing it would only starve
    the integral."""
    target = dict(goals.overshoot)
    bound = dict(goals.overshoot)
    active = set(target)
    calibration = []
    got = check(gains)
    for rnd in range(rounds + 1):
        calibration.append({"round": rnd, "bound": dict(bound), "sampled": dict(got)})
        if progress is not None:
            progress("sampled-loop check: " + ", ".join(
                f"{k} overshoot {100 * got[k]:.1f} % (goal {100 * target[k]:.1f} %, "
                f"polynomial bound {100 * bound[k]:.1f} %)" for k in got))
        over = [k for k in active if got[k] > 1.02 * target[k]]
        if not over or rnd == rounds:
            break
        trial = dict(bound)
        for k in over:
            trial[k] *= target[k] / got[k]
        g2 = replace(goals, overshoot=trial)
        redo = [loops for loops in CASCADES[cascade] if any(k in loops for k in over)]
        new_base, redone = _search(redo, base, plants, g2, seed, maxiter, popsize, progress,
                                   submit)
        new_stages = {**stages, **redone}
        new_got = check(_finish(new_base, goals, sets))
        for k in over:
            if new_got[k] - target[k] > 0.5 * (got[k] - target[k]):
                loops = next(lp for lp in CASCADES[cascade] if k in lp)
                new_base = with_values(new_base, _stage_values(loops, base))
                new_stages[loops] = stages[loops]
                active -= set(loops)
                trial = {**trial, **{n: bound[n] for n in loops if n in bound}}
                if progress is not None:
                    progress(f"sampled-loop check: {k}: a tighter bound moved the flown "
                             f"overshoot only to {100 * new_got[k]:.1f} %; kept the previous "
                             f"{' + '.join(loops)} gains (goal missed on the sampled loop)")
        base, stages, bound = new_base, new_stages, trial
        gains = _finish(base, goals, sets)
        got = check(gains)
    return gains, base, stages, calibration


def tune(sets: dict, mass, actuator, goals: TuneGoals | None = None, cascade: str = "joint",
         seed: int = 0, maxiter: int = 30, popsize: int = 8,
         progress: Callable[[str], None] | None = None, sampled=None,
         rounds: int = 3, submit=None) -> TuneResult:
    """Tune the heading PID, pitch PD and depth PI.

    Parameters
    ----------
    sets : dict of str to LinearSet
        Nominal set first, then the speed sets the goals must also hold at.
    mass : LinearMass
    actuator : ActuatorParams
    goals : TuneGoals, optional
    cascade : {"joint", "sequential"}
        Stage order (module docstring).
    seed, maxiter, popsize : int
        Search settings (:func:`tune_stage`).
    progress : callable, optional
        Receives progress lines.
    sampled : callable, optional
        Check the overshoot goals on the sampled loop the apps fly: ``sampled(gains)``
        returns ``{"heading": overshoot, "depth": overshoot}`` (fractions of the goals'
        steps, the worst over ``sets``) of the goals' heading and depth steps flown with
        ``gains`` (e.g. :class:`apps.launch.flights.StepCheck`: the apps themselves, in one
        process). Where a loop's flown step overshoots its goal, its stage is searched again
        with the polynomial model's bound scaled by goal/flown, at most ``rounds`` times.
        The flight adds what the polynomials leave out: the ±15° clip and the 15°/s rate
        limit of the §9 steps, and the pitch app's finite-difference rate of the desired
        pitch. A loop whose flown overshoot does not respond to the tighter bound is left as
        it was (the goal is then reported missed in ``calibration``, not chased by a
        degraded design).
    rounds : int
        Most re-searches per loop.
    submit : callable, optional
        ``submit(fn, *args)`` returning a future (``concurrent.futures.Executor.submit``,
        e.g. a process pool's): stages that do not read each other's gains (:data:`READS`:
        heading beside pitch + depth) are searched at once, one of them here. The same
        gains as without it.
    """
    goals = goals or TuneGoals()
    if cascade not in CASCADES:
        raise ValueError(f"cascade {cascade!r}: expected one of {', '.join(CASCADES)}")
    if not sets:
        raise ValueError("tune: no linear sets given")
    t0 = time.perf_counter()
    plants = [plant_polys(lin, mass, actuator, goal_delays(goals)[0]) for lin in sets.values()]
    if progress is not None:
        progress(f"tuning {', then '.join(' + '.join(lp) for lp in CASCADES[cascade])} over "
                 f"{len(plants)} sets ({', '.join(sets)}) ...")
    base, stages = _search(list(CASCADES[cascade]), START, plants, goals, seed, maxiter,
                           popsize, progress, submit)
    gains = _finish(base, goals, sets)
    calibration = []
    if sampled is not None:
        gains, base, stages, calibration = _sampled_rounds(
            sampled, sets, plants, goals, cascade, seed, maxiter, popsize, progress, rounds,
            gains, base, stages, submit)
    return TuneResult(gains, tuple(stages.values()), tuple(sets), goals, cascade,
                      time.perf_counter() - t0, tuple(calibration))
