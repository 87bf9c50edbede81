"""The vehicle layout of run recordings: pose convention, live and bulk paths agree, blueprint."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
from alogs import write_alog

from apps.logger import derived, layout, pose, recording
from bus.logs.alog.read import read_alog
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
                   layout.EVENTS, layout.HEADING, "/vars/NAV_X", "/vars/IVPHELM_STATE"):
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
    # a pose at every NAV_X/NAV_Y from the first one that has a depth on
    first_depth = next(i for i, m in enumerate(msgs) if m.name == "NAV_DEPTH")
    n_updates = sum(m.name in ("NAV_X", "NAV_Y") for m in msgs[first_depth:])
    assert len(_entity(bulk, "/world/vehicle")["sim_time"]) == n_updates
    assert rr.chunk.RrdReader(str(bulk)).blueprints(), "the blueprint is stored in the file"


def _derived(msgs):
    d = derived.Derived()
    for m in msgs:
        d.feed(m.name, m.t, m.value, m.source)
    return d


def test_pose_uses_latest_values_from_the_first_fix_with_a_depth():
    msgs = [Message(0.0, "NAV_X", 1.0, "s"), Message(0.5, "NAV_HEADING", 90.0, "s"),
            Message(1.0, "NAV_Y", 2.0, "s"), Message(1.0, "NAV_DEPTH", 4.0, "s"),
            Message(2.0, "NAV_X", 3.0, "s"), Message(2.0, "NAV_PITCH", 10.0, "s"),
            Message(3.0, "NAV_Y", 5.0, "s")]
    d = _derived(msgs)
    t, nav = d._pose
    # no point at the surface before the first NAV_DEPTH (the fix at t = 1 s has none yet)
    assert t == [2.0, 3.0]
    np.testing.assert_array_equal(nav, [[3.0, 2.0, 4.0, 90.0, 0.0, 0.0],
                                        [3.0, 5.0, 4.0, 90.0, 10.0, 0.0]])


def test_a_vehicle_without_depth_is_drawn_on_the_surface():
    msgs = [Message(float(k), "NAV_X" if k % 2 else "NAV_Y", float(k), "s") for k in range(30)]
    t, nav = _derived(msgs)._pose
    assert t[0] == float(derived.SURFACE_FIXES)  # the first update is at k = 1
    assert len(t) == 30 - derived.SURFACE_FIXES and all(row[2] == 0.0 for row in nav)


def test_heading_is_continuous_and_the_goal_follows_it():
    seq = [350.0, 355.0, 359.5, 2.0, 10.0, 5.0, 358.0, 181.0, 1.0]
    msgs = [Message(float(k), "NAV_HEADING", h, "s") for k, h in enumerate(seq)]
    msgs += [Message(4.5, "DESIRED_HEADING", 20.0, "h"),
             Message(8.5, "DESIRED_HEADING", 340.0, "h")]
    d = _derived(sorted(msgs, key=lambda m: m.t))
    t, h = d._hdg
    # the steps between samples are the shorter way round (181 -> 1: -180 taken as -180)
    np.testing.assert_allclose(h, [350.0, 355.0, 359.5, 362.0, 370.0, 365.0, 358.0, 181.0, 1.0])
    np.testing.assert_allclose(np.diff(h), (np.diff(seq) + 180.0) % 360.0 - 180.0)
    # a goal is drawn at the angle nearest to the heading at that time (370 at 4.5 s; 1 at 8.5)
    np.testing.assert_allclose(d._goal[1], [380.0, -20.0])


def test_events_are_changes_of_text_variables_with_their_names():
    msgs = [Message(0.0, "HEADING_CONTROL", "true", "helm"),
            Message(0.2, "HEADING_CONTROL", "true", "helm"),
            Message(0.2, "APPCAST", "{...}", "helm"),
            Message(0.4, "HELM_ALLSTOP", "nav stale", "helm"),
            Message(0.6, "HEADING_CONTROL", "false", "helm"),
            Message(0.8, "HELM_ALLSTOP", "cleared", "helm"),
            Message(1.0, "NOTE", "x" * 500, "poke"),
            Message(1.2, "IVPHELM_STATE", "DR\udcffVE", "pHelmIvP")]  # a byte not UTF-8
    t, text, level = _derived(msgs)._events
    assert t == [0.0, 0.4, 0.6, 0.8, 1.0, 1.2]
    assert text[5] == "IVPHELM_STATE = DR\\xffVE (pHelmIvP)"
    assert text[:4] == ["HEADING_CONTROL = true (helm)", "HELM_ALLSTOP = nav stale (helm)",
                        "HEADING_CONTROL = false (helm)", "HELM_ALLSTOP = cleared (helm)"]
    assert level[:4] == ["INFO", "WARN", "INFO", "INFO"]
    assert len(text[4]) == derived.EVENT_CHARS and text[4].endswith("…")


def test_hull_mesh_is_the_series_58_body_at_true_scale():
    from apps.logger.hull import hull_mesh
    from vehicle.hull.geometry import EXTENDED_MIDBODY, Hull

    v, tri, n = hull_mesh()
    h = Hull(midbody=EXTENDED_MIDBODY)
    np.testing.assert_allclose(np.ptp(v[:, 0]), h.length, rtol=1e-12)  # 3.561 m (§2)
    np.testing.assert_allclose(2 * np.hypot(v[:, 1], v[:, 2]).max(), 0.533, rtol=1e-3)
    a, b, c = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0  # > 0: faces point outwards
    np.testing.assert_allclose(volume, h.volume, rtol=0.02)
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert set(counts) == {2}  # closed: every edge between two triangles
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=1e-12)
    assert np.all(np.einsum("ij,ij->i", n[tri[:, 0]], np.cross(b - a, c - a)) > 0)


def test_blueprint_builds_with_the_thesis_plots():
    bp = layout.blueprint()
    assert isinstance(bp, rr.blueprint.Blueprint)
    names = [n for n, _, _ in layout.MISSION_VARS]
    assert names == ["DESIRED_THRUST", "DESIRED_RUDDER", "DESIRED_ELEVATOR"]


def test_close_is_idempotent(tmp_path):
    rec = recording.open(tmp_path / "c.rrd", "c")
    rec.log_message("NAV_X", 0.0, 1.0, "s")
    rec.close()
    rec.close()
    assert rec.closed
    with pytest.raises(ValueError, match="closed"):
        rec.log_message("NAV_X", 1.0, 1.0, "s")
