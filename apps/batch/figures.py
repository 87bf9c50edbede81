"""A flight's figures, one table row: what the launch summary reports, plus the steps.

From the variables recorded in memory during the flight (:data:`RECORD`, the values as posted;
an ``.alog`` would round doubles to 5 decimals and times to the ms):

- per leg (the helm's ``HELM_LEG`` markers, :func:`apps.launch.summary.leg_summary`, after its
  ``settle_s``): depth, heading and pitch error RMS, max, band (max − min) and mean, as
  ``leg<i>_<depth|heading|pitch>_<rms|max|band|mean>_<m|deg>``;
- per goal change (a leg whose heading or depth goal differs from the previous leg's, with its
  loop on): overshoot past the new goal, settling time into the §8 band (2°, 0.1 m) and whether
  it settled before the leg ended (:func:`apps.launch.summary.goal_steps`), as
  ``leg<i>_<heading|depth>_<overshoot_deg|overshoot_m|settling_s|settled>``;
- all-stops: how many (``HELM_ALLSTOP`` posts other than ``cleared``) and their reasons;
- how the flight ended: ``status`` (``ok``: MISSION_DONE true and no app failed; ``failed``:
  it flew but not so), ``mission_done``, ``ended``, ``failures``, ``sim_time_s``.
"""

from __future__ import annotations

from apps.launch.flights import RECORD
from apps.launch.summary import allstops, goal_steps, leg_summary
from vehicle.design.flown import GOALS

__all__ = ["RECORD", "flight_figures"]

_UNITS = {"depth_m": ("depth", "m"), "heading_deg": ("heading", "deg"),
          "pitch_deg": ("pitch", "deg")}


def _steps(log) -> dict:
    """The goal changes' columns, in plan order (heading before depth in a leg)."""
    steps = [(ch.leg, j, idx, loop, f) for j, loop in enumerate(("heading", "depth"))
             for idx, ch, f in goal_steps(log, loop)]
    out: dict = {}
    for _pos, _j, idx, loop, f in sorted(steps, key=lambda s: s[:2]):
        out[f"leg{idx}_{loop}_overshoot_{GOALS[loop][3]}"] = f.overshoot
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
    stops = allstops(log)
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
