"""``auv sysid LOG --plane P`` with no other option on missions flown in lockstep on a hidden
truth (issue 16's "done when"), in this process (:func:`apps.launch.inproc.launch_inproc`: the
``.alog`` the launcher's processes write, line for line, tests/test_launch_inproc.py).

The truth is T9.3 set A with every plane coefficient moved by ±20–30 %
(``tests/truths.py``, seed 1), written into a copy of the vehicle file and
flown by the linear simulator through ``rudder_steps`` and ``elevator_steps`` with the
missions' own field offset (−6° on the rudder) and noise. The tool is told nothing: it starts
from set A, finds the steps, the recovery, the offset and the input itself. Checked:

- poles and zeros within 5 %, the RMS rate error at least halved, the fit trusted;
- the same logs with every ``SYSID_STEP``, ``HELM_LEG`` and ``*_CONTROL`` line deleted give the
  same fit within 1 % (the command sources find the steps), and so do they with every line's
  source made the same (the deflection signals alone);
- with ``NAV_YAW_RATE`` (and the DVL's ``NAV_V``) deleted, the rate differentiated from
  ``NAV_HEADING`` gives the yaw poles within 10 %.

tests/test_sysid_defaults.py runs the same checks on several synthetic truths without
processes.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from truths import perturbed

from apps import cli
from apps.launch.inproc import launch_inproc
from apps.launch.mission import load_mission
from vehicle.linear.plane import plane_tf
from vehicle.model.files import load_vehicle, with_linear_set

pytestmark = pytest.mark.slow

VEH = load_vehicle("caribou_extended")
TRUTH = perturbed(VEH.linear_sets["A"], np.random.default_rng(1))
MISSION = {"yaw": "rudder_steps", "pitch": "elevator_steps"}


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    root = tmp_path_factory.mktemp("sysid_hidden")
    vehicle = root / "hidden.yaml"
    with_linear_set(VEH.path, "hidden", TRUTH, vehicle)
    out = {}
    for plane, name in MISSION.items():
        mission = load_mission(name, ["apps.sim.model=linear", "apps.sim.set=hidden",
                                      f"apps.sim.vehicle={vehicle}"])
        sim = next(a for a in mission.apps if a.kind == "sim").config
        assert sim.faults == "field_faults" and sim.noise.rate_deg_s > 0
        res = launch_inproc(mission, root / name, progress=lambda line: None)
        assert res.ok, (name, res.ended, res.failures)
        out[plane] = root / name / f"{name}.alog"
    return out


@pytest.fixture(scope="module")
def fits():
    """The no-option fits of the full logs, once (``{plane: JSON}``), filled by the first test
    that needs one."""
    return {}


def _sysid(capsys, path, plane, *extra):
    code = cli.main(["sysid", str(path), "--plane", plane, "--quiet", "--json", *extra])
    cap = capsys.readouterr()
    assert code == 0, cap.err + cap.out[-500:]
    return json.loads(cap.out)


def _roots(d, kind):
    return np.array([complex(re, im) for re, im in d["tf_fitted"][kind]])


def _errors(d, plane):
    tf = plane_tf(TRUTH, VEH.linear_mass, plane)
    out = []
    for kind, true in (("poles", tf.poles()), ("zeros", tf.zeros())):
        got = _roots(d, kind)
        true, got = true[np.abs(true) > 1e-9], got[np.abs(got) > 1e-9]
        out.append(np.array([np.min(np.abs(got - z)) / abs(z) for z in true]))
    return out


def _without(path, out, names=(), suffixes=(), sources=False):
    """A copy of an .alog without the lines of some variables (the field after the time);
    with ``sources``, every line's source is one name (no app can be told from another)."""
    lines = []
    for line in path.read_text().splitlines(keepends=True):
        parts = line.split(None, 3)
        if not line.startswith("%") and len(parts) > 1:
            if parts[1] in names or parts[1].endswith(tuple(suffixes)):
                continue
            if sources and len(parts) == 4:
                line = f"{parts[0]:<15s} {parts[1]:<20s} {'app':<15s} {parts[3]}"
        lines.append(line)
    out.write_text("".join(lines))
    return out


