"""``--vary KEY=DIST``: what a batch varies from flight to flight, and how it is drawn.

KEY is a dotted path: ``vehicle.<path in the vehicle file>`` (SI units and radians, as in the
file; each flight flies a perturbed copy of it) or any mission value as ``-D`` takes it (the units
its name says), not ``seed``. Examples and what a flight does with each: docs/batch.md.

DIST is one of

================================  =========================================================
``normal:MEAN:SD``                a normal draw (SD ≥ 0)
``uniform:LO:HI``                 a uniform draw in [LO, HI]
``choice:A,B,…``                  one of the values, drawn at random for each run
``A,B,…`` (or one value)          every value for every run: a factor, the runs paired across
                                  its values (``--runs 100 --vary gains=A1,B`` flies 200
                                  missions, each seed with A1 and with B)
================================  =========================================================

The numbers of ``normal`` and ``uniform`` are the value itself, or, written with ``%``, a
change relative to the nominal value: ``normal:0:10%`` is ``nominal·(1 + N(0, 0.10))``,
``uniform:-5%:5%`` ``nominal·(1 + U(−0.05, 0.05))``. A leading ``+`` adds the draw to the
nominal value: ``+normal:0:0.5`` is ``nominal + N(0, 0.5)`` in the key's units. Values of a
list are read as YAML (``true``, ``1.5``, ``A1``).

Draws are reproducible: a key's draw for a run depends only on the run's seed and the key
(:func:`draw`), so adding another ``--vary`` leaves the others' draws as they were.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass

import numpy as np
import yaml

from apps.errors import UsageError

__all__ = ["Vary", "parse_vary", "draw", "nominal_value"]

DISTS = ("normal", "uniform", "choice")


@dataclass(frozen=True)
class Vary:
    """One ``--vary`` (see the module docstring).

    Attributes
    ----------
    text : str
        As given.
    key : str
        The dotted key; ``vehicle`` is True for a key into the vehicle file (``path`` then
        leaves out the ``vehicle.`` prefix).
    dist : str
        ``normal``, ``uniform``, ``choice`` or ``list``.
    args : tuple
        Two numbers (normal, uniform), or the values (choice, list).
    mode : str
        ``value`` (the draw is the value), ``relative`` (``%``: nominal·(1 + draw)) or
        ``add`` (``+``: nominal + draw).
    """

    text: str
    key: str
    vehicle: bool
    path: tuple[str, ...]
    dist: str
    args: tuple
    mode: str = "value"

    @property
    def factor(self) -> bool:
        """A list: every value flown for every run."""
        return self.dist == "list"


def _number(text: str, what: str) -> tuple[float, bool]:
    t = text.strip()
    rel = t.endswith("%")
    try:
        x = float(t[:-1] if rel else t)
    except ValueError:
        raise UsageError(f"{what}: {text!r} is not a number (e.g. 1.5, -8 or 10%)") from None
    if not math.isfinite(x):
        raise UsageError(f"{what}: {text!r} is not a finite number")
    return (x / 100.0 if rel else x), rel


def parse_vary(text: str) -> Vary:
    """Parse ``KEY=DIST`` (raises :class:`apps.errors.UsageError` saying what was expected)."""
    where = f"--vary {text}"
    key, sep, spec = text.partition("=")
    key, spec = key.strip(), spec.strip()
    if not sep or not key or not spec:
        raise UsageError(f"{where}: expected KEY=DIST, e.g. vehicle.coefficients.Nrr="
                         "normal:0:10% or gains=A1,B")
    path = tuple(key.split("."))
    if any(not p for p in path):
        raise UsageError(f"{where}: bad key {key!r} (dotted names, e.g. apps.sim.seed)")
    if key == "seed":
        raise UsageError(f"{where}: the seed is the run's own (--seed-start + run number)")
    vehicle = path[0] == "vehicle" and len(path) > 1
    if vehicle:
        path = path[1:]
    mode = "add" if spec.startswith("+") else "value"
    body = spec[1:] if mode == "add" else spec
    name, colon, rest = body.partition(":")
    if colon and name in ("normal", "uniform"):
        parts = rest.split(":")
        if len(parts) != 2:
            raise UsageError(f"{where}: {name} takes two numbers: {name}:"
                             f"{'MEAN:SD' if name == 'normal' else 'LO:HI'}")
        (a, ra), (b, rb) = (_number(p, where) for p in parts)
        if ra != rb and not (a == 0.0 if rb else b == 0.0):  # a bare 0 is 0 %, too
            raise UsageError(f"{where}: give both numbers in % of the nominal value or "
                             f"neither (e.g. {name}:5%:10%)")
        ra = ra or rb
        if ra and mode == "add":
            raise UsageError(f"{where}: '+' (add to the nominal value) and '%' (relative to "
                             "it) do not go together")
        if name == "normal" and b < 0:
            raise UsageError(f"{where}: the standard deviation must be >= 0")
        if name == "uniform" and b < a:
            raise UsageError(f"{where}: uniform:LO:HI needs LO <= HI")
        return Vary(text, key, vehicle, path, name, (a, b), "relative" if ra else mode)
    if mode == "add":
        raise UsageError(f"{where}: '+' goes with normal: or uniform: (e.g. +normal:0:0.5)")
    if colon and name == "choice":
        values = tuple(_yaml(v, where) for v in rest.split(","))
        if not rest.strip() or len(values) < 1:
            raise UsageError(f"{where}: choice: needs values, e.g. choice:A1,B")
        return Vary(text, key, vehicle, path, "choice", values)
    if colon and name.isalpha() and name not in DISTS and "," not in body:
        raise UsageError(f"{where}: unknown distribution {name!r} (normal:MEAN:SD, "
                         "uniform:LO:HI, choice:A,B or a list A,B)")
    values = tuple(_yaml(v, where) for v in body.split(","))
    return Vary(text, key, vehicle, path, "list", values)


def _yaml(text: str, where: str):
    try:
        return yaml.safe_load(text) if text.strip() else ""
    except yaml.YAMLError:
        raise UsageError(f"{where}: {text!r} is not a YAML value") from None


def draw(v: Vary, seed: int, nominal=None):
    """The value ``v`` gives the run with ``seed`` (not for lists: their values are levels).

    ``nominal`` is the key's value without the batch (needed by ``%`` and ``+``)."""
    if v.factor:
        raise ValueError(f"{v.text}: a list gives every value, not a draw")
    rng = np.random.default_rng([int(seed), zlib.crc32(v.key.encode())])
    if v.dist == "choice":
        return v.args[int(rng.integers(len(v.args)))]
    a, b = v.args
    x = float(rng.normal(a, b) if v.dist == "normal" else rng.uniform(a, b))
    if v.mode == "relative":
        return float(nominal) * (1.0 + x)
    if v.mode == "add":
        return float(nominal) + x
    return x


def nominal_value(root, path: tuple[str, ...], where: str):
    """The value at ``path`` in nested mappings, lists and dataclasses (raises UsageError
    naming what is there instead)."""
    import dataclasses

    node = root
    for i, k in enumerate(path):
        here = ".".join(path[:i]) or "(top)"
        if dataclasses.is_dataclass(node) and not isinstance(node, type):
            names = [f.name for f in dataclasses.fields(node)]
            if k not in names:
                raise UsageError(f"{where}: {here} has no {k!r} (it has: {', '.join(names)})")
            node = getattr(node, k)
        elif isinstance(node, dict):
            if k not in node:
                raise UsageError(f"{where}: {here} has no {k!r} (it has: "
                                 f"{', '.join(map(str, node)) or 'nothing'})")
            node = node[k]
        elif isinstance(node, (list, tuple)):
            if not k.isdigit() or int(k) >= len(node):
                raise UsageError(f"{where}: {here} is a list of {len(node)}; {k!r} is not an "
                                 "index of it")
            node = node[int(k)]
        else:
            raise UsageError(f"{where}: {here} is a value ({node!r}), not a section")
    return node
