"""``auv sysid``: fit the linear plane models to recorded step missions (§9.3, issues 6, 16).

``auv sysid LOG… [--plane yaw|pitch]`` with no other option finds the steps and their
recoveries, chooses the zero offset, the input and the velocity from the data, fits, prints the
defaults it applied, the report and whether the fit can be trusted (exit status 3 when not),
and writes a PNG per plane next to the first log. What the defaults do and every override
(``--window``, ``--offset-deg``, ``--free``, ``--speeds``, ``--out`` ...): docs/sysid.md
("The command"). ``auv sysid --bench`` times a four-window fit on synthetic data instead.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from apps.errors import UsageError
from apps.jsonutil import jsonable as _jsonable
from bus.argtypes import COUNT, number

NAME = "sysid"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``auv sysid``."""
    p.add_argument("logs", nargs="*", metavar="LOG", help=".alog or .rrd files of step missions")
    p.add_argument("--plane", choices=("yaw", "pitch"), default="yaw")
    p.add_argument("--initial", default="caribou_extended:A", metavar="VEHICLE:SET",
                   help="vehicle (name or path) and its linear set to start from "
                        "(default caribou_extended:A)")
    p.add_argument("--out", metavar="FILE", default=None,
                   help="write a copy of the vehicle file with the fitted set added")
    p.add_argument("--name", default="fit", help="name of the fitted set (default fit)")
    off = p.add_mutually_exclusive_group()
    off.add_argument("--offset-deg", type=number(-45, 45, units='deg'), default=None, metavar="X",
                     help="hold the deflection zero offset at X degrees (the duct's true zero "
                          "relative to the command; the field's rudder was -6). Default: "
                          "estimated, unless the vehicle file marks it measured")
    off.add_argument("--estimate-offset", action="store_true", default=None,
                     help="fit the zero offset even where the vehicle file marks it measured")
    p.add_argument("--window", action="append", default=[], metavar="T0:T1",
                   help="a window by hand, seconds of log time (repeatable; replaces the "
                        "step rules)")
    p.add_argument("--window-s", type=float,
                   default=None, metavar="S",
                   help="seconds of each step to use (default: the whole step; its first "
                        "10 s and the rest while the record stays linear)")
    p.add_argument("--after-s", type=float, default=None, metavar="S",
                   help="use up to S seconds of the closed-loop recovery after each step "
                        "(0: the step only; default: up to 60 s while the record stays "
                        "linear — speed, fin saturation, surface, roll)")
    lat = p.add_mutually_exclusive_group()
    lat.add_argument("--delay-s", type=float, default=0.0, metavar="T",
                     help="input latency: the duct angle reaches the plant T s after the "
                          "logged command times (default 0; |T| <= 0.05)")
    lat.add_argument("--estimate-delay", action="store_true",
                     help="fit the input latency too")
    p.add_argument("--latency-s", type=float, default=None, metavar="S",
                   help="the navigation data were logged S s after the commands they answer "
                        "(the 2003 MOOS posting delays, §12). Default 0, but a fit that is "
                        "refused or leaves well above the noise is fitted again with the "
                        "latency found over 0-0.4 s, kept when it explains the record better")
    p.add_argument("--find-latency", action="store_true",
                   help="find the navigation latency by the fit over 0-0.4 s")
    chk = p.add_mutually_exclusive_group()
    chk.add_argument("--position-check", action="store_true", default=None,
                     help="the rudder stepper makes the vehicle file's position check "
                          "(§11.1); its phase is found by the fit unless --check-phase-s "
                          "holds it. Default: a yaw fit that is refused or leaves well above "
                          "the noise is fitted again with the check, kept when it explains "
                          "the record clearly better")
    chk.add_argument("--no-position-check", dest="position_check", action="store_false",
                     help="never model the position check")
    p.add_argument("--check-phase-s", type=float, default=None, metavar="S",
                   help="log time of the position checks, modulo their period (s)")
    p.add_argument("--method", choices=("lsq", "nelder-mead"), default="lsq",
                   help="least squares with the Jacobian (default) or the thesis's simplex")
    p.add_argument("--max-iter", type=COUNT, default=None, metavar="N",
                   help="iteration limit (lsq: evaluations, default 200; simplex: 3000)")
    vel = p.add_mutually_exclusive_group()
    vel.add_argument("--use-velocity", action="store_true", default=None,
                     help="add the DVL body velocity (NAV_V / NAV_W) to the cost (default: "
                          "when logged and the fitted model explains it)")
    vel.add_argument("--no-velocity", dest="use_velocity", action="store_false",
                     help="fit the rate alone")
    p.add_argument("--velocity-weight", type=number(0, 1e6), default=None, metavar="W",
                   help="weight of the velocity error, deg/s per m/s (default: the ratio of "
                        "the rate and velocity noise levels seen in the data)")
    p.add_argument("--free", nargs="+", default=[], metavar="NAME",
                   help="also fit these (e.g. Izz, which then no longer follows N_dr)")
    p.add_argument("--fix", nargs="+", default=[], metavar="NAME[=VALUE]",
                   help="hold these (at VALUE, SI units; offset in degrees; Z0, the pitch "
                        "plane's constant heave force fitted by default, in N: --fix Z0 "
                        "holds it at 0, a neutral vehicle)")
    p.add_argument("--prior-weight", type=float, default=0.3, metavar="W",
                   help="pull toward the initial model: a 100%% change of every parameter "
                        "costs W times the rate noise of RMS error (default 0.3; 0 = none)")
    p.add_argument("--speeds", type=number(0, 20, above=True, units='m/s'),
                   nargs="+", default=[], metavar="U",
                   help="also write the fitted set carried to these speeds (m/s)")
    p.add_argument("--speed-law", choices=("thesis", "buildup"), default="thesis",
                   help="speed dependence for carrying sets (default: T9.3's)")
    p.add_argument("--fit-speed", type=number(0, 20, above=True, units='m/s'),
                   default=None, metavar="U",
                   help="U of the fit (default: mean logged forward speed)")
    p.add_argument("--no-carry", action="store_true",
                   help="use the initial set's values as they are at the fit speed")
    p.add_argument("--pitch-from-yaw", action="store_true",
                   help="pitch: start from the mirror image of the initial set's yaw plane "
                        "(seed the pitch fit with a yaw fit, §9.3)")
    p.add_argument("--initial-velocity", choices=("measured", "fit"), default="measured",
                   help="each window's initial sway/heave velocity: the logged NAV_V / NAV_W "
                        "(default) or fitted, tied to the logged one by its standard error")
    p.add_argument("--initial-state", choices=("measured", "fit"), default="measured",
                   help="each window's whole initial state (velocity, rate, and pitch angle): "
                        "from the log (default) or fitted, the velocity and angle tied to the "
                        "logged ones by their standard errors")
    p.add_argument("--about-trim", action="store_true",
                   help="pitch: start each window about the log's trim (NAV_W, NAV_PITCH and "
                        "DESIRED_ELEVATOR before the steps) rather than w = θ = δe = 0, where "
                        "the linear model is not at rest on a vehicle trimmed at an angle of "
                        "attack (exact when every step starts from that trim; the fitted "
                        "heave force Z0 makes any trim a rest point without it)")
    p.add_argument("--input", choices=("auto", "model", "actual"), default="auto",
                   help="duct angle: logged ACTUAL_* referred to the command's zero, or the "
                        "actuator model of DESIRED_* (default auto: ACTUAL_* when logged)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    plot = p.add_mutually_exclusive_group()
    plot.add_argument("--plot", metavar="DIR", default=None,
                      help="write sysid_<plane>.png, the fit's progress and a Rerun recording "
                           "sysid_<plane>.rrd into DIR (default: the PNG next to the first "
                           "log, with the text report)")
    plot.add_argument("--no-plot", action="store_true", help="no figures")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--bench", action="store_true",
                   help="time a four-window fit on synthetic data and exit")


