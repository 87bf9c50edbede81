"""Numerical linearisation of the nonlinear model against the analytic build-up (§5)."""

from __future__ import annotations

import numpy as np
import pytest

from vehicle.linear import buildup as lb
from vehicle.linear import numeric as ln
from vehicle.model.dynamics import build_model
from vehicle.model.files import load_vehicle

VEH = load_vehicle("caribou_extended")
MODEL = build_model(VEH)


@pytest.mark.parametrize("U", [1.0, 2.0])
def test_numeric_matches_buildup_without_crossflow(U):
    T, pct = lb.trim_thrust(VEH, U)
    ana = lb.analytic_buildup(lb.inputs_from_vehicle(VEH), U, T).totals(crossflow=False)
    num = ln.numeric_coefficients(VEH, U, model=MODEL)
    for k in lb.KEYS:
        # Task bound 10 %; measured ≤ 0.2 % (table Y_ur = −26 vs C_A's X_u̇ = −26.2, etc.)
        np.testing.assert_allclose(num[k], ana[k], rtol=0.01, err_msg=k)


def test_crossflow_has_no_slope_at_zero():
    """The tables' crossflow parts are what separates them from the model's slopes."""
    U = 1.5
    T, _ = lb.trim_thrust(VEH, U)
    b = lb.analytic_buildup(lb.inputs_from_vehicle(VEH), U, T)
    num = ln.numeric_coefficients(VEH, U, model=MODEL)
    # With the crossflow parts the numeric Y_v is off by Y_v|v| c_v = −113 kg/s (T5.3).
    np.testing.assert_allclose(b.total("Yv") - num["Yv"], -944 * 0.12, rtol=0.01)
    np.testing.assert_allclose(b.total("Nr") - num["Nr"], -1027 * 0.06, rtol=0.01)


def test_thrust_changes_only_control_derivatives():
    lo = ln.numeric_coefficients(VEH, 1.5, thrust_pct=40.0, model=MODEL)
    hi = ln.numeric_coefficients(VEH, 1.5, thrust_pct=80.0, model=MODEL)
    dT = lb.propeller_thrust(VEH, 80.0, 1.5) - lb.propeller_thrust(VEH, 40.0, 1.5)
    np.testing.assert_allclose(hi["Ydr"] - lo["Ydr"], dT, rtol=1e-4)
    np.testing.assert_allclose(hi["Ndr"] - lo["Ndr"], VEH.propeller.x * dT, rtol=1e-4)
    np.testing.assert_allclose(hi["Zde"] - lo["Zde"], -dT, rtol=1e-4)
    for k in ("Yv", "Nv", "Yr", "Nr", "Zw", "Mw", "Zq", "Mq"):
        np.testing.assert_allclose(hi[k], lo[k], rtol=1e-6, atol=1e-6, err_msg=k)


def test_generalised_force_restoring_and_trim():
    """∂M/∂θ = W z_CM (eq. 4.4, z_CV = 0), the −W z_CM term of eq. 5.104."""
    s = ln.trim_state(1.5)
    h = 1e-4
    sp, sm = s.copy(), s.copy()
    sp[4], sm[4] = h, -h
    _, pct = lb.trim_thrust(VEH, 1.5)
    dM = (ln.generalised_force(MODEL, sp, pct / 100, 0, 0)[4]
          - ln.generalised_force(MODEL, sm, pct / 100, 0, 0)[4]) / (2 * h)
    np.testing.assert_allclose(dM, VEH.weight * VEH.mass.z_cm, rtol=1e-5)
    # At trim thrust the surge force vanishes (thrust = drag).
    F = ln.generalised_force(MODEL, s, pct / 100, 0.0, 0.0)
    assert abs(F[0]) < 1e-9 * VEH.mass.m


def test_rejects_non_positive_speed():
    with pytest.raises(ValueError, match="speed U must be positive"):
        ln.numeric_coefficients(VEH, 0.0, model=MODEL)
