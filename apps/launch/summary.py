"""Per-leg summary of a run: depth, heading and pitch errors after settling (from the log).

Legs are cut at the helm's HELM_LEG markers (the last one ends at MISSION_DONE or the end of
the log); a live goal change (HELM_UPDATE) is such a marker too, and its row is the rest of the
leg on the new goals, marked ``(upd N)``. In each leg the first ``settle_s`` seconds (at most
half the leg) are left out, then:

- depth error NAV_DEPTH − goal (m), when the depth loop was on;
- heading error angle180(NAV_HEADING − goal) (deg), when the heading loop was on;
- pitch error NAV_PITCH − DESIRED_PITCH (deg), when the pitch loop was on;

- speed error NAV_SPEED − goal (m/s), in legs flown on a speed goal (``speed_mps``, or
  DESIRED_SPEED in an external leg);

each as RMS and maximum absolute value, plus the band (max − min, the thesis's ± figures of
T11.1 are half of it). In an ``external`` leg the goals are the ones that arrived on the bus
(DESIRED_HEADING, DESIRED_DEPTH, DESIRED_SPEED as logged, each sample against the newest goal
before it); a leg whose goals never arrived shows "-".
"""

from __future__ import annotations

import math

import numpy as np

from bus.logs.types import Log


def _parse_kv(text: str) -> dict[str, str]:
    out = {}
    for part in str(text).split(","):
        if "=" in part:
            k, v = part.split("=", 1)
            out[k.strip()] = v.strip()
    return out


def leg_spans(log: Log) -> list[tuple[float, float, dict[str, str]]]:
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
    return [(float(legs.times[i]),
             float(legs.times[i + 1]) if i + 1 < len(legs) else end_t,
             _parse_kv(legs.values[i])) for i in range(len(legs))]


def _num(x: str | None) -> float | None:
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _flag(log: Log, name: str, t0: float, t1: float) -> bool:
    if name not in log:
        return False
    s = log[name]
    i = np.searchsorted(s.times, 0.5 * (t0 + t1))
    return i > 0 and str(s.values[i - 1]) == "true"


def _window(log: Log, name: str, t0: float, t1: float):
    if name not in log or not log[name].numeric:
        return np.array([]), np.array([])
    s = log[name]
    m = (s.times >= t0) & (s.times < t1)
    return s.times[m], s.values[m].astype(float)


def _stats(err: np.ndarray) -> dict[str, float] | None:
    if err.size == 0:
        return None
    return {"rms": float(np.sqrt(np.mean(err ** 2))), "max": float(np.max(np.abs(err))),
            "band": float(np.max(err) - np.min(err)), "mean": float(np.mean(err))}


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


def _wrap180(x: np.ndarray) -> np.ndarray:
    return (x + 180.0) % 360.0 - 180.0


def leg_summary(log: Log, settle_s: float = 20.0) -> list[dict]:
    """One dict per leg: index, leg kind, start, end, goals and the error statistics."""
    out = []
    for i, (t0, t1, kv) in enumerate(leg_spans(log)):
        a = t0 + min(settle_s, 0.5 * (t1 - t0))
        row = {"index": int(_num(kv.get("index")) or i + 1), "leg": kv.get("leg", "?"),
               "start": t0, "end": t1, "settled_from": a}
        if kv.get("update"):  # the rest of a leg after a live goal change (HELM_UPDATE)
            row["update"] = int(_num(kv["update"]) or 0)
        depth_goal, heading_goal = _num(kv.get("depth_m")), _num(kv.get("heading_deg"))
        speed_goal = _num(kv.get("speed_mps"))
        if kv.get("leg") == "external":  # against the goals that arrived
            for key, nav, goal, wrap in (("depth_m", "NAV_DEPTH", "DESIRED_DEPTH", False),
                                         ("heading_deg", "NAV_HEADING", "DESIRED_HEADING", True),
                                         ("speed_mps", "NAV_SPEED", "DESIRED_SPEED", False)):
                err = _against(log, nav, goal, t0, t1, a)
                if err.size:
                    row[key] = _stats(_wrap180(err) if wrap else err)
            depth_goal = heading_goal = speed_goal = None
        if speed_goal is not None:
            _, u = _window(log, "NAV_SPEED", a, t1)
            row["speed_mps"] = _stats(u - speed_goal)
        if depth_goal is not None and _flag(log, "DEPTH_CONTROL", a, t1):
            _, d = _window(log, "NAV_DEPTH", a, t1)
            row["depth_m"] = _stats(d - depth_goal)
        if heading_goal is not None and _flag(log, "HEADING_CONTROL", a, t1):
            _, h = _window(log, "NAV_HEADING", a, t1)
            row["heading_deg"] = _stats(_wrap180(h - heading_goal))
        if _flag(log, "PITCH_CONTROL", a, t1):
            tp, p = _window(log, "NAV_PITCH", a, t1)
            td, dp = _window(log, "DESIRED_PITCH", t0 - 5.0, t1)
            if tp.size and td.size:
                idx = np.clip(np.searchsorted(td, tp, side="right") - 1, 0, td.size - 1)
                row["pitch_deg"] = _stats(p - dp[idx])
        out.append(row)
    return out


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