def _split_initial(text: str) -> tuple[str, str]:
    veh, sep, set_name = text.rpartition(":")
    if not sep or not veh or not set_name:
        raise UsageError(f"--initial {text!r}: expected VEHICLE:SET, e.g. caribou_extended:A")
    return veh, set_name


def _parse_windows(items: list[str]) -> tuple:
    out = []
    for item in items:
        a, sep, b = item.partition(":")
        try:
            t0, t1 = float(a), float(b)
        except ValueError:
            raise UsageError(f"--window {item!r}: expected T0:T1 in seconds of log time, e.g. "
                             "120:165") from None
        if not sep or not t1 > t0:
            raise UsageError(f"--window {item!r}: expected T0:T1 with T1 after T0")
        out.append((t0, t1))
    return tuple(out)


def _parse_fix(items: list[str]) -> dict:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not name:
            raise UsageError(f"--fix {item!r}: expected NAME or NAME=VALUE")
        if sep:
            try:
                out[name] = float(value)
            except ValueError:
                raise UsageError(f"--fix {item!r}: {value!r} is not a number") from None
        else:
            out[name] = None
    return out


def _load(paths: list[str]) -> list[tuple[str, dict]]:
    from bus.logs import load_log
    from bus.logs.types import LogError
    from vehicle.sysid.signals import Signal

    logs = []
    for path in paths:
        try:
            log = load_log(path)
        except LogError as exc:
            raise UsageError(str(exc)) from None
        signals = {name: Signal(s.times, s.values, s.sources) for name, s in log.series.items()}
        logs.append((Path(path).name, signals))
    return logs


