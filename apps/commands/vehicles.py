"""What the ``auv`` commands share about vehicle files: the default vehicle, the ``--vehicle``
option, loading a file or set with a clear error, and printing roots."""

from __future__ import annotations

import argparse

DEFAULT_VEHICLE = "caribou_extended"


def vehicle_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", default=DEFAULT_VEHICLE, metavar="NAME|PATH",
                   help=f"packaged vehicle name or YAML path (default {DEFAULT_VEHICLE})")


def resolve_vehicle(name_or_path: str):
    """Load a vehicle file; a missing or invalid file becomes a :class:`UsageError`."""
    from apps.errors import UsageError
    from vehicle.model.files import load_vehicle
    from vehicle.model.params import VehicleFileError

    try:
        return load_vehicle(name_or_path)
    except VehicleFileError as exc:
        raise UsageError(str(exc)) from None


def pick(table: dict, key: str, what: str, veh) -> object:
    """``table[key]`` or a :class:`UsageError` naming the entries that exist."""
    from apps.errors import UsageError

    if key not in table:
        known = ", ".join(table) or "none"
        raise UsageError(f"{veh.name}: no {what} {key!r} (available: {known})")
    return table[key]


