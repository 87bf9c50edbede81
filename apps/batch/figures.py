"""A flight's figures, one table row: what the launch summary reports, plus the steps.

From the variables recorded in memory during the flight (:data:`RECORD`, the values as posted;
an ``.alog`` would round doubles to 5 decimals and times to the ms):

- per leg (the helm's ``HELM_LEG`` markers, :func:`apps.launch.summary.leg_summary`, after its
  ``settle_s``): depth, heading and pitch error RMS, max, band (max − min) and mean, as
  ``leg<i>_<depth|heading|pitch>_<rms|max|band|mean>_<m|deg>``;
- per goal change (a leg whose heading or depth goal differs from the previous leg's, with its
  loop on): overshoot past the new goal, settling time into the §8 band (2°, 0.1 m) and whether
  it settled before the leg ended (:func:`vehicle.design.performance.step_figures`), as
  ``leg<i>_<heading|depth>_<overshoot_deg|overshoot_m|settling_s|settled>``;
- all-stops: how many (``HELM_ALLSTOP`` posts other than ``cleared``) and their reasons;
- how the flight ended: ``status`` (``ok``: MISSION_DONE true and no app failed; ``failed``:
  it flew but not so), ``mission_done``, ``ended``, ``failures``, ``sim_time_s``.
"""

from __future__ import annotations

import math

import numpy as np

from apps.launch.flights import RECORD
from apps.launch.summary import leg_spans, leg_summary

__all__ = ["RECORD", "HEADING_BAND_DEG", "DEPTH_BAND_M", "flight_figures"]

#: Settling bands (§8 goals: hold heading within 2°, depth within 10 cm).
HEADING_BAND_DEG = 2.0
DEPTH_BAND_M = 0.1
_UNITS = {"depth_m": ("depth", "m"), "heading_deg": ("heading", "deg"),
          "pitch_deg": ("pitch", "deg")}


def _on(log, name: str, t0: float, t1: float) -> bool:
    if name not in log:
        return False
    s = log[name]
    i = np.searchsorted(s.times, 0.5 * (t0 + t1))
    return i > 0 and str(s.values[i - 1]) == "true"


def _num(text) -> float | None:
    try:
        x = float(text)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _steps(log) -> dict:
    from vehicle.design.performance import angle_error_deg, step_figures

    out: dict = {}
    prev: dict[str, float | None] = {"heading_deg": None, "depth_m": None}
    spans = leg_spans(log)
    for i, (t0, t1, kv) in enumerate(spans):
        idx = int(_num(kv.get("index")) or i + 1)
        for key, var, flag, band, loop, unit in (
                ("heading_deg", "NAV_HEADING", "HEADING_CONTROL", HEADING_BAND_DEG, "heading",
                 "deg"),
                ("depth_m", "NAV_DEPTH", "DEPTH_CONTROL", DEPTH_BAND_M, "depth", "m")):
            new, old = _num(kv.get(key)), prev[key]
            if new is not None:
                prev[key] = new
            if new is None or old is None or new == old or var not in log or \
                    not _on(log, flag, t0, t1) or not t1 > t0:
                continue
            s = log[var]
            y = s.values.astype(float)
            err = angle_error_deg(y, new) if loop == "heading" else y - new
            d = float(angle_error_deg(new, old)) if loop == "heading" else new - old
            try:
                f = step_figures(s.times, err, d, t0, t1, band)
            except ValueError:
                continue  # no sample in the leg
            out[f"leg{idx}_{loop}_overshoot_{unit}"] = f.overshoot
            out[f"leg{idx}_{loop}_settling_s"] = f.settling_s
            out[f"leg{idx}_{loop}_settled"] = bool(f.settled)
    return out


def flight_figures(res) -> dict:
    """The row of a flown :class:`apps.launch.launcher.RunResult` (recorded with
    :data:`RECORD`); see the module docstring."""
    row = {"status": "ok" if res.ok else "failed", "mission_done": res.mission_done,
           "ended": res.ended, "failures": "; ".join(res.failures),
           "sim_time_s": round(float(res.sim_time), 6)}
    log = res.recorded
    if log is None:
        return row
    stops = []
    if "HELM_ALLSTOP" in log:
        stops = [str(v) for v in log["HELM_ALLSTOP"].values if str(v) != "cleared"]
    row["allstops"] = len(stops)
    row["allstop_reasons"] = "; ".join(dict.fromkeys(stops))
    for leg in leg_summary(log):
        for key, (kind, unit) in _UNITS.items():
            st = leg.get(key)
            if st:
                for stat in ("rms", "max", "band", "mean"):
                    row[f"leg{leg['index']}_{kind}_{stat}_{unit}"] = st[stat]
    row.update(_steps(log))
    return row
