"""YAML machinery behind :mod:`vehicle.model.params`: line-aware loading, validation, text edits.

A vehicle file is *composed* (not just loaded) with PyYAML so that every key keeps the line it
was written on; :func:`build` then turns a mapping node into a frozen dataclass whose fields
describe their YAML key, kind and allowed range in ``dataclasses.field(metadata=...)``::

    length: float = num("length_m", lo=0.1, hi=20.0)      # a finite float in [lo, hi]
    yaw: YawParams = sub("yaw", YawParams)                  # a nested mapping
    sets: dict = table("linear_sets", LinearSet)            # name -> mapping
    den: tuple = floats("lag_den", 3)                       # a list of 3 floats
    on: bool = flag("enabled")                              # true / false
    mode: str = word("kind", choices=("a", "b"))            # one of the choices

Anything unexpected raises :class:`VehicleFileError` naming ``file:line``, the dotted key path
and what was expected. :func:`replace_entry` edits one entry of a mapping *in the text*, so
comments and the rest of the file survive (used by ``with_linear_set`` / ``with_gain_set``).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import yaml
from yaml.constructor import SafeConstructor
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_BOOL = "tag:yaml.org,2002:bool"
_STR = "tag:yaml.org,2002:str"


class VehicleFileError(ValueError):
    """A vehicle file that cannot be accepted; the message names file, line, key and the rule."""


def num(key: str, lo: float = -math.inf, hi: float = math.inf, default: Any = dataclasses.MISSING,
        *, lo_open: bool = False) -> Any:
    """Field: a finite number in ``[lo, hi]`` (``(lo, hi]`` when ``lo_open``) stored as float."""
    meta = {"key": key, "kind": "num", "lo": lo, "hi": hi, "lo_open": lo_open}
    return dataclasses.field(default=default, metadata=meta)


def sub(key: str, cls: type, default: Any = dataclasses.MISSING) -> Any:
    """Field: a nested mapping built into dataclass ``cls`` (optional when ``default`` given)."""
    return dataclasses.field(default=default, metadata={"key": key, "kind": "sub", "cls": cls})


def table(key: str, cls: type) -> Any:
    """Field: a mapping of names to mappings, each built into ``cls`` (a dict, insertion order)."""
    return dataclasses.field(metadata={"key": key, "kind": "table", "cls": cls})


def floats(key: str, n: int, lo: float = -math.inf, hi: float = math.inf) -> Any:
    """Field: a list of exactly ``n`` finite numbers in ``[lo, hi]`` stored as a tuple."""
    return dataclasses.field(metadata={"key": key, "kind": "floats", "n": n, "lo": lo, "hi": hi})


def flag(key: str, default: Any = dataclasses.MISSING) -> Any:
    """Field: ``true`` or ``false``."""
    return dataclasses.field(default=default, metadata={"key": key, "kind": "flag"})


def word(key: str, choices: tuple[str, ...] | None = None,
         default: Any = dataclasses.MISSING) -> Any:
    """Field: a string (one of ``choices`` when given)."""
    meta = {"key": key, "kind": "word", "choices": choices}
    return dataclasses.field(default=default, metadata=meta)


class Context:
    """Where a node came from: the file name used in every error message."""

    def __init__(self, source: str) -> None:
        self.source = source
        self._ctor = SafeConstructor()

    def fail(self, node: Node | None, path: str, what: str) -> VehicleFileError:
        """Build the error for ``path`` at ``node``'s line (1-based)."""
        line = f":{node.start_mark.line + 1}" if node is not None else ""
        return VehicleFileError(f"{self.source}{line}: {path}: {what}")

    def scalar(self, node: Node) -> Any:
        """The Python value of a scalar node (yaml's safe resolution)."""
        return self._ctor.construct_object(node, deep=True)


