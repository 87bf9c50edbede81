"""``--vary`` (apps.batch.vary) and a batch's plan (apps.batch.plan): the grammar and its errors,
reproducible and independent draws, the % and + forms, the keys checked against the vehicle
file and the mission before anything flies."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from apps.batch.plan import flights, make_spec
from apps.batch.vary import draw, parse_vary
from apps.errors import UsageError

MISSION = ["apps.helm.plan.0.duration_s=5"]


def test_grammar():
    v = parse_vary("vehicle.coefficients.Nrr=normal:0:10%")
    assert v.vehicle and v.path == ("coefficients", "Nrr") and v.dist == "normal"
    assert v.args == (0.0, pytest.approx(0.1)) and v.mode == "relative"
    v = parse_vary("apps.sim.rudder_offset_deg=uniform:-8:-4")
    assert not v.vehicle and v.args == (-8.0, -4.0) and v.mode == "value"
    v = parse_vary("apps.sim.start_heading_deg=+normal:0:5")
    assert v.mode == "add"
    v = parse_vary("gains=A1,B")
    assert v.factor and v.args == ("A1", "B")
    v = parse_vary("apps.sim.position_check=choice:true,false")
    assert v.dist == "choice" and v.args == (True, False)
    assert parse_vary("apps.helm.max_depth_m=50").args == (50,)  # one value: a constant


@pytest.mark.parametrize("text, match", [
    ("gains", "KEY=DIST"),
    ("x..y=1", "bad key"),
    ("seed=normal:0:1", "seed is the run's"),
    ("a.b=normal:1", "two numbers"),
    ("a.b=normal:0:-1", "standard deviation"),
    ("a.b=uniform:5:1", "LO <= HI"),
    ("a.b=normal:1:10%", "in % of the nominal value or neither"),
    ("a.b=+normal:0:10%", "do not go together"),
    ("a.b=+A1,B", "goes with normal"),
    ("a.b=gauss:0:1", "unknown distribution"),
    ("a.b=normal:x:1", "not a number"),
])
def test_grammar_errors(text, match):
    with pytest.raises(UsageError, match=match):
        parse_vary(text)


def test_draws_are_reproducible_and_independent_of_other_keys():
    a = parse_vary("apps.sim.rudder_offset_deg=uniform:-8:-4")
    b = parse_vary("vehicle.coefficients.Nrr=normal:0:10%")
    xs = [draw(a, s) for s in range(200)]
    assert xs == [draw(a, s) for s in range(200)]                  # reproducible
    assert all(-8.0 <= x <= -4.0 for x in xs) and np.std(xs) > 0.8  # U(-8,-4): sd 1.15
    # relative: nominal·(1 + N(0, 0.1)); the draw of a does not depend on b being there
    ys = np.array([draw(b, s, -1027.0) for s in range(2000)])
    assert np.mean(ys) == pytest.approx(-1027.0, rel=0.01)
    assert np.std(ys) == pytest.approx(102.7, rel=0.06)
    add = parse_vary("apps.sim.start_heading_deg=+uniform:-1:1")
    assert all(279.0 <= draw(add, s, 280.0) <= 281.0 for s in range(50))
    with pytest.raises(ValueError, match="every value"):
        draw(parse_vary("gains=A1,B"), 1)


def test_plan_pairs_the_levels_of_a_list_across_each_run():
    spec = make_spec("straight_run", MISSION, ["gains=A1,B",
                                               "apps.sim.rudder_offset_deg=uniform:-8:-4"], 10)
    fl = flights(spec, 3)
    assert [(f.run, f.seed, dict(f.levels)["gains"]) for f in fl] == [
        (0, 10, "A1"), (0, 10, "B"), (1, 11, "A1"), (1, 11, "B"), (2, 12, "A1"), (2, 12, "B")]
    assert fl[0].draws == fl[1].draws != fl[2].draws               # paired by run
    assert [f.name for f in fl[:2]] == ["00000-A1", "00000-B"]
    assert spec.digest == make_spec("straight_run", MISSION,
                                    ["gains=A1,B", "apps.sim.rudder_offset_deg=uniform:-8:-4"],
                                    10).digest


@pytest.mark.parametrize("vary, match", [
    ("vehicle.coefficients.Nr=normal:0:10%", r"coefficients has no 'Nr' \(it has: Xuu"),
    ("vehicle.mass=normal:0:10%", "a section"),
    ("apps.sim.rudder_offset_deg=normal:0:10%", "needs a number there"),
    ("apps.sim.faults.rudder_zero_offset_deg=uniform:-8:-4", "is a value .'field_faults'."),
    ("apps.nosuch.kp=uniform:0:1", "apps has no 'nosuch'"),
    ("apps.helm.plan.9.duration_s=uniform:1:2", "list of 1"),
    ("vehicle.mass.mass_kg=uniform:-10:-5", "run 0's mission"),  # the file's range check
    ("apps.sim.noise.depth_m=uniform:-1:-0.5", "run 0's mission"),  # the config's range
])
def test_bad_keys_and_values_fail_before_anything_flies(vary, match):
    with pytest.raises(UsageError, match=match):
        make_spec("straight_run", MISSION, [vary], 1)


def test_a_vehicle_key_flies_a_perturbed_copy(tmp_path):
    from apps.batch.flight import mission_for
    from vehicle.model.files import load_vehicle

    spec = make_spec("straight_run", MISSION, ["vehicle.coefficients.Nrr=normal:0:10%"], 3)
    f = flights(spec, 1)[0]
    m = mission_for(spec, f, tmp_path)
    copy = tmp_path / "vehicle.yaml"
    assert copy.is_file() and "A perturbed copy of" in copy.read_text()
    src = load_vehicle("caribou_extended").path
    # the source's lines, comments too, but the drawn value's (and the header's 2)
    old, new = Path(src).read_text().splitlines(), copy.read_text().splitlines()[2:]
    assert [i for i, (a, b) in enumerate(zip(old, new, strict=True)) if a != b] == [
        next(i for i, t in enumerate(old) if t.startswith("  Nrr:"))]
    for a in m.apps:
        if "vehicle" in a.config.__dataclass_fields__:
            assert a.config.vehicle == str(copy), a.name   # every app of the same file
    got = load_vehicle(copy).coefficients.Nrr
    assert got == dict(f.draws)["vehicle.coefficients.Nrr"] != -1027.0
    assert load_vehicle(copy).coefficients.Mqq == load_vehicle("caribou_extended").coefficients.Mqq


@pytest.mark.parametrize("argv", [["batch", "--help"], ["bench", "batch", "--help"],
                                  ["bench", "mission", "--help"], ["launch", "--help"]])
def test_help_renders(argv, capsys):
    from apps import cli

    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 0 and "usage:" in capsys.readouterr().out
