"""What ``auv forward-design`` flies and reads back: the missions and their overrides, the
truth the simulator runs, flying one mission, and the figures read off the flown logs; the
progress printer and the error type the other stages share.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from apps.errors import UsageError

#: The step missions flown with the start gains: yaw from the datasheet's long rudder steps
#: (+5° and +7° for 30 s: small enough for the nonlinear Caribou to stay near one linear model,
#: long enough to pin the poles; the thesis's −10/+10/−15/+15° steps of 10 s leave the
#: nonlinear vehicle's poles poorly pinned), pitch from the elevator steps.
STEP_MISSIONS = ("rudder_steps_long", "elevator_steps")
MISSIONS = (*STEP_MISSIONS, "straight_run", "heading_change", "depth_change")


class Say:
    """Progress lines on stderr with the elapsed time."""

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.t0 = time.monotonic()

    def __call__(self, text: str) -> None:
        if not self.quiet:
            sys.stderr.write(f"[forward-design {time.monotonic() - self.t0:6.1f} s] {text}\n")
            sys.stderr.flush()

    @property
    def elapsed(self) -> float:
        return time.monotonic() - self.t0


class PipelineError(RuntimeError):
    """A stage of the pipeline failed (message says which and why)."""


# ----------------------------------------------------------------------------- set-up
def split_set(text: str, what: str) -> tuple[str, str]:
    veh, sep, name = text.rpartition(":")
    if not sep or not veh or not name:
        raise UsageError(f"{what} {text!r}: expected VEHICLE:SET")
    return veh, name


def truth_overrides(args, start_veh) -> tuple[list[str], str]:
    """Overrides that make the simulator fly the truth, and a description of it."""
    from apps.commands.vehicles import resolve_vehicle

    t = args.truth
    if ":" in t and not Path(t).exists():
        vname, set_name = split_set(t, "--truth")
        veh = resolve_vehicle(vname)
        if set_name not in veh.linear_sets:
            raise UsageError(f"--truth {t}: no linear set {set_name!r} in {veh.name} (known: "
                             f"{', '.join(veh.linear_sets)})")
        return ([f"apps.sim.vehicle={veh.path}", "apps.sim.model=linear",
                 f"apps.sim.set={set_name}"], f"linear set {set_name} of {veh.name}")
    if t in start_veh.linear_sets:
        return ([f"apps.sim.vehicle={start_veh.path}", "apps.sim.model=linear",
                 f"apps.sim.set={t}"], f"linear set {t} of {start_veh.name}")
    veh = resolve_vehicle(t)
    return [f"apps.sim.vehicle={veh.path}"], f"nonlinear {veh.name}"


def truth_stepper(args, start_veh) -> tuple[bool, bool]:
    """What the truth's log cannot state but the identification must model: whether its
    rudder stepper makes the position check in the missions' ``field_faults`` (or
    ``--position-check``), and whether its navigation data reach the log late (a ``sensors``
    section with a delay). The timings themselves are found by the fit
    (:mod:`vehicle.sysid.scan`)."""
    from apps.commands.vehicles import resolve_vehicle

    t = args.truth
    if ":" in t and not Path(t).exists():
        veh = resolve_vehicle(split_set(t, "--truth")[0])
    elif t in start_veh.linear_sets:
        veh = start_veh
    else:
        veh = resolve_vehicle(t)
    preset = veh.actuator.presets.get("field_faults")
    check = bool(args.position_check or (preset is not None and preset.position_check))
    sensors = getattr(veh, "sensors", None)
    return check, bool(sensors is not None and sensors.delay > 0.0)


def _step_legs(mission_name: str, overrides: list[str], kind: str) -> list[int]:
    """Indices in the helm's plan of ``mission_name`` (with ``overrides``) of its ``kind``
    legs (``rudder_step``, ``elevator_step``)."""
    from apps.launch.mission import MissionError, load_mission

    try:
        m = load_mission(mission_name, overrides)
    except MissionError as exc:
        raise UsageError(str(exc)) from None
    plan = next(a.config.plan for a in m.apps if a.kind == "helm")
    return [i for i, leg in enumerate(plan) if leg.leg == kind]


def steps_about_trim(mission_name: str, overrides: list[str], trim_deg: float,
                     step_deg: float) -> list[str]:
    """Overrides that fly ``mission_name``'s rudder steps at ``trim_deg ± step_deg``
    alternately (deg, the first one up): steps about the straight-running rudder, as the
    thesis's field steps were (§9.3, steps under 10°), rather than about the command's zero,
    which on a vehicle with a −6° zero offset makes the +5°/+7° steps ±1°."""
    idx = _step_legs(mission_name, overrides, "rudder_step")
    return [f"apps.helm.plan.{i}.rudder_deg="
            f"{trim_deg + (step_deg if k % 2 == 0 else -step_deg):.2f}"
            for k, i in enumerate(idx)]


def elevator_step_sizes(mission_name: str, overrides: list[str], sizes) -> list[str]:
    """Overrides that fly ``mission_name``'s elevator steps at ``sizes`` in turn (deg; none
    when ``sizes`` is empty or ``[0]``): the thesis's usable steps (§9.3, Fig. 9.5: 3° and 5°)
    in place of the mission's 3, 5, 10 and 15°, which on the field twin pitch it 48° and 68°
    in their 10 s and saturate A1's recoveries (docs/field_twin.md)."""
    sizes = [float(d) for d in sizes or ()]
    if not sizes or sizes == [0.0]:
        return []
    idx = _step_legs(mission_name, overrides, "elevator_step")
    return [f"apps.helm.plan.{i}.elevator_deg={sizes[k % len(sizes)]:g}"
            for k, i in enumerate(idx)]


