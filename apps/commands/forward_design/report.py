"""Figures, table, plots and Markdown of ``auv forward-design`` (from the closed-loop logs).

The logs' arrays are cut by :mod:`apps.launch.summary` (legs at the helm's ``HELM_LEG``
markers, goals from the markers' ``heading_deg``/``depth_m``, the run's end at ``MISSION_DONE``;
each goal change's figures) and handed to the pure figures of :mod:`vehicle.design.performance`
and :mod:`vehicle.design.flown`, whose docstrings define every figure.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from apps.commands.forward_design.censored import (
    censored,
    censored_verdict,
    ratio_text,
    worst_text,
)
from apps.launch.summary import goal_steps, leg_spans
from vehicle.design import performance as vm
from vehicle.design.flown import BANDS, DEPTH_BAND_M, GOALS, HEADING_BAND_DEG, number
from vehicle.linear.tf import format_roots
from vehicle.plotting import pyplot

__all__ = ["CLOSED_LOOP", "legs", "mission_figures", "format_table", "markdown", "plot_compare"]

#: The closed-loop missions of the comparison, in report order.
CLOSED_LOOP = ("straight_run", "heading_change", "depth_change")
#: The changing loop of each step mission.
STEP_LOOP = {"heading_change": "heading", "depth_change": "depth"}


def legs(log) -> list[dict]:
    """The plan's legs: ``{"t0", "t1", "leg", "heading_deg", "depth_m"}`` (s, deg, m)."""
    if "HELM_LEG" not in log:
        raise ValueError(f"{log.path}: no HELM_LEG markers (not a helm mission log?)")
    return [{"t0": t0, "t1": t1, "leg": kv.get("leg", "?"), "heading_deg": _goal_of(kv, "heading"),
             "depth_m": _goal_of(kv, "depth")} for t0, t1, kv in leg_spans(log)]


def _goal_of(fields, loop: str) -> float:
    """A marker's goal of ``loop`` (deg or m), NaN if it gives none."""
    x = number(fields.get(GOALS[loop][0]))
    return math.nan if x is None else x


def _series(log, name: str) -> tuple[np.ndarray, np.ndarray]:
    s = log[name]
    return s.times, s.values.astype(float)


def _goal(lg: list[dict], key: str, t: np.ndarray) -> np.ndarray:
    t0 = np.array([g["t0"] for g in lg])
    idx = np.clip(np.searchsorted(t0, t, side="right") - 1, 0, len(lg) - 1)
    return np.array([g[key] for g in lg])[idx]


def mission_figures(mission: str, log, settle_s: float) -> tuple[dict, dict]:
    """The figures of one closed-loop mission log.

    Parameters
    ----------
    mission : {"straight_run", "heading_change", "depth_change"}
    log : bus.logs.types.Log
    settle_s : float
        Straight run: seconds left out at the start (the integrators trim the offsets).

    Returns
    -------
    (dict, dict)
        The table's figures ``{metric: value}`` and details (per-step figures, settled flags).
    """
    if mission in STEP_LOOP:
        loop = STEP_LOOP[mission]
        legs(log)  # a log without the helm's markers is refused
        steps = goal_steps(log, loop)
        if not steps:
            raise ValueError(f"{mission}: the plan changes no goal")
        w = vm.worst_step([f for _i, _c, f in steps])
        detail = {"steps": [{"t_step": c.t0, "from": c.old, "to": c.new,
                             "overshoot": f.overshoot, "settling_s": f.settling_s,
                             "settled": f.settled, "final_error": f.final_error}
                            for _i, c, f in steps],
                  "settled": w.settled, "band": BANDS[loop]}
        return {f"overshoot_{GOALS[loop][3]}": w.overshoot, "settling_s": w.settling_s}, detail
    if mission != "straight_run":
        raise ValueError(f"unknown closed-loop mission {mission!r}")
    lg = legs(log)
    th, hdg = _series(log, "NAV_HEADING")
    herr = vm.angle_error_deg(hdg, _goal(lg, "heading_deg", th))
    tp, pitch = _series(log, "NAV_PITCH")
    td, dep = _series(log, "NAV_DEPTH")
    derr = dep - _goal(lg, "depth_m", td)
    t0, t1 = lg[0]["t0"], lg[-1]["t1"]
    if not t1 - t0 > settle_s:
        raise ValueError(f"straight run of {t1 - t0:.0f} s is not longer than the "
                         f"{settle_s:g} s left out for settling")
    f = vm.straight_run_figures((th, herr), (tp, pitch), (td, derr), t0 + settle_s, t1)
    count = {k: int(np.count_nonzero((tt >= t0 + settle_s) & (tt < t1)))
             for k, tt in (("heading", th), ("pitch", tp), ("depth", td))}
    return f.as_dict(), {"window_s": [t0 + settle_s, t1], "samples": count}


