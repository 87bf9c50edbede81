"""``auv reproduce t11``: the thesis's field comparison (T11.1) flown on the field twin.

Flies the §11 closed-loop missions on ``caribou_field`` with controllers A1 and B (T10.1), in
this process (:func:`apps.launch.flights.fly`), and prints T11.1's bands beside the
thesis's, with the aims as checks; ``--png`` writes the straight run in the layout of
Fig. 11.3/11.4 (:mod:`apps.commands.reproduce.figure`). How the figures are taken and the aims:
docs/field_twin.md ("How auv reproduce t11 measures").
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

#: T11.1, field results: bands (±) held by controllers A1 and B (deg, deg, m).
THESIS = {"A1": {"heading_deg": 2.5, "pitch_deg": 10.0, "depth_m": 0.50},  # T11.1
          "B": {"heading_deg": 2.0, "pitch_deg": 2.5, "depth_m": 0.10}}    # T11.1
MISSIONS = ("straight_run", "heading_change", "depth_change")  # §11
FIGURES = ("heading_deg", "pitch_deg", "depth_m")
#: The aims of the comparison: each figure within this factor of the thesis's ...
FACTOR = 1.5
#: ... and A1's pitch and depth bands at least this many times B's (T11.1: 4× and 5×).
A1_OVER_B = 3.0
#: What the flights record (the helm's markers, the controlled signals, the figure's panels).
RECORD = ("HELM_LEG", "MISSION_DONE", "HEADING_CONTROL", "DEPTH_CONTROL", "PITCH_CONTROL",
          "HELM_ALLSTOP", "NAV_HEADING", "NAV_DEPTH", "NAV_PITCH", "NAV_ROLL", "DESIRED_PITCH",
          "NAV_YAW_RATE", "NAV_PITCH_RATE", "NAV_ROLL_RATE", "DESIRED_RUDDER",
          "DESIRED_ELEVATOR", "DESIRED_THRUST", "ACTUAL_RUDDER", "ACTUAL_ELEVATOR")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("what", choices=("t11",), help="t11: T11.1, the field comparison of §11")
    p.add_argument("--vehicle", default="caribou_field", metavar="NAME|PATH",
                   help="the truth flown (default caribou_field, the field twin)")
    p.add_argument("--gains", nargs="+", default=["A1", "B"], metavar="SET",
                   help="gain sets of the vehicle file to compare (default A1 B; the thesis's "
                        "numbers exist for A1 and B)")
    p.add_argument("--design", default=None, metavar="DIR",
                   help="a report folder of auv forward-design: its new gains fly as one more "
                        "column (the controllers load its vehicle file, the pitch app's "
                        "desired-rate low-pass as the design chose)")
    p.add_argument("--seed", type=int, default=1, help="noise seed of every flight (default 1)")
    p.add_argument("--settle-s", type=float, default=30.0, metavar="S",
                   help="seconds left out at the start of each leg (default 30)")
    p.add_argument("--startup-s", type=float, default=100.0, metavar="S",
                   help="seconds left out at the start of the first leg, at most half of it "
                        "(default 100: the integrators trim the rudder offset from a cold start)")
    p.add_argument("-D", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="extra mission override for every flight, e.g. apps.sim.sensors=ideal")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="run folders, t11.json and the PNGs (default runs/reproduce-t11-TIME)")
    p.add_argument("--no-png", action="store_true", help="do not write the figures")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")


def design_gains(folder: Path) -> tuple[str, list[str], str]:
    """The new gains of a forward-design report folder, as a gain-set name and the mission
    overrides that fly them: the controllers load the report's vehicle file (which holds the
    set), the pitch app gets the design's desired-rate low-pass.

    Returns
    -------
    name, overrides, truth : str, list of str, str
        The set's name, the ``-D`` overrides, and the truth the design was made on.

    Raises
    ------
    apps.errors.UsageError
        When the folder holds no readable ``forward_design.json`` or its vehicle file.
    """
    from apps.errors import UsageError

    path = folder / "forward_design.json"
    try:
        doc = json.loads(path.read_text())
        name, tau = str(doc["gains_name"]), float(doc["desired_rate_tau_s"])
        vfile = next(folder / f for f in doc["files"] if str(f).endswith("_forward.yaml"))
    except (OSError, ValueError, KeyError, TypeError, StopIteration) as exc:
        raise UsageError(f"--design {folder}: no forward-design report there ({path}: "
                         f"{type(exc).__name__}: {exc})") from None
    if not vfile.is_file():
        raise UsageError(f"--design {folder}: its vehicle file {vfile} is missing")
    from apps.commands.forward_design.missions import controller_overrides

    return name, controller_overrides(vfile, tau), str(doc.get("truth", "?"))


def mission_bands(log, settle_s: float, startup_s: float | None = None) -> dict[str, float]:
    """T11.1's bands of one flown mission: the worst leg's half peak-to-peak after settling.

    Parameters
    ----------
    log : bus.logs.types.Log
        The flight's record (HELM_LEG markers, NAV_HEADING, NAV_DEPTH, NAV_PITCH, the loops'
        *_CONTROL flags).
    settle_s : float
        Seconds left out at the start of each leg (at most half the leg).
    startup_s : float, optional
        Seconds left out at the start of the first leg instead (at most half of it).

    Returns
    -------
    dict
        ``heading_deg``, ``pitch_deg`` (deg) and ``depth_m`` (m); NaN where no leg had the loop on.
    """
    import numpy as np

    from apps.launch.summary import leg_summary
    from vehicle.design.performance import half_band, window

    out = dict.fromkeys(FIGURES, math.nan)
    pitch = log["NAV_PITCH"]

    def worse(key: str, value: float) -> None:
        out[key] = value if math.isnan(out[key]) else max(out[key], value)

    rows = leg_summary(log, settle_s)
    if startup_s is not None and rows:
        rows[0] = leg_summary(log, startup_s)[0]
    for row in rows:
        for key in ("heading_deg", "depth_m"):
            if row.get(key):
                worse(key, 0.5 * row[key]["band"])
        if "pitch_deg" in row:  # the pitch loop was on (the leg's pitch error is there)
            _, p = window(pitch.times, np.asarray(pitch.values, float), row["settled_from"],
                          row["end"])
            if p.size:
                worse("pitch_deg", half_band(p))
    return out


def compare(table: dict) -> dict:
    """The T11.1 figures (worst of the missions) against the thesis's, and the aims' checks.

    ``table[gains][mission]`` holds :func:`mission_bands`; returns ``{"t11": {gains: {fig:
    value}}, "ratio": {gains: {fig: twin/thesis}}, "a1_over_b": {fig: (thesis, twin)},
    "checks": [(text, ok)]}``.
    """
    t11 = {g: {f: max(table[g][m][f] for m in table[g]) for f in FIGURES} for g in table}
    ratio = {g: {f: t11[g][f] / THESIS[g][f] for f in FIGURES} for g in t11 if g in THESIS}
    checks = []
    for g, r in ratio.items():
        for f, x in r.items():
            checks.append((f"{g} {f}: twin/thesis = {x:.2f} (aim 1/{FACTOR:g} … {FACTOR:g})",
                           1.0 / FACTOR <= x <= FACTOR))
    a1b = {}
    if "A1" in t11 and "B" in t11:
        for f in FIGURES:
            a1b[f] = (THESIS["A1"][f] / THESIS["B"][f], t11["A1"][f] / t11["B"][f])
        for f in ("pitch_deg", "depth_m"):
            checks.append((f"A1/B {f}: twin {a1b[f][1]:.2f}× (thesis {a1b[f][0]:.1f}×, aim ≥ "
                           f"{A1_OVER_B:g}×)", a1b[f][1] >= A1_OVER_B))
    return {"t11": t11, "ratio": ratio, "a1_over_b": a1b, "checks": checks}


def format_report(doc: dict) -> str:
    """The printed tables: per mission, then T11.1 beside the thesis, then the checks."""
    table, cmp_ = doc["table"], doc["compare"]
    lines = [f"T11.1 on {doc['vehicle']} (seed {doc['seed']}): bands = half the peak-to-peak "
             f"over each leg after its first {doc['settle_s']:g} s (the first leg after "
             f"{doc['startup_s']:g} s, at most half), worst leg",
             f"  {'mission':<16s}{'gains':<7s}{'heading ±deg':>13s}{'pitch ±deg':>12s}"
             f"{'depth ±m':>10s}"]
    for g, per in table.items():
        for m, b in per.items():
            lines.append(f"  {m:<16s}{g:<7s}{b['heading_deg']:13.2f}{b['pitch_deg']:12.2f}"
                         f"{b['depth_m']:10.3f}")
    lines.append("")
    head = f"  {'T11.1 (worst mission)':<24s}"
    cols = []
    for g in cmp_["t11"]:
        if g in THESIS:
            cols += [f"thesis {g}", f"twin {g}", "ratio"]
        else:
            cols.append(f"twin {g}")
    lines.append(head + "".join(f"{c:>11s}" for c in cols))
    for f, label in zip(FIGURES, ("heading ±deg", "pitch ±deg", "depth ±m"), strict=True):
        row = f"  {label:<24s}"
        for g, fig in cmp_["t11"].items():
            nd = 3 if f == "depth_m" else 2
            if g in THESIS:
                row += f"{THESIS[g][f]:11.{nd}f}{fig[f]:11.{nd}f}{cmp_['ratio'][g][f]:11.2f}"
            else:
                row += f"{fig[f]:11.{nd}f}"
        lines.append(row)
    if cmp_["a1_over_b"]:
        lines.append("  A1/B: " + ", ".join(
            f"{f} thesis {a:.1f}× twin {b:.2f}×" for f, (a, b) in cmp_["a1_over_b"].items()))
    lines.append("")
    lines += [f"  [{'ok' if ok else 'MISS'}] {text}" for text, ok in cmp_["checks"]]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from apps.commands.vehicles import pick, resolve_vehicle
    from apps.errors import UsageError
    from apps.launch.flights import FlightError, fly
    from apps.launch.mission import MissionError

    veh = resolve_vehicle(args.vehicle)
    for g in args.gains:
        pick(veh.gain_sets, g, "gain set", veh)
    sets = {g: [f"gains={g}"] for g in args.gains}
    if args.design:
        name, over, truth = design_gains(Path(args.design))
        if name in sets:
            raise UsageError(f"--design {args.design}: its gains are named {name}, as a set "
                             f"given with --gains")
        sets[name] = [f"gains={name}", *over]
        if not args.json:
            print(f"reproduce: gains {name} from {args.design} (designed on {truth})",
                  flush=True)
    for opt, v in (("--settle-s", args.settle_s), ("--startup-s", args.startup_s)):
        if not 0.0 <= v < 300.0:
            raise UsageError(f"{opt} {v:g}: expected seconds in [0, 300) (the straight run "
                             f"is 300 s; at most half of a leg is left out)")
    out = Path(args.out or f"runs/reproduce-t11-{time.strftime('%Y%m%d-%H%M%S')}")
    out.mkdir(parents=True, exist_ok=True)
    say = (lambda _s: None) if args.json else (lambda s: print(s, flush=True))
    table: dict = {}
    logs: dict = {}
    for g, set_over in sets.items():
        table[g] = {}
        for m in MISSIONS:
            t0 = time.monotonic()
            ov = [f"vehicle={args.vehicle}", *set_over, f"seed={args.seed}", *args.overrides]
            try:
                _res, log = fly(m, ov, out / f"{m}-{g}", record=RECORD)
            except (MissionError, FlightError) as exc:
                raise UsageError(str(exc)) from None
            table[g][m] = mission_bands(log, args.settle_s, args.startup_s)
            logs[(g, m)] = log
            b = table[g][m]
            say(f"reproduce: {m} with {g}: heading ±{b['heading_deg']:.2f}°, pitch "
                f"±{b['pitch_deg']:.2f}°, depth ±{b['depth_m']:.3f} m "
                f"({time.monotonic() - t0:.0f} s wall)")
    doc = {"vehicle": veh.name, "seed": args.seed, "settle_s": args.settle_s,
           "startup_s": args.startup_s,
           "overrides": args.overrides, "table": table, "thesis": THESIS}
    doc["compare"] = compare(table)
    if not args.no_png:
        from apps.commands.reproduce.figure import t11_png

        doc["png"] = [str(t11_png(logs[(g, "straight_run")], out / f"t11_{g}.png",
                                  f"{veh.name}, straight_run, gains {g} (cf. Fig. 11.3/11.4)"))
                      for g in sets]
    (out / "t11.json").write_text(json.dumps(doc, indent=1, default=str) + "\n")
    if args.json:
        print(json.dumps(doc, default=str))
    else:
        print(format_report(doc))
        print(f"  written: {out / 't11.json'}" + "".join(f", {p}" for p in doc.get("png", [])))
    return 0
