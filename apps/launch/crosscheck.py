"""Checks and settings that need the whole mission, not one app: who writes what, and units.

- **One writer per actuator** (:func:`local_writers`): for every variable one of the mission's
  own apps declares as its output (its interface's ``publishes``), the apps that write it. A
  MOOS bridge in the mission is told them (``local_outputs``) and does not import those
  variables from MOOS unless its ``moos_owns`` names them. The goals an ``external`` leg
  leaves to the outside (DESIRED_HEADING, DESIRED_DEPTH, DESIRED_SPEED, DESIRED_THRUST) are
  not the helm's in such a plan, so a bridge may bring them (a speed app still owns the thrust).
- **Speed**: a plan that gives ``speed_mps`` or a bridge that imports DESIRED_SPEED needs a
  speed app (``apps: speed: {}``); the helm is told its name (``speed_app``).
- **Rights** (:func:`steering_writers`): in a secure mission, who may write each variable that
  steers: the apps of :data:`bus.netconf.STEERING_WRITERS`' kinds, and a MOOS bridge for the
  goals its ``from_moos`` routes import (and that no app here owns), nothing more.
- **Units** (:func:`variable_units`): every variable's units as the apps' interfaces declare
  them; the bridge refuses a route between two names of different units.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from bus.config import ConfigError

#: Interface names that are no variable of their own.
_NOT_VARIABLES = ("*", "APPCAST")


def variable_units(classes) -> dict[str, str]:
    """Variable name → units, from the interfaces of the app classes (names without units and
    names two apps declare with different units are left out)."""
    seen: dict[str, set[str]] = {}
    for cls in classes:
        iface = cls.INTERFACE
        for v in (*iface.subscribes, *iface.publishes):
            if v.name not in _NOT_VARIABLES and v.units:
                seen.setdefault(v.name, set()).add(v.units)
    return {n: next(iter(u)) for n, u in seen.items() if len(u) == 1}


def local_writers(entries, app_class) -> dict[str, tuple[str, ...]]:
    """Variable → the mission's own apps (not bridges) that write it (see the module doc);
    ``app_class`` gives the App class of an app kind."""
    from apps.helm.plan import EXTERNAL_GOALS, External

    out: dict[str, list[str]] = {}
    for a in entries:
        if a.kind == "moosbridge":
            continue
        external = a.kind == "helm" and any(isinstance(leg, External) for leg in a.config.plan)
        for v in app_class(a.kind).INTERFACE.publishes:
            if v.name in _NOT_VARIABLES or (external and v.name in EXTERNAL_GOALS):
                continue
            out.setdefault(v.name, []).append(a.name)
    return {k: tuple(v) for k, v in out.items()}


def cross_check(entries: tuple, fail: Callable[[ConfigError], Exception], app_class) -> tuple:
    """The entries with the settings that depend on the others filled in; raises
    ``fail(ConfigError)`` for a mission whose apps do not fit together."""
    speed = [a.name for a in entries if a.kind == "speed"]
    out = []
    for a in entries:
        cfg = a.config
        if a.kind == "helm":
            for i, leg in enumerate(cfg.plan):
                if getattr(leg, "speed_mps", None) is not None and not speed:
                    raise fail(ConfigError(
                        f"apps.{a.name}.plan[{i}]: speed_mps needs a speed loop to turn it "
                        "into thrust: add `speed: {}` to apps", ("apps", a.name, "plan", i)))
            if speed and not cfg.speed_app:
                cfg = dataclasses.replace(cfg, speed_app=speed[0])
        if a.kind == "moosbridge":
            imported = {r.target or r.pattern for r in cfg.routes("from_moos")}
            if "DESIRED_SPEED" in imported and not speed:
                raise fail(ConfigError(
                    f"apps.{a.name}.from_moos: DESIRED_SPEED (m/s) is imported, but no app "
                    "here turns a speed into thrust: add `speed: {}` to apps",
                    ("apps", a.name, "from_moos")))
            writers = local_writers(entries, app_class)
            cfg = dataclasses.replace(cfg, local_outputs=tuple(
                f"{k}={'+'.join(v)}" for k, v in sorted(writers.items())))
        out.append(dataclasses.replace(a, config=cfg) if cfg is not a.config else a)
    return tuple(out)


def bridge_imports(config, names) -> set[str]:
    """Of ``names`` (bus variables), the ones a bridge's ``from_moos`` routes bring and that
    the community's own apps do not own (``local_outputs`` less ``moos_owns``)."""
    owners = config.owners()
    out = set()
    for r in config.routes("from_moos"):
        rx = r.regex()
        for n in names:
            if n in owners:
                continue
            if r.target and "*" not in r.target:
                hit = n == r.target
            elif r.target:  # PATTERN*->NEW*: n is a NEW* name
                pre, _, post = r.target.partition("*")
                hit = n.startswith(pre) and n.endswith(post) and len(n) >= len(pre + post)
            else:
                hit = rx.match(n) is not None
            if hit:
                out.add(n)
    return out


def steering_writers(entries) -> dict[str, tuple[str, ...]]:
    """Variable that steers → the app names that may write it (secure missions)."""
    from bus.netconf import STEERING_WRITERS

    out = {var: [a.name for a in entries if a.kind in kinds]
           for var, kinds in STEERING_WRITERS.items()}
    for a in entries:
        if a.kind == "moosbridge":
            for var in bridge_imports(a.config, tuple(STEERING_WRITERS)):
                out[var].append(a.name)
    return {k: tuple(v) for k, v in out.items()}