def agreement(veh, nominal, gains: dict, goals, table: dict, on_fit: dict | None = None,
              taus: dict | None = None) -> dict:
    """Designed vs flown overshoot of the heading and depth changes, per gain set.

    ``polynomial``: the continuous loop without delays; ``pade``: with the tick delays
    (what the tuner bounds); ``sampled``: the goals' step flown by the apps on the nominal
    fitted set (:class:`apps.launch.flights.StepCheck`; noise-free, no faults); ``mission``:
    the mission flown on that set with the missions' faults, noise and seed (``on_fit``
    ``{gains key: {mission: recorded log}}``, :func:`apps.launch.flights.flown_overshoot`);
    ``flown``: the closed-loop mission on the truth. Fractions of the step. ``mission`` vs
    ``flown`` is the fitted model's own error. ``taus``: the pitch app's desired-rate low-pass
    (s) each gain set flies with (default 0).
    """
    from apps.launch.flights import StepCheck, flown_overshoot
    from vehicle.design import responses
    from vehicle.design.objective import goal_delays, loop_polys, plant_polys

    steps = {"heading": goals.heading_step_deg, "depth": goals.depth_step}
    flown = {"heading": ("heading_change", "overshoot_deg"),
             "depth": ("depth_change", "overshoot_m")}
    out = {}
    jobs = [("nominal", g, loop, (taus or {}).get(key, 0.0)) for key, g in gains.items()
            for loop in ("heading", "depth")]
    with StepCheck(veh, {"nominal": nominal}, goals) as check:  # flown side by side
        sampled = iter(check.overshoots(jobs))
        for key, g in gains.items():
            out[key] = {}
            tau = (taus or {}).get(key, 0.0)
            for loop in ("heading", "depth"):
                row = {}
                for label, (inner, outer) in (("polynomial", (0.0, 0.0)),
                                              ("pade", goal_delays(goals))):
                    pl = plant_polys(nominal, veh.linear_mass, veh.actuator, inner)
                    lp = loop_polys(loop, pl, g, goals.pitch_path, goals.ref_path, outer, tau)
                    row[label] = responses.loop_step_figures(lp, 200.0, 2048).overshoot
                row["sampled"] = next(sampled)
                m, metric = flown[loop]
                log = (on_fit or {}).get(key, {}).get(m)
                if log is not None:
                    row["mission"] = flown_overshoot(log, loop) / steps[loop]
                row["flown"] = table[key][m][metric] / steps[loop]
                out[key][loop] = row
    return out


def _fmt(v: float) -> str:
    return f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"


#: Straight-run bands compared with a noise-floor tie
#: (:func:`vehicle.design.performance.verdict`): metric
#: → (signal whose sample count is used, noise level key of the pipeline's noise dict).
FLOOR_BANDS = {"heading_band_deg": ("heading", "noise_angle_deg"),
               "pitch_band_deg": ("pitch", "noise_angle_deg"),
               "depth_band_m": ("depth", "noise_depth")}