class _Progress:
    """Progress lines on stderr, at most a few per second."""

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.last = 0.0
        self.tty = sys.stderr.isatty()

    def __call__(self, stage: str, info: dict) -> None:
        if self.quiet:
            return
        now = time.monotonic()
        if stage == "windows":
            ws = info["windows"]
            ok = sum(w.accepted for w in ws)
            self._line(f"windows: {ok} of {len(ws)} accepted", final=True)
            for w in ws:
                if not w.accepted:
                    self._line(f"  rejected {w.label}: {w.rejected}", final=True)
        elif stage == "scan":
            self._line(f"fitting again: {info['what']}…", final=True)
        elif stage == "accel":
            self._line("initial angular acceleration: fitting each window…", final=True)
        elif stage == "fit":
            if info["iteration"] == 1 or now - self.last > 0.25:
                self.last = now
                self._line(f"fit: iteration {info['iteration']}, {info['nfev']} evaluations, "
                           f"RMS rate error {info['rms']:.4f} deg/s")
        elif stage == "done":
            self._line(f"fit: done, RMS rate error {info['rms']:.4f} deg/s", final=True)

    def _line(self, text: str, final: bool = False) -> None:
        if self.tty:
            end = "\n" if final else ""
            sys.stderr.write("\r\x1b[K" + text + end)
        else:
            sys.stderr.write(text + "\n")
        sys.stderr.flush()


