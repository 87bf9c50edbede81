"""The missions whose steps meet a refused fit's advice (:mod:`vehicle.sysid.advice`).

``auv sysid`` and ``auv forward-design`` print, under a refusal, which packaged missions (and
any in the folder of the logs given) fly steps that would pin the plane: every step leg of the
plane's kind (``rudder_step`` / ``elevator_step``) of the mission held at least the advised
length and within the advised size.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["matching_missions", "refusal_advice"]

_LEG = {"yaw": ("rudder_step", "rudder_deg"), "pitch": ("elevator_step", "elevator_deg")}


def _steps(path: Path, plane: str) -> list[tuple[float, float]] | None:
    from apps.launch.mission import MissionError, load_mission

    try:
        plan = load_mission(str(path)).raw.get("apps", {}).get("helm", {}).get("plan", [])
    except (MissionError, OSError, ValueError, AttributeError):
        return None
    leg, key = _LEG[plane]
    out = []
    for entry in plan if isinstance(plan, list) else []:
        if isinstance(entry, dict) and entry.get("leg") == leg:
            try:
                out.append((float(entry[key]), float(entry["duration_s"])))
            except (KeyError, TypeError, ValueError):
                return None
    return out


def matching_missions(advice, folders=()) -> list[str]:
    """Names of the missions (packaged, then in ``folders``) whose every ``advice.plane`` step
    meets ``advice`` (:meth:`vehicle.sysid.advice.StepAdvice.admits`); a mission with no such
    step is left out."""
    from apps.launch.mission import MISSIONS_DIR

    names, seen = [], set()
    for folder in (MISSIONS_DIR, *map(Path, folders)):
        for path in sorted(Path(folder).glob("*.yaml")):
            if path.name.startswith("_") or path.stem in seen:
                continue
            steps = _steps(path, advice.plane)
            if steps and all(advice.admits(cmd, dur) for cmd, dur in steps):
                seen.add(path.stem)
                names.append(path.stem)
    return names


def refusal_advice(ident, fin_limit_deg: float) -> tuple[object, str]:
    """``(StepAdvice, text)``: what to fly instead of the record of a refused fit, naming the
    missions that do it (or saying that none of the packaged ones does)."""
    from vehicle.sysid.advice import advise

    advice = advise(ident, fin_limit_deg)
    folders = sorted({str(Path(w.log).parent) for w in ident.windows
                      if w.log and Path(w.log).parent != Path("")})
    names = matching_missions(advice, folders)
    fly = (f"fly {' or '.join(names)} (auv launch {names[0]}) and fit its log"
           if names else f"no packaged mission flies such steps: write one (a "
                         f"{_LEG[advice.plane][0]} leg per step)")
    return advice, f"{advice.line()}. {fly[0].upper()}{fly[1:]}"
