"""``auv forward-design``: the whole design loop — steps, fit, tune, compare (issue 7 item 3).

``auv forward-design [--truth VEHICLE_OR_SET] [--out DIR] [--json] [-D [MISSION:]KEY=VALUE …]``

Starting from model A and gains A1 (``--start``, ``--gains``), on the simulator running the
truth (default: the nonlinear Caribou; the missions' base adds the field faults — the −6°
rudder zero offset — and sensor noise):

1. fly ``rudder_steps_long`` (+5° and +7° rudder steps of 30 s) and ``elevator_steps`` with A1;
2. identify the yaw plane, then the pitch plane seeded with the mirrored yaw fit (§9.3), both
   on ``auv sysid``'s windows (each step and its recovery while the record stays linear;
   ``--yaw-window-s`` / ``--pitch-window-s`` fit a fixed length of each step instead). The
   thesis's −10/+10/−15/+15° steps of 10 s (``rudder_steps``) pin the nonlinear Caribou's yaw
   poles to ±50–70 % only, which ``auv sysid`` does not trust; the smaller, longer steps pin
   them to ±7 %. The pitch fit holds Z_ẇ at the start model's value: rate data do not see the
   heave equation's scale, and left free it drifts to the fit's floor. A fit the
   identification does not trust stops the design there (exit 1, the fit's report written).
   A fit that ends at a non-physical inertia is moved along the moment scale it cannot see
   (:func:`vehicle.design.forward.rescale_moment`; responses unchanged);
3. carry the fit to the mission speed (the mean forward speed of the step missions' approach
   legs) and to the robustness speeds (``--tune-speeds``) with T9.3's speed law; a plane whose
   fit fails H5's adequacy test (RMS rate error above twice the noise — on the default truth
   the yaw plane, 0.46 against 0.09 deg/s) adds a set with the start model's plane at the
   mission speed, so that the goals hold on both;
4. tune new gains on those sets (H6's :func:`vehicle.design.search.tune`, the thesis's
   loop structure) and write them, with the fitted sets, into a copy of the vehicle file.
   Goals given to the tuner besides its defaults: the integral limits sized for the trim
   rudder, elevator and pitch measured in the step missions' approach legs; the overshoot
   bound of the §8 holding goals over the §9 changes flown (2° of 20°, 0.1 m of 1 m: 10 %);
   the missions' sensor noise, and at most ``--noise-margin`` (0.8) times the fin jitter the
   start gains make of it (at the noise floor that jitter sets the straight-run bands);
   ``--goal KEY=VALUE`` sets any other :class:`vehicle.design.goals.TuneGoals` field.
   The loops are modelled with the missions' 0.1 s tick delays (Padé), and the overshoot goals
   are checked on the §9 steps flown by the apps on every tuning set
   (:class:`apps.launch.flights.StepCheck`: ticks, ±15° clip, 15°/s rate limit, the pitch
   app's desired-pitch difference) — a loop that overshoots there is searched again with a
   tighter polynomial bound;
5. fly ``straight_run`` (400 s; figures over its last 150 s, after ``--settle-s`` 250 s in
   which the integrators take up the trims: the new heading and depth integrals have time
   constants of ~40–60 s, and their tail would otherwise show in bands that are at the
   sensor-noise floor), ``heading_change`` and ``depth_change`` with A1 and with the new
   gains and print the comparison (:mod:`vehicle.design.performance`). Straight-run bands at
   the sensor-noise floor for both gain sets that differ by less than two seed-to-seed spreads
   of the noise's own band are reported as ties (:func:`vehicle.design.performance.verdict`). The
   designed overshoot (continuous, Padé, the step flown on the fitted set) is printed beside
   the flown one, with the missions flown again on the fitted set: that column against the
   flown one is the fitted model's own error.

Every mission flies with the apps in this process (``auv launch --inproc``: the logs the
processes would write, in a fraction of the time).

``--reuse-steps DIR`` identifies from the step missions of an earlier report folder instead of
flying them again.

The report folder (``--out``, default ``runs/forward_design-<time>``) holds the run folders
(logs ``.alog``/``.rrd``; ``step_check/`` and ``on_fit/`` the flights on the fitted sets),
``fit_yaw.json``/``fit_pitch.json`` and their figures, the vehicle copy,
``compare_<mission>.png``, ``forward_design.json`` and ``summary.md``. Progress goes to stderr;
``--json`` prints ``{"A1": {MISSION: {METRIC: value}}, "new": {…}, "gains_new": {…}}``
(plus ``unsettled``, ``report`` and ``wall_time_s``).
"""

