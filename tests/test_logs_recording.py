"""The vehicle layout of run recordings: pose convention, live and bulk paths agree, blueprint."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr

from apps.logger import layout, pose, recording
from bus.logs.alog.read import read_alog
from bus.logs.alog.write import write_alog
from bus.logs.types import Message


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion xyzw (shape (4,) -> (3, 3))."""
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def rot(axis: int, a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(3)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def test_pose_convention_in_plain_cases():
    fwd, port, up = np.eye(3)
    cases = [  # (heading, pitch, roll) deg -> where the body axes point in (east, north, up)
        ((0, 0, 0), fwd, [0, 1, 0]),  # north
        ((90, 0, 0), fwd, [1, 0, 0]),  # east
        ((270, 0, 0), fwd, [-1, 0, 0]),  # west
        ((90, 30, 0), fwd, [np.cos(np.pi / 6), 0, 0.5]),  # nose up
        ((0, 0, 30), -port, [np.cos(np.pi / 6), 0, -0.5]),  # starboard side goes down
        ((0, 0, 30), up, [0.5, 0, np.cos(np.pi / 6)]),  # top tilts to starboard (east)
    ]
    for (h, p, r), body, world in cases:
        tr, q = pose.nav_pose(10.0, 20.0, 3.0, h, p, r)
        np.testing.assert_allclose(tr[0], [10.0, 20.0, -3.0], rtol=0, atol=0)
        np.testing.assert_allclose(quat_to_matrix(q[0]) @ body, world, rtol=0, atol=1e-12)


def test_pose_matches_composed_rotations():
    rng = np.random.default_rng(3)
    h, p, r = rng.uniform(0, 360, 50), rng.uniform(-60, 60, 50), rng.uniform(-60, 60, 50)
    _, q = pose.nav_pose(np.zeros(50), np.zeros(50), np.zeros(50), h, p, r)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, rtol=0, atol=1e-12)
    for k in range(50):
        want = (rot(2, np.pi / 2 - np.radians(h[k])) @ rot(1, -np.radians(p[k]))
                @ rot(0, np.radians(r[k])))
        np.testing.assert_allclose(quat_to_matrix(q[k]), want, rtol=0, atol=1e-12)


def _mission(n: int = 200) -> list[Message]:
    rng = np.random.default_rng(11)
    out, t = [], 0.0
    for i in range(n):
        t += float(rng.choice([0.0, 0.05]))
        k = i % 9
        name = ["NAV_X", "NAV_HEADING", "NAV_Y", "NAV_DEPTH", "NAV_PITCH", "NAV_ROLL",
                "DESIRED_RUDDER", "SYSID_STEP", "IVPHELM_STATE"][k]
        if name == "IVPHELM_STATE":
            v: float | str = "DRIVE"
        else:
            v = round(float(rng.normal() * 30), 5)
        out.append(Message(round(t, 3), name, v, "sim"))
    return out


def _entity(path, entity: str) -> dict[str, list]:
    cols: dict[str, list] = {}
    for ch in rr.chunk.RrdReader(str(path)).stream():
        if str(ch.entity_path) != entity or "sim_time" not in ch.timeline_names:
            continue
        b = ch.to_record_batch()
        for name in b.schema.names:
            if name == "sim_time":
                cols.setdefault(name, []).extend(b.column(name).cast(pa.int64()).to_pylist())
            elif ":" in name:
                cols.setdefault(name, []).extend(b.column(name).to_pylist())
    return cols


def test_live_and_bulk_recordings_agree(tmp_path):
    msgs = _mission()
    live, bulk = tmp_path / "live.rrd", tmp_path / "bulk.rrd"
    with recording.open(live, "r1") as rec:
        for m in msgs:
            rec.log_message(m.name, m.t, m.value, m.source)
    write_alog(tmp_path / "m.alog", msgs, logstart=0.0)
    log = read_alog(tmp_path / "m.alog")
    recording.convert(log, bulk, "r1")
    for entity in ("/world/vehicle", "/world/track", layout.DEPTH_X10, layout.STEP_MARKS,
                   layout.STEP_EVENTS, "/vars/NAV_X", "/vars/IVPHELM_STATE"):
        a, b = _entity(live, entity), _entity(bulk, entity)
        assert a and set(a) == set(b), entity
        order_a, order_b = np.argsort(a["sim_time"], kind="stable"), np.argsort(b["sim_time"],
                                                                                  kind="stable")
        for col in a:
            va, vb = [a[col][i] for i in order_a], [b[col][i] for i in order_b]
            if col.startswith(("Transform3D", "LineStrips3D", "Scalars")):
                np.testing.assert_allclose(np.array(va, dtype=float), np.array(vb, dtype=float),
                                           rtol=0, atol=1e-9, err_msg=f"{entity} {col}")
            else:
                assert va == vb, f"{entity} {col}"
    n_updates = sum(m.name in ("NAV_X", "NAV_Y") for m in msgs) - 1  # first X comes before any Y
    assert len(_entity(bulk, "/world/vehicle")["sim_time"]) == n_updates
    assert rr.chunk.RrdReader(str(bulk)).blueprints(), "the blueprint is stored in the file"


def test_pose_uses_latest_values_at_each_xy_update(tmp_path):
    msgs = [Message(0.0, "NAV_X", 1.0, "s"), Message(0.5, "NAV_HEADING", 90.0, "s"),
            Message(1.0, "NAV_Y", 2.0, "s"), Message(1.0, "NAV_DEPTH", 4.0, "s"),
            Message(2.0, "NAV_X", 3.0, "s"), Message(2.0, "NAV_PITCH", 10.0, "s")]
    write_alog(tmp_path / "p.alog", msgs, logstart=0.0)
    t, tr, q = pose.pose_arrays(read_alog(tmp_path / "p.alog"))
    np.testing.assert_array_equal(t, [1.0, 2.0])
    np.testing.assert_allclose(tr, [[1.0, 2.0, 0.0], [3.0, 2.0, -4.0]], rtol=0, atol=0)
    _, q_want = pose.nav_pose([1.0, 3.0], [2.0, 2.0], [0.0, 4.0], [90.0, 90.0],
                                   [0.0, 0.0], [0.0, 0.0])
    np.testing.assert_allclose(q, q_want, rtol=0, atol=1e-15)


def test_blueprint_builds_with_the_thesis_plots():
    bp = layout.blueprint()
    assert isinstance(bp, rr.blueprint.Blueprint)
    names = [n for n, _ in layout.MISSION_VARS]
    assert names == ["DESIRED_THRUST", "DESIRED_RUDDER", "DESIRED_ELEVATOR"]


def test_close_is_idempotent(tmp_path):
    rec = recording.open(tmp_path / "c.rrd", "c")
    rec.log_message("NAV_X", 0.0, 1.0, "s")
    rec.close()
    rec.close()
    assert rec.closed
    with pytest.raises(ValueError, match="closed"):
        rec.log_message("NAV_X", 1.0, 1.0, "s")