@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_no_options_within_5_percent_and_the_rms_halved(capsys, flights, fits, plane):
    d = fits[plane] = _sysid(capsys, flights[plane], plane)
    poles, zeros = _errors(d, plane)
    print(f"\nhidden truth, {plane}, no options: poles {np.round(100 * poles, 2)} %, zeros "
          f"{np.round(100 * zeros, 2)} %; RMS {d['rms_before']['overall']:.3f} -> "
          f"{d['rms_after']['overall']:.4f} deg/s; offset {d['offset_deg']:.2f}°; windows "
          + ", ".join(f"{w['t0']:.1f}-{w['t_end'] or w['t1']:.1f} s" for w in d["windows"]))
    assert np.all(poles < 0.05) and np.all(zeros < 0.05)
    assert d["rms_after"]["overall"] <= 0.5 * d["rms_before"]["overall"]
    assert d["verdict"]["ok"], d["verdict"]
    assert d["offset_estimated"]
    assert d["offset_deg"] == pytest.approx(-6.0 if plane == "yaw" else 0.0, abs=0.2)
    assert len(d["windows"]) == 4 and all(w["accepted"] for w in d["windows"])
    assert any("zero offset estimated" in p for p in d["defaults"])
    # the logged duct angle drives the model, referred to the command's zero: the
    # simulator's readback holds the field offset
    assert {i["input"] for i in d["inputs"]} == {"actual"}
    assert {round(i["readback_deg"], 1) for i in d["inputs"]} == {-6.0 if plane == "yaw" else 0.0}


@pytest.mark.parametrize("plane", ["yaw", "pitch"])
def test_without_markers_legs_and_loop_flags_the_same_fit(capsys, flights, fits, plane,
                                                          tmp_path):
    full = fits[plane] if plane in fits else _sysid(capsys, flights[plane], plane)
    bare = _without(flights[plane], tmp_path / "bare.alog", ("SYSID_STEP", "HELM_LEG"),
                    ("_CONTROL",))
    assert "SYSID_STEP" not in bare.read_text() and "_CONTROL" not in bare.read_text()
    d = _sysid(capsys, bare, plane)
    assert [w["origin"] for w in d["windows"]] == ["source"] * 4
    # and with no sources either: the deflection signals alone
    alone = _without(flights[plane], tmp_path / "alone.alog", ("SYSID_STEP", "HELM_LEG"),
                     ("_CONTROL",), sources=True)
    d2 = _sysid(capsys, alone, plane)
    assert [w["origin"] for w in d2["windows"]] == ["signal"] * 4
    for got in (d, d2):
        for a, b in zip(got["windows"], full["windows"], strict=True):
            assert a["t0"] == pytest.approx(b["t0"], abs=0.11)
        for kind in ("poles", "zeros"):
            np.testing.assert_allclose(_roots(got, kind), _roots(full, kind), rtol=0.01)


def test_heading_alone_gives_the_yaw_poles_within_10_percent(capsys, flights, tmp_path):
    only = _without(flights["yaw"], tmp_path / "heading.alog", ("NAV_YAW_RATE", "NAV_V"))
    d = _sysid(capsys, only, "yaw")
    poles, zeros = _errors(d, "yaw")
    print(f"\nhidden truth, yaw from NAV_HEADING alone: poles {np.round(100 * poles, 2)} %, "
          f"zeros {np.round(100 * zeros, 2)} %; RMS {d['rms_after']['overall']:.3f} deg/s "
          f"against the derivative's noise {d['rate_noise_dps']:.3f}")
    assert np.all(poles < 0.10)
    assert d["rates_derived"]["yaw"]["heading.alog"]["from"] == "NAV_HEADING"
    assert not d["use_velocity"]