def run(args: argparse.Namespace) -> int:
    """Identify the plane; report; write the sets and figures."""
    if args.bench:
        from apps.bench.sysid import run_bench

        run_bench(print)
        return 0
    if not args.logs:
        raise UsageError("give at least one LOG (or --bench)")
    if args.window_s is not None and not args.window_s > 0:
        raise UsageError(f"--window-s {args.window_s}: expected a positive number of seconds")
    if args.after_s is not None and not args.after_s >= 0:
        raise UsageError(f"--after-s {args.after_s}: expected zero or a positive number of "
                         "seconds")
    from vehicle.sysid.problem import DELAY_LIMIT

    if not abs(args.delay_s) <= DELAY_LIMIT:
        raise UsageError(f"--delay-s {args.delay_s}: expected a latency within "
                         f"±{DELAY_LIMIT:g} s")
    if args.prior_weight < 0 or (args.velocity_weight is not None and args.velocity_weight <= 0):
        raise UsageError("--prior-weight must be >= 0 and --velocity-weight > 0")
    from apps.commands.vehicles import pick, resolve_vehicle
    from vehicle.sysid.identify import identify
    from vehicle.sysid.options import Options, SysidError
    from vehicle.sysid.report import to_json, to_text
    from vehicle.sysid.verdict import EXIT_UNTRUSTED

    veh_name, set_name = _split_initial(args.initial)
    veh = resolve_vehicle(veh_name)
    initial = pick(veh.linear_sets, set_name, "linear set", veh)
    opts = Options(plane=args.plane, window_s=args.window_s, after_s=args.after_s,
                   windows=_parse_windows(args.window),
                   delay_s=args.delay_s, estimate_delay=args.estimate_delay, method=args.method,
                   max_iter=args.max_iter, use_velocity=args.use_velocity,
                   velocity_weight=args.velocity_weight, free=tuple(args.free),
                   fix=_parse_fix(args.fix), offset_deg=args.offset_deg,
                   estimate_offset=args.estimate_offset, prior_weight=args.prior_weight,
                   input=args.input, fit_speed=args.fit_speed, carry_initial=not args.no_carry,
                   speed_law=args.speed_law, speeds=tuple(args.speeds),
                   fit_initial_velocity=args.initial_velocity == "fit",
                   fit_initial_state=args.initial_state == "fit",
                   pitch_from_yaw=args.pitch_from_yaw, position_check=bool(args.position_check),
                   check_phase_s=args.check_phase_s, about_trim=args.about_trim,
                   latency_s=None if args.find_latency else (args.latency_s or 0.0))
    if opts.latency_s is not None and opts.latency_s < 0:
        raise UsageError(f"--latency-s {args.latency_s:g}: expected 0 or more seconds")
    logs = _load(args.logs)
    try:
        # what no option fixes, the data decide (vehicle.sysid.choices)
        from vehicle.sysid.choices import identify_choosing_timings

        ident, _ = identify_choosing_timings(
            identify, logs, veh, initial, opts, progress=_Progress(args.quiet or False),
            check=args.position_check is None,
            latency=args.latency_s is None and not args.find_latency)
    except SysidError as exc:
        raise UsageError(str(exc)) from None
    trusted = ident.verdict.ok
    written = _write_sets(args, veh, ident) if args.out and trusted else []
    plots = _figures(args, ident) if not args.no_plot and (args.plot or not args.json) else []
    extra = {"vehicle": veh.name, "initial_set": set_name, "logs": list(args.logs),
             "out": args.out, "name": args.name, "written_sets": written,
             "plots": [str(p) for p in plots]}
    status = 0 if trusted else EXIT_UNTRUSTED
    advice = None
    if not trusted:
        from apps.commands.step_advice import refusal_advice

        advice_obj, advice = refusal_advice(ident, veh.actuator.limit_deg)
        extra["advice"] = {**advice_obj.as_dict(), "text": advice}
    if args.json:
        print(json.dumps(to_json(ident, extra), default=_jsonable))
        return status
    print(f"{veh.name}: {args.plane} plane from {len(logs)} log(s), initial set {set_name}")
    print(to_text(ident))
    for name in written:
        print(f"wrote set {name} to {args.out}")
    if args.out and not trusted:
        print(f"{args.out} not written: the fit is not trusted")
    for p in plots:
        print(f"wrote {p}")
    if advice:
        print(advice)
    print(ident.verdict.line(args.plane))
    return status


def _set_name(base: str, U: float) -> str:
    return f"{base}_{U:.1f}".replace(".", "_").replace("-", "m")


def _write_sets(args, veh, ident) -> list[str]:
    from vehicle.model.files import with_linear_set
    from vehicle.model.params import VehicleFileError

    names = []
    src = veh.path
    try:
        with_linear_set(src, args.name, ident.fitted_set, args.out)
        names.append(args.name)
        for U, lin in ident.speed_sets.items():
            name = _set_name(args.name, U)
            with_linear_set(args.out, name, lin, args.out)
            names.append(name)
    except (VehicleFileError, OSError) as exc:
        raise UsageError(f"--out {args.out}: {exc}") from None
    return names


def _figures(args, ident) -> list[Path]:
    """``--plot DIR``: the PNGs and a Rerun recording there; by default the plane's PNG next
    to the first log (nothing, and a note, without matplotlib or a writable folder)."""
    from vehicle.sysid.figures import write_png, write_rrd

    paths = []
    if args.plot:
        out = Path(args.plot)
        paths.append(write_rrd(ident, out / f"sysid_{args.plane}.rrd"))
    else:
        out = Path(args.logs[0]).resolve().parent
    try:
        paths += write_png(ident, out, progress=bool(args.plot))
    except ImportError:
        if not args.quiet:
            print("matplotlib is not installed: no PNG figures (pip install "
                  "'caribou-autopilot[plot]')", file=sys.stderr)
    except OSError as exc:
        if args.plot:
            raise UsageError(f"--plot {args.plot}: {exc}") from None
        if not args.quiet:
            print(f"no PNG next to the log ({exc}); --plot DIR writes it elsewhere",
                  file=sys.stderr)
    return paths
