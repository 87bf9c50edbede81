"""Mission files: YAML with line numbers, ``extends``, ``-D`` overrides, full validation.

A mission names the vehicle, the clock, the apps with their configuration and the helm's plan
(an annotated example: docs/missions.md, "A mission file"). ``extends: other.yaml`` starts from
another mission, merged key by key; ``-D key.path=value`` overrides any value (read as YAML).
Everything is validated before any process starts: every error names the file, the line, the
key and what was expected, and raises :class:`MissionError`.
"""

from __future__ import annotations

import copy
import importlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from bus.config import ConfigError, from_mapping

#: App kind -> "module:Class". The module is also what the launcher runs (``python -m``).
APP_KINDS = {
    "sim": "apps.sim.app:SimApp",
    "helm": "apps.helm.app:HelmApp",
    "heading": "apps.heading.app:HeadingApp",
    "pitch": "apps.pitch.app:PitchApp",
    "depth": "apps.depth.app:DepthApp",
    "logger": "apps.logger.app:LoggerApp",
    "moosbridge": "apps.moosbridge.app:MoosBridgeApp",
    "speed": "apps.speed.app:SpeedApp",
}
CONTROLLERS = ("heading", "pitch", "depth")
MISSIONS_DIR = Path(__file__).resolve().parents[2] / "missions"


class MissionError(ValueError):
    """A mission that cannot be flown; the message names file, line, key and the rule."""


def app_class(kind: str):
    """The App class of an app kind."""
    mod, cls = APP_KINDS[kind].split(":")
    return getattr(importlib.import_module(mod), cls)


@dataclass(frozen=True)
class Clock:
    """How community time runs."""

    mode: str = field(default="lockstep", metadata={"choices": ("lockstep", "real")})
    tick: float = field(default=0.1, metadata={"range": (0.001, 10.0), "units": "s"})
    warp: float = field(default=1.0, metadata={"range": (0.01, 1000.0)})


@dataclass(frozen=True)
class AppEntry:
    """An app of the mission: its kind, restart policy and configuration mapping."""

    name: str
    kind: str
    restart: str
    config: Any


@dataclass(frozen=True)
class Mission:
    """A validated mission."""

    name: str
    path: str
    description: str
    vehicle: str
    clock: Clock
    timeout_s: float
    seed: int
    apps: tuple[AppEntry, ...]
    raw: dict
    security_enabled: bool = False


@dataclass(frozen=True)
class Security:
    """``security:`` of a mission: Zenoh username/password and write access control."""

    enabled: bool = field(default=False, metadata={
        "help": "credentials per app; only the helm writes the goals, only the controllers "
                "(and the helm's open-loop steps) the deflections"})


@dataclass(frozen=True)
class _Top:
    name: str = ""
    description: str = ""
    extends: str = ""
    vehicle: str = "caribou_extended"
    gains: str = ""
    seed: int = field(default=0, metadata={"range": (0, 2**32 - 1)})
    lat_origin: float | None = field(default=None, metadata={
        "range": (-80.0, 84.0), "units": "deg", "help": "datum of NAV_X/NAV_Y (a .moos "
                                                        "file's LatOrigin)"})
    long_origin: float | None = field(default=None, metadata={
        "range": (-180.0, 180.0), "units": "deg", "help": "datum (LongOrigin)"})
    clock: Clock = field(default_factory=Clock)
    timeout_s: float = field(default=3600.0, metadata={"range": (1.0, 1e7), "units": "s"})
    apps: dict = field(default_factory=dict)
    security: Security = field(default_factory=lambda: Security())


# -- YAML with lines -------------------------------------------------------------------------
def _lines(node, path: tuple, out: dict) -> None:
    out.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            key = k.value
            out[(*path, key)] = k.start_mark.line + 1
            _lines(v, (*path, key), out)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            out[(*path, i)] = v.start_mark.line + 1
            _lines(v, (*path, i), out)


def _read(path: Path) -> tuple[dict, dict]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MissionError(f"{path}: no such mission file") from None
    except OSError as exc:
        raise MissionError(f"{path}: cannot read: {exc.strerror}") from None
    key = (str(path), text)
    hit = _PARSED.get(key)
    if hit is None:  # a batch worker loads one mission per flight: parsed once
        hit = _parse(path, text)
        while len(_PARSED) >= 16:
            _PARSED.pop(next(iter(_PARSED), None), None)
        _PARSED[key] = hit
    data, where = hit
    return copy.deepcopy(data), dict(where)  # the caller's own: overrides edit it


#: (path, text) -> the mission file's (data, where) (:func:`_read`).
_PARSED: dict[tuple[str, str], tuple[dict, dict]] = {}


