"""Per-leg summary of a run: depth, heading and pitch errors after settling (from the log).

Legs are cut at the helm's HELM_LEG markers (a live HELM_UPDATE is one too, its row marked
``(upd N)``); after the first ``settle_s`` seconds of each leg, the depth, heading, pitch and
speed errors of the loops that were on, as RMS, maximum and band (the rules: docs/missions.md,
"The summary of a run"). This is the log half of a flown mission's figures: it cuts the arrays
out of the log for the pure figures of :mod:`vehicle.design.flown`; :func:`goal_steps` gives
each goal change's overshoot and settling, :func:`allstops` the helm's all-stops.
``auv launch``, ``auv batch``, the tuner's step check and ``auv forward-design`` read their
figures here.
"""

from __future__ import annotations

import numpy as np

from bus.logs.types import Log
from vehicle.design.flown import (
    GOALS,
    GoalChange,
    Leg,
    change_figures,
    goal_changes,
    number,
    switched_on,
)
from vehicle.design.flown import error_stats as _stats
from vehicle.design.performance import StepFigures

__all__ = ["leg_spans", "loop_on", "leg_summary", "goal_steps", "allstops", "format_summary"]
from vehicle.model.frames import angle180


def _parse_kv(text: str) -> dict[str, str]:
    out = {}
    for part in str(text).split(","):
        if "=" in part:
            k, v = part.split("=", 1)
            out[k.strip()] = v.strip()
    return out


def leg_spans(log: Log) -> list[Leg]:
    """The helm's legs from its ``HELM_LEG`` markers: (start s, end s, marker fields).

    A leg ends where the next begins; the last at ``MISSION_DONE`` (or the end of the log).
    An empty list if the log has no markers.
    """
    if "HELM_LEG" not in log:
        return []
    legs = log["HELM_LEG"]
    end_t = log.span[1] if log.span else 0.0
    if "MISSION_DONE" in log and len(log["MISSION_DONE"]):
        end_t = float(log["MISSION_DONE"].times[0])
    return [Leg(float(legs.times[i]),
                float(legs.times[i + 1]) if i + 1 < len(legs) else end_t,
                _parse_kv(legs.values[i])) for i in range(len(legs))]


def loop_on(log: Log, name: str, t0: float, t1: float) -> bool:
    """Whether the on/off variable ``name`` (``DEPTH_CONTROL`` …) was on in ``[t0, t1)``
    (:func:`vehicle.design.flown.switched_on`); False if the log lacks it."""
    return name in log and switched_on(log[name].times, log[name].values, t0, t1)


def _index(leg: Leg, i: int) -> int:
    """The leg's number: its marker's ``index`` (1-based), else its position + 1."""
    return int(number(leg.fields.get("index")) or i + 1)


def _window(log: Log, name: str, t0: float, t1: float):
    if name not in log or not log[name].numeric:
        return np.array([]), np.array([])
    s = log[name]
    m = (s.times >= t0) & (s.times < t1)
    return s.times[m], s.values[m].astype(float)


def _against(log: Log, nav: str, goal: str, t0: float, t1: float, a: float):
    """Samples of ``nav`` in [a, t1) minus the newest ``goal`` posted since ``t0`` before each
    (an empty array when no goal arrived)."""
    tn, v = _window(log, nav, a, t1)
    tg, g = _window(log, goal, t0, t1)
    if not tg.size:
        return np.array([])
    idx = np.searchsorted(tg, tn, side="right") - 1
    keep = idx >= 0
    return v[keep] - g[idx[keep]]