def noise_floors(details: dict, noise: dict) -> dict:
    """``{metric: NoiseFloor}`` of the straight-run bands, for the window's sample count (the
    smaller of the two runs') and the missions' sensor noise (``noise_angle_deg`` …)."""
    out = {}
    runs = [details.get(k, {}).get("straight_run", {}) for k in ("A1", "new")]
    for metric, (sig, key) in FLOOR_BANDS.items():
        counts = [r.get("samples", {}).get(sig) for r in runs]
        if any(c is None or c < 2 for c in counts) or key not in noise:
            continue
        out[metric] = vm.noise_floor_band(float(noise[key]), min(counts))
    return out


def _rows(table: dict, details: dict, floors: dict | None = None):
    floors = floors or {}
    for mission in CLOSED_LOOP:
        for metric in table["A1"].get(mission, {}):
            a, b = table["A1"][mission][metric], table["new"][mission][metric]
            ca, cb = (censored(details, k, mission, metric) for k in ("A1", "new"))
            marks = [f">{_fmt(v)}" if c else _fmt(v) for v, c in ((a, ca), (b, cb))]
            fl = floors.get(metric) if mission == "straight_run" else None
            yield (mission, metric, marks[0], marks[1], ratio_text(a, b, ca, cb),
                   censored_verdict(a, b, ca, cb, fl))


def floor_note(floors: dict) -> str:
    """One line stating the tie rule and each band's floor and tolerance."""
    if not floors:
        return ""
    parts = [f"{m} floor {f.mean:.3g} ± {f.sd:.2g} (σ {f.sigma:g}, n {f.n})"
             for m, f in floors.items()]
    return ("tie = both bands at the sensor-noise floor (≤ 1.5 × the band of the noise alone) "
            "and within 2 seed-to-seed spreads of it (vehicle.design.performance.verdict): "
            + "; ".join(parts))


def format_table(table: dict, details: dict, floors: dict | None = None) -> str:
    """The A1-vs-new table as text (``>`` marks a settling time censored at the leg's end, and
    a ratio with such a figure is a bound; ``tie``: within the noise floor's spread,
    :func:`vehicle.design.performance.verdict`; ``unknown``: censored figures that the bounds do
    not order)."""
    lines = [f"{'mission':<15} {'metric':<17} {'A1':>9} {'new':>9} {'A1/new':>8}  ok"]
    word = {"yes": "yes", "tie": "tie (noise floor)", "no": "WORSE",
            "unknown": "unknown (unsettled)"}
    for mission, metric, a, b, r, ok in _rows(table, details, floors):
        lines.append(f"{mission:<15} {metric:<17} {a:>9} {b:>9} {r:>8}  {word[ok]}")
    note = floor_note(floors or {})
    return "\n".join(lines + ([note] if note else []))


def _gain_rows(gains: dict) -> list[str]:
    rows = ["| loop | Kp | Kd | Ki | Ki limit |", "|---|---|---|---|---|"]
    for loop in ("heading", "pitch", "depth"):
        g = gains[loop]
        rows.append(f"| {loop} | {g['kp']:.4g} | {g['kd']:.4g} | {g['ki']:.4g} | "
                    f"{g['ki_limit']:.4g} |")
    return rows


def roots_text(rs) -> str:
    """Roots of the JSON document (numbers, pairs ``[re, im]``) as text, ``-0.803, -0.64 ± 0.295i``
    (:func:`vehicle.linear.tf.format_roots`)."""
    return format_roots([complex(*r) if isinstance(r, list) else complex(r) for r in rs])


