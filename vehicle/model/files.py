"""Vehicle files: resolve a name to a packaged file, load and validate, edit a set, dump.

``load_vehicle("caribou_extended")`` resolves a bare name to the packaged file
(``vehicle/model/vehicles/<name>.yaml``); anything else is a path. Every key is checked:
unknown, missing, mistyped or out-of-range entries raise :class:`VehicleFileError` (a
``ValueError``) naming ``file:line``, the dotted key path and what was expected.

Editing: :func:`with_linear_set` and :func:`with_gain_set` write a copy of a vehicle file with
one parameter set replaced or added, keeping every other line (and comment) of the file;
:func:`with_values` one with single values replaced (a batch flight's perturbed vehicle).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import yaml

from vehicle.model.params import GainSet, LinearSet, Vehicle
from vehicle.model.yamledit import replace_values, shared_nodes
from vehicle.model.yamlfile import (
    Context,
    VehicleFileError,
    build,
    compose_file,
    replace_entry,
    to_plain,
)

__all__ = [
    "MODELS_DIR", "VehicleFileError", "load_vehicle", "vehicle_path",
    "with_gain_set", "with_linear_set", "with_values",
]

#: Folder of the packaged vehicle files.
MODELS_DIR = Path(__file__).resolve().parent / "vehicles"


def vehicle_path(name_or_path: str | Path) -> Path:
    """Resolve a bare name (``caribou_extended``) to its packaged file; anything else is a path."""
    text = str(name_or_path)
    if isinstance(name_or_path, str) and "/" not in text and not text.endswith((".yaml", ".yml")):
        return MODELS_DIR / f"{text}.yaml"
    return Path(name_or_path)


def load_vehicle(name_or_path: str | Path) -> Vehicle:
    """Load and validate a vehicle file.

    Parameters
    ----------
    name_or_path : str or Path
        ``caribou_extended`` / ``caribou_short`` (packaged files) or a path to a YAML file.

    Returns
    -------
    Vehicle
        Frozen description with SI units; ``Vehicle.path`` records the file.

    Raises
    ------
    VehicleFileError
        Naming ``file:line``, the key path and what was expected.
    """
    path = vehicle_path(name_or_path)
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in MODELS_DIR.glob("*.yaml")))
        raise VehicleFileError(f"{path}: no such vehicle file (packaged vehicles: {known})")
    try:  # the same text gives the same (frozen) vehicle: every app of a run loads the file
        key = (str(path), path.read_bytes())
    except OSError:
        key = None
    veh = _LOADED.get(key) if key is not None else None
    if veh is None:
        root, _ = compose_file(path)
        veh = build(Vehicle, Context(str(path)), root, "")
        if key is not None:
            _keep(key, veh)
    return dataclasses.replace(veh, path=str(path))


#: (path, file bytes) -> the vehicle built from them (:func:`load_vehicle`, :func:`with_values`).
_LOADED: dict[tuple[str, bytes], Vehicle] = {}


def _keep(key: tuple[str, bytes], veh: Vehicle) -> None:
    while len(_LOADED) >= 32:  # the oldest goes first
        _LOADED.pop(next(iter(_LOADED), None), None)
    _LOADED[key] = veh


def with_values(path_in: str | Path, edits, path_out: str | Path, header: str = "") -> Path:
    """Write a copy of a vehicle file with single values replaced, keeping every other line.

    The copy is not checked here: :func:`load_vehicle` checks it as any file (a value out of
    range is its error, naming the copy's line). Loading it in this process costs only the
    edited sections: their nodes are built from the source file's (parsed and built once per
    process), and when they build the vehicle is kept for :func:`load_vehicle`, under the
    copy's bytes, as the whole copy read and built gives it. (A source whose YAML aliases a
    node is not taken that way: the copy is read as any file.)

    Parameters
    ----------
    path_in : str or Path
        Source vehicle (bare name or path).
    edits : list of (tuple of str, value)
        Key paths in the file (``("coefficients", "Nrr")``; list items by index) and the
        value (number, bool or text) to write at each.
    path_out : str or Path
        Destination file.
    header : str
        Comment lines (each starting with ``#``) written before the file's text.

    Returns
    -------
    Path
        ``path_out``.
    """
    if any(line and not line.startswith("#") for line in header.splitlines()):
        raise ValueError(f"header: expected comment lines, got {header!r}")
    src = vehicle_path(path_in)
    text, root, shared, memo = _source(src)
    new_text, new_root = replace_values(text, root, edits, str(src), shared)
    out = Path(path_out)
    data = (header + new_text).encode("utf-8")
    out.write_bytes(data)
    if memo is not None:
        try:
            veh = build(Vehicle, Context(str(out)), new_root, "", dict(memo))
        except VehicleFileError:
            return out  # load_vehicle(out) says what is wrong, at the copy's line
        _keep((str(out), data), veh)
    return out


#: (path, file bytes) -> (text, root node, its shared nodes, memo of its build or None).
_SOURCES: dict[tuple[str, bytes], tuple] = {}


def _source(src: Path) -> tuple:
    key = (str(src), src.read_bytes())
    hit = _SOURCES.get(key)
    if hit is None:
        root, text = compose_file(src)
        shared = shared_nodes(root)
        memo: dict | None = None
        if not shared:
            memo = {}
            try:
                build(Vehicle, Context(str(src)), root, "", memo)
            except VehicleFileError:
                memo = None  # the copies are read as any file (and say what is wrong)
        while len(_SOURCES) >= 8:
            _SOURCES.pop(next(iter(_SOURCES), None), None)
        hit = _SOURCES[key] = (text, root, shared, memo)
    return hit


def _edit(path_in: str | Path, section: str, name: str, plain: dict,
          path_out: str | Path) -> Vehicle:
    src = vehicle_path(path_in)
    root, text = compose_file(src)
    new_text = replace_entry(text, root, section, name, plain, str(src))
    out = Path(path_out)
    # Validate before writing: never leave a broken vehicle file behind.
    check_root = yaml.compose(new_text, Loader=yaml.SafeLoader)
    build(Vehicle, Context(f"{out} (edited)"), check_root, "")
    out.write_text(new_text, encoding="utf-8")
    return load_vehicle(out)


def with_linear_set(path_in: str | Path, name: str, lin: LinearSet,
                    path_out: str | Path) -> Vehicle:
    """Write a copy of a vehicle file with linear set ``name`` replaced (or added).

    Parameters
    ----------
    path_in : str or Path
        Source vehicle (bare name or path).
    name : str
        Set name under ``linear_sets`` (e.g. ``B`` or ``my_fit``).
    lin : LinearSet
        The parameters to write.
    path_out : str or Path
        Destination file (may equal the source path).

    Returns
    -------
    Vehicle
        The written file, loaded back.
    """
    _check_name(name)
    return _edit(path_in, "linear_sets", name, to_plain(lin), path_out)


def with_gain_set(path_in: str | Path, name: str, gains: GainSet,
                  path_out: str | Path) -> Vehicle:
    """Write a copy of a vehicle file with gain set ``name`` replaced (or added); see above."""
    _check_name(name)
    return _edit(path_in, "gain_sets", name, to_plain(gains), path_out)


def _check_name(name: str) -> None:
    if not name or not all(ch.isalnum() or ch == "_" for ch in name):
        raise VehicleFileError(f"set name {name!r}: expected letters, digits and underscores")
