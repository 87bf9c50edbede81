"""The ``external`` leg's verdict on the goals from outside (pure: no bus).

An external leg flies DESIRED_HEADING, DESIRED_DEPTH and one drive from outside: DESIRED_SPEED
(m/s, through the speed loop) or DESIRED_THRUST (%). :func:`external_problem` says, for one
helm tick, whether they can be flown, why not, and whether that ends the mission.
"""

from __future__ import annotations

from dataclasses import dataclass

from apps.helm.plan import EXTERNAL_DRIVES

#: The reason given while a leg waits for its first goals.
WAITING = "waiting for the first goals"


@dataclass(frozen=True)
class Verdict:
    """``problem`` None: fly; ``latch`` True: abort the mission, None: still waiting."""

    problem: str | None
    latch: bool | None
    drive: str = ""


def external_problem(t: float, leg, index: int, leg_t0: float, goals: dict, sources: dict,
                     speed_app: str, speed_on_since: float | None,
                     loop_thrust_t: float | None, max_depth_m: float) -> Verdict:
    """The verdict at community time ``t`` (s).

    Parameters
    ----------
    leg : apps.helm.plan.External
        ``stale_s`` and ``wait_s`` (s).
    index, leg_t0 : int, float
        The leg's index in the plan (0-based) and start time (s).
    goals, sources : dict
        Name → (value, time) of the newest goal from outside, and name → who posted it.
    speed_app : str
        The speed loop's name ("" when the community has none).
    speed_on_since, loop_thrust_t : float or None
        Since when the speed loop is enabled, and the time of its newest DESIRED_THRUST (s).
    max_depth_m : float
        The helm's depth limit (m).
    """
    where = f"leg {index + 1} (external)"
    fresh = [n for n in EXTERNAL_DRIVES if n in goals and t - goals[n][1] <= leg.stale_s]
    if len(fresh) == 2:
        a, b = (f"{n} ({u}, from {sources.get(n, '?')})"
                for n, u in zip(EXTERNAL_DRIVES, ("m/s", "%"), strict=True))
        return Verdict(f"{where}: refused: both {a} and {b} come from outside; an external "
                       "leg takes one drive (route DESIRED_SPEED for the speed loop, or "
                       "DESIRED_THRUST)", True)
    seen = [n for n in EXTERNAL_DRIVES if n in goals]
    drive = fresh[0] if fresh else max(seen, key=lambda n: goals[n][1]) if seen else ""
    needed = ["DESIRED_HEADING", "DESIRED_DEPTH"] + ([drive] if drive else [])
    missing = [n for n in needed if n not in goals]
    if not drive:
        missing.append("DESIRED_SPEED or DESIRED_THRUST")
    if missing:
        if t - leg_t0 < leg.wait_s:
            return Verdict(WAITING, None, drive)
        return Verdict(f"{where}: no {', '.join(missing)} from outside within wait_s "
                       f"{leg.wait_s:g} s", True, drive)
    for name in needed:
        if t - goals[name][1] > leg.stale_s:
            return Verdict(f"goals stale: no {name} from outside for more than "
                           f"{leg.stale_s:g} s", False, drive)
    if drive == "DESIRED_SPEED":
        if not speed_app:
            return Verdict("DESIRED_SPEED from outside, but no speed loop here turns it into "
                           "thrust (add apps: speed: {} to the mission)", False, drive)
        if speed_on_since is not None and t - speed_on_since > leg.stale_s and (
                loop_thrust_t is None or t - loop_thrust_t > leg.stale_s):
            return Verdict(f"speed loop {speed_app}: no DESIRED_THRUST for more than "
                           f"{leg.stale_s:g} s", False, drive)
    depth = goals["DESIRED_DEPTH"][0]
    if depth > max_depth_m:
        return Verdict(f"goal DESIRED_DEPTH {depth:g} m beyond max_depth_m {max_depth_m:g}",
                       False, drive)
    return Verdict(None, False, drive)
