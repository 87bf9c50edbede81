"""Mission files: every thesis mission validates; malformed ones name file, line and key."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest
from conftest import ROOT

from apps.launch.mission import MISSIONS_DIR, MissionError, load_mission, parse_override

MISSIONS = sorted(p.stem for p in MISSIONS_DIR.glob("*.yaml") if not p.stem.startswith("_"))


def test_the_thesis_missions_are_all_there():
    assert set(MISSIONS) >= {"rudder_steps", "rudder_steps_long", "elevator_steps",
                             "straight_run", "heading_change", "depth_change", "coupled_change",
                             "shallow_1m", "thrust_change", "tailcone_bench"}


@pytest.mark.parametrize("name", MISSIONS)
def test_every_mission_validates(name):
    m = load_mission(name)
    kinds = {a.kind for a in m.apps}
    assert kinds - {"moosbridge", "speed"} == {"sim", "helm", "heading", "pitch", "depth",
                                                "logger"}
    assert "speed" not in kinds or "moosbridge" in kinds  # moos_ivp_helm: pHelmIvP's speed
    assert ("moosbridge" in kinds) == (m.clock.mode == "real")  # moos_heading_change
    helm = next(a for a in m.apps if a.kind == "helm")
    assert len(helm.config.plan) >= 1


def test_extends_and_overrides():
    m = load_mission("rudder_steps", ["apps.sim.model=linear", "apps.sim.set=C1_3",
                                      "gains=B", "apps.helm.plan.1.rudder_deg=-12"])
    sim = next(a for a in m.apps if a.kind == "sim").config
    assert (sim.model, sim.set, sim.faults, sim.start_depth_m) == ("linear", "C1_3",
                                                                   "field_faults", 4.0)
    assert next(a for a in m.apps if a.kind == "heading").config.gains == "B"
    assert next(a for a in m.apps if a.kind == "helm").config.plan[1].rudder_deg == -12.0
    assert parse_override("a.b=[1, 2]") == (("a", "b"), [1, 2])


def write(tmp_path, text, name="m.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


GOOD = """\
    name: t
    apps:
      sim: {start_depth_m: 4}
      heading: {}
      helm:
        plan:
          - {leg: hold, heading_deg: 280, depth_m: 4, duration_s: 10}
    """

BAD = [
    ("name: [unclosed\n", r"m\.yaml:2: not valid YAML: expected .,. or .\]."),
    ("- just\n- a list\n", r"m\.yaml:1: expected a mapping of mission keys"),
    ("name: t\n", r"m\.yaml:1: apps: missing"),
    (GOOD + "colour: red\n", r"m\.yaml:8: mission: unknown key 'colour'"),
    (GOOD.replace("heading: {}", "heading: {gains: Z9}"),
     r"m\.yaml:4: apps\.heading: gains: unknown gain set 'Z9'"),
    (GOOD.replace("heading: {}", "heading: {kp: fast}"),
     r"m\.yaml:4: apps\.heading: kp: expected a number"),
    (GOOD.replace("heading: {}", "heading: {kpp: 1}"),
     r"m\.yaml:4: apps\.heading: unknown key 'kpp' \(did you mean 'kp'\?\)"),
    (GOOD.replace("heading: {}", "navigator: {}"), r"m\.yaml:4: apps\.navigator: unknown app"),
    (GOOD.replace("duration_s: 10}", "duration_s: -10}"),
     r"m\.yaml:7: apps\.helm: plan\[0\]: duration_s: -10\.0 is out of range"),
    (GOOD.replace("{leg: hold,", "{leg: rudder_step, rudder_deg: 40,"),
     r"m\.yaml:7: .*rudder_deg: 40\.0 is out of range \[-15\.0, 15\.0\] deg"),
    (GOOD.replace("{leg: hold,", "{leg: hover,"), r"m\.yaml:7: .*unknown kind 'hover'"),
    (GOOD.replace("plan:\n", "plan: 3\n").replace(
        "          - {leg: hold, heading_deg: 280, depth_m: 4, duration_s: 10}\n", ""),
     r"m\.yaml:6: apps\.helm: plan: expected a non-empty list of legs"),
    (GOOD.replace("sim: {start_depth_m: 4}", "sim: {start_depth_m: -4}"),
     r"m\.yaml:3: apps\.sim: start_depth_m: -4\.0 is out of range"),
    (GOOD.replace("sim: {start_depth_m: 4}", "sim: {model: linear}"),
     r"m\.yaml:3: apps\.sim: model: linear needs set"),
    (GOOD.replace("sim: {start_depth_m: 4}", "sim: {model: linear, set: Q7}"),
     r"m\.yaml:3: apps\.sim: set: unknown linear set 'Q7'"),
    (GOOD.replace("sim: {start_depth_m: 4}", "sim: {model: warp}"),
     r"m\.yaml:3: apps\.sim: model: 'warp' is not one of nonlinear, linear, bench"),
    (GOOD + "vehicle: no_such_vehicle\n", r"apps\.sim: vehicle: .*no_such_vehicle"),
    (GOOD + "clock: {mode: fast}\n", r"m\.yaml:8: mission: clock: mode: 'fast' is not one of"),
    (GOOD + "clock: {tick: 0}\n", r"m\.yaml:8: mission: clock: tick: 0\.0 is out of range"),
    (GOOD + "timeout_s: soon\n", r"m\.yaml:8: mission: timeout_s: expected a number"),
    (GOOD.replace("heading: {}", "heading: {restart: always}"),
     r"apps\.heading: restart: 'always' is not one of no, on-failure"),
    (GOOD.replace("sim: {start_depth_m: 4}", "sim: {noise: {rate_deg_s: -1}}"),
     r"m\.yaml:3: apps\.sim: noise: rate_deg_s: -1\.0 is out of range"),
    (GOOD + "extends: nowhere.yaml\n", r"m\.yaml:8: extends: no such mission file 'nowhere"),
    (GOOD.replace("heading: {}", "heading: {start_enabled: maybe}"),
     r"m\.yaml:4: apps\.heading: start_enabled: expected true or false"),
]


@pytest.mark.parametrize("text, match", BAD)
def test_malformed_missions_name_file_line_and_key(tmp_path, text, match):
    with pytest.raises(MissionError, match=match):
        load_mission(str(write(tmp_path, text)))


def test_cyclic_extends(tmp_path):
    write(tmp_path, "extends: b.yaml\n", "a.yaml")
    write(tmp_path, "extends: a.yaml\n", "b.yaml")
    with pytest.raises(MissionError, match=r"extends: cycle of missions: a\.yaml -> b\.yaml -> "
                                           r"a\.yaml"):
        load_mission(str(tmp_path / "a.yaml"))


def test_bad_override_names_it(tmp_path):
    p = write(tmp_path, GOOD)
    with pytest.raises(MissionError, match=r"-D apps\.heading\.kp: apps\.heading: kp: expected"):
        load_mission(str(p), ["apps.heading.kp=fast"])
    with pytest.raises(MissionError, match=r"is a list of 1 items; '5' is not an index"):
        load_mission(str(p), ["apps.helm.plan.5.duration_s=3"])


def test_cli_exit_2_one_message_nothing_started(tmp_path):
    p = write(tmp_path, GOOD.replace("duration_s: 10}", "duration_s: -10}"))
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "apps.cli", "launch", str(p), "--out", str(out)],
                       capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert "m.yaml:7:" in lines[0] and "duration_s" in lines[0]
    assert not out.exists()


BAD_VEHICLE = [
    ("schema: 1.0\nname: v\n", r"bad\.yaml.*(missing|expected)"),
    ("not: [valid\n", r"bad\.yaml:\d+: .*"),
]


@pytest.mark.parametrize("text, match", BAD + [(GOOD + "vehicle: {VEH}\n", m)
                                               for _t, m in BAD_VEHICLE])
def test_cli_rejects_each_bad_mission_with_status_2_and_one_line(tmp_path, capsys, text,
                                                                 match):
    from apps.cli import main

    veh_text = next((t for t, m in BAD_VEHICLE if m == match), None)
    if veh_text is not None:
        (tmp_path / "bad.yaml").write_text(veh_text)
        text = text.replace("{VEH}", str(tmp_path / "bad.yaml"))
    p = write(tmp_path, text)
    out = tmp_path / "run"
    assert main(["launch", str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("auv launch: error: ")
    import re

    assert re.search(match, err[0]), err[0]
    assert not out.exists()


def test_relative_vehicle_path_in_a_mission_file_is_relative_to_that_file(tmp_path, monkeypatch):
    import shutil

    from vehicle.model.files import vehicle_path

    d = tmp_path / "trip"
    d.mkdir()
    shutil.copy(vehicle_path("caribou_short"), d / "boat.yaml")
    (d / "m.yaml").write_text("extends: " + str(ROOT / "missions" / "straight_run.yaml")
                              + "\nvehicle: boat.yaml\n")
    monkeypatch.chdir(tmp_path)  # not the mission's folder
    m = load_mission(str(d / "m.yaml"))
    sims = [e.config for e in m.apps if e.kind == "sim"]
    assert sims and sims[0].vehicle == str(d / "boat.yaml")
    # a -D path stays as typed (relative to where the user is)
    m = load_mission(str(d / "m.yaml"), ["vehicle=trip/boat.yaml"])
    assert [e.config.vehicle for e in m.apps if e.kind == "sim"] == ["trip/boat.yaml"]


def test_a_mission_read_again_is_its_file_now_and_the_callers_own(tmp_path):
    """A file is parsed once per text (a batch loads its mission per flight): each load gets
    its own tree (an override edits only it), and a changed file is read as it is now."""
    base = tmp_path / "base.yaml"
    base.write_text("apps:\n  sim: {start_depth_m: 2.0}\n  helm:\n    plan:\n"
                    "      - {leg: hold, heading_deg: 10, depth_m: 1, thrust_pct: 50, "
                    "duration_s: 5}\n")
    child = tmp_path / "child.yaml"
    child.write_text("extends: base.yaml\nseed: 3\n")
    a = load_mission(str(child), ["apps.sim.start_depth_m=4.5"])
    a.raw["apps"]["helm"]["plan"][0]["depth_m"] = 99.0
    b = load_mission(str(child))
    sims = [{x.name: x for x in m.apps}["sim"].config for m in (a, b)]
    assert (sims[0].start_depth_m, sims[1].start_depth_m, sims[1].seed) == (4.5, 2.0, 3)
    assert b.raw["apps"]["helm"]["plan"][0]["depth_m"] == 1
    base.write_text(base.read_text().replace("start_depth_m: 2.0", "start_depth_m: 7.25"))
    c = load_mission(str(child))
    assert {x.name: x for x in c.apps}["sim"].config.start_depth_m == 7.25
    base.write_text(base.read_text().replace("start_depth_m: 7.25", "start_depth_m: [1"))
    with pytest.raises(MissionError, match=r"base\.yaml:2: not valid YAML"):
        load_mission(str(child))


@pytest.mark.parametrize("text", ["1.5", "-3", "1e-05", "1.0e+3", "true", "no", "~", "A1",
                                  "'007'", "[1, 2.5]", "{a: 1}", "2026-12-22", "0x1F", ".inf",
                                  "a: b: c", "[1", "x # c", "  7  "])
def test_override_values_read_as_pyyaml_reads_them(text):
    import yaml

    try:
        want = yaml.safe_load(text)
    except yaml.YAMLError:
        want = text
    assert parse_override(f"k={text}") == (("k",), want)