def markdown(doc: dict) -> str:
    """The report's ``summary.md`` from the pipeline's JSON document."""
    t, det = doc["table"], doc["details"]
    L = ["# Forward design: steps → fit → tune → compare", "",
         f"Truth: {doc['truth']}; start: model {doc['start_set']} with gains "
         f"{doc['start_gains']}; faults {doc['faults']}; sensor noise on; seed {doc['seed']}.",
         f"Wall time {doc['wall_time_s']:.0f} s.", "", "## Closed-loop comparison", "",
         "| mission | metric | A1 | new | A1/new | new no worse |", "|---|---|---|---|---|---|"]
    floors = {m: vm.NoiseFloor(**f) for m, f in doc.get("floors", {}).items()}
    word = {"yes": "yes", "tie": "tie (noise floor)", "no": "**no**",
            "unknown": "unknown (unsettled)"}
    for mission, metric, a, b, r, ok in _rows(t, det, floors):
        L.append(f"| {mission} | {metric} | {a} | {b} | {r} | {word[ok]} |")
    L += ["", "Figures (smaller is better; see `vehicle/design/performance.py`): straight run "
          f"over [{doc['settle_s']:g} s, end) — bands are half peak-to-peak (T11.1's ±), "
          "heading and depth RMS about the goal, pitch RMS about its mean; heading and depth "
          f"changes: overshoot past each new goal and settling time to ±{HEADING_BAND_DEG:g}° / "
          f"±{DEPTH_BAND_M:g} m, the worse of the two steps; `>` = not settled by the leg's "
          "end (censored at the leg's length).", ""]
    if floors:
        L += [floor_note(floors) + ".", ""]
    L += [f"A1's worst figure relative to the goals: {worst_text(doc)}.", ""]
    if doc.get("agreement"):
        cols = ("polynomial", "pade", "sampled", "mission", "flown")
        L += ["Designed vs flown overshoot (fraction of the step; polynomial = continuous loop, "
              "pade = with the tick delays as the tuner models them, sampled = the step flown "
              "by the apps on the nominal fitted set, noise-free; mission = the mission flown "
              "on that set with its faults, noise and seed; flown = the mission on the truth):",
              "", "| gains | loop | " + " | ".join(cols) + " |", "|---" * (len(cols) + 2) + "|"]
        for key, loops in doc["agreement"].items():
            for loop, r in loops.items():
                L.append(f"| {key} | {loop} | " + " | ".join(
                    f"{100 * r[c]:.1f} %" if c in r else "–" for c in cols) + " |")
        L.append("")
    L += ["## Identified models", ""]
    for plane in ("yaw", "pitch"):
        f = doc["fits"][plane]
        size = f"{f['window_s']:g} s" if f["window_s"] else "sysid's length"
        L.append(f"- {plane}: {f['windows']} windows of {size}, U = {f['U']:.2f} "
                 f"m/s, RMS rate error {f['rms_before']:.3f} → {f['rms_after']:.3f} deg/s "
                 f"(noise {f['rate_noise']:.3f}); α = {f['alpha']:.3f} s⁻²; "
                 f"poles {roots_text(f['key']['poles'])}; zeros {roots_text(f['key']['zeros'])}; "
                 f"steady {f['key']['steady_state_name']} {f['key']['steady_state']:.3g}")
        for n in f.get("notes", []):
            L.append(f"  - {n}")
    tu = doc["tune"]
    g = tu["goals"]
    L += ["", "Tuning sets (nominal first): " + ", ".join(
        f"{k} (U {v:.2f} m/s)" for k, v in doc["tuning_sets"].items()) + ".",
          f"Tuner: `vehicle.design.search.tune` (cascade {tu['cascade']}), "
          f"{tu['seconds']:.1f} s; all goals met at every set: "
          f"{'yes' if tu['feasible'] else '**no**'} (" + ", ".join(
              f"{n} σ {v['sigma']:.3g} rad/s" + ("" if v["feasible"] else
                                                 f", penalty {v['penalty']:.3g}")
              for n, v in tu["loops"].items()) + f"). Integral limits sized for a "
          f"{g['rudder_bias_deg']:g}° rudder bias and {g['elevator_trim_deg']:.2f}° elevator, "
          f"{g['pitch_trim_deg']:.2f}° pitch trim (measured in the step missions' approach "
          f"legs at {g['trim_speed']:.2f} m/s).", ""]
    tau = doc.get("desired_rate_tau_s", 0.0)
    L += ["## Gains", "", "New gains" + (f" (flown with the pitch app's desired-rate low-pass, "
                                         f"desired_rate_tau_s = {tau:g} s)" if tau else "")
          + ":", "", *_gain_rows(doc["gains_new"]), "",
          f"{doc['start_gains']}:", "", *_gain_rows(doc["gains_start"]), "",
          "Closed-loop figures on the nominal fitted set (thesis's reference path):", "",
          "| gains | loop | slowest pole rad/s | dominant ζ | bandwidth rad/s | GM dB | "
          "PM deg |", "|---|---|---|---|---|---|---|"]
    for key in ("start", "new"):
        for loop, a in doc["loops"][key].items():
            def f(x, fmt=".3g"):
                return "–" if x is None else format(x, fmt)
            L.append(f"| {doc['start_gains'] if key == 'start' else 'new'} | {loop} | "
                     f"{f(a['slowest_pole'])} | {f(a['damping'])} | {f(a['bandwidth'])} | "
                     f"{f(a['gain_margin_db'], '.1f')} | {f(a['phase_margin'], '.1f')} |")
    if doc.get("robustness"):
        L += ["", "Robustness across speeds (linear sets: the tuning sets and the thesis's speed "
              "sets; smallest margins over the three loops; reference-step overshoot through "
              "the flown path):", "",
              "| gains | set | U m/s | stable | slowest σ rad/s | min GM dB | min PM deg | "
              "heading os % | depth os % |", "|---|---|---|---|---|---|---|---|---|"]

        def pct(x):
            return "–" if x is None else f"{100 * x:.1f}"

        def num(x, fmt):
            return "–" if x is None else format(x, fmt)
        for r in doc["robustness"]:
            L.append(f"| {r['gains']} | {r['set']} | {r['U']:.2f} | "
                     f"{'yes' if r['stable'] else '**no**'} | {r['sigma']:.3g} | "
                     f"{num(r['gain_margin_db'], '.1f')} | {num(r['phase_margin'], '.1f')} | "
                     f"{pct(r['overshoot_heading'])} | {pct(r['overshoot_depth'])} |")
    L += ["", "## Files", ""] + [f"- `{p}`" for p in doc["files"]]
    if doc.get("notes"):
        L += ["", "## Notes", ""] + [f"- {n}" for n in doc["notes"]]
    return "\n".join(L) + "\n"


