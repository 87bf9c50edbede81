"""A batch's flights: the spec (mission, overrides, ``--vary``), the nominal values, the draws.

Run ``i`` (0, 1, …) flies with seed ``--seed-start + i`` (the simulator's sensor noise) and the
draws of every distribution for that seed (:func:`apps.batch.vary.draw`); a ``--vary`` list is a
factor: each run flies once per value (per combination of values, with several lists). A
flight is named by its run and its levels; its folder is ``<out>/flights/<name>``.

Everything is checked before a flight starts: each key exists (the vehicle file's or the
mission's, with the keys that are there named otherwise), a relative or added draw has a
number to start from, and run 0's mission loads (:func:`check`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from apps.batch.vary import Vary, draw, nominal_value, parse_vary
from apps.errors import UsageError

__all__ = ["Spec", "Flight", "make_spec", "flights", "check"]


@dataclass(frozen=True)
class Flight:
    """One mission of the batch: its run, seed, list levels and drawn values (key, value)."""

    run: int
    seed: int
    levels: tuple = ()
    draws: tuple = ()

    @property
    def name(self) -> str:
        """Folder name: ``00042`` or ``00042-B`` (the run, then each level)."""
        tail = "".join("-" + re.sub(r"[^A-Za-z0-9_.]+", "_", level_text(v))
                       for _k, v in self.levels)
        return f"{self.run:05d}{tail}"

    @property
    def ident(self) -> tuple:
        """What the table knows the flight by: the run and its levels as text."""
        return (int(self.run), *(level_text(v) for _k, v in self.levels))

    def head(self) -> dict:
        """The row's first columns: run, seed, the levels (as text: a table column of one
        type, read back as written) and the draws under their keys."""
        return {"run": self.run, "seed": self.seed, "flight": self.name,
                **{k: level_text(v) for k, v in self.levels}, **{k: v for k, v in self.draws}}


def level_text(value) -> str:
    """A listed value as the table writes it: text as given, anything else as JSON
    (``100``, ``3.5``, ``true``)."""
    return value if isinstance(value, str) else json.dumps(value)


@dataclass(frozen=True)
class Spec:
    """What makes a batch the same batch (the table of one spec can be continued)."""

    mission: str
    name: str
    overrides: tuple[str, ...]
    varies: tuple[Vary, ...]
    seed_start: int
    rrd: bool = False
    keep_logs: bool = False
    #: Key -> nominal value (for the draws relative to it or added to it).
    nominals: dict = field(default_factory=dict, compare=False)

    def doc(self) -> dict:
        """As JSON (``batch.json``): what the figures depend on (not whether logs are kept)."""
        return {"mission": self.mission, "name": self.name, "overrides": list(self.overrides),
                "vary": [v.text for v in self.varies], "seed_start": self.seed_start}

    @property
    def digest(self) -> str:
        """A short hash of :meth:`doc` (the default output folder's suffix)."""
        return hashlib.sha256(json.dumps(self.doc(), sort_keys=True).encode()).hexdigest()[:8]

    @property
    def factor_keys(self) -> list[str]:
        """The keys of the ``--vary`` lists (the table's columns after ``run``)."""
        return [v.key for v in self.varies if v.factor]


def _mission_root(mission) -> dict:
    """The mission's values where ``-D`` reaches them, the apps' with their defaults."""
    return {**mission.raw, "apps": {a.name: a.config for a in mission.apps},
            "timeout_s": mission.timeout_s, "vehicle": mission.vehicle,
            "clock": mission.clock}


def make_spec(mission_name: str, overrides: list[str], varies: list[str], seed_start: int,
              rrd: bool = False, keep_logs: bool = False) -> Spec:
    """Parse and check the batch (every ``--vary`` key against the nominal mission)."""
    from apps.batch.flight import sim_vehicle_file
    from apps.launch.mission import MissionError, load_mission, resolve

    vs = tuple(parse_vary(t) for t in varies)
    keys = [v.key for v in vs]
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise UsageError(f"--vary {dup[0]}: given twice")
    try:
        nominal = load_mission(mission_name, overrides)
    except MissionError as exc:
        raise UsageError(str(exc)) from None
    nominals = {}
    raw_vehicle = None
    for v in vs:
        where = f"--vary {v.text}"
        if v.vehicle:
            if raw_vehicle is None:
                path = sim_vehicle_file(nominal)
                raw_vehicle = yaml.safe_load(path.read_text(encoding="utf-8"))
            value = nominal_value(raw_vehicle, v.path, f"{where} (in {path.name})")
        else:
            value = nominal_value(_mission_root(nominal), v.path, where)
        if isinstance(value, dict) or (hasattr(value, "__dataclass_fields__")):
            raise UsageError(f"{where}: {v.key} is a section, not a value")
        if v.mode != "value" and (isinstance(value, bool) or
                                  not isinstance(value, (int, float))):
            raise UsageError(f"{where}: a draw relative to the nominal value or added to it "
                             f"needs a number there; {v.key} is {value!r} (give absolute "
                             "values, e.g. uniform:LO:HI)")
        nominals[v.key] = value
    spec = Spec(str(resolve(mission_name)), nominal.name, tuple(overrides), vs, int(seed_start),
                bool(rrd), bool(keep_logs), nominals)
    check(spec)
    return spec


def flights(spec: Spec, runs: int) -> list[Flight]:
    """Every flight of runs ``0 … runs−1`` (each run once per combination of list values)."""
    if runs < 1:
        raise UsageError(f"--runs {runs}: expected at least 1")
    factors = [v for v in spec.varies if v.factor]
    others = [v for v in spec.varies if not v.factor]
    out = []
    for run in range(runs):
        seed = spec.seed_start + run
        drawn = tuple((v.key, draw(v, seed, spec.nominals.get(v.key))) for v in others)
        for combo in itertools.product(*(v.args for v in factors)):
            out.append(Flight(run, seed, tuple(zip([v.key for v in factors], combo,
                                                   strict=True)), drawn))
    return out


def check(spec: Spec) -> None:
    """Load run 0's first flight's mission (the draws applied) and the vehicle copy's values:
    a bad key or value fails here, before any flight (raises UsageError)."""
    from apps.batch.flight import mission_for
    from apps.launch.mission import MissionError

    first = flights(spec, 1)[0]
    try:
        with tempfile.TemporaryDirectory(prefix="auv-batch-check-") as d:
            mission_for(spec, first, Path(d))
    except MissionError as exc:
        raise UsageError(f"run 0's mission with the draws: {exc}") from None
    except ValueError as exc:
        raise UsageError(f"run 0's vehicle with the draws: {exc}") from None