def _parse(path: Path, text: str) -> tuple[dict, dict]:
    try:
        try:  # libyaml's parser when there is one; errors in pure PyYAML's words
            fast = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
            node = yaml.compose(text, Loader=fast)
            data = yaml.load(text, Loader=fast)  # noqa: S506 - a safe loader
        except yaml.YAMLError:
            node = yaml.compose(text)
            data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        line = f"{mark.line + 1}" if mark else "?"
        problem = getattr(exc, "problem", None) or str(exc)
        raise MissionError(f"{path}:{line}: not valid YAML: {problem}") from None
    if not isinstance(data, dict):
        raise MissionError(f"{path}:1: expected a mapping of mission keys at the top")
    lines: dict = {}
    if node is not None:
        _lines(node, (), lines)
    where = {k: (str(path), v) for k, v in lines.items()}
    return data, where


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _load_tree(path: Path, seen: tuple[Path, ...] = ()) -> tuple[dict, dict]:
    path = path.resolve()
    if path in seen:
        chain = " -> ".join(p.name for p in (*seen, path))
        raise MissionError(f"{seen[-1]}: extends: cycle of missions: {chain}")
    data, where = _read(path)
    ext = data.get("extends")
    if ext:
        if not isinstance(ext, str):
            f, ln = where.get(("extends",), (str(path), 1))
            raise MissionError(f"{f}:{ln}: extends: expected a file name, got {ext!r}")
        base_path = (path.parent / ext)
        if not base_path.exists():
            f, ln = where.get(("extends",), (str(path), 1))
            raise MissionError(f"{f}:{ln}: extends: no such mission file {ext!r}")
        base, bwhere = _load_tree(base_path, (*seen, path))
        data = _merge(base, {k: v for k, v in data.items() if k != "extends"})
        where = {**bwhere, **where}
    return data, where


def parse_override(text: str) -> tuple[tuple[str, ...], Any]:
    """``key.path=value`` → (keys, value read as YAML)."""
    if "=" not in text:
        raise MissionError(f"-D {text}: expected key.path=value")
    key, value = text.split("=", 1)
    keys = tuple(k for k in key.strip().split("."))
    if not keys or any(not k for k in keys):
        raise MissionError(f"-D {text}: bad key path {key!r}")
    try:  # libyaml's parser when there is one: the same values, the same resolution
        v = yaml.load(value, Loader=_LOADER) if value.strip() else ""  # noqa: S506 - safe
    except yaml.YAMLError:
        try:
            v = yaml.safe_load(value)
        except yaml.YAMLError:
            v = value
    return keys, v


_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def override(key: str, value: Any) -> str:
    """The ``-D`` text ``key=value`` that :func:`parse_override` reads back as ``value``
    exactly (floats bit for bit, strings that look like numbers quoted)."""
    text = yaml.dump(value, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper),
                     default_flow_style=True, width=10**9)
    if text.endswith("\n...\n"):
        text = text[:-5]
    return f"{key}={text.rstrip()}"


def _apply(data: dict, keys: tuple[str, ...], value: Any) -> tuple:
    """Set ``value`` at ``keys`` (list items by index); returns the path with indices as ints."""
    d: Any = data
    path: list = []
    for i, k in enumerate(keys):
        last = i == len(keys) - 1
        if isinstance(d, list):
            if not k.isdigit() or int(k) >= len(d):
                raise MissionError(f"-D {'.'.join(keys)}: {'.'.join(keys[:i])} is a list of "
                                   f"{len(d)} items; {k!r} is not an index of it")
            k = int(k)
        path.append(k)
        if last:
            d[k] = value
        else:
            if isinstance(d, dict) and not isinstance(d.get(k), (dict, list)):
                d[k] = {}
            d = d[k]
    return tuple(path)


def resolve(name_or_path: str) -> Path:
    """A mission path: as given, or ``missions/<name>.yaml``."""
    p = Path(name_or_path)
    if p.exists() or p.suffix in (".yaml", ".yml") or "/" in name_or_path:
        return p
    return MISSIONS_DIR / f"{name_or_path}.yaml"


def _anchor_vehicle_paths(data: dict, where: dict) -> None:
    """A relative vehicle file path written in a mission file is relative to that file.

    (``vehicle: payload.yaml`` beside the mission works from any directory; a path given with
    ``-D`` stays relative to the working directory, where the user typed it.)
    """
    spots = [("vehicle",)] + [("apps", n, "vehicle") for n in (data.get("apps") or {})
                              if isinstance((data["apps"] or {}).get(n), dict)]
    for keys in spots:
        node = data
        for k in keys[:-1]:
            node = node.get(k) if isinstance(node, dict) else None
        v = node.get(keys[-1]) if isinstance(node, dict) else None
        src = where.get(keys)
        if not (isinstance(v, str) and src and src[0] != "-D"):
            continue
        if (v.endswith((".yaml", ".yml")) or "/" in v) and not Path(v).is_absolute():
            candidate = Path(src[0]).parent / v
            if candidate.is_file():
                node[keys[-1]] = str(candidate)


