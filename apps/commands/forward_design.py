"""``auv forward-design``: the whole design loop — steps, fit, tune, compare (issue 7 item 3).

``auv forward-design [--truth VEHICLE_OR_SET] [--out DIR] [--json] [-D [MISSION:]KEY=VALUE …]``

Starting from model A and gains A1 (``--start``, ``--gains``), on the simulator running the
truth (default: the nonlinear Caribou; the missions' base adds the field faults — the −6°
rudder zero offset — and sensor noise):

1. fly ``rudder_steps`` and ``elevator_steps`` with A1;
2. identify the yaw plane (windows of ``--yaw-window-s``, default 5 s: the nonlinear Caribou
   loses a third of its speed within 10 s of a −10° rudder step, and one linear model describes
   the first 5 s far better — RMS rate error 0.46 against 1.31 deg/s on the default truth),
   then the pitch plane seeded with the mirrored yaw fit (§9.3; ``--pitch-window-s``, default
   10 s: elevator steps barely slow the vehicle, and the slow pitch pole, ≈ −0.13 rad/s, needs
   the longer window). A fit that ends at a non-physical inertia is moved along the moment
   scale it cannot see (:func:`vehicle.design.forward.rescale_moment`; responses unchanged);
3. carry the fit to the mission speed (the mean forward speed of the step missions' approach
   legs) and to the robustness speeds (``--tune-speeds``) with T9.3's speed law; a plane whose
   fit fails H5's adequacy test (RMS rate error above twice the noise — on the default truth
   the yaw plane, 0.46 against 0.09 deg/s) adds a set with the start model's plane at the
   mission speed, so that the goals hold on both;
4. tune new gains on those sets (H6's :func:`vehicle.design.search.tune`, the thesis's
   loop structure) — in a second process while the A1 closed-loop missions fly (``--serial``:
   one after the other) — and write them, with the fitted sets, into a copy of the vehicle
   file. Goals given to the tuner besides its defaults: the integral limits sized for the trim
   rudder, elevator and pitch measured in the step missions' approach legs; the overshoot
   bound of the §8 holding goals over the §9 changes flown (2° of 20°, 0.1 m of 1 m: 10 %);
   the missions' sensor noise, and at most ``--noise-margin`` (0.8) times the fin jitter the
   start gains make of it (at the noise floor that jitter sets the straight-run bands);
   ``--goal KEY=VALUE`` sets any other :class:`vehicle.design.goals.TuneGoals` field.
   The loops are modelled with the missions' 0.1 s tick delays (Padé), and the overshoot goals
   are checked on the emulated sampled loop (:mod:`vehicle.design.sampled`: ticks, ±15° clip,
   15°/s rate limit, the pitch app's desired-pitch difference) on every tuning set — a loop
   that overshoots there is searched again with a tighter polynomial bound;
5. fly ``straight_run`` (400 s; figures over its last 150 s, after ``--settle-s`` 250 s in
   which the integrators take up the trims: the new heading and depth integrals have time
   constants of ~40–60 s, and their tail would otherwise show in bands that are at the
   sensor-noise floor), ``heading_change`` and ``depth_change`` with A1 and with the new
   gains and print the comparison (:mod:`vehicle.design.performance`). Straight-run bands at
   the sensor-noise floor for both gain sets that differ by less than two seed-to-seed spreads
   of the noise's own band are reported as ties (:func:`vehicle.design.performance.verdict`). The
   designed overshoot (continuous, Padé, sampled) is printed beside the flown one, with the
   missions emulated on the fitted set: that column against the flown one is the fitted
   model's own error.

``--reuse-steps DIR`` identifies from the step missions of an earlier report folder instead of
flying them again.

The report folder (``--out``, default ``runs/forward_design-<time>``) holds the run folders
(logs ``.alog``/``.rrd``), ``fit_yaw.json``/``fit_pitch.json`` and their figures, the vehicle
copy, ``compare_<mission>.png``, ``forward_design.json`` and ``summary.md``. Progress goes to
stderr; ``--json`` prints ``{"A1": {MISSION: {METRIC: value}}, "new": {…}, "gains_new": {…}}``
(plus ``unsettled``, ``report`` and ``wall_time_s``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import asdict
from pathlib import Path

from apps.errors import UsageError
from apps.jsonutil import jsonable as _jsonable

NAME = "forward-design"
STEP_MISSIONS = ("rudder_steps", "elevator_steps")
MISSIONS = (*STEP_MISSIONS, "straight_run", "heading_change", "depth_change")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``auv forward-design``."""
    p.add_argument("--truth", default="caribou_extended", metavar="VEHICLE_OR_SET",
                   help="what the simulator flies: a vehicle (name or path; nonlinear model), "
                        "a linear set of the start vehicle (e.g. C1_3) or VEHICLE:SET "
                        "(default caribou_extended)")
    p.add_argument("--start", default="caribou_extended:A", metavar="VEHICLE:SET",
                   help="vehicle file and linear set to start from (default caribou_extended:A)")
    p.add_argument("--gains", default="A1", help="gain set flown first (default A1)")
    p.add_argument("--name", default="new", help="name of the new gain set (default new)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="report folder (default runs/forward_design-<time>)")
    p.add_argument("--json", action="store_true", help="print the final table as JSON")
    p.add_argument("--seed", type=int, default=1, help="noise seed of every mission (default 1)")
    p.add_argument("--position-check", action="store_true",
                   help="also the stepper's periodic −10° rudder swing (the other field fault)")
    off = p.add_mutually_exclusive_group()
    off.add_argument("--offset-deg", type=float, default=-6.0, metavar="X",
                     help="rudder zero offset held in the yaw fit (default −6, §9.2)")
    off.add_argument("--estimate-offset", action="store_true",
                     help="fit the rudder zero offset too")
    p.add_argument("--yaw-window-s", type=float, default=5.0, metavar="S",
                   help="seconds of each rudder step fitted (default 5)")
    p.add_argument("--pitch-window-s", type=float, default=10.0, metavar="S",
                   help="seconds of each elevator step fitted (default 10)")
    p.add_argument("--tune-speeds", type=float, nargs="*", default=[1.0, 2.0], metavar="U",
                   help="speeds (m/s) the design must also hold at, besides the mission and "
                        "fit speeds (default 1.0 2.0)")
    p.add_argument("--no-start-plane", action="store_true",
                   help="tune on the fitted sets only, even when a plane's fit is inadequate "
                        "(default: the start model's plane joins the sets then)")
    p.add_argument("--noise-margin", type=float, default=0.8, metavar="F",
                   help="the new gains may pass at most F times the start gains' sensor-noise "
                        "fin jitter (default 0.8)")
    p.add_argument("--desired-rate-tau-s", type=float, default=0.6, metavar="S",
                   help="the new gains fly with the pitch app's low-pass of this time constant "
                        "on the desired-pitch rate (0: none, as A1; default 0.6 = three depth "
                        "ticks, corner 1.7 rad/s: at the pitch loop's bandwidth, above the "
                        "depth loop's); the tuner models it")
    p.add_argument("--goal", action="append", default=[], metavar="KEY=VALUE",
                   help="a tuner goal (vehicle.design.goals.TuneGoals field, value as "
                        "YAML), e.g. --goal 'overshoot={heading: 0.1, depth: 0.1}'")
    p.add_argument("--reuse-steps", metavar="DIR", default=None,
                   help="identify from the step missions of an earlier report folder DIR "
                        "instead of flying them")
    p.add_argument("--tune-maxiter", type=int, default=30, metavar="N",
                   help="generations of the tuner's search per stage (default 30)")
    p.add_argument("--tune-popsize", type=int, default=8, metavar="N",
                   help="population factor of the tuner's search (default 8)")
    p.add_argument("--straight-s", type=float, default=400.0, metavar="S",
                   help="length of the straight run (default 400; the mission file has 300)")
    p.add_argument("--settle-s", type=float, default=250.0, metavar="S",
                   help="straight run: seconds left out before the figures (default 250)")
    p.add_argument("--leg-s", type=float, default=None, metavar="S",
                   help="length of each leg of the heading and depth changes (default: the "
                        "mission files' 120 s)")
    p.add_argument("-D", dest="defines", action="append", default=[],
                   metavar="[MISSION:]KEY=VALUE",
                   help="mission override for every mission, or only MISSION's")
    p.add_argument("--serial", action="store_true",
                   help="tune first, then fly (default: the tuner searches in a second "
                        "process while the A1 missions fly)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


class _Say:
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
def _split(text: str, what: str) -> tuple[str, str]:
    veh, sep, name = text.rpartition(":")
    if not sep or not veh or not name:
        raise UsageError(f"{what} {text!r}: expected VEHICLE:SET")
    return veh, name


def _truth(args, start_veh) -> tuple[list[str], str]:
    """Overrides that make the simulator fly the truth, and a description of it."""
    from apps.commands.model import resolve_vehicle

    t = args.truth
    if ":" in t and not Path(t).exists():
        vname, set_name = _split(t, "--truth")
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


def _defines(items: list[str]) -> dict[str, list[str]]:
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


def _durations(args) -> dict[str, list[str]]:
    out = {m: [] for m in MISSIONS}
    out["straight_run"].append(f"apps.helm.plan.0.duration_s={args.straight_s:g}")
    if args.leg_s is not None:
        for m in ("heading_change", "depth_change"):
            out[m] += [f"apps.helm.plan.{i}.duration_s={args.leg_s:g}" for i in range(3)]
    return out


def _goals(items: list[str]) -> dict:
    import yaml

    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise UsageError(f"--goal {item!r}: expected KEY=VALUE")
        try:
            out[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise UsageError(f"--goal {item!r}: {exc}") from None
    return out


def _check_args(args) -> None:
    args.goal = _goals(args.goal)
    for name in ("yaw_window_s", "pitch_window_s", "straight_s"):
        if not getattr(args, name) > 0:
            raise UsageError(f"--{name.replace('_', '-')} must be positive")
    if args.leg_s is not None and not args.leg_s > 0:
        raise UsageError("--leg-s must be positive")
    if not 0 <= args.settle_s < args.straight_s:
        raise UsageError(f"--settle-s {args.settle_s:g} must be in [0, --straight-s "
                         f"{args.straight_s:g})")
    if args.tune_maxiter < 1 or args.tune_popsize < 4:
        raise UsageError("--tune-maxiter must be >= 1 and --tune-popsize >= 4")
    if not args.noise_margin > 0:
        raise UsageError("--noise-margin must be positive")
    if not 0.0 <= args.desired_rate_tau_s <= 10.0:
        raise UsageError("--desired-rate-tau-s must be in [0, 10] s")
    if any(not u > 0 for u in args.tune_speeds):
        raise UsageError("--tune-speeds must be positive speeds (m/s)")


# ----------------------------------------------------------------------------- flying
def _fly(mission_name: str, overrides: list[str], run_dir: Path, say) -> Path:
    """Fly one mission; returns its ``.alog``. Raises PipelineError if it did not finish."""
    from apps.launch.launcher import launch
    from apps.launch.mission import MissionError, load_mission

    try:
        mission = load_mission(mission_name, overrides)
    except MissionError as exc:
        raise UsageError(str(exc)) from None
    tag = f"{run_dir.parent.name}/{run_dir.name}"
    say(f"{tag}: flying {mission_name}")
    res = launch(mission, run_dir, progress=lambda line: say(f"  {tag}: {line}"))
    if not res.ok:
        raise PipelineError(f"{mission_name} in {run_dir} did not finish: "
                            f"{res.mission_done or res.ended}; {'; '.join(res.failures)}")
    say(f"{tag}: {res.sim_time:.0f} s of mission in {res.wall_time:.1f} s")
    return run_dir / f"{mission.name}.alog"


def _load(path: Path):
    from bus.logs import load_log

    return load_log(path)


def _signals(log) -> dict:
    from vehicle.sysid.signals import Signal

    return {n: Signal(s.times, s.values, s.sources) for n, s in log.series.items()}


def _approach_mean(logs: list, name: str) -> float:
    """Mean of ``name`` over the second half of each log's first leg (closed loop, before any
    step): the cruise speed / trim of the missions."""
    from apps.commands.forward_design_report import legs

    vals = []
    for log in logs:
        lg = legs(log)[0]
        s = log[name]
        m = (s.times >= 0.5 * (lg["t0"] + lg["t1"])) & (s.times < lg["t1"])
        vals.extend(s.values[m].astype(float).tolist())
    if not vals:
        raise PipelineError(f"no {name} samples in the step missions' approach legs")
    return float(sum(vals) / len(vals))


def _noise_levels(overrides: list[str]) -> dict:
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


def _largest_step(overrides: list[str], key: str) -> float:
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


def run(args: argparse.Namespace) -> int:
    """Run the pipeline; print the table (or JSON)."""
    from apps.commands.forward_design_pipeline import pipeline

    _check_args(args)
    say = _Say(args.quiet)
    try:
        doc = pipeline(args, say)
    except PipelineError as exc:
        print(f"auv forward-design: {exc}", file=sys.stderr)
        return 1
    if args.json:
        out = {"A1": doc["table"]["A1"], "new": doc["table"]["new"],
               "gains_new": doc["gains_new"], "unsettled": doc["unsettled"],
               "report": doc["report"], "wall_time_s": doc["wall_time_s"]}
        print(json.dumps(out, default=_jsonable))
        return 0
    from apps.commands.forward_design_report import format_table

    print(f"forward design on {doc['truth']} (faults {doc['faults']}, noise on): "
          f"{args.gains} vs new gains '{args.name}'")
    from vehicle.design.performance import NoiseFloor

    floors = {m: NoiseFloor(**f) for m, f in doc.get("floors", {}).items()}
    print(format_table(doc["table"], doc["details"], floors))
    w = doc["worst_a1"]
    print(f"A1's worst figure: {w['mission']} {w['metric']} — improved {w['ratio']} "
          "(target 3x)")
    g = doc["gains_new"]
    if doc.get("desired_rate_tau_s"):
        print(f"new gains fly with the pitch app's desired-rate low-pass "
              f"desired_rate_tau_s = {doc['desired_rate_tau_s']:g} s (A1 without)")
    print("new gains: " + "; ".join(
        f"{k} kp {v['kp']:.4g} kd {v['kd']:.4g} ki {v['ki']:.4g} limit {v['ki_limit']:.4g}"
        for k, v in g.items()))
    for plane in ("yaw", "pitch"):
        f = doc["fits"][plane]
        print(f"{plane} fit: U {f['U']:.2f} m/s, RMS {f['rms_before']:.3f} -> "
              f"{f['rms_after']:.3f} deg/s, poles {f['key']['poles']}")
    print(f"report: {doc['report']} (summary.md); wall time {doc['wall_time_s']:.0f} s")
    return 0


def gains_dict(g) -> dict:
    """A GainSet as ``{loop: {kp, kd, ki, ki_limit}}`` (radians)."""
    return {loop: asdict(getattr(g, loop)) for loop in ("heading", "pitch", "depth")}


def finite_or_none(x):
    """JSON-safe number (None for non-finite)."""
    return float(x) if x is not None and math.isfinite(x) else None
