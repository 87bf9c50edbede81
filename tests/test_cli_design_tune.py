"""``auv design --tune`` and ``auv design --robustness``: written vehicle file, JSON, table,
usage errors."""

from __future__ import annotations

import json

import pytest

from apps import cli
from vehicle.model.files import load_vehicle

# A short search (a few generations): the plumbing, not the optimum (see
# tests/test_design_tuner.py for the default search).
QUICK = ["--maxiter", "4", "--popsize", "5", "--quiet"]


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    out = tmp_path_factory.mktemp("tune") / "tuned.yaml"
    argv = ["design", "--vehicle", "caribou_extended", "--set", "A", "--tune", "--name",
            "T_test", "--out", str(out), "--speeds", "C2_0", "--sets", "C2_0", "--json",
            *QUICK]
    return argv, out


@pytest.mark.slow
def test_tune_writes_a_loadable_vehicle_with_the_set(tuned, capsys):
    argv, out = tuned
    assert cli.main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["name"] == "T_test" and d["written"] == str(out)
    assert d["tuning_sets"] == ["A", "C2_0"] and d["cascade"] == "joint"
    veh = load_vehicle(out)
    g = veh.gain_sets["T_test"]
    assert set(veh.gain_sets) == {"A1", "A2", "B", "T_test"}
    for loop in ("heading", "pitch", "depth"):
        assert vars(getattr(g, loop)) == pytest.approx(d["gains"][loop], rel=1e-12)
    assert g.pitch.ki == 0.0 and g.depth.kd == 0.0
    assert g.heading.ki_limit == pytest.approx(1.25 * 8.0 * 3.141592653589793 / 180, rel=1e-3)
    # the robustness rows: new gains, B and A1 at A and C2_0, three loops each
    rows = d["robustness"]
    assert [r["gains"] for r in rows[::6]] == ["T_test", "B", "A1"]
    assert len(rows) == 3 * 2 * 3
    assert all(r["stable"] for r in rows if r["gains"] == "T_test")
    # the sampled-loop check ran; a loop still over its goal (7 %, 5 %) at the end has had
    # its re-search undone (its bound is the goal's own), the others' bounds only tightened
    chk = d["sampled_check"]
    goal = {"heading": 0.07, "depth": 0.05}
    assert chk and chk[0]["bound"] == goal
    for k, v in goal.items():
        assert chk[-1]["bound"][k] <= v
        if chk[-1]["sampled"][k] > 1.02 * v:
            assert chk[-1]["bound"][k] == v
    # the original vehicle file is untouched
    assert "T_test" not in load_vehicle("caribou_extended").gain_sets


@pytest.mark.slow
def test_tune_text_prints_the_set_and_plots(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    argv = ["design", "--tune", "--speeds", "C2_0", "--sets", "C2_0", "--plot", str(tmp_path),
            "--no-sampled-check", *QUICK]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "gain set T_A:" in out and "T_A: {heading: {kp:" in out
    assert "robustness" in out and "T_A: stable at every set (A, C2_0)" in out
    for loop in ("heading", "pitch", "depth"):
        assert (tmp_path / f"rootlocus_{loop}.png").read_bytes()[:4] == b"\x89PNG"


def test_robustness_reports_b_at_c2_0(capsys):
    argv = ["design", "--robustness", "--gains", "A1,B", "--sets", "C1_0,C2_0,buildup:2.0",
            "--json"]
    assert cli.main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["sets"] == ["A", "C1_0", "C2_0", "buildup@2"] and d["unstable"] == []
    b = {(r["set"], r["loop"]): r for r in d["rows"] if r["gains"] == "B"}
    assert all(b[("C2_0", loop)]["stable"] for loop in ("heading", "pitch", "depth"))
    assert b[("buildup@2", "heading")]["gain_margin"] < b[("C2_0", "heading")]["gain_margin"]
    assert cli.main(["design", "--robustness", "--gains", "B", "--sets", "C2_0"]) == 0
    text = capsys.readouterr().out
    assert "B: stable at every set (A, C2_0)" in text and "goals missed" in text


@pytest.mark.parametrize("argv, msg", [
    (["design", "--tune", "--speeds", "Q9"], "no such linear set"),
    (["design", "--tune", "--speeds", "7.5"], "outside 0.1"),
    (["design", "--tune", "--name", "bad-name"], "letters, digits and underscores"),
    (["design", "--tune", "--overshoot-heading", "-1"], "overshoot"),
    (["design", "--tune", "--maxiter", "0"], "--maxiter 0"),
    (["design", "--tune", "--set", "Z"], "no linear set 'Z'"),
    (["design", "--robustness", "--gains", "A1,Q"], "no gain set 'Q'"),
])
def test_usage_errors(capsys, argv, msg):
    assert cli.main(argv) == 2
    assert msg in capsys.readouterr().err
