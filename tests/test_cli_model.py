"""``auv model tf`` / ``auv model linearize``: JSON keys, published numbers, usage errors."""

from __future__ import annotations

import json
import textwrap

import numpy as np
import pytest

from apps import cli
from apps.commands import model as model_cmd


def _json(capsys, argv):
    assert cli.main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_tf_yaw_json_model_a(capsys):
    d = _json(capsys, ["model", "tf", "--vehicle", "caribou_extended", "--set", "A",
                       "--plane", "yaw", "--json"])
    for key in ("num", "den", "poles", "zeros", "steady_state", "stability_factor"):
        assert key in d
    # §6.3: ψ/δr = (−0.6944 s − 0.4325) / (s³ + 1.471 s² + 0.2891 s)
    np.testing.assert_allclose(d["num"], [-0.6944, -0.4325], rtol=0.02)
    np.testing.assert_allclose(d["den"][:3], [1.0, 1.471, 0.2891], rtol=0.02)
    assert d["den"][0] == 1.0
    np.testing.assert_allclose(sorted(p[0] for p in d["poles"]), [-1.2369, -0.2337, 0.0],
                               rtol=0.02, atol=1e-12)
    np.testing.assert_allclose(d["zeros"], [[-0.6229, 0.0]], rtol=0.02, atol=1e-12)
    np.testing.assert_allclose(d["steady_state"], -0.4325 / 0.2891, rtol=0.02)
    assert d["stability_factor"] > 0


def test_tf_pitch_and_depth_json(capsys):
    p = _json(capsys, ["model", "tf", "--set", "A", "--plane", "pitch", "--json"])
    np.testing.assert_allclose(p["den"], [1.0, 1.471, 0.4288, 0.06328], rtol=0.02)
    np.testing.assert_allclose(p["steady_state"], -6.83, rtol=0.02)  # §6.3 DC gain
    assert "stability_factor" not in p
    d = _json(capsys, ["model", "tf", "--set", "A", "--plane", "depth", "--json"])
    np.testing.assert_allclose(d["num"], [-1.0416, -0.6488], rtol=0.02)  # §6.3 −z/δe
    assert d["units"] == "m/rad"
    np.testing.assert_allclose(d["steady_state"], 1.5 * p["steady_state"], rtol=1e-12)


def test_tf_human_output_states_units(capsys):
    assert cli.main(["model", "tf", "--set", "C1_3", "--plane", "yaw"]) == 0
    out = capsys.readouterr().out
    assert "[rad/rad]" in out and "rad/s per rad" in out and "stability factor" in out
    assert "U = 1.3 m/s" in out


@pytest.mark.parametrize("argv, msg", [
    (["model", "tf", "--set", "Z"], "no linear set 'Z' (available: A, B,"),
    (["model", "tf", "--vehicle", "nope"], "packaged vehicles: caribou_extended"),
    (["model", "linearize", "--speed", "-1"], "--speed -1.0: expected a forward speed"),
    (["model", "linearize", "--speed", "1.5", "--thrust", "150"], "expected a percentage"),
])
def test_usage_errors(capsys, argv, msg):
    assert cli.main(argv) == 2
    assert msg in capsys.readouterr().err


def test_linearize_analytic_json(capsys):
    d = _json(capsys, ["model", "linearize", "--speed", "1.5", "--json"])
    for key in ("Yv", "Nv", "Yr", "Nr", "Ydr", "Ndr", "Zw", "Mw", "Zq", "Mq", "Zde", "Mde",
                "thrust"):
        assert key in d
    # T5.3/T5.4 totals at 1.5 m/s; thrust = drag ≈ −X_u|u| U² = 34 N (T5.9)
    np.testing.assert_allclose([d["Yv"], d["Yr"], d["Nv"], d["Nr"]], [-501, 308, -275, -597],
                               rtol=0.03)
    np.testing.assert_allclose(d["thrust"], 34.0, rtol=0.03)
    np.testing.assert_allclose(d["Ydr"], 294 + d["thrust"], rtol=0.03)
    np.testing.assert_allclose(d["Ndr"], -524 - 1.78 * d["thrust"], rtol=0.03)
    # §4.5.2 calibration: 1.5 m/s needs ≈ 60 % thrust
    np.testing.assert_allclose(d["trim_thrust_pct"], 60.0, atol=1.0)
    assert "c_v" in d["note"]


def test_linearize_thrust_pct_changes_only_control_terms(capsys):
    a = _json(capsys, ["model", "linearize", "--speed", "1.5", "--json"])
    b = _json(capsys, ["model", "linearize", "--speed", "1.5", "--thrust", "80", "--json"])
    assert b["thrust"] > a["thrust"] and b["thrust_pct"] == 80.0
    assert b["Yv"] == a["Yv"] and b["Mq"] == a["Mq"]
    np.testing.assert_allclose(b["Ydr"] - a["Ydr"], b["thrust"] - a["thrust"], rtol=1e-9)


def test_extra_subcommand_registered_when_present(tmp_path, monkeypatch, capsys):
    (tmp_path / "fake_model_extra.py").write_text(textwrap.dedent('''
        def add_arguments(p):
            p.add_argument("--word", default="hi")

        def run(args):
            print("extra", args.word)
            return 0
    '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(model_cmd, "EXTRA_SUBCOMMANDS",
                        [("extra", "fake_model_extra", "test"),
                         ("missing", "no_such_module_xyz", "absent")])
    assert cli.main(["model", "extra", "--word", "yo"]) == 0
    assert capsys.readouterr().out.strip() == "extra yo"
    with pytest.raises(SystemExit) as exc:  # argparse: not a known subcommand
        cli.main(["model", "missing"])
    assert exc.value.code == 2
    assert "invalid choice: 'missing'" in capsys.readouterr().err


def test_fmt_poly_and_roots():
    from vehicle.linear.tf import format_poly, format_roots

    assert format_poly([1.0, 1.471, 0.2891, 0.0]) == "s³ + 1.471 s² + 0.2891 s"
    assert format_poly([-0.6944, -0.4325]) == "-0.6944 s - 0.4325"
    assert format_roots([-1 + 2j, -1 - 2j, -3 + 0j]) == "-1 ± 2i, -3"
    assert format_roots([]) == "none"
    assert format_roots([-0.5 - 0.25j, -0.5 + 0.25j, -2.0 + 0j],
                        [(0.01, 0.02), (0.01, 0.02), (None, None)]
                        ) == "-0.5 ± 0.25i (±0.01, ±0.02i), -2"


def test_linearize_numeric_agrees_with_buildup_minus_crossflow(capsys):
    a = _json(capsys, ["model", "linearize", "--speed", "1.5", "--json"])
    n = _json(capsys, ["model", "linearize", "--speed", "1.5", "--numeric", "--json"])
    assert n["method"] == "numeric" and "crossflow" in n["note"]
    for k in ("Yv", "Nv", "Yr", "Nr", "Ydr", "Ndr", "Zw", "Mw", "Zq", "Mq", "Zde", "Mde"):
        expected = sum(v for p, v in a["parts"][k].items() if p != "crossflow")
        np.testing.assert_allclose(n[k], expected, rtol=0.10, err_msg=k)
    assert n["thrust"] == a["thrust"]