def compose_file(path: Path) -> tuple[MappingNode, str]:
    """Compose ``path`` into its root mapping node; returns (node, text)."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise VehicleFileError(f"{path}: cannot read the vehicle file ({exc.strerror})") from exc
    try:
        try:  # libyaml's parser when there is one (16x faster); errors in pure PyYAML's words
            root = yaml.compose(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
        except yaml.YAMLError:
            root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f":{mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or " ".join(str(exc).split())
        raise VehicleFileError(f"{path}{line}: not valid YAML: {problem}") from exc
    if not isinstance(root, MappingNode):
        raise VehicleFileError(f"{path}:1: (top level): expected a mapping of sections")
    return root, text


def _pairs(ctx: Context, node: MappingNode, path: str) -> dict[str, tuple[Node, Node]]:
    out: dict[str, tuple[Node, Node]] = {}
    for knode, vnode in node.value:
        if not isinstance(knode, ScalarNode):
            raise ctx.fail(knode, path or "(top level)", "keys must be plain names")
        key = str(knode.value)
        if key in out:
            raise ctx.fail(knode, _join(path, key), "duplicate key")
        out[key] = (knode, vnode)
    return out


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _number(ctx: Context, node: Node, path: str, meta: dict) -> float:
    if not isinstance(node, ScalarNode) or node.tag not in (_INT, _FLOAT):
        raise ctx.fail(node, path, f"expected a number, got {_show(node)}")
    value = float(ctx.scalar(node))
    lo, hi = meta["lo"], meta["hi"]
    bad_lo = value <= lo if meta.get("lo_open") else value < lo
    if not math.isfinite(value) or bad_lo or value > hi:
        left = "(" if meta.get("lo_open") else "["
        raise ctx.fail(node, path, f"expected a finite number in {left}{lo:g}, {hi:g}], "
                                   f"got {value!r}")
    return value


def _show(node: Node) -> str:
    if isinstance(node, ScalarNode):
        return repr(node.value) if node.tag == _STR else node.value or "nothing"
    return "a list" if isinstance(node, SequenceNode) else "a mapping"


def build(cls: type, ctx: Context, node: Node, path: str, memo: dict | None = None) -> Any:
    """Build dataclass ``cls`` from mapping ``node`` (key path ``path``), validating everything.

    ``memo`` (optional, kept by the caller between builds) holds what was built from each node
    object: a node built before gives the object built then, without being walked again. A
    tree edited by :func:`vehicle.model.yamledit.replace_values` shares every node it did not
    change with the tree it came from, so building it with the first build's memo builds only
    the edited nodes' sections (each with its checks) and gives what a build of the whole
    tree gives. Nodes are never changed in place.
    """
    if memo is not None:
        hit = memo.get((id(node), cls))
        if hit is not None and hit[0] is node:
            return hit[1]
    obj = _build(cls, ctx, node, path, memo)
    if memo is not None:
        memo[(id(node), cls)] = (node, obj)  # the node kept with it: its id stays its own
    return obj


def _build(cls: type, ctx: Context, node: Node, path: str, memo: dict | None) -> Any:
    if not isinstance(node, MappingNode):
        raise ctx.fail(node, path, f"expected a mapping of {_keys(cls)}, got {_show(node)}")
    pairs = _pairs(ctx, node, path)
    known = {f.metadata["key"]: f for f in dataclasses.fields(cls) if f.metadata.get("key")}
    for key, (knode, _) in pairs.items():
        if key not in known:
            raise ctx.fail(knode, _join(path, key), f"unknown key; expected one of {_keys(cls)}")
    kwargs = {}
    for key, f in known.items():
        where = _join(path, key)
        if key not in pairs:
            has_default = f.default is not dataclasses.MISSING
            if has_default:
                continue
            raise ctx.fail(node, where, f"missing key ({_expect(f.metadata)})")
        kwargs[f.name] = _value(ctx, f.metadata, pairs[key][1], where, memo)
    obj = cls(**kwargs)
    check = getattr(obj, "_check", None)
    if check is not None:
        problem = check()
        if problem:
            raise ctx.fail(node, path or "(top level)", problem)
    return obj


def _value(ctx: Context, meta: dict, node: Node, where: str, memo: dict | None) -> Any:
    kind = meta["kind"]
    if kind == "num":
        return _number(ctx, node, where, meta)
    if kind == "sub":
        return build(meta["cls"], ctx, node, where, memo)
    if kind == "table":
        if not isinstance(node, MappingNode) or not node.value:
            raise ctx.fail(node, where, f"expected a non-empty mapping of names, got {_show(node)}")
        return {k: build(meta["cls"], ctx, v, _join(where, k), memo)
                for k, (_, v) in _pairs(ctx, node, where).items()}
    if kind == "floats":
        if not isinstance(node, SequenceNode) or len(node.value) != meta["n"]:
            raise ctx.fail(node, where, f"expected a list of {meta['n']} numbers, got "
                                        f"{_show(node)}")
        return tuple(_number(ctx, v, f"{where}[{i}]", meta) for i, v in enumerate(node.value))
    if kind == "flag":
        if not isinstance(node, ScalarNode) or node.tag != _BOOL:
            raise ctx.fail(node, where, f"expected true or false, got {_show(node)}")
        return bool(ctx.scalar(node))
    if not isinstance(node, ScalarNode) or node.tag != _STR:
        raise ctx.fail(node, where, f"expected a string, got {_show(node)}")
    value = str(node.value)
    if meta["choices"] and value not in meta["choices"]:
        raise ctx.fail(node, where, f"expected one of {', '.join(meta['choices'])}, got {value!r}")
    return value


def _keys(cls: type) -> str:
    return ", ".join(f.metadata["key"] for f in dataclasses.fields(cls) if f.metadata.get("key"))


def _expect(meta: dict) -> str:
    kind = meta["kind"]
    if kind == "num":
        return f"a number in [{meta['lo']:g}, {meta['hi']:g}]"
    if kind in ("sub", "table"):
        return f"a mapping of {_keys(meta['cls'])}" if kind == "sub" else "a mapping of names"
    if kind == "floats":
        return f"a list of {meta['n']} numbers"
    return "true or false" if kind == "flag" else "a string"


def to_plain(obj: Any) -> Any:
    """The YAML-ready mapping of a dataclass built by :func:`build` (inverse of ``build``)."""
    if dataclasses.is_dataclass(obj):
        out = {}
        for f in dataclasses.fields(obj):
            if not f.metadata.get("key"):
                continue
            value = getattr(obj, f.name)
            if f.metadata["kind"] == "table":
                out[f.metadata["key"]] = {k: to_plain(v) for k, v in value.items()}
            elif f.metadata["kind"] == "floats":
                out[f.metadata["key"]] = [float(v) for v in value]
            else:
                out[f.metadata["key"]] = to_plain(value)
        return out
    return obj


def _flow(value: Any) -> str:
    """One-line YAML flow rendering of plain data (floats in shortest round-trip form)."""
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        text = repr(value)
        return text if ("." in text or "e" in text or "n" in text) else text + ".0"
    return str(value)


def render_entry(name: str, plain: dict, indent: int) -> str:
    """Render ``name: {...}`` with one line per nested mapping, aligned under the first brace."""
    head = f"{name}: {{"
    pad = " " * (indent + len(head))
    parts = [f"{k}: {_flow(v)}" for k, v in plain.items()]
    scalars = [p for (k, v), p in zip(plain.items(), parts, strict=True) if not isinstance(v, dict)]
    nested = [p for (k, v), p in zip(plain.items(), parts, strict=True) if isinstance(v, dict)]
    lines = [", ".join(scalars)] if scalars else []
    lines += nested
    return head + (",\n" + pad).join(lines) + "}"


def replace_entry(text: str, root: MappingNode, section: str, name: str, plain: dict,
                  source: str) -> str:
    """Return ``text`` with entry ``name`` of top-level mapping ``section`` replaced or added.

    The entry is written in flow style; every other byte of the file is kept.
    """
    ctx = Context(source)
    pairs = _pairs(ctx, root, "")
    if section not in pairs or not isinstance(pairs[section][1], MappingNode):
        raise VehicleFileError(f"{source}: {section}: the file has no such mapping to edit")
    snode = pairs[section][1]
    if snode.flow_style:
        raise VehicleFileError(f"{source}:{snode.start_mark.line + 1}: {section}: "
                               "cannot edit a flow-style section; write it in block style")
    entries = _pairs(ctx, snode, section)
    if name in entries:
        knode, vnode = entries[name]
        start, end = knode.start_mark.index, _content_end(text, vnode)
        rendered = render_entry(name, plain, knode.start_mark.column)
        return text[:start] + rendered + text[end:]
    last_k, last_v = snode.value[-1]
    col = last_k.start_mark.column
    end = _content_end(text, last_v)
    rendered = "\n" + " " * col + render_entry(name, plain, col)
    return text[:end] + rendered + text[end:]


def _content_end(text: str, node: Node) -> int:
    """Index just past a node's last character (block nodes end at the next line: back off)."""
    end = node.end_mark.index
    while end > 0 and text[end - 1] in " \t\r\n":
        end -= 1
    return end

