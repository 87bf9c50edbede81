"""The stages of ``auv forward-design`` (see :mod:`apps.commands.forward_design`).

:func:`pipeline` flies, fits (:mod:`.fit`), tunes (:mod:`.tune`) and compares, writing the
report folder as it goes, and returns the JSON document the command prints from.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from apps.commands.forward_design.fit import ADEQUATE, identify_planes, write_json
from apps.commands.forward_design.missions import (
    STEP_MISSIONS,
    PipelineError,
    Say,
    approach_mean,
    controller_overrides,
    defines,
    durations,
    elevator_step_sizes,
    finite_or_none,
    fly,
    gains_dict,
    largest_step,
    load,
    noise_levels,
    split_set,
    steps_about_trim,
    truth_overrides,
    truth_stepper,
    with_seen_rate_noise,
)
from apps.commands.forward_design.report import (
    CLOSED_LOOP,
    markdown,
    mission_figures,
    plot_compare,
)
from apps.commands.forward_design.tune import nominal_depth_noise, tune_doc, tune_gains
from apps.errors import UsageError
from vehicle.design.flown import DEPTH_BAND_M, HEADING_BAND_DEG

__all__ = ["pipeline", "identify_planes", "tune_gains", "worst_a1", "GOALS", "ADEQUATE"]

#: Rudder step (deg) about the straight-running rudder the yaw steps are flown at on a truth
#: whose stepper makes the position check (its swings fill the recoveries; the held steps
#: must pin the plane, and ±1° about the trim does not).
AUTO_TRIM_STEP_DEG = 2.5
#: The elevator steps flown on such a truth (deg, in turn): the thesis's usable ones (§9.3,
#: Fig. 9.5). The mission's 10° and 15° pitch the field twin 48° and 68° in their 10 s and
#: saturate A1's recoveries: its pitch fit is 38-44 % off T9.3's C sets with them, 22-24 %
#: with 3, 5, 3, 5°. On the default truth the same change put the tuner's pitch Kp at its
#: floor (depth band 0.048 against A1's 0.042 m): there the mission's own are kept.
USABLE_ELEVATOR_STEPS_DEG = (3.0, 5.0)
#: Scale of each figure for "which does A1 do worst": the §8 holding goals (heading 2°, depth
#: 0.1 m; overshoots likewise), T11.1's pitch band of controller B (2.5°) and, for settling,
#: the 60 s the thesis's mission legs allowed before a new goal (half a 120 s leg).
GOALS = {"heading_band_deg": 2.0, "heading_rms_deg": 2.0, "pitch_band_deg": 2.5,
         "pitch_rms_deg": 2.5, "depth_band_m": 0.1, "depth_rms_m": 0.1, "overshoot_deg": 2.0,
         "overshoot_m": 0.1, "settling_s": 60.0}


def worst_a1(table: dict) -> dict:
    """A1's worst figure relative to :data:`GOALS`, and how much the new gains improve it."""
    from vehicle.design.performance import improvement

    best = None
    for mission, figs in table["A1"].items():
        for metric, v in figs.items():
            score = v / GOALS[metric]
            if best is None or score > best[0]:
                best = (score, mission, metric)
    _, mission, metric = best
    a, b = table["A1"][mission][metric], table["new"][mission][metric]
    r = improvement(a, b)
    return {"mission": mission, "metric": metric, "A1": a, "new": b,
            "ratio_value": finite_or_none(r), "ratio": "inf" if math.isinf(r) else f"{r:.2f}x",
            "relative_to_goal": best[0]}


def _fly_on_fit(flights: dict, out: Path, vfile: Path, set_name: str) -> dict:
    """``{gains key: {mission: recorded log}}`` of the heading and depth changes
    (``flights``: ``{gains key: {mission: overrides}}``) flown on linear set ``set_name`` of
    ``vfile`` (run folders under ``out/on_fit``)."""
    from apps.launch.flights import FlightError, fly
    from apps.launch.mission import MissionError

    fit = [f"apps.sim.vehicle={vfile.resolve()}", "apps.sim.model=linear",
           f"apps.sim.set={set_name}"]
    logs: dict = {}
    for key, missions in flights.items():
        for m, over in missions.items():
            try:
                _res, logs.setdefault(key, {})[m] = fly(m, [*over, *fit],
                                                        out / "on_fit" / key / m)
            except MissionError as exc:
                raise UsageError(str(exc)) from None
            except FlightError as exc:
                raise PipelineError(f"{key} {m} on the fitted set: {exc}") from None
    return logs


