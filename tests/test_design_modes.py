"""What each closed-loop pole is (vehicle.design.modes) and how ``auv design`` reports it."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT

from vehicle.design import analysis as design
from vehicle.design import modes
from vehicle.linear.tf import TransferFunction
from vehicle.model.files import load_vehicle

VEH = load_vehicle("caribou_extended")


@pytest.fixture(scope="module", params=["A1", "B"])
def loops(request):
    return design.analyse_loops(VEH.linear_sets["A"], VEH.linear_mass,
                                VEH.gain_sets[request.param], VEH.actuator)


def test_thesis_loops_pitch_and_depth_pole_at_origin_is_cancelled(loops):
    # §8 lists a closed-loop pole at 0 for pitch and depth (PITCH_A1/DEPTH_A1 of
    # test_design_analysis): the PD's 1/s with Ki = 0, cancelled by the zero at 0.
    for name in ("pitch", "depth"):
        a = loops[name]
        kinds = modes.pole_kinds(a.loop, a.poles)
        origin = [k for p, k in zip(a.poles, kinds, strict=True) if abs(p) < 1e-9]
        assert origin == [modes.CANCELLED]
        assert kinds.count(modes.CANCELLED) == 1
        assert modes.verdict(a.poles, kinds) == "yes"
        slow = modes.slowest_mode(a.poles, kinds)
        assert slow == pytest.approx(a.slowest_pole, rel=1e-12) and slow > 1e-3
    h = loops["heading"]
    assert set(modes.pole_kinds(h.loop, h.poles)) == {modes.ORDINARY}  # Ki > 0: no pole at 0


def _loop(num_l, den_l, num_r=None):
    L = TransferFunction.make(num_l, den_l)
    R = L if num_r is None else TransferFunction.make(num_r, den_l)
    return design.Loop("test", L, R)


def test_uncancelled_pole_at_origin_is_an_integrator_and_marginal():
    lp = _loop([-1.0], [1.0, 1.0])  # 1 + L = 0: s + 1 − 1 = s
    poles = design.closed_loop_poles(lp)
    kinds = modes.pole_kinds(lp, poles)
    assert kinds == [modes.INTEGRATOR]
    assert modes.verdict(poles, kinds) == "marginal"
    assert modes.slowest_mode(poles, kinds) == pytest.approx(0.0, abs=1e-12)


def test_pole_cancelled_by_the_reference_path_zero():
    # L = 2/(s + 1): closed-loop pole −3; R = 2(s + 3)/(2(s + 1))... a zero of T at −3
    lp = _loop([2.0], [1.0, 1.0], num_r=[1.0, 3.0])
    poles = design.closed_loop_poles(lp)
    np.testing.assert_allclose(poles, [-3.0], atol=1e-12)
    assert modes.pole_kinds(lp, poles) == [modes.REFERENCE_ZERO]
    # a zero 5 % away is no cancellation, but a dipole
    lp = _loop([2.0], [1.0, 1.0], num_r=[1.0, 3.15])
    kinds = modes.pole_kinds(lp, poles)
    assert kinds == [modes.ORDINARY]
    (p, z), = modes.dipoles(lp, poles, kinds)
    assert p == pytest.approx(-3.0) and z == pytest.approx(-3.15)


def test_unstable_is_no_even_when_cancelled():
    lp = _loop([1.0, -1.0], [1.0, -1.0, 0.0])  # (s − 1)/(s (s − 1)): the pole at +1 cancels
    poles = design.closed_loop_poles(lp)
    kinds = modes.pole_kinds(lp, poles)
    assert modes.CANCELLED in kinds and modes.verdict(poles, kinds) == "NO"


def test_design_report_names_the_cancelled_pole():
    r = subprocess.run([sys.executable, "-m", "apps.cli", "design"], capture_output=True,
                       text=True, cwd=ROOT, timeout=60)
    assert r.returncode == 0, r.stderr
    pitch = " ".join(r.stdout.split("pitch:")[1].split("depth:")[0].split())
    assert "0 (cancelled)" in pitch and "not a mode of the flown loop" in pitch
    assert "slowest pole 0.4892 rad/s (cancelled poles aside)" in pitch
    assert "stable: yes, every mode decays" in pitch
    j = subprocess.run([sys.executable, "-m", "apps.cli", "design", "--json"],
                       capture_output=True, text=True, cwd=ROOT, timeout=60)
    doc = json.loads(j.stdout)
    assert doc["pitch"]["pole_kinds"].count("cancelled") == 1
    assert doc["depth"]["stability"] == "yes"
