"""One flight of a batch, in a worker: its vehicle copy, its mission in-process, its row.

:func:`fly` never raises: a flight that cannot start (a drawn value its vehicle file rejects,
say) or whose run raises is a row with ``status = error`` and the error, and the batch goes
on. The flight's folder keeps ``mission.json`` and, when ``vehicle.*`` keys vary, the perturbed
``vehicle.yaml`` (so any flight can be looked at or flown again); its ``.alog`` (and ``.rrd``)
only with ``--keep-logs`` (``--rrd``): a batch's figures come from the variables recorded in
memory, and without the logger the other apps fly exactly the same (none reads its posts).
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
import traceback
from pathlib import Path

__all__ = ["Job", "fly", "mission_for", "sim_vehicle_file", "vehicle_copy", "warm_up"]


@dataclasses.dataclass(frozen=True)
class Job:
    """What a worker gets: the batch spec, the flight and its folder."""

    spec: object
    flight: object
    out: str


def vehicle_copy(src: Path, edits: list[tuple[tuple[str, ...], object]], dest: Path) -> Path:
    """Write ``src`` with ``edits`` ((path in the file, value), …) to ``dest``: every other line
    and comment as in ``src``, a header naming the source and the changes
    (:func:`vehicle.model.files.with_values`: the apps' load of the copy then costs only the
    edited sections)."""
    from vehicle.model.files import with_values

    head = "".join(f"#   {'.'.join(p)}: {v!r}\n" for p, v in edits)
    return with_values(src, edits, dest, f"# A perturbed copy of {src} (auv batch), with\n{head}")


def sim_vehicle_file(mission) -> Path:
    """The vehicle file the mission's simulator flies."""
    from apps.errors import UsageError
    from vehicle.model.files import vehicle_path

    sims = [a for a in mission.apps if a.kind == "sim"]
    if not sims:
        raise UsageError(f"{mission.path}: no sim app: nothing flies a vehicle")
    return vehicle_path(sims[0].config.vehicle)


def mission_for(spec, flight, out: Path):
    """The flight's validated mission: the batch's overrides, its seed, its levels and draws;
    a vehicle copy in ``out`` when vehicle keys vary."""
    from apps.launch.mission import load_mission, override

    values = dict((*flight.levels, *flight.draws))
    by_key = {v.key: v for v in spec.varies}
    ov = [*spec.overrides, override("seed", flight.seed)]
    ov += [override(k, val) for k, val in values.items() if not by_key[k].vehicle]
    edits = [(by_key[k].path, val) for k, val in values.items() if by_key[k].vehicle]
    if not edits:
        return load_mission(spec.mission, ov)
    src, same = _vehicle_users(spec, ov, [k for k in values if not by_key[k].vehicle])
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    dest = vehicle_copy(src, edits, folder / "vehicle.yaml")
    return load_mission(spec.mission, [*ov, *(override(f"apps.{n}.vehicle", str(dest))
                                              for n in same)])


#: (mission, overrides) -> (the sim's vehicle file, the apps that fly it), once per worker.
_USERS: dict = {}


def _vehicle_users(spec, ov: list, mission_keys: list[str]) -> tuple[Path, list[str]]:
    """The sim's vehicle file and the apps whose ``vehicle`` is that file. They depend on the
    mission and its fixed overrides only (not on the seed or a drawn mission value, unless a
    drawn key sets an app's vehicle), so a worker finds them once for all its flights."""
    from apps.launch.mission import load_mission
    from vehicle.model.files import vehicle_path

    fixed = not any(k.rsplit(".", 1)[-1] == "vehicle" for k in mission_keys)
    key = (spec.mission, tuple(spec.overrides)) if fixed else None
    hit = _USERS.get(key) if key is not None else None
    if hit is None:
        base = load_mission(spec.mission, ov)
        src = sim_vehicle_file(base)
        hit = (src, [a.name for a in base.apps if "vehicle" in a.config.__dataclass_fields__
                     and vehicle_path(a.config.vehicle).resolve() == src.resolve()])
        if key is not None:
            _USERS[key] = hit
    return hit


def warm_up() -> float:
    """Load, once per worker, what every flight uses: the apps' modules, the packaged vehicle
    and the compiled plant (numba's cached machine code, or its one compile on a worker whose
    cache is cold), so that no flight pays for them. Returns the seconds it took."""
    t0 = time.monotonic()
    import apps.launch.inproc  # noqa: F401 - the in-process runner and, through it, the apps
    from vehicle.model.files import load_vehicle
    from vehicle.model.frames import initial_state
    from vehicle.sim.plant import make_plant

    plant = make_plant(load_vehicle("caribou_extended"), "nonlinear",
                       state0=initial_state(depth=1.0, speed=1.0), h=0.01)
    plant.step(0.1, 0.5, 0.0, 0.0)
    return time.monotonic() - t0


def fly(job: Job) -> dict:
    """Fly one flight; its table row (see the module docstring)."""
    from apps.batch.figures import RECORD, flight_figures
    from apps.launch.inproc import launch_inproc

    t0 = time.monotonic()
    spec, flight = job.spec, job.flight
    out = Path(job.out)
    row = flight.head()
    try:
        out.mkdir(parents=True, exist_ok=True)
        mission = mission_for(spec, flight, out)
        if not spec.keep_logs:
            mission = dataclasses.replace(
                mission, apps=tuple(a for a in mission.apps if a.kind != "logger"))
        res = launch_inproc(mission, out, progress=lambda _line: None, rrd=spec.rrd,
                            record=RECORD)
        row.update(flight_figures(res))
        row["run_wall_time_s"] = round(res.run_wall_time, 4)  # the ticks alone
        if res.failures:
            (out / "failures.txt").write_text("\n".join([*res.failures, *res.events]) + "\n")
        row["error"] = ""
    except Exception as exc:  # the batch goes on: the row says what happened
        row.update(status="error", error=f"{type(exc).__name__}: {exc}")
        with contextlib.suppress(OSError):
            (out / "error.txt").write_text(traceback.format_exc())
    row["wall_time_s"] = round(time.monotonic() - t0, 4)
    return row
