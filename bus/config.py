"""Frozen-dataclass configuration built from YAML/JSON mappings, with clear errors.

A config class is a frozen dataclass whose fields carry optional metadata::

    @dataclass(frozen=True)
    class Config:
        app_tick: float = field(default=10.0, metadata={"range": (0.1, 100.0), "units": "Hz"})
        mode: str = field(default="pid", metadata={"choices": ("pid", "p")})

:func:`from_mapping` rejects unknown keys (naming them, with the nearest valid key), missing
required keys, wrong types and out-of-range values, raising :class:`ConfigError` whose text
names where the mapping came from and the key.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import types
import typing
from collections.abc import Mapping
from typing import Any


class ConfigError(ValueError):
    """A configuration value that cannot be accepted (message names source and key).

    ``path`` holds the keys (and list indices) from the mapping's root to the offending value,
    so that a caller holding the YAML text can add the line number.
    """

    def __init__(self, message: str, path: tuple = ()) -> None:
        super().__init__(message)
        self.path = tuple(path)


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp))


def _coerce(value: Any, tp: Any, where: str, path: tuple = ()) -> Any:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _coerce(value, a, where, path)
            except ConfigError as exc:
                errors.append(exc)
        if errors:
            raise errors[0]
        raise ConfigError(f"{where}: bad value {value!r}", path)
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected a list, got {type(value).__name__} {value!r}",
                              path)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], f"{where}[{i}]", (*path, i))
                         for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"{where}: expected a list of {len(args)} items, got {len(value)}",
                              path)
        pairs = enumerate(zip(args, value, strict=True))
        return tuple(_coerce(v, a, f"{where}[{i}]", (*path, i)) for i, (a, v) in pairs)
    if origin in (dict, Mapping) or tp is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: expected a mapping, got {type(value).__name__}", path)
        return dict(value)
    if tp is Any:
        return value
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{where}: expected true or false, got {value!r}", path)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(
                f"{where}: expected a number, got {type(value).__name__} {value!r}", path)
        if not math.isfinite(value):
            raise ConfigError(f"{where}: expected a finite number, got {value!r}", path)
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected a whole number, got {value!r}", path)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(
                f"{where}: expected text, got {type(value).__name__} {value!r}", path)
        return value
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: expected a mapping, got {type(value).__name__}", path)
        return from_mapping(tp, value, where, path)
    if isinstance(value, tp):
        return value
    raise ConfigError(f"{where}: expected {_type_name(tp)}, got {value!r}", path)


def from_mapping(cls: type, mapping: Mapping[str, Any] | None, source: str = "config",
                 path: tuple = ()) -> Any:
    """Build the frozen dataclass ``cls`` from ``mapping``.

    Parameters
    ----------
    cls:
        A dataclass type; field metadata ``range=(lo, hi)`` (inclusive) and ``choices`` are
        checked; ``parse=fn(value, where, path)`` replaces the type check for that field.
    mapping:
        Keys and values (e.g. parsed YAML). ``None`` means empty.
    source:
        Where the mapping came from, for messages (e.g. ``missions/x.yaml: apps.heading``).

    Raises
    ------
    ConfigError
        Naming the source and key, and what was expected.
    """
    mapping = {} if mapping is None else mapping
    if not isinstance(mapping, Mapping):
        raise ConfigError(f"{source}: expected a mapping of keys, got {type(mapping).__name__}",
                          path)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = [k for k in mapping if k not in fields]
    if unknown:
        k = unknown[0]
        close = difflib.get_close_matches(str(k), list(fields), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(f"{source}: unknown key {k!r}{hint}; valid keys: {', '.join(fields)}",
                          (*path, k))
    hints = _hints(cls)
    kwargs = {}
    for name, f in fields.items():
        where = f"{source}: {name}"
        if name not in mapping:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"{where}: missing (required)", path)
            continue
        parse = f.metadata.get("parse")
        if parse is not None:  # a field with its own parser (e.g. a mission plan)
            kwargs[name] = parse(mapping[name], where, (*path, name))
            continue
        value = _coerce(mapping[name], hints[name], where, (*path, name))
        rng = f.metadata.get("range")
        if rng is not None and value is not None:
            lo, hi = rng
            items = value if isinstance(value, tuple) else (value,)
            for v in items:
                if not lo <= v <= hi:
                    units = f.metadata.get("units", "")
                    msg = f"{where}: {v!r} is out of range [{lo}, {hi}] {units}"
                    raise ConfigError(msg.rstrip(), (*path, name))
        choices = f.metadata.get("choices")
        if choices is not None and value not in choices:
            raise ConfigError(f"{where}: {value!r} is not one of {', '.join(map(str, choices))}",
                              (*path, name))
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"{source}: {exc}", path) from None


@functools.lru_cache(maxsize=256)
def _hints(cls: type) -> dict[str, Any]:
    """A config class's field types (resolved once per class: from_mapping runs per app per
    mission, hundreds of times in a batch)."""
    return typing.get_type_hints(cls)


def describe(cls: type) -> list[dict[str, Any]]:
    """Fields of a config class as data: name, type, default, units, range, help."""
    out = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        default = f.default if f.default is not dataclasses.MISSING else (
            f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
        out.append({
            "name": f.name,
            "type": _type_name(hints[f.name]),
            "default": default,
            "units": f.metadata.get("units", ""),
            "range": f.metadata.get("range"),
            "choices": f.metadata.get("choices"),
            "help": f.metadata.get("help", ""),
        })
    return out


def plain(value: Any) -> Any:
    """A config value as plain YAML/JSON data (dataclasses → mappings, tuples → lists)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, tuple):
        return [plain(v) for v in value]
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    return value


def example(cls: type) -> dict[str, Any]:
    """An example mapping of a config class: every field at its default."""
    return {d["name"]: plain(d["default"]) for d in describe(cls)}