from __future__ import annotations

import argparse
import json
import sys

from apps.commands.forward_design.missions import PipelineError, Say
from apps.errors import UsageError
from apps.jsonutil import jsonable as _jsonable
from bus.argtypes import SEED, number

NAME = "forward-design"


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
    p.add_argument("--seed", type=SEED, default=1, help="noise seed of every mission (default 1)")
    p.add_argument("--position-check", action="store_true",
                   help="also the stepper's periodic −10° rudder swing (the other field fault)")
    off = p.add_mutually_exclusive_group()
    off.add_argument("--offset-deg", type=number(-45, 45, units='deg'), default=-6.0, metavar="X",
                     help="rudder zero offset held in the yaw fit (default −6, §9.2)")
    off.add_argument("--estimate-offset", action="store_true",
                     help="fit the rudder zero offset too")
    p.add_argument("--yaw-window-s", type=float,
                   default=None, metavar="S",
                   help="seconds of each rudder step fitted (default: auv sysid's windows, "
                        "each step and its recovery while the record stays linear)")
    p.add_argument("--pitch-window-s", type=float,
                   default=None, metavar="S",
                   help="seconds of each elevator step fitted (default: auv sysid's windows)")
    p.add_argument("--tune-speeds", type=float,
                   nargs="*", default=[1.0, 2.0], metavar="U",
                   help="speeds (m/s) the design must also hold at, besides the mission and "
                        "fit speeds (default 1.0 2.0)")
    p.add_argument("--no-start-plane", action="store_true",
                   help="tune on the fitted sets only, even when a plane's fit is inadequate "
                        "(default: the start model's plane joins the sets then)")
    p.add_argument("--noise-margin", type=float, default=0.8, metavar="F",
                   help="the new gains may pass at most F times the start gains' sensor-noise "
                        "fin jitter (default 0.8)")
    p.add_argument("--desired-rate-tau-s", type=float,
                   default=0.6, metavar="S",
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
    p.add_argument("--straight-s", type=number(0, 1e6, above=True, units='s'),
                   default=400.0, metavar="S",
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
                   help=argparse.SUPPRESS)  # no effect: tuning and flying share this process
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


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
        if getattr(args, name) is not None and not getattr(args, name) > 0:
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


def run(args: argparse.Namespace) -> int:
    """Run the pipeline; print the table (or JSON)."""
    from apps.commands.forward_design.pipeline import pipeline

    _check_args(args)
    say = Say(args.quiet)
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
    from apps.commands.forward_design.report import format_table, roots_text

    print(f"forward design on {doc['truth']} (faults {doc['faults']}, noise on): "
          f"{args.gains} vs new gains '{args.name}'")
    from vehicle.design.performance import NoiseFloor

    floors = {m: NoiseFloor(**f) for m, f in doc.get("floors", {}).items()}
    print(format_table(doc["table"], doc["details"], floors))
    from apps.commands.forward_design.censored import worst_text

    print(f"A1's worst figure relative to the goals: {worst_text(doc)}")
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
              f"{f['rms_after']:.3f} deg/s, poles {roots_text(f['key']['poles'])} rad/s")
    print(f"report: {doc['report']} (summary.md); wall time {doc['wall_time_s']:.0f} s")
    return 0