def _check_apps_shape(data: dict) -> None:
    """``apps:`` is a mapping of app name → mapping (or empty), before anything walks it."""
    apps = data.get("apps")
    if apps is None:
        return
    if not isinstance(apps, dict):
        raise ConfigError(f"mission: apps: expected a mapping of app name -> settings, got "
                          f"{type(apps).__name__} {apps!r}", ("apps",))
    for name, raw in apps.items():
        if not isinstance(name, str):
            raise ConfigError(f"mission: apps: app names are text, got {name!r}", ("apps",))
        if raw is not None and not isinstance(raw, dict):
            raise ConfigError(f"apps.{name}: expected a mapping of settings (or nothing), got "
                              f"{type(raw).__name__} {raw!r}", ("apps", name))


def load_mission(name_or_path: str, overrides: list[str] = ()) -> Mission:
    """Read, merge, override and validate a mission (raises :class:`MissionError`)."""
    path = resolve(name_or_path)
    data, where = _load_tree(path)
    for text in overrides:
        keys, value = parse_override(text)
        where[_apply(data, keys, value)] = ("-D", 0)

    def fail(exc: ConfigError) -> MissionError:
        p = tuple(exc.path)
        while p and p not in where:
            p = p[:-1]
        f, ln = where.get(p, (str(path), 1))
        loc = f"-D {'.'.join(map(str, exc.path))}" if f == "-D" else f"{f}:{ln}"
        return MissionError(f"{loc}: {exc}")

    try:
        _check_apps_shape(data)
    except ConfigError as exc:
        raise fail(exc) from None
    _anchor_vehicle_paths(data, where)
    try:
        top = from_mapping(_Top, data, "mission")
    except ConfigError as exc:
        raise fail(exc) from None
    if not top.apps:
        raise MissionError(f"{path}:1: apps: missing (the apps to start)")
    entries = []
    for name, raw in top.apps.items():
        raw = dict(raw or {})
        kind = raw.pop("app", name)
        restart = raw.pop("restart", "no")
        at = ("apps", name)
        if kind not in APP_KINDS:
            raise fail(ConfigError(f"apps.{name}: unknown app {kind!r} (known: "
                                   f"{', '.join(APP_KINDS)}; set app: KIND for another name)",
                                   at))
        if restart not in ("no", "on-failure"):
            raise fail(ConfigError(f"apps.{name}: restart: {restart!r} is not one of no, "
                                   f"on-failure", (*at, "restart")))
        cls = app_class(kind)
        keys = {f for f in cls.Config.__dataclass_fields__}
        if "vehicle" in keys:
            raw.setdefault("vehicle", top.vehicle)
        if kind in CONTROLLERS and top.gains:
            raw.setdefault("gains", top.gains)
        if kind == "sim":
            raw.setdefault("seed", top.seed)
        for k in ("lat_origin", "long_origin"):  # the datum: the bridge's NAV_LAT/NAV_LONG
            if k in keys and getattr(top, k) is not None:
                raw.setdefault(k, getattr(top, k))
        clocks = getattr(cls, "CLOCKS", ("lockstep", "real"))
        if top.clock.mode not in clocks:  # e.g. the MOOS bridge: a MOOSDB has no lockstep
            why = getattr(importlib.import_module(cls.__module__), "LOCKSTEP_REFUSAL", "")
            raise fail(ConfigError(f"apps.{name}: {kind} runs with the {' or '.join(clocks)} "
                                   f"clock, not {top.clock.mode}" + (f": {why}" if why else ""),
                                   ("clock", "mode")))
        try:
            cfg = from_mapping(cls.Config, raw, f"apps.{name}", at)
            cls.check_config(cfg)
        except ConfigError as exc:
            raise fail(exc) from None
        except ValueError as exc:
            raise fail(ConfigError(f"apps.{name}: {exc}", at)) from None
        entries.append(AppEntry(name, kind, restart, cfg))
    from apps.launch.crosscheck import cross_check

    entries = list(cross_check(tuple(entries), fail, app_class))
    return Mission(top.name or path.stem, str(path), top.description, top.vehicle, top.clock,
                   top.timeout_s, top.seed, tuple(entries), data, top.security.enabled)
