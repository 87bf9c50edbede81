"""``auv model derive``: JSON, written file, human output, usage errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from apps import cli
from vehicle.model.files import load_vehicle

KEYS = ("Xuu", "Xudot", "Yvv", "Yrr", "Yvdot", "Yrdot", "Yuv", "Zww", "Zqq", "Zwdot", "Zqdot",
        "Zuw", "Mww", "Mqq", "Mwdot", "Mqdot", "Muw", "Nvv", "Nrr", "Nvdot", "Nrdot", "Nuv",
        "Xwq", "Xqq", "Xvr", "Xrr", "Yur", "Ywp", "Ypq", "Zuq", "Zvp", "Zrp", "Muq", "Mvp",
        "Mrp", "Nur", "Nwp", "Npq", "Kpp", "Kpdot", "Kup")


def _json(capsys, argv):
    assert cli.main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def short_json():
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert cli.main(["model", "derive", "--midbody", "0.377", "--json"]) == 0
    return json.loads(buf.getvalue())


def test_json_keys_and_short_hull(short_json):
    d = short_json
    assert set(KEYS) <= set(d["coefficients"])
    g = d["geometry"]
    for key in ("volume_m3", "wetted_area_m2", "planform_area_m2", "length_m", "x_cv"):
        assert key in g
    np.testing.assert_allclose(g["volume_m3"], 0.394, rtol=0.03)  # §2
    np.testing.assert_allclose(g["wetted_area_m2"], 3.378, rtol=0.03)  # §2
    np.testing.assert_allclose(g["planform_area_m2"], 1.34, rtol=0.03)  # §2
    np.testing.assert_allclose(d["coefficients"]["Yvv"], -624.0, rtol=0.10)  # T4.2
    np.testing.assert_allclose(d["coefficients"]["Nrr"], -229.0, rtol=0.10)  # T4.3
    assert d["sources"]["Xwq"] == "relation" and d["sources"]["Yvv"] == "formula"
    assert d["formulas"]["Xwq"].startswith("Zwdot; sign of T4.2-T4.5")
    # By default the tables' signs (T4.2: Y_rdot +32.4, X_wq +395); the other choice alongside.
    np.testing.assert_allclose([d["coefficients"]["Yrdot"], d["coefficients"]["Xwq"]],
                               [32.4, 395.0], rtol=0.05)
    assert d["cross_terms"] == "tables" and d["other_cross_terms"]["choice"] == "physical"
    assert d["other_cross_terms"]["Xwq"] == -d["coefficients"]["Xwq"]
    assert d["other_cross_terms"]["Yrdot"] == -d["coefficients"]["Yrdot"]
    assert "Xrr" not in d["other_cross_terms"]  # alike in both choices
    assert d["linear"]["set"] == "derived" and d["linear"]["U_mps"] == 1.5
    assert d["out"] is None


def test_json_basis_and_inferred_data(short_json):
    d = short_json
    basis = d["basis"]
    assert set(basis) == set(KEYS)
    assert {k for k, v in basis.items() if v == "addition"} == {"Kup"}
    assert {k for k, v in basis.items() if v == "table sign"} == {
        "Yrdot", "Nvdot", "Zqdot", "Mwdot", "Nur", "Muq", "Xwq", "Xvr", "Ywp", "Zvp", "Mrp",
        "Npq"}
    assert {v for v in basis.values()} == {"from formula", "table sign", "addition"}
    np.testing.assert_allclose(d["coefficients"]["Muw"], 213.0, rtol=0.01)  # T4.3
    used = d["inferred_data"]["used"]
    assert used["c_sf"] == 0.004 and used["tail_cut_m"] == 0.1375
    np.testing.assert_allclose(used["x_t_m"], -2.511 / 2 + 0.1375, rtol=1e-12)
    assert "T4.2" in d["inferred_data"]["c_sf"]
    np.testing.assert_allclose(d["coefficients"]["Xuu"], -13.8, rtol=0.015)  # T4.2


def test_csf_option(capsys, tmp_path):
    d = _json(capsys, ["model", "derive", "--midbody", "1.427", "--csf", "schoenherr", "--json"])
    p = d["parts"]["Xuu"]
    assert p["c_sf"] == p["c_sf_schoenherr"] < 0.0035
    np.testing.assert_allclose(d["coefficients"]["Xuu"], -15.0 * p["c_sf"] / 0.004, rtol=0.015)
    d = _json(capsys, ["model", "derive", "--midbody", "1.427", "--csf", "0.005", "--json"])
    np.testing.assert_allclose(d["coefficients"]["Xuu"], -15.0 * 1.25, rtol=0.015)  # T4.4 × 1.25
    out = tmp_path / "s.yaml"
    assert cli.main(["model", "derive", "--midbody", "0.5", "--csf", "schoenherr", "--out",
                     str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert "--csf schoenherr" in text and "c_sf = Schoenherr" in text
    assert "# [formula; from formula]" in text and "[formula; table sign]" in text
    assert "[formula; addition]" in text


def test_out_file_loads_and_feeds_model_tf(tmp_path, capsys):
    out = tmp_path / "payload.yaml"
    d = _json(capsys, ["model", "derive", "--midbody", "0.877", "--out", str(out), "--json"])
    assert d["out"] == str(out)
    veh = load_vehicle(out)
    assert veh.name == "caribou_mid0877"
    for key, val in d["coefficients"].items():
        assert getattr(veh.coefficients, key) == val
    np.testing.assert_allclose(veh.geometry.volume, d["geometry"]["volume_m3"], rtol=1e-12)
    assert "# Command: auv model derive --midbody 0.877" in out.read_text(encoding="utf-8")
    tf = _json(capsys, ["model", "tf", "--vehicle", str(out), "--set", "derived", "--plane",
                        "yaw", "--json"])
    assert tf["stability_factor"] > 0


def test_cross_terms_option(capsys, tmp_path):
    tables = _json(capsys, ["model", "derive", "--midbody", "1.427", "--json"])
    phys = _json(capsys, ["model", "derive", "--midbody", "1.427", "--cross-terms", "physical",
                          "--json"])
    assert phys["cross_terms"] == "physical" and phys["other_cross_terms"]["choice"] == "tables"
    for k, v in tables["coefficients"].items():
        flipped = k in tables["other_cross_terms"]
        assert phys["coefficients"][k] == (-v if flipped else v), k
    np.testing.assert_allclose(phys["coefficients"]["Yrdot"], -57.1, rtol=0.02)  # −T4.5
    assert set(phys["basis"].values()) == {"from formula", "formula sign", "addition"}
    # N_ur U: +86 (T5.3) with the tables' sign, −86 with the formula's; N_r moves by 2·86.
    nr_t = tables["linear"]["parts"]["Nr"]["added_mass"]
    nr_p = phys["linear"]["parts"]["Nr"]["added_mass"]
    np.testing.assert_allclose([nr_t, nr_p], [86.0, -86.0], rtol=0.02)
    out = tmp_path / "p.yaml"
    assert cli.main(["model", "derive", "--midbody", "1.427", "--cross-terms", "physical",
                     "--out", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert "--cross-terms physical" in text and "[formula; formula sign]" in text
    assert load_vehicle(out).coefficients.Yrdot < 0.0
    assert cli.main(["model", "derive", "--midbody", "1", "--cross-terms", "table"]) == 2
    assert "--cross-terms table: expected 'tables'" in capsys.readouterr().err


def test_given_mass_and_centre(capsys):
    d = _json(capsys, ["model", "derive", "--midbody", "1.427", "--mass", "632", "--xcm", "0.09",
                       "--zcm", "-0.015", "--json"])
    assert d["mass"]["mass_kg"] == 632.0
    assert (d["mass"]["x_cm_m"], d["mass"]["z_cm_m"]) == (0.09, -0.015)
    np.testing.assert_allclose(d["hydrostatics"]["net_buoyancy_kg"],
                               d["geometry"]["displaced_mass_kg"] - 632.0, rtol=1e-12)


def test_prints_the_file_without_out(capsys, tmp_path):
    assert cli.main(["model", "derive", "--midbody", "0.5", "--name", "my_auv"]) == 0
    text = capsys.readouterr().out
    path = tmp_path / "printed.yaml"
    path.write_text(text, encoding="utf-8")
    veh = load_vehicle(path)
    assert veh.name == "my_auv"
    assert "--name my_auv" in text


def test_human_summary_with_out(capsys, tmp_path):
    out = tmp_path / "v.yaml"
    assert cli.main(["model", "derive", "--midbody", "1.427", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert str(out) in text and "3.63 m with ring fin" in text
    assert "linear set 'derived' at 1.5 m/s" in text
    assert "Y_rdot 56.93" in text and "the signs of T4.2-T4.5" in text and "K_up -0.659" in text


@pytest.mark.parametrize("argv, msg", [
    (["--midbody", "-0.1"], r"--midbody -0.1: expected a length in \[0, 10\] m"),
    (["--midbody", "nan"], "--midbody nan: expected a length"),
    (["--midbody", "0.5", "--mass", "0"], "--mass 0.0: expected a positive mass"),
    (["--midbody", "0.5", "--mass", "100"], "net buoyancy .* would exceed"),
    (["--midbody", "0.5", "--xcm", "3"], "--xcm 3.0: expected a position inside the hull"),
    (["--midbody", "0.5", "--zcm", "0.3"], "--zcm 0.3: expected a height inside the hull"),
    (["--midbody", "0.5", "--speed", "0"], "--speed 0.0: expected a forward speed"),
    (["--midbody", "0.5", "--name", "a b"], "--name 'a b': expected letters"),
    (["--midbody", "0.5", "--template", "nope"], "packaged vehicles: caribou_extended"),
    (["--midbody", "0.5", "--csf", "0"], r"--csf 0: expected a skin-friction coefficient"),
    (["--midbody", "0.5", "--csf", "lots"], r"--csf lots: expected .* or 'schoenherr'"),
])
def test_usage_errors(capsys, argv, msg):
    import re

    assert cli.main(["model", "derive", *argv]) == 2
    err = capsys.readouterr().err
    assert re.search(msg, err), err


def test_out_is_a_directory(capsys, tmp_path):
    assert cli.main(["model", "derive", "--midbody", "0.5", "--out", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_outside_the_vehicle_file_ranges_is_a_usage_error(capsys, tmp_path):
    # A 10 m payload gives M_q|q| ≈ −1.8e5 kg·m², beyond what a vehicle file accepts: no file.
    out = tmp_path / "huge.yaml"
    assert cli.main(["model", "derive", "--midbody", "10", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "coefficients.Mqq" in err and "outside what a vehicle file accepts" in err
    assert not out.exists()
