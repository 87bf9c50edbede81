"""Speed sets and the robustness report (vehicle.design.robust): B over 1.0–2.0 m/s."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from vehicle.design import analysis as design
from vehicle.design.robust import buildup_set, resolve_sets, robustness, unstable
from vehicle.model.files import load_vehicle
from vehicle.model.params import PIDGains
from vehicle.sysid.speeds import carry

VEH = load_vehicle("caribou_extended")


def test_resolve_sets_tokens():
    sets = resolve_sets(VEH, "A", ["C2_0", " 1.0", "buildup:2", ""])
    assert list(sets) == ["A", "C2_0", "A@1", "buildup@2"]
    assert sets["C2_0"] is VEH.linear_sets["C2_0"]
    np.testing.assert_allclose(sets["A@1"].yaw.Ndr, carry(VEH.linear_sets["A"], VEH, 1.0).yaw.Ndr,
                               rtol=1e-12)
    b = sets["buildup@2"]
    assert b.U == 2.0 and b.thrust_pct == pytest.approx(buildup_set(VEH, 2.0).thrust_pct)
    # the vehicle's own model: duct control force ∝ U² plus thrust, stronger than T9.3's ∝ U
    assert abs(b.yaw.Ndr) > abs(VEH.linear_sets["C2_0"].yaw.Ndr)


@pytest.mark.parametrize("tokens, msg", [
    (["Q"], "no such linear set"),
    (["9.0"], "outside 0.1"),
    (["buildup:x"], "expected a set name"),
])
def test_resolve_sets_errors(tokens, msg):
    with pytest.raises(ValueError, match=msg):
        resolve_sets(VEH, "A", tokens)
    with pytest.raises(ValueError, match="no linear set 'Z'"):
        resolve_sets(VEH, "Z", [])


@pytest.fixture(scope="module")
def rows_b():
    sets = resolve_sets(VEH, "A", ["C1_0", "C1_5", "C2_0", "buildup:2.0"])
    return robustness(VEH, {"B": VEH.gain_sets["B"]}, sets)


def test_b_is_stable_at_c2_0_in_the_linear_models(rows_b):
    # §9/§11: B went unstable at 80 % thrust (2.0 m/s) in the field. The linear models do not
    # show it: every loop of B is stable at C2_0 (T9.3's extrapolation, control forces ∝ U)
    # and on the vehicle's own 2.0 m/s model (∝ U²); only margins shrink.
    assert len(rows_b) == 5 * 3 and not unstable(rows_b)
    by = {(r.set_name, r.loop): r for r in rows_b}
    c2 = by[("C2_0", "heading")]
    exact = design.analyse_loops(VEH.linear_sets["C2_0"], VEH.linear_mass, VEH.gain_sets["B"],
                                 VEH.actuator, "measurement")["heading"]
    np.testing.assert_allclose(c2.analysis.gain_margin, exact.gain_margin, rtol=1e-9)
    assert 2.0 < c2.analysis.gain_margin < by[("A", "heading")].analysis.gain_margin
    bu = by[("buildup@2", "heading")]
    assert bu.analysis.gain_margin < c2.analysis.gain_margin and bu.analysis.gain_margin < 2.0
    assert "gain_margin" in bu.broken
    # B's integral (limit 0.1 rad) cannot hold the 8° bias: 4.1° steady error (T10.1)
    np.testing.assert_allclose(c2.steady_error, (8.0 - np.degrees(0.1)) / 0.55, rtol=1e-9)
    assert c2.trim_time == float("inf")
    json.dumps([r.as_dict() for r in rows_b], allow_nan=False)


def test_unstable_gains_are_flagged():
    g = VEH.gain_sets["A1"]
    bad = dataclasses.replace(g, heading=PIDGains(12.0, 0.1, 0.01, 0.1))
    rows = robustness(VEH, {"bad": bad}, resolve_sets(VEH, "A", ["C2_0"]))
    flagged = unstable(rows)
    assert {(r.set_name, r.loop) for r in flagged} == {("A", "heading"), ("C2_0", "heading")}
    assert all(r.broken == ("stable",) and r.step is None for r in flagged)
    d = flagged[0].as_dict()
    assert d["stable"] is False and d["trim_time"] is None
