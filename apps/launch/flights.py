"""Short missions the design tools fly with the apps in this process (:mod:`apps.launch.inproc`).

- :func:`fly`: a mission (file or name, ``-D`` overrides) flown in-process, the variables the
  figures need recorded in memory; the logger only if asked.
- :class:`StepCheck`: the tuner's check of its overshoot goals (``auv design --tune``, ``auv
  forward-design``): the goals' §9 heading and depth steps flown by the apps with a gain set on
  each tuning set — the simulator on that linear set, noise-free, no faults, from the trim at
  280° and 4 m — as :func:`vehicle.design.search.tune`'s ``sampled`` check. The community that
  flies it is the one every mission flies: nothing of it is emulated.
- :func:`flown_overshoot`: the largest overshoot past a changed goal in a flown log.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import shutil
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import yaml

from apps.launch.inproc import launch_inproc
from apps.launch.mission import load_mission, override
from apps.launch.summary import goal_steps

__all__ = ["RECORD", "FlightError", "fly", "StepCheck", "flown_overshoot", "gain_overrides"]

#: What the design tools' figures read from a flight.
RECORD = ("NAV_HEADING", "NAV_DEPTH", "NAV_PITCH", "DESIRED_PITCH", "HELM_LEG", "MISSION_DONE",
          "HEADING_CONTROL", "DEPTH_CONTROL", "PITCH_CONTROL", "HELM_ALLSTOP")


class FlightError(RuntimeError):
    """A flight that did not finish its plan (the message says why)."""


def fly(mission: str, overrides: list[str], out: Path, *, logger: bool = False,
        rrd: bool = False, record: tuple[str, ...] = RECORD):
    """Fly ``mission`` in this process; returns ``(RunResult, recorded Log)``.

    Parameters
    ----------
    mission, overrides:
        As ``auv launch MISSION -D …`` (raises :class:`apps.launch.mission.MissionError`).
    out:
        Run folder.
    logger, rrd:
        Keep the mission's logger (its ``.alog``; the ``.rrd`` too with ``rrd``); without it
        the other apps fly exactly as with it (none of them reads its posts).

    Raises
    ------
    FlightError
        The mission did not finish (MISSION_DONE true) or an app failed.
    """
    m = load_mission(mission, overrides)
    if not logger:
        m = dataclasses.replace(m, apps=tuple(a for a in m.apps if a.kind != "logger"))
    res = launch_inproc(m, out, progress=lambda _line: None, rrd=rrd, record=record)
    if not res.ok:
        raise FlightError(f"{m.name} in {out} did not finish: {res.mission_done or res.ended}"
                          f"{'; ' if res.failures else ''}{'; '.join(res.failures)}")
    return res, res.recorded


def gain_overrides(gains) -> list[str]:
    """``-D`` overrides flying a :class:`vehicle.model.params.GainSet` by its numbers (rad)."""
    out = []
    for loop in ("heading", "pitch", "depth"):
        g = getattr(gains, loop)
        out += [override(f"apps.{loop}.{k}", float(getattr(g, k)))
                for k in ("kp", "kd", "ki", "ki_limit")]
    return out


def flown_overshoot(log, loop: str) -> float:
    """Largest overshoot past a changed goal of ``loop`` in a flown log: degrees of heading or
    metres of depth (:func:`apps.launch.summary.goal_steps`), 0 if no goal changed.

    The goals are the helm's leg markers (``heading_deg``, ``depth_m``); each step runs from
    its leg's marker to the next (the last to MISSION_DONE).
    """
    return max((f.overshoot for _idx, _change, f in goal_steps(log, loop)), default=0.0)


class StepCheck:
    """The overshoot of the goals' heading and depth steps, flown by the apps (module docstring).

    Parameters
    ----------
    vehicle : vehicle.model.params.Vehicle
        The vehicle (its file: actuator, mass, gain sets).
    sets : dict of str to LinearSet
        The tuning sets the steps are flown on (written into a copy of the vehicle file).
    goals : vehicle.design.goals.TuneGoals
        ``heading_step_deg``, ``depth_step``, ``tick``, ``depth_tick``, ``max_pitch_deg``,
        ``desired_rate_tau_s``, ``overshoot`` (the loops checked).
    lead_s, hold_s : float
        Seconds flown before and after the step.
    workdir : Path, optional
        Where the vehicle copy, the mission and the run folders go (default: a temporary
        folder, removed by :meth:`close`).
    workers : int, optional
        Processes that fly the steps of one :meth:`overshoots` call side by side (default:
        the machine's cores, at most 2; 1 flies them here). Each flight is the same whatever
        process flies it (seed 0, no noise), and its run folder is numbered in the order of
        the calls, so the figures and the folders do not depend on it.

    ``check(gains)`` returns ``{loop: overshoot}`` (a fraction of the step, the worst over the
    sets) for each loop of ``goals.overshoot``; a gain set checked before is not flown again.
    """

    H0, D0 = 280.0, 4.0  #: heading (deg) and depth (m) before the steps

    def __init__(self, vehicle, sets: dict, goals, *, lead_s: float = 10.0,
                 hold_s: float = 120.0, workdir: Path | None = None,
                 workers: int | None = None) -> None:
        from vehicle.model.files import with_linear_set

        self._tmp = workdir is None
        self.dir = Path(tempfile.mkdtemp(prefix="auv-steps-")) if workdir is None \
            else Path(workdir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.goals, self.lead_s, self.hold_s = goals, float(lead_s), float(hold_s)
        self.vfile = self.dir / "vehicle.yaml"
        self.names = {}
        src = vehicle.path
        for i, (key, lin) in enumerate(sets.items()):
            self.names[key] = f"check_{i}"
            with_linear_set(src, self.names[key], lin, self.vfile)
            src = self.vfile
        self.mission = self.dir / "step_check.yaml"
        self.mission.write_text(yaml.safe_dump(self._mission(), sort_keys=False))
        self.flights = 0
        self.workers = min(2, os.cpu_count() or 1) if workers is None else max(1, workers)
        self._pool: ProcessPoolExecutor | None = None
        self._checked: dict[tuple, dict[str, float]] = {}

    def _mission(self) -> dict:
        g = self.goals
        leg = {"leg": "hold", "heading_deg": self.H0, "depth_m": self.D0, "thrust_pct": 58.0,
               "duration_s": self.lead_s}
        return {
            "name": "step_check", "vehicle": str(self.vfile), "seed": 0,
            "clock": {"mode": "lockstep", "tick": g.tick},
            "timeout_s": self.lead_s + self.hold_s + 60.0,
            "apps": {
                "sim": {"model": "linear", "set": next(iter(self.names.values())),
                        "start_depth_m": self.D0, "start_heading_deg": self.H0,
                        "start_thrust_pct": 58.0, "faults": "none", "app_tick": 1.0 / g.tick},
                "heading": {"app_tick": 1.0 / g.tick}, "pitch": {"app_tick": 1.0 / g.tick},
                "depth": {"app_tick": 1.0 / g.depth_tick, "max_pitch_deg": g.max_pitch_deg},
                "helm": {"app_tick": 5.0, "required_apps": ["sim", "heading", "pitch", "depth"],
                         "plan": [leg, {"leg": "hold", "duration_s": self.hold_s}]},
            },
        }

    def _flight(self, key: str, gains, loop: str, tau: float | None) -> tuple:
        """What :func:`_fly_step` needs to fly ``loop``'s step on set ``key`` (numbered)."""
        g = self.goals
        step = g.heading_step_deg if loop == "heading" else g.depth_step
        if loop not in ("heading", "depth") or not step > 0:
            raise ValueError(f"step_overshoot: loop {loop!r} with step {step}: expected heading "
                             "or depth and a positive step")
        if key not in self.names:
            raise KeyError(key)
        goal = (override("apps.helm.plan.1.heading_deg", (self.H0 + step) % 360.0)
                if loop == "heading" else override("apps.helm.plan.1.depth_m", self.D0 + step))
        tau = g.desired_rate_tau_s if tau is None else tau
        self.flights += 1
        return (str(self.mission),
                [override("apps.sim.set", self.names[key]), goal,
                 override("apps.pitch.desired_rate_tau_s", float(tau)), *gain_overrides(gains)],
                self.dir / f"flight_{self.flights}", loop, step)

    def overshoots(self, jobs: list[tuple]) -> list[float]:
        """Overshoots (fractions of the goals' steps) of the steps ``jobs``, each ``(key,
        gains, loop, tau)`` as :meth:`step_overshoot`'s arguments, flown by up to
        ``workers`` processes; in the order of ``jobs``."""
        flights = [self._flight(*job) for job in jobs]
        if self.workers < 2 or len(flights) < 2:
            return [_fly_step(*f) for f in flights]
        if self._pool is None:
            # forked from this process: the compiled plant and the imports come along
            ctx = multiprocessing.get_context("fork") if "fork" in \
                multiprocessing.get_all_start_methods() else None
            self._pool = ProcessPoolExecutor(self.workers, mp_context=ctx)
        return list(self._pool.map(_fly_step, *zip(*flights, strict=True)))

    def step_overshoot(self, key: str, gains, loop: str, tau: float | None = None) -> float:
        """Overshoot (fraction of the goals' step) of ``loop``'s step flown on set ``key``
        with ``gains``, the pitch app's desired-rate low-pass ``tau`` (s; default the goals')."""
        return self.overshoots([(key, gains, loop, tau)])[0]

    def __call__(self, gains) -> dict[str, float]:
        seen = tuple(gain_overrides(gains))
        if seen not in self._checked:
            loops = list(self.goals.overshoot)
            got = self.overshoots([(k, gains, loop, None) for loop in loops
                                   for k in self.names])
            n = len(self.names)
            self._checked[seen] = {loop: max(got[i * n:(i + 1) * n])
                                   for i, loop in enumerate(loops)}
        return dict(self._checked[seen])

    def close(self) -> None:
        """Stop the workers; remove the temporary folder (when no ``workdir`` was given)."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
        if self._tmp:
            shutil.rmtree(self.dir, ignore_errors=True)

    def __enter__(self) -> StepCheck:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _fly_step(mission: str, overrides: list[str], out: Path, loop: str, step: float) -> float:
    """One step of :class:`StepCheck` flown (in this process or a worker): its overshoot as a
    fraction of ``step``."""
    _res, log = fly(mission, overrides, out)
    return flown_overshoot(log, loop) / step
