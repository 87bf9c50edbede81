"""Live goals: ``HELM_UPDATE`` text changes the goals of the leg in progress (MOOS-IvP's
``*_UPDATES`` variables).

The text is ``key=value`` pairs separated by commas, e.g. ``heading=320,depth=6,thrust=60`` or
``speed=1.5`` (``heading_deg``, ``depth_m``, ``thrust_pct``, ``speed_mps`` are the same keys as in
a mission file; the short names are the same keys without their units, as MOOS-IvP's
``speed=``). It is checked like a leg of a mission file: the keys must be known, the values
numbers in the legs' ranges (heading 0–360°, depth 0–1000 m and not beyond the helm's
``max_depth_m``, thrust 0–100 %, speed 0–5 m/s), thrust and speed not both. A text that fails
changes nothing.

A thrust replaces a speed goal and a speed replaces a thrust (one drive at a time). A speed
needs a speed loop in the community (``apps: speed: {}``) to turn it into thrust; without one
it is refused.

An accepted update replaces those goals of the leg in progress (the others stay); the later legs
take it over for the goals they leave out, as they do a previous leg's. It is refused while no
leg is in progress (before the first fix, after the end) and in a leg whose goals do not come
from the helm (``external``).
"""

from __future__ import annotations

from dataclasses import replace

from apps.helm.plan import Goals
from bus.config import ConfigError, from_mapping

#: Keys of an update -> the goal they set (a mission file's key).
KEYS = {"heading": "heading_deg", "heading_deg": "heading_deg",
        "depth": "depth_m", "depth_m": "depth_m",
        "thrust": "thrust_pct", "thrust_pct": "thrust_pct",
        "speed": "speed_mps", "speed_mps": "speed_mps"}
#: Legs whose goals are not the helm's to change.
FOREIGN_GOAL_LEGS = ("external",)
SOURCE = "HELM_UPDATE"


def parse_update(text: str, max_depth_m: float | None = None) -> dict[str, float]:
    """The goals an update sets, checked as a mission file's leg would be.

    Parameters
    ----------
    text : str
        ``key=value[,key=value…]``, keys in :data:`KEYS`.
    max_depth_m : float, optional
        The helm's depth limit (m): a deeper depth goal is refused.

    Returns
    -------
    dict
        ``{"heading_deg": deg, "depth_m": m, "thrust_pct": %, "speed_mps": m/s}`` (only
        the keys given).

    Raises
    ------
    ConfigError
        Naming the key (or the pair) and what was expected.
    """
    pairs = [p.strip() for p in str(text).split(",")]
    if not any(pairs):
        raise ConfigError(f"{SOURCE}: empty; expected key=value pairs such as "
                          "heading=320,depth=6,thrust=60 or speed=1.5")
    mapping: dict[str, float | str] = {}
    for pair in pairs:
        if "=" not in pair:
            raise ConfigError(f"{SOURCE}: {pair!r}: expected key=value (keys: heading, depth, "
                              "thrust, speed)")
        key, value = (s.strip() for s in pair.split("=", 1))
        goal = KEYS.get(key)
        if goal is None:
            raise ConfigError(f"{SOURCE}: unknown key {key!r}; valid keys: heading, depth, "
                              "thrust, speed (or heading_deg, depth_m, thrust_pct, "
                              "speed_mps)")
        if goal in mapping:
            raise ConfigError(f"{SOURCE}: {key!r} given twice")
        try:
            mapping[goal] = float(value)
        except ValueError:
            mapping[goal] = value  # from_mapping names it: expected a number
    if "thrust_pct" in mapping and "speed_mps" in mapping:
        raise ConfigError(f"{SOURCE}: give thrust (%) or speed (m/s), not both")
    goals = from_mapping(Goals, mapping, SOURCE)
    if max_depth_m is not None and goals.depth_m is not None and goals.depth_m > max_depth_m:
        raise ConfigError(f"{SOURCE}: depth_m: {goals.depth_m:g} m is beyond the helm's "
                          f"max_depth_m {max_depth_m:g}")
    return {k: getattr(goals, k) for k in mapping}


def apply_update(seq, goals: dict[str, float], speed_app: str = "") -> str:
    """Change the goals of ``seq``'s leg in progress; returns its new ``HELM_LEG`` marker.

    Parameters
    ----------
    seq : apps.helm.plan.Sequencer
    goals : dict
        From :func:`parse_update`.
    speed_app : str
        The community's speed loop ("" when it has none: a speed goal is refused).

    Raises
    ------
    ValueError
        No leg in progress, one whose goals are not the helm's, or a speed with no speed loop.
    """
    leg = seq.leg
    if leg is None:
        state = "the mission is over" if seq.done else "no leg has started yet"
        raise ValueError(f"{SOURCE}: {state}")
    if leg.leg in FOREIGN_GOAL_LEGS:
        raise ValueError(f"{SOURCE}: the goals of an {leg.leg} leg come from the bus")
    if "speed_mps" in goals and not speed_app:
        raise ValueError(f"{SOURCE}: a speed goal needs a speed loop to turn it into thrust, "
                         "and this mission has none (add `speed: {}` to apps, or give thrust=%)")
    if "thrust_pct" in goals:  # a thrust replaces a speed goal (one drive at a time)
        goals = {**goals, "speed_mps": None}
    elif "speed_mps" in goals:  # and a speed replaces a thrust
        goals = {**goals, "thrust_pct": None}
    seq.goals = replace(seq.goals, **goals)
    seq.settled_since = None  # "until: settled" starts over on the new goals
    seq.updates += 1
    g = seq.goals
    speed = f",speed_mps={g.speed_mps:g}" if g.speed_mps is not None else ""
    return (f"index={seq.index + 1},leg={leg.leg},heading_deg={g.heading_deg},"
            f"depth_m={g.depth_m},thrust_pct={g.thrust_pct}{speed},update={seq.updates}")