def leg_summary(log: Log, settle_s: float = 20.0) -> list[dict]:
    """One dict per leg: index, leg kind, start, end, goals and the error statistics."""
    out = []
    for i, (t0, t1, kv) in enumerate(leg_spans(log)):
        a = t0 + min(settle_s, 0.5 * (t1 - t0))
        row = {"index": _index(Leg(t0, t1, kv), i), "leg": kv.get("leg", "?"),
               "start": t0, "end": t1, "settled_from": a}
        if kv.get("update"):  # the rest of a leg after a live goal change (HELM_UPDATE)
            row["update"] = int(number(kv["update"]) or 0)
        depth_goal, heading_goal = number(kv.get("depth_m")), number(kv.get("heading_deg"))
        speed_goal = number(kv.get("speed_mps"))
        if kv.get("leg") == "external":  # against the goals that arrived
            for key, nav, goal, wrap in (("depth_m", "NAV_DEPTH", "DESIRED_DEPTH", False),
                                         ("heading_deg", "NAV_HEADING", "DESIRED_HEADING", True),
                                         ("speed_mps", "NAV_SPEED", "DESIRED_SPEED", False)):
                err = _against(log, nav, goal, t0, t1, a)
                if err.size:
                    row[key] = _stats(angle180(err) if wrap else err)
            depth_goal = heading_goal = speed_goal = None
        if speed_goal is not None:
            _, u = _window(log, "NAV_SPEED", a, t1)
            row["speed_mps"] = _stats(u - speed_goal)
        if depth_goal is not None and loop_on(log, "DEPTH_CONTROL", a, t1):
            _, d = _window(log, "NAV_DEPTH", a, t1)
            row["depth_m"] = _stats(d - depth_goal)
        if heading_goal is not None and loop_on(log, "HEADING_CONTROL", a, t1):
            _, h = _window(log, "NAV_HEADING", a, t1)
            row["heading_deg"] = _stats(angle180(h - heading_goal))
        if loop_on(log, "PITCH_CONTROL", a, t1):
            tp, p = _window(log, "NAV_PITCH", a, t1)
            td, dp = _window(log, "DESIRED_PITCH", t0 - 5.0, t1)
            if tp.size and td.size:
                idx = np.clip(np.searchsorted(td, tp, side="right") - 1, 0, td.size - 1)
                row["pitch_deg"] = _stats(p - dp[idx])
        out.append(row)
    return out


def goal_steps(log: Log, loop: str) -> list[tuple[int, GoalChange, StepFigures]]:
    """Each change of ``loop``'s goal (``"heading"`` or ``"depth"``) at a leg's start, with the
    loop on in that leg: ``(leg number, the change, its figures)``
    (:func:`vehicle.design.flown.change_figures`: overshoot past the new goal, settling into
    the band by the leg's end). A log without the loop's on/off variable (``HEADING_CONTROL``,
    ``DEPTH_CONTROL``: another helm's) counts the loop as on. Changes in a leg without samples
    are left out; an empty list if the log has no measured variable or no change."""
    if loop not in GOALS:
        raise ValueError(f"goal_steps: loop {loop!r}: expected one of {sorted(GOALS)}")
    _key, var, flag, _unit = GOALS[loop]
    legs = leg_spans(log)
    if var not in log:
        return []
    t, y = log[var].times, log[var].values
    out = []
    for ch in goal_changes(legs, loop):
        if flag in log and not loop_on(log, flag, ch.t0, ch.t1):
            continue
        try:
            f = change_figures(t, y, ch, loop)
        except ValueError:
            continue  # no sample in the leg
        out.append((_index(legs[ch.leg], ch.leg), ch, f))
    return out


def allstops(log: Log) -> list[str]:
    """The helm's all-stop reasons in order (``HELM_ALLSTOP`` posts other than ``cleared``)."""
    if "HELM_ALLSTOP" not in log:
        return []
    return [str(v) for v in log["HELM_ALLSTOP"].values if str(v) != "cleared"]


def format_summary(rows: list[dict]) -> str:
    """The summary as a table (m and deg)."""
    head = (f"{'#':>2} {'leg':<14} {'start s':>8} {'end s':>8}  {'depth RMS/max m':>16}  "
            f"{'heading RMS/max deg':>20}  {'pitch RMS/max deg':>18}")
    speed = any(r.get("speed_mps") for r in rows)
    if speed:
        head += f"  {'speed RMS/max m/s':>18}"
    lines = [head]

    def cell(st, w):
        return f"{st['rms']:.3f}/{st['max']:.3f}".rjust(w) if st else "-".rjust(w)

    for r in rows:
        leg = f"{r['leg']} (upd {r['update']})" if r.get("update") else r["leg"]
        lines.append(f"{r['index']:>2} {leg:<14} {r['start']:>8.1f} {r['end']:>8.1f}  "
                     f"{cell(r.get('depth_m'), 16)}  {cell(r.get('heading_deg'), 20)}  "
                     f"{cell(r.get('pitch_deg'), 18)}"
                     + (f"  {cell(r.get('speed_mps'), 18)}" if speed else ""))
    return "\n".join(lines)
