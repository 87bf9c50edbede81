"""Vehicle file loading, validation (file:line: key: expectation) and editing."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from vehicle.model.files import (
    MODELS_DIR,
    load_vehicle,
    vehicle_path,
    with_gain_set,
    with_linear_set,
)
from vehicle.model.params import GainSet, LinearSet, PIDGains, VehicleFileError
from vehicle.model.yamlfile import to_plain

EXT = MODELS_DIR / "caribou_extended.yaml"


def _line_of(text: str, needle: str) -> int:
    return text[: text.index(needle)].count("\n") + 1


def _variant(tmp_path: Path, old: str, new: str) -> tuple[Path, str]:
    text = EXT.read_text()
    assert old in text
    out = tmp_path / "variant.yaml"
    changed = text.replace(old, new, 1)
    out.write_text(changed)
    return out, changed


def test_both_packaged_vehicles_load_with_published_sets():
    for name in ("caribou_extended", "caribou_short"):
        v = load_vehicle(name)
        assert v.name == name
        assert Path(v.path) == MODELS_DIR / f"{name}.yaml"
        assert list(v.linear_sets) == ["A", "B", "C1_3_nominal", "C1_3", "C1_0", "C1_5", "C2_0"]
        assert list(v.gain_sets) == ["A1", "A2", "B"]
    v = load_vehicle("caribou_extended")
    a = v.linear_sets["A"]
    # T9.3 set A
    np.testing.assert_allclose([a.thrust_pct, a.U, a.yaw.Yv, a.yaw.Ndr, a.yaw.Izz],
                               [58, 1.5, -570, -644, 469], rtol=0, atol=0)
    np.testing.assert_allclose([a.pitch.Mw, a.pitch.Zde, a.pitch.zcm], [390, -354, -0.021],
                               rtol=0, atol=0)
    c = v.linear_sets["C2_0"]  # T9.3 C2_0
    np.testing.assert_allclose([c.thrust_pct, c.U, c.yaw.Nr, c.pitch.Iyy], [80, 2.0, -767, 659],
                               rtol=0, atol=0)
    lm = v.linear_mass  # §6.3
    np.testing.assert_allclose([lm.m, lm.xcm, lm.Yrdot, lm.Zqdot, lm.g],
                               [632, 0.09, 57.1, -57.1, 9.81], rtol=0, atol=0)
    b = v.gain_sets["B"]  # T10.1
    assert b.heading == PIDGains(kp=0.55, kd=1.35, ki=0.01, ki_limit=0.1)
    assert b.pitch == PIDGains(kp=0.55, kd=1.2, ki=0.0, ki_limit=0.0)
    assert v.gain_sets["A1"].depth == PIDGains(kp=0.13, kd=0.0, ki=0.001, ki_limit=0.004)
    # Net buoyancy of 2.2 kg (§2): B − W ≈ 22 N
    np.testing.assert_allclose(v.buoyancy - v.weight, 2.2 * 9.81, rtol=1e-12)
    np.testing.assert_allclose(v.actuator.limit, np.radians(15.0), rtol=1e-15)


def test_short_vehicle_carries_short_hull_figures():
    s = load_vehicle("caribou_short")
    # T2.2, T2.3, T4.2
    np.testing.assert_allclose([s.mass.x_cm, s.mass.Ixx, s.mass.Iyy, s.coefficients.Muw,
                                s.coefficients.Yvv, s.duct.x],
                               [0.082, 12.0, 133.0, 213.0, -624.0, -1.27], rtol=0, atol=0)


def test_name_or_path_resolution(tmp_path):
    assert vehicle_path("caribou_short") == MODELS_DIR / "caribou_short.yaml"
    copy = tmp_path / "mine.yaml"
    copy.write_text(EXT.read_text())
    assert vehicle_path(str(copy)) == copy
    assert load_vehicle(copy) == load_vehicle("caribou_extended")
    with pytest.raises(VehicleFileError, match=r"no such vehicle file.*caribou_extended"):
        load_vehicle("caribou_nothing")


@pytest.mark.parametrize(
    ("old", "new", "needle", "pattern"),
    [
        ("  Xuu: -15.0    #", "  Xuuu: 3.0\n  Xuu: -15.0    #", "Xuuu",
         r"coefficients\.Xuuu: unknown key; expected one of Xuu, Xudot"),
        ("  mass_kg: 632.0\n", "  mass_kg: heavy\n", "mass_kg: heavy",
         r"mass\.mass_kg: expected a number, got 'heavy'"),
        ("  limit_deg: 15.0\n", "  limit_deg: -3.0\n", "limit_deg: -3.0",
         r"actuator\.limit_deg: expected a finite number in \(0, 45\], got -3\.0"),
        ("U_mps: 1.5,\n                 yaw:   {Yv: -570", "U_mps: 1.5,\n                 yaw: "
         "  {Yv: .nan", "Yv: .nan", r"linear_sets\.A\.yaw\.Yv: expected a finite number"),
        ("  roll_compensation: false\n", "  roll_compensation: 0\n", "roll_compensation: 0",
         r"model\.roll_compensation: expected true or false, got 0"),
        ("  A1: {heading: {kp: 0.65,", "  A1: {heading: {kp: 0.65, kq: 1,", "A1:",
         r"gain_sets\.A1\.heading\.kq: unknown key"),
        ("  rudder: {lag_den: [0.04, 0.3, 1.0]", "  rudder: {lag_den: [0.04, 0.3]", "rudder:",
         r"actuator\.rudder\.lag_den: expected a list of 3 numbers"),
    ],
)
def test_bad_values_name_file_line_key_and_expectation(tmp_path, old, new, needle, pattern):
    path, text = _variant(tmp_path, old, new)
    line = _line_of(text, needle)
    with pytest.raises(VehicleFileError, match=re.escape(f"{path}:{line}: ") + pattern):
        load_vehicle(path)


def test_missing_key_names_the_section_line(tmp_path):
    path, text = _variant(tmp_path, "  Izz_kgm2: 469.0          # T9.3 set A\n", "")
    line = _line_of(text, "  mass_kg:")  # a block mapping starts at its first key
    with pytest.raises(VehicleFileError,
                       match=re.escape(f"{path}:{line}: mass.Izz_kgm2: missing key")):
        load_vehicle(path)


def test_volume_must_match_mass_and_buoyancy(tmp_path):
    path, _ = _variant(tmp_path, "volume_m3: 0.61873", "volume_m3: 0.7")
    with pytest.raises(VehicleFileError, match=r"volume_m3 .* must equal .*mass_kg"):
        load_vehicle(path)


def test_not_yaml_and_not_a_mapping(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\nb: 3\n")
    with pytest.raises(VehicleFileError, match=r"bad\.yaml:\d+: not valid YAML"):
        load_vehicle(bad)
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(VehicleFileError, match=r"bad\.yaml:1: .*expected a mapping"):
        load_vehicle(bad)
    assert issubclass(VehicleFileError, ValueError)


def test_with_linear_set_replaces_and_adds_keeping_the_rest(tmp_path):
    v = load_vehicle("caribou_extended")
    rng = np.random.default_rng(3)
    a = v.linear_sets["A"]
    yaw = dataclasses.replace(a.yaw, Yv=float(rng.uniform(-700, -400)), Ndr=-601.123456789)
    new = LinearSet(thrust_pct=60.0, U=1.41, yaw=yaw, pitch=a.pitch)
    out = tmp_path / "fit.yaml"
    v2 = with_linear_set("caribou_extended", "B", new, out)
    assert v2.linear_sets["B"] == new  # bit-exact round trip of floats
    assert v2.linear_sets["A"] == a
    assert list(v2.linear_sets) == list(v.linear_sets)
    v3 = with_linear_set(out, "fit_day3", new, out)
    assert list(v3.linear_sets)[-1] == "fit_day3" and v3.linear_sets["fit_day3"] == new
    # Everything else is the same vehicle, comments included.
    assert dataclasses.replace(v3, linear_sets=v.linear_sets, path="") == \
        dataclasses.replace(v, path="")
    text = out.read_text()
    assert "# T9.3 — yaw and pitch plane parameter sets" in text
    assert "# Duct crossflow drag, counted once" in text
    assert text.count("\n") == EXT.read_text().count("\n") + 3


def test_with_gain_set_and_rejected_names(tmp_path):
    g = GainSet(heading=PIDGains(0.5, 1.2, 0.002, 0.02), pitch=PIDGains(0.7, 1.5, 0.0),
                depth=PIDGains(0.1, 0.0, 0.002, 0.01))
    out = tmp_path / "g.yaml"
    v = with_gain_set("caribou_extended", "C", g, out)
    assert v.gain_sets["C"] == g and v.gain_sets["A1"] == load_vehicle(EXT).gain_sets["A1"]
    v = with_gain_set(out, "A1", g, out)
    assert v.gain_sets["A1"] == g
    with pytest.raises(VehicleFileError, match=r"set name 'a b'"):
        with_gain_set(out, "a b", g, out)
    bad = dataclasses.replace(g, pitch=PIDGains(-1.0, 0.0, 0.0))
    before = out.read_text()
    with pytest.raises(VehicleFileError, match=r"gain_sets\.A1\.pitch\.kp: expected a finite"):
        with_gain_set(out, "A1", bad, out)
    assert out.read_text() == before  # nothing written on failure


def test_dump_round_trip(tmp_path):
    """A vehicle rendered as plain YAML (the form with_linear_set writes) loads back equal."""
    for name in ("caribou_extended", "caribou_short"):
        v = load_vehicle(name)
        p = tmp_path / f"{name}.yaml"
        p.write_text(yaml.safe_dump(to_plain(v), sort_keys=False, default_flow_style=None))
        assert load_vehicle(p) == v


# -- with_values: a copy with single values replaced (a batch flight's perturbed vehicle) ------
EDITS = [
    [(("coefficients", "Nrr"), -1100.25), (("coefficients", "Mqq"), -2345.5)],  # block
    [(("linear_sets", "C1_3", "yaw", "Nr"), 0.123456789)],  # flow mapping in a table
    [(("actuator", "rudder", "lag_den", "1"), 0.35)],  # a list item
    [(("actuator", "position_check", "enabled"), True)],  # a flag
    [(("coefficients", "Nrr"), 1e-05)],  # a float whose shortest text has no point
    [(("name",), "caribou: perturbed")],  # text with YAML's punctuation
]


@pytest.mark.parametrize("edits", EDITS)
def test_with_values_gives_what_reading_the_copy_gives(tmp_path, edits):
    from vehicle.model import files

    src = vehicle_path("caribou_extended")
    out = files.with_values(src, edits, tmp_path / "v.yaml", "# a copy\n#   with edits\n")
    kept = load_vehicle(out)  # the vehicle with_values kept for the copy's bytes
    files._LOADED.clear()
    read = load_vehicle(out)  # the copy read and built as any file
    assert kept == read and kept is not read
    for keys, value in edits:
        node = yaml.safe_load(out.read_text())
        for k in keys:
            node = node[int(k)] if isinstance(node, list) else node[k]
        assert node == value and type(node) is type(value)
    # every other line as in the source, comments too
    old, new = src.read_text().splitlines(), out.read_text().splitlines()[2:]
    changed = [i for i, (a, b) in enumerate(zip(old, new, strict=True)) if a != b]
    assert 1 <= len(changed) <= len(edits)
    assert read != load_vehicle(src)


def test_with_values_out_of_range_is_the_copys_error(tmp_path):
    from vehicle.model import files

    out = files.with_values("caribou_extended", [(("water", "rho_kgpm3"), 5.0)],
                            tmp_path / "v.yaml", "# a copy\n")
    line = next(i for i, t in enumerate(out.read_text().splitlines(), 1) if "rho_kgpm3" in t)
    with pytest.raises(VehicleFileError,
                       match=rf"v\.yaml:{line}: water\.rho_kgpm3: expected a finite number "
                             r"in \[900, 1100\], got 5\.0"):
        load_vehicle(out)
    with pytest.raises(VehicleFileError, match=r"coefficients\.Nope: no such key"):
        files.with_values("caribou_extended", [(("coefficients", "Nope"), 1.0)],
                          tmp_path / "w.yaml")
    with pytest.raises(VehicleFileError, match=r"coefficients: is a mapping, not a single"):
        files.with_values("caribou_extended", [(("coefficients",), 1.0)], tmp_path / "w.yaml")


def test_with_values_of_a_file_with_an_alias_reads_the_copy(tmp_path):
    from vehicle.model import files

    text = vehicle_path("caribou_extended").read_text()
    text = text.replace("  Mqq: ", "  Mqq: &n ", 1).replace("  Nrr: ", "  Nrr: *n #", 1)
    src = tmp_path / "aliased.yaml"
    src.write_text(text)
    assert load_vehicle(src).coefficients.Mqq == load_vehicle(src).coefficients.Nrr
    out = files.with_values(src, [(("coefficients", "Zww"), -950.0)], tmp_path / "v.yaml")
    assert (str(out), out.read_bytes()) not in files._LOADED  # not taken from the nodes
    veh = load_vehicle(out)
    assert veh.coefficients.Zww == -950.0 and veh.coefficients.Mqq == veh.coefficients.Nrr
    with pytest.raises(VehicleFileError, match="an anchor, alias or tag"):
        files.with_values(src, [(("coefficients", "Nrr"), -1.0)], tmp_path / "w.yaml")
    with pytest.raises(VehicleFileError, match=r"aliased\.yaml:\d+: coefficients\.Mqq: cannot"):
        files.with_values(src, [(("coefficients", "Mqq"), -1.0)], tmp_path / "w.yaml")