def defines(items: list[str]) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {m: [] for m in MISSIONS}
    for item in items:
        key = item.split("=", 1)[0]
        if ":" in key:
            m, _, rest = item.partition(":")
            if m not in out:
                raise UsageError(f"-D {item}: {m!r} is not one of {', '.join(MISSIONS)}")
            out[m].append(rest)
        else:
            for m in MISSIONS:
                out[m].append(item)
    return out


def durations(args) -> dict[str, list[str]]:
    out = {m: [] for m in MISSIONS}
    out["straight_run"].append(f"apps.helm.plan.0.duration_s={args.straight_s:g}")
    if args.leg_s is not None:
        for m in ("heading_change", "depth_change"):
            out[m] += [f"apps.helm.plan.{i}.duration_s={args.leg_s:g}" for i in range(3)]
    return out


# ----------------------------------------------------------------------------- flying
def fly(mission_name: str, overrides: list[str], run_dir: Path, say) -> Path:
    """Fly one mission with the apps in this process (:func:`apps.launch.inproc.
    launch_inproc`: the logs the processes would write); returns its ``.alog``. Raises
    PipelineError if it did not finish."""
    from apps.launch.inproc import launch_inproc
    from apps.launch.mission import MissionError, load_mission

    try:
        mission = load_mission(mission_name, overrides)
    except MissionError as exc:
        raise UsageError(str(exc)) from None
    tag = f"{run_dir.parent.name}/{run_dir.name}"
    say(f"{tag}: flying {mission_name}")
    res = launch_inproc(mission, run_dir, progress=lambda line: say(f"  {tag}: {line}"))
    if not res.ok:
        raise PipelineError(f"{mission_name} in {run_dir} did not finish: "
                            f"{res.mission_done or res.ended}; {'; '.join(res.failures)}")
    say(f"{tag}: {res.sim_time:.0f} s of mission in {res.wall_time:.1f} s")
    return run_dir / f"{mission.name}.alog"


def load(path: Path):
    from bus.logs import load_log

    return load_log(path)


def signals(log) -> dict:
    from vehicle.sysid.signals import Signal

    return {n: Signal(s.times, s.values, s.sources) for n, s in log.series.items()}


def approach_mean(logs: list, name: str) -> float:
    """Mean of ``name`` over the second half of each log's first leg (closed loop, before any
    step): the cruise speed / trim of the missions."""
    from apps.commands.forward_design.report import legs

    vals = []
    for log in logs:
        lg = legs(log)[0]
        s = log[name]
        m = (s.times >= 0.5 * (lg["t0"] + lg["t1"])) & (s.times < lg["t1"])
        vals.extend(s.values[m].astype(float).tolist())
    if not vals:
        raise PipelineError(f"no {name} samples in the step missions' approach legs")
    return float(sum(vals) / len(vals))


def noise_levels(overrides: list[str]) -> dict:
    """The simulator's sensor noise and the depth app's period in a closed-loop mission, as
    :class:`vehicle.design.goals.TuneGoals` fields."""
    from apps.launch.mission import MissionError, load_mission

    try:
        m = load_mission("straight_run", overrides)
    except MissionError as exc:
        raise UsageError(str(exc)) from None
    apps = {a.kind: a.config for a in m.apps}
    n = apps["sim"].noise
    return {"noise_angle_deg": n.angle_deg, "noise_rate_dps": n.rate_deg_s,
            "noise_depth": n.depth_m, "tick": m.clock.tick,
            "depth_tick": max(1.0 / apps["depth"].app_tick, m.clock.tick)}