@contextlib.contextmanager
def _beside(fn, calls: list[tuple]):
    """Run ``fn(*call)`` for each of ``calls`` in order in one forked process while the
    body runs; yields a function that waits for and returns their results (a list). The
    flights are the same in any process (their seed and run folders are given)."""
    if "fork" not in multiprocessing.get_all_start_methods():  # pragma: no cover
        results = [fn(*c) for c in calls]
        yield lambda: results
        return
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool:
        futures = [pool.submit(fn, *c) for c in calls]
        yield lambda: [f.result() for f in futures]


def _out_dir(args) -> Path:
    out = Path(args.out) if args.out else \
        Path("runs") / f"forward_design-{time.strftime('%Y%m%d-%H%M%S')}"
    if out.exists() and any(out.iterdir()):
        raise UsageError(f"--out {out}: the folder exists and is not empty")
    out.mkdir(parents=True, exist_ok=True)
    return out


def pipeline(args, say) -> dict:
    """Fly, fit, tune, compare; write the report folder; return the document."""
    from apps.commands.vehicles import pick, resolve_vehicle
    from vehicle.design.analysis import analyse_loops
    from vehicle.design.forward import robustness_set, tuning_sets
    from vehicle.design.goals import TuneGoals, deflection_noise
    from vehicle.model.files import with_gain_set, with_linear_set
    from vehicle.model.params import VehicleFileError

    vname, set_name = split_set(args.start, "--start")
    veh = resolve_vehicle(vname)
    start = pick(veh.linear_sets, set_name, "linear set", veh)
    gains0 = pick(veh.gain_sets, args.gains, "gain set", veh)
    if args.name in veh.gain_sets:
        raise UsageError(f"--name {args.name}: {veh.name} already has a gain set of that name")
    truth_over, truth_desc = truth_overrides(args, veh)
    per_mission, durs = defines(args.defines), durations(args)
    out = _out_dir(args)
    base = [f"vehicle={veh.path}", f"seed={args.seed}", *truth_over]
    if args.position_check:
        base.append("apps.sim.position_check=true")

    def over(m: str, extra=()) -> list[str]:
        return [*base, *extra, *durs[m], *per_mission[m]]

    say(f"truth: {truth_desc}; start: {veh.name} set {set_name}, gains {args.gains}; "
        f"report folder {out}")
    # 1. step missions
    if args.reuse_steps:
        step_logs = {}
        for m in STEP_MISSIONS:
            path = Path(args.reuse_steps) / "steps" / m / f"{m}.alog"
            if not path.is_file():
                raise UsageError(f"--reuse-steps {args.reuse_steps}: no {path}")
            say(f"steps/{m}: reusing {path}")
            step_logs[m] = load(path)
    else:
        step_logs = {}
        about = args.yaw_step_deg
        if about is None:  # with the swings in every recovery, the held steps must tell
            about = AUTO_TRIM_STEP_DEG if truth_stepper(args, veh)[0] else 0.0
        for m in (STEP_MISSIONS[1], STEP_MISSIONS[0]):  # elevator first: its approach trims
            extra = [f"gains={args.gains}"]
            if m == STEP_MISSIONS[1]:
                want = args.elevator_steps_deg
                if want is None:  # the field vehicle's usable steps (as for the rudder's)
                    want = USABLE_ELEVATOR_STEPS_DEG if truth_stepper(args, veh)[0] else [0.0]
                sizes = elevator_step_sizes(m, over(m, extra), want)
                if sizes:
                    extra += sizes
                    say(f"steps/{m}: elevator steps of "
                        f"{', '.join(e.split('=')[1] for e in sizes)}° (the thesis's usable "
                        f"steps, Fig. 9.5; --elevator-steps-deg 0 flies the mission's own)")
            if m == STEP_MISSIONS[0] and about > 0.0:
                trim = approach_mean([step_logs[STEP_MISSIONS[1]]], "DESIRED_RUDDER")
                extra += steps_about_trim(m, over(m, extra), trim, about)
                say(f"steps/{m}: rudder steps ±{about:g}° about the straight-running rudder "
                    f"command {trim:.2f}° ({', '.join(e.split('=')[1] for e in extra[1:])}°)")
            step_logs[m] = load(fly(m, over(m, extra), out / "steps" / m, say))
    # 2. identification
    stepper = truth_stepper(args, veh)
    fitted, fits, files = identify_planes(step_logs, veh, start, args, out, say, stepper)
    # 3. mission speed, trims, tuning sets
    logs = list(step_logs.values())
    speed_var = "NAV_U" if all("NAV_U" in lg for lg in logs) else "NAV_SPEED"
    U = round(approach_mean(logs, speed_var), 2)
    rudder = abs(approach_mean(logs, "DESIRED_RUDDER"))
    # the duct angle where the truth posts it, else the command (no elevator zero offset)
    elev_var = "ACTUAL_ELEVATOR" if all("ACTUAL_ELEVATOR" in lg for lg in logs) else \
        "DESIRED_ELEVATOR"
    elev = abs(approach_mean(logs, elev_var))
    pitch = abs(approach_mean(logs, "NAV_PITCH"))
    # The heading integral must hold the trim rudder the approach legs needed (or the offset
    # held in the fit, if larger), plus the position check's −1° mean when it is on; the
    # tuner adds its own margin.
    bias = math.ceil(2.0 * (max(rudder, abs(fits["yaw"]["offset_deg"]))
                            + (1.0 if stepper[0] else 0.0))) / 2.0
    say(f"mission speed {U:.2f} m/s ({speed_var}); trims: rudder command {rudder:.2f}°, "
        f"elevator {elev:.2f}°, pitch {pitch:.2f}° -> integral sized for a {bias:.1f}° rudder "
        "bias")
    inadequate = () if args.no_start_plane else \
        tuple(p for p in ("yaw", "pitch") if not fits[p]["adequate"])
    sets = tuning_sets(fitted, veh, U, args.tune_speeds)
    if inadequate:
        # A plane the fit does not describe (H5's adequacy test: RMS rate error > 2 × noise)
        # is not trusted alone: the goals must also hold with the start model's plane.
        k = f"{set_name}_{'_'.join(inadequate)}_{U:.2f}".replace(".", "_")
        sets[k] = robustness_set(fitted, start, veh, U, inadequate)
        say(f"tune: the {' and '.join(inadequate)} fit is inadequate; the goals must also "
            f"hold on {k} (the fit with the start model's {'/'.join(inadequate)} plane)")
    # Fin jitter from sensor noise sets the straight-run bands near the noise floor: ask
    # for less than the start gains cause (by --noise-margin), at the missions' noise.
    noise = noise_levels(over("straight_run", [f"gains={args.gains}"]))
    noise = with_seen_rate_noise(noise, logs, say)
    # the navigation latency the fits found joins the modelled loop delays
    latency = max(fits[p].get("latency_s", 0.0) for p in ("yaw", "pitch"))
    # §8: hold heading within 2° and depth within 10 cm — over the §9 changes flown here
    # (20°, 1 m) that bounds the overshoot at band/step.
    steps = {"heading": largest_step(over("heading_change"), "heading_deg"),
             "depth": largest_step(over("depth_change"), "depth_m")}
    overshoot = {"heading": HEADING_BAND_DEG / steps["heading"],
                 "depth": DEPTH_BAND_M / steps["depth"]}
    g0 = TuneGoals(rudder_bias_deg=bias, elevator_trim_deg=elev, pitch_trim_deg=pitch,
                   trim_speed=U, overshoot=overshoot, depth_step=steps["depth"],
                   heading_step_deg=steps["heading"], nav_latency_s=latency, **noise)
    # per fin: the rudder's own bound (its jitter is a sixth of the elevator's)
    jitter_h = deflection_noise("heading", gains0, g0)
    jitter0 = max(jitter_h, deflection_noise("depth", gains0, g0))
    # the biases a mission starts with must be trimmed out before the straight run's figures
    trim_s = 0.8 * args.settle_s if args.trim_s is None else args.trim_s
    goals = dataclasses.replace(g0, deflection_noise_deg=args.noise_margin * jitter0,
                                heading_noise_deg=args.noise_margin * jitter_h,
                                desired_rate_tau_s=args.desired_rate_tau_s, trim_s=trim_s)
    # ... and for less of the depth motion that jitter drives through the closed loop: less
    # jitter through a softer depth hold can move the vehicle more (the start gains as they
    # fly: without the desired-rate low-pass)
    wander0 = nominal_depth_noise(gains0, next(iter(sets.values())), veh,
                                  dataclasses.replace(goals, desired_rate_tau_s=0.0))
    goals = dataclasses.replace(goals, depth_noise_m=args.noise_margin * wander0)
    if args.goal:
        try:
            goals = dataclasses.replace(goals, **args.goal)
        except (TypeError, ValueError) as exc:
            raise UsageError(f"--goal: {exc}") from None
    say("tune: overshoot at most " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in
                                                 goals.overshoot.items())
        + f"; biases trimmed to the sensor noise within {goals.trim_s:g} s"
        + f"; fin jitter from sensor noise: {args.gains} {jitter0:.2f}° RMS, asking for at "
        f"most {goals.deflection_noise_deg:.2f}° (rudder: {args.gains} {jitter_h:.2f}°, at most "
        f"{goals.heading_noise_deg:.2f}°); depth it drives: {args.gains} {wander0:.3f} m RMS, "
        f"at most {goals.depth_noise_m:.3f} m")
    say(f"tune: {len(sets)} sets ({', '.join(f'{k} U {v.U:.2f}' for k, v in sets.items())})")
    # 4. tuning, then 5a. the A1 closed-loop missions (every mission flies in this process)
    table, details, cl_logs = {"A1": {}, "new": {}}, {"A1": {}, "new": {}}, {}

    def fly_closed(key: str, extra: list[str], flown: dict | None = None) -> None:
        for m in CLOSED_LOOP:
            log = load(flown[m] if flown else fly(m, over(m, extra), out / key / m, say))
            cl_logs.setdefault(m, {})[key if key == "new" else args.gains] = log
            try:
                table[key][m], details[key][m] = mission_figures(m, log, args.settle_s)
            except ValueError as exc:
                raise PipelineError(f"{key} {m}: {exc}") from None
            say(f"{key} {m}: " + ", ".join(f"{n} {v:.3g}" for n, v in table[key][m].items()))

    # the A1 missions do not depend on the tuning: a second process flies them meanwhile
    a1 = [f"gains={args.gains}"]
    with _beside(fly, [(m, over(m, a1), out / "A1" / m, Say(True)) for m in CLOSED_LOOP]) \
            as a1_flown:
        tuned = tune_gains(sets, veh, goals, args.seed, args.tune_maxiter, args.tune_popsize,
                           say, out / "step_check")
        say(f"A1: {', '.join(CLOSED_LOOP)} flown beside the tuning")
        fly_closed("A1", a1, dict(zip(CLOSED_LOOP, a1_flown(), strict=True)))
    new = tuned.gains
    vfile = out / f"{veh.name}_forward.yaml"
    try:
        with_linear_set(veh.path, "fit", fitted, vfile)
        for k, lin in sets.items():
            with_linear_set(vfile, k, lin, vfile)
        with_gain_set(vfile, args.name, new, vfile)
    except (VehicleFileError, OSError) as exc:
        raise PipelineError(f"writing {vfile}: {exc}") from None
    files.append(vfile)
    nominal = next(iter(sets.values()))
    loops = {key: {n: a.as_dict() for n, a in analyse_loops(
        nominal, veh.linear_mass, g, veh.actuator).items()}
        for key, g in (("start", gains0), ("new", new))}
    say("tune: new gains " + "; ".join(
        f"{k} " + ", ".join(f"{n} {v:.4g}" for n, v in d.items())
        for k, d in gains_dict(new).items()))
    # 5b. the new gains' closed-loop missions; meanwhile a second process flies the heading
    # and depth changes again with the simulator on the nominal fitted set (the missions'
    # faults, noise and seed): against the truth's, the fitted model's error
    ctrl_new = controller_overrides(vfile, goals.desired_rate_tau_s)
    again = {key: {m: over(m, extra) for m in ("heading_change", "depth_change")}
             for key, extra in (("A1", [f"gains={args.gains}"]),
                                ("new", [f"gains={args.name}", *ctrl_new]))}
    with _beside(_fly_on_fit, [(again, out, vfile, next(iter(sets)))]) as on_fit_flown:
        fly_closed("new", [f"gains={args.name}", *ctrl_new])
        on_fit = on_fit_flown()[0]
    say(f"flown on the fitted set {next(iter(sets))}: " + ", ".join(
        f"{k} {m}" for k, v in on_fit.items() for m in v))
    for m in CLOSED_LOOP:
        p = plot_compare(m, cl_logs[m], out)
        if p is not None:
            files.append(p)
    from apps.commands.forward_design.report import agreement, noise_floors

    floors = noise_floors(details, noise)
    agree = agreement(veh, nominal, {"A1": gains0, "new": new}, goals, table, on_fit,
                      {"new": goals.desired_rate_tau_s})
    for key, loops_ in agree.items():
        say(f"designed vs flown overshoot, {key}: " + "; ".join(
            f"{lp} " + ", ".join(f"{k} {100 * v:.1f} %" for k, v in row.items())
            for lp, row in loops_.items()))
    from vehicle.design.forward import THESIS_SPEED_SETS, speed_robustness

    rob_sets = {**sets, **{k: veh.linear_sets[k] for k in THESIS_SPEED_SETS
                           if k in veh.linear_sets}}
    rob_gains = {"new": new, **({"B": veh.gain_sets["B"]} if "B" in veh.gain_sets else {})}
    rob = speed_robustness(veh, rob_sets, rob_gains,
                           {"new": goals, "B": dataclasses.replace(goals, desired_rate_tau_s=0.0)})
    unsettled = {k: [m for m, d in details[k].items() if d.get("settled") is False]
                 for k in details}
    notes = [f"{k} did not settle within the band by the end of a leg in: {', '.join(v)} "
             "(settling_s is the leg's length, a lower bound)" for k, v in unsettled.items() if v]
    doc = {"truth": truth_desc, "start_vehicle": veh.name, "start_set": set_name,
           "start_gains": args.gains, "gains_name": args.name,
           "faults": "field_faults (−6° rudder zero offset)" +
                     (" + position check" if stepper[0] else ""),
           "seed": args.seed, "settle_s": args.settle_s, "mission_speed": U,
           "table": table, "details": details, "unsettled": unsettled,
           "gains_new": gains_dict(new), "gains_start": gains_dict(gains0),
           "tune": tune_doc(tuned, goals),
           "tuning_sets": {k: v.U for k, v in sets.items()}, "fits": fits, "loops": loops,
           "worst_a1": worst_a1(table), "report": str(out), "notes": notes,
           "floors": {m: dataclasses.asdict(f) for m, f in floors.items()},
           "desired_rate_tau_s": goals.desired_rate_tau_s, "robustness": rob,
           "agreement": agree}
    doc["wall_time_s"] = say.elapsed
    files += [out / "forward_design.json", out / "summary.md"]
    doc["files"] = [str(Path(f).relative_to(out)) if Path(f).is_relative_to(out) else str(f)
                    for f in files]
    write_json(out / "forward_design.json", doc)
    (out / "summary.md").write_text(markdown(doc))
    say(f"done: report in {out}")
    return doc