def plot_compare(mission: str, logs: dict, out: Path) -> Path | None:
    """``compare_<mission>.png``: heading error, pitch and depth of each gain set's run.

    ``logs`` maps a label (``"A1"``, ``"new"``) to a loaded log. Returns None without
    matplotlib.
    """
    plt = pyplot()
    if plt is None:
        return None
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for (label, log), color in zip(logs.items(), ("tab:blue", "tab:red"), strict=False):
        lg = legs(log)
        th, hdg = _series(log, "NAV_HEADING")
        axes[0].plot(th, vm.angle_error_deg(hdg, _goal(lg, "heading_deg", th)), color=color,
                     lw=0.8, label=label)
        tp, p = _series(log, "NAV_PITCH")
        axes[1].plot(tp, p, color=color, lw=0.8, label=label)
        td, d = _series(log, "NAV_DEPTH")
        axes[2].plot(td, d, color=color, lw=0.8, label=label)
        axes[2].step([g["t0"] for g in lg], [g["depth_m"] for g in lg], where="post",
                     color="0.5", lw=0.8, ls="--")
    for band, ax in ((HEADING_BAND_DEG, axes[0]), (None, axes[1]), (None, axes[2])):
        if band:
            ax.axhspan(-band, band, color="0.9")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axes[0].set_ylabel("heading error (deg)")
    axes[1].set_ylabel("NAV_PITCH (deg)")
    axes[2].set_ylabel("NAV_DEPTH (m)")
    axes[2].invert_yaxis()
    axes[2].set_xlabel("mission time (s)")
    fig.suptitle(mission)
    fig.tight_layout()
    path = Path(out) / f"compare_{mission}.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
