"""Analytic build-up of the linear coefficients against T5.3/T5.4 (caribou.md §5), part by part."""

from __future__ import annotations

import numpy as np
import pytest

from vehicle.linear import buildup as lb
from vehicle.linear import plane as linear
from vehicle.model.files import load_vehicle

# T4.4/T4.5 extended-configuration coefficients; duct and propeller data of caribou.md §4.
COEFFS = dict(Yvv=-944, Yrr=-34, Yuv=-128, Yur=-26, Nvv=-33, Nrr=-1027, Nuv=-413, Nur=57,
              Zww=-944, Zqq=34, Zuw=-128, Zuq=26, Mww=33, Mqq=-1027, Muw=413, Muq=57)
INPUTS = lb.BuildupInputs(coeffs=COEFFS, rho=1025.0, duct_area=0.0498, duct_cla=5.1,
                          duct_x=-1.79, prop_x=-1.78)

# T5.3/T5.4 at U = 1.5 m/s (caribou.md §5 table): parts of each coefficient.
T5 = {
    "Yv": {"crossflow": -113, "body_lift": -192, "tailcone": -196},
    "Yr": {"crossflow": -2, "added_mass": -39, "tailcone": 349},
    "Ydr": {"tailcone": 294},
    "Nv": {"crossflow": -4, "body_lift": -620, "tailcone": 349},
    "Nr": {"crossflow": -62, "added_mass": 86, "tailcone": -621},
    "Ndr": {"tailcone": -524},
}
T5_TOTALS = {"Yv": -501, "Yr": 308, "Nv": -275, "Nr": -597}
# "Z_w, Z_q, Z_δe: mirror of yaw"; "M_w, M_q, M_δe = 275, −597, −524 − 1.78 T_p"
MIRROR = {"Zw": ("Yv", 1), "Zq": ("Yr", -1), "Zde": ("Ydr", -1),
          "Mw": ("Nv", -1), "Mq": ("Nr", 1), "Mde": ("Ndr", 1)}


def _parts_close(b: lb.Buildup, key: str, expected: dict, sign: float = 1.0):
    got = b.parts[key]
    for part, val in expected.items():
        # crossflow −2 and −4 are printed to one significant figure: allow half a unit.
        atol = 0.5 if abs(val) < 10 else 0.0
        np.testing.assert_allclose(got[part], sign * val, rtol=0.03, atol=atol,
                                   err_msg=f"{key}.{part}")


def test_yaw_parts_match_T5_3_T5_4():
    b = lb.analytic_buildup(INPUTS, 1.5, thrust=0.0)
    for key, parts in T5.items():
        _parts_close(b, key, parts)
    for key, total in T5_TOTALS.items():
        np.testing.assert_allclose(b.total(key), total, rtol=0.03, err_msg=key)


def test_pitch_parts_mirror_yaw():
    b = lb.analytic_buildup(INPUTS, 1.5, thrust=0.0)
    for key, (ykey, sign) in MIRROR.items():
        _parts_close(b, key, T5[ykey], sign)
        if ykey in T5_TOTALS:
            np.testing.assert_allclose(b.total(key), sign * T5_TOTALS[ykey], rtol=0.03)


def test_thrust_parts():
    T = 34.0
    b = lb.analytic_buildup(INPUTS, 1.5, thrust=T)
    b0 = lb.analytic_buildup(INPUTS, 1.5, thrust=0.0)
    # T5.3: Y_δr = 294 + T_p, N_δr = −524 − 1.78 T_p; pitch: Z_δe = −294 − T_p, M_δe likewise.
    np.testing.assert_allclose(b.total("Ydr") - b0.total("Ydr"), T, rtol=1e-12)
    np.testing.assert_allclose(b.total("Ndr") - b0.total("Ndr"), -1.78 * T, rtol=1e-12)
    np.testing.assert_allclose(b.total("Zde") - b0.total("Zde"), -T, rtol=1e-12)
    np.testing.assert_allclose(b.total("Mde") - b0.total("Mde"), -1.78 * T, rtol=1e-12)
    for key in ("Yv", "Nv", "Yr", "Nr", "Zw", "Mw", "Zq", "Mq"):
        assert b.total(key) == b0.total(key)


def test_speed_scaling_and_crossflow_switch():
    """Hydrodynamic parts scale with U, control parts with U², crossflow is speed independent."""
    b1 = lb.analytic_buildup(INPUTS, 1.0, thrust=0.0)
    b2 = lb.analytic_buildup(INPUTS, 2.0, thrust=0.0)
    for key in ("Yv", "Nv", "Yr", "Nr", "Zw", "Mw", "Zq", "Mq"):
        np.testing.assert_allclose(b2.parts[key]["crossflow"], b1.parts[key]["crossflow"])
        np.testing.assert_allclose(b2.total(key, crossflow=False),
                                   2.0 * b1.total(key, crossflow=False), rtol=1e-12)
    for key in ("Ydr", "Ndr", "Zde", "Mde"):
        np.testing.assert_allclose(b2.total(key), 4.0 * b1.total(key), rtol=1e-12)
    np.testing.assert_allclose(b1.total("Yv") - b1.total("Yv", crossflow=False), -944 * 0.12)


def test_rejects_non_positive_speed():
    with pytest.raises(ValueError, match="speed U must be positive"):
        lb.analytic_buildup(INPUTS, 0.0, thrust=0.0)


def test_inputs_from_vehicle_file_match_reference():
    veh = load_vehicle("caribou_extended")
    inp = lb.inputs_from_vehicle(veh)
    for k, v in COEFFS.items():
        assert inp.coeffs[k] == pytest.approx(v), k
    assert (inp.duct_x, inp.prop_x) == pytest.approx((-1.79, -1.78))
    np.testing.assert_allclose(lb.duct_lift_gain(inp), 130.2, rtol=0.01)  # §4: L ≈ 131 U² α
    # Trim thrust at 1.5 m/s: hull drag X_u|u| U² = −34 N (T5.9) plus a small duct drag.
    T = lb.quadratic_drag_thrust(veh, 1.5)
    assert 33.75 < T < 35.0


def test_linear_set_from_buildup_is_a_stable_plane_model():
    veh = load_vehicle("caribou_extended")
    T, pct = lb.trim_thrust(veh, 1.5)
    b = lb.analytic_buildup(lb.inputs_from_vehicle(veh), 1.5, T)
    lin = lb.linear_set_from_buildup(b, veh, pct)
    assert lin.yaw.Yv == pytest.approx(b.total("Yv")) and lin.pitch.zcm == -0.021
    # The T5.3 build-up is straight-line stable (C > 0) and pitch stable, like model A.
    assert linear.stability_factor(lin.yaw, lin.U, veh.linear_mass) > 0
    assert np.all(linear.plane_tf(lin, veh.linear_mass, "pitch").poles().real < 0)