def largest_step(overrides: list[str], key: str) -> float:
    """Largest change of the helm's ``key`` goal between legs of a closed-loop mission."""
    from apps.launch.mission import MissionError, load_mission
    from vehicle.design.performance import angle_error_deg

    name = "heading_change" if key == "heading_deg" else "depth_change"
    try:
        m = load_mission(name, overrides)
    except MissionError as exc:
        raise UsageError(str(exc)) from None
    plan = next(a.config.plan for a in m.apps if a.kind == "helm")
    goals = [getattr(leg, key, None) for leg in plan]
    held = []
    for g in goals:
        held.append(g if g is not None else (held[-1] if held else None))
    diffs = [abs(float(angle_error_deg(b, a)) if key == "heading_deg" else b - a)
             for a, b in zip(held, held[1:], strict=False) if a is not None and b is not None]
    step = max(diffs, default=0.0)
    if not step > 0:
        raise UsageError(f"{name}: the plan changes no {key} goal")
    return step


def rate_noise(logs: list) -> float:
    """The rate noise the controllers saw (deg/s RMS, the larger plane's): each logged rate
    against the centred slope of its angle (:mod:`vehicle.sysid.differentiate`, whose own
    noise is taken out in quadrature) over the second half of each log's first leg. A rate
    differenced from 10 Hz attitude (the 2003 sensors, §12) shows √2/Δt times the angle's
    noise, 1.4 deg/s from 0.1°; NaN without rates."""
    from apps.commands.forward_design.report import legs
    from vehicle.sysid.differentiate import with_derived_rates
    from vehicle.sysid.signals import ANGLE_VAR, RATE_VAR

    levels = []
    for plane, rate_var in RATE_VAR.items():
        res = []
        for log in logs:
            sig = signals(log)
            if rate_var not in sig or ANGLE_VAR[plane] not in sig:
                continue
            bare = {k: v for k, v in sig.items() if k != rate_var}
            derived, made = with_derived_rates(bare)
            lg = legs(log)[0]
            a, b = 0.5 * (lg["t0"] + lg["t1"]), lg["t1"]
            s_log, s_der = sig[rate_var], derived[rate_var]
            m = (s_log.times >= a) & (s_log.times < b)
            if m.sum() < 20:
                continue
            ref = np.interp(s_log.times[m], s_der.times, s_der.values.astype(float))
            diff = s_log.values[m].astype(float) - ref
            res.append(max(0.0, float(np.var(diff)) - made[plane].noise ** 2))
        if res:
            levels.append(math.sqrt(float(np.mean(res))))
    return max(levels) if levels else math.nan


def with_seen_rate_noise(noise: dict, logs: list, say) -> dict:
    """``noise`` (:func:`noise_levels`) with the rate noise the step missions' rates show
    (:func:`rate_noise`) when it is more than twice the missions' setting: differenced rates
    (the 2003 sensors) are 14 times noisier than the setting says, while a measured rate
    shows about 1.4 times it (the slope's smoothing of the true rate adds to the difference)."""
    seen = rate_noise(logs)
    if not seen > 2.0 * noise["noise_rate_dps"]:
        return noise
    say(f"tune: the step missions' rates carry {seen:.2f} deg/s of noise (the missions set "
        f"{noise['noise_rate_dps']:g}): the tuner takes the measured one")
    return {**noise, "noise_rate_dps": round(seen, 3)}


def gains_dict(g) -> dict:
    """A GainSet as ``{loop: {kp, kd, ki, ki_limit}}`` (radians)."""
    return {loop: asdict(getattr(g, loop)) for loop in ("heading", "pitch", "depth")}


def finite_or_none(x):
    """JSON-safe number (None for non-finite)."""
    return float(x) if x is not None and math.isfinite(x) else None


def controller_overrides(vfile: Path, desired_rate_tau_s: float) -> list[str]:
    """The mission overrides that fly a design's new gains: the controllers load ``vfile``
    (which holds the set), the pitch app gets the design's desired-rate low-pass (s)."""
    over = [f"apps.{a}.vehicle={Path(vfile).resolve()}" for a in ("heading", "pitch", "depth")]
    over.append(f"apps.pitch.desired_rate_tau_s={desired_rate_tau_s:g}")
    return over
