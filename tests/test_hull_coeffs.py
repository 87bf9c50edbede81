"""Coefficients from geometry (vehicle.hull.coeffs) against T4.2–T4.5 and physical invariants.

Every coefficient the tables print is reproduced within 10 %, sign included (the default sign
choice follows the tables where the formulas disagree, vehicle.hull.added_mass); see also the
module docstrings of vehicle.hull.coeffs, vehicle.hull.body and vehicle.hull.roll.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vehicle.hull.added_mass import (
    FIRST_MOMENT_KEYS,
    SIGN_CHOICE_KEYS,
    lamb_coefficients,
    with_cross_term_choice,
)
from vehicle.hull.coeffs import (
    ADDITIONS,
    COEFF_ORDER,
    CSF_THESIS,
    TAIL_CUT,
    derive_coefficients,
    schoenherr_cf,
    thesis_basis,
)
from vehicle.hull.geometry import EXTENDED_MIDBODY, SHORT_MIDBODY, Hull
from vehicle.hull.tailcone import Tailcone

RHO, NU = 1025.0, 1.190e-6

# T4.2/T4.3 (short) and T4.4/T4.5 (extended), as caribou.md §3 lists them.
THESIS = {
    "short": {
        "Xuu": -13.8, "Xudot": -26.2, "Xwq": 395, "Xqq": 32, "Xvr": -395, "Xrr": 32,
        "Yvv": -624, "Yrr": -8, "Yvdot": -395, "Yrdot": 32.4, "Yur": -26, "Ywp": -395,
        "Ypq": -32, "Yuv": -90, "Zww": -624, "Zqq": 8, "Zwdot": -395, "Zqdot": -32.4,
        "Zuq": 26, "Zvp": 395, "Zrp": -32, "Zuw": -90, "Kpp": 0, "Kpdot": 0, "Mww": 16,
        "Mqq": -229, "Mwdot": -32.4, "Mqdot": -127, "Muq": 32, "Mvp": 32, "Mrp": -127,
        "Muw": 213, "Nvv": -16, "Nrr": -229, "Nvdot": 32.4, "Nrdot": -127, "Nur": 32,
        "Nwp": 32, "Npq": 127, "Nuv": -213,
    },
    "extended": {
        "Xuu": -15.0, "Xudot": -26.2, "Xwq": 632, "Xqq": 57, "Xvr": -632, "Xrr": 57,
        "Yvv": -944, "Yrr": -34, "Yvdot": -632, "Yrdot": 57.1, "Yur": -26, "Ywp": -632,
        "Ypq": -57, "Yuv": -128, "Zww": -944, "Zqq": 34, "Zwdot": -632, "Zqdot": -57.1,
        "Zuq": 26, "Zvp": 632, "Zrp": -57, "Zuw": -128, "Kpp": 0, "Kpdot": 0, "Mww": 33,
        "Mqq": -1027, "Mwdot": -57.1, "Mqdot": -458, "Muq": 57, "Mvp": 57, "Mrp": -458,
        "Muw": 413, "Nvv": -33, "Nrr": -1027, "Nvdot": 57.1, "Nrdot": -458, "Nur": 57,
        "Nwp": 57, "Npq": 458, "Nuv": -413,
    },
}
MIDBODY = {"short": SHORT_MIDBODY, "extended": EXTENDED_MIDBODY}

# Every coefficient the tables print (the roll terms are 0 in the tables and here, see
# test_roll_terms_of_the_tables_are_zero; K_up is not in the tables).
PRINTED = tuple(k for k in COEFF_ORDER if THESIS["short"].get(k, 0) != 0)


@pytest.fixture(scope="module")
def derived():
    tc = Tailcone()
    return {cfg: derive_coefficients(Hull(mid), tc, RHO, NU) for cfg, mid in MIDBODY.items()}


@pytest.fixture(scope="module")
def physical():
    tc = Tailcone()
    return {cfg: derive_coefficients(Hull(mid), tc, RHO, NU, cross_terms="physical")
            for cfg, mid in MIDBODY.items()}


@pytest.fixture(scope="module")
def bare():
    return {cfg: derive_coefficients(Hull(mid), None, RHO, NU) for cfg, mid in MIDBODY.items()}


def _ratio(derived, cfg, key):
    return derived[cfg].coefficients[key] / THESIS[cfg][key]


def test_basis_of_every_coefficient():
    # 38 printed coefficients, 26 from their formula, 12 with the tables' sign; K_up added.
    assert len(PRINTED) == 38 and set(SIGN_CHOICE_KEYS) < set(PRINTED)
    assert set(ADDITIONS) == {"Kup"} and len(COEFF_ORDER) == 41
    bases = {k: thesis_basis(k) for k in COEFF_ORDER}
    assert {k for k, b in bases.items() if b == "table sign"} == set(SIGN_CHOICE_KEYS)
    assert {k for k, b in bases.items() if b == "addition"} == {"Kup"}
    assert sum(b == "from formula" for b in bases.values()) == 28  # 26 printed + K_pp, K_pdot
    assert {thesis_basis(k, "physical") for k in SIGN_CHOICE_KEYS} == {"formula sign"}
    with pytest.raises(KeyError, match="unknown coefficient"):
        thesis_basis("Xvv")
    with pytest.raises(ValueError, match="cross terms must be one of tables, physical"):
        derive_coefficients(Hull(), Tailcone(), RHO, NU, cross_terms="table")


@pytest.mark.parametrize("cfg", ["short", "extended"])
@pytest.mark.parametrize("key", PRINTED)
def test_reproduces_tables_within_10pct(derived, cfg, key):
    # T4.2/T4.3 short, T4.4/T4.5 extended, by default with every sign the tables print
    np.testing.assert_allclose(_ratio(derived, cfg, key), 1.0, atol=0.10)


def test_the_two_sign_choices_differ_only_in_sign(derived, physical):
    for cfg in MIDBODY:
        t, p = derived[cfg].coefficients, physical[cfg].coefficients
        differ = {k for k in COEFF_ORDER if t[k] != p[k]}
        assert differ == set(SIGN_CHOICE_KEYS)
        for k in differ:
            assert t[k] == -p[k], k
        assert with_cross_term_choice(p, "tables") == t
        assert with_cross_term_choice(t, "physical", given="tables") == p
        assert derived[cfg].info["cross_terms"] == "tables"


def test_body_moment_is_the_thesis_arithmetic(derived):
    # caribou.md §3 (§4.4.2): ½·1025·1.34·2.511·0.123 = 212 short, C_M interpolated in d/l
    # (Hoerner 0.0022/deg at 0.25, 0.0020/deg at 0.10); T4.3 213, T4.5 413.
    short, ext = (derived[c].terms["Muw"] for c in ("short", "extended"))
    np.testing.assert_allclose(short.parts["d_over_l"], 0.533 / 2.511, rtol=1e-9)
    np.testing.assert_allclose(short.parts["C_M_per_rad"], 0.123, atol=0.0005)
    np.testing.assert_allclose(short.value, 0.5 * 1025 * 1.34 * 2.511 * 0.123, rtol=0.003)
    np.testing.assert_allclose([short.value, ext.value], [213, 413], rtol=0.01)
    assert short.parts["outside_chart"] == ext.parts["outside_chart"] == 0.0
    # What earlier versions derived: slender-body theory with DATCOM's cut-off, +14 % short.
    np.testing.assert_allclose(short.parts["slender_body"] / 213, 1.14, atol=0.01)
    np.testing.assert_allclose(ext.parts["slender_body"] / 413, 0.956, atol=0.01)
    # The ring fin's length in A_p, l and d/l instead of the streamlined length: +5 % / +3 %.
    from vehicle.hull.body import hoerner_cm

    for cfg, overall in (("short", 2.58), ("extended", 3.63)):
        cm, _ = hoerner_cm(0.533 / overall)
        with_fin = 0.5 * RHO * overall * 0.533 * overall * cm
        assert 1.025 < with_fin / THESIS[cfg]["Muw"] < 1.06
    cm, outside = hoerner_cm(0.05)  # a long payload: beyond the chart, extrapolated
    assert outside and cm < hoerner_cm(0.10)[0]


def test_roll_terms_of_the_tables_are_zero(derived):
    for cfg in MIDBODY:
        c = derived[cfg].coefficients
        assert c["Kpp"] == 0.0 and c["Kpdot"] == 0.0  # T4.2–T4.5: 0
        assert derived[cfg].terms["Kpp"].source == "zero"
        assert derived[cfg].terms["Kpp"].parts["still_water_estimate"] < 0.0


def test_roll_damping_from_skin_friction(derived):
    # K_up = −π ρ C_f ∫R³ dx − ½ ρ A_eff C_d0 a², duct lift 0 (vehicle/hull/roll.py).
    tc = Tailcone()
    for cfg, mid in MIDBODY.items():
        hull, t = Hull(mid), derived[cfg].terms["Kup"]
        xs = np.linspace(hull.x_tail, hull.x_nose, 200001)  # an independent quadrature
        r3 = np.trapezoid(hull.radius(xs) ** 3, xs)
        np.testing.assert_allclose(t.parts["hull"], -math.pi * RHO * CSF_THESIS * r3, rtol=1e-4)
        a = 0.5 * tc.duct_diameter
        np.testing.assert_allclose(t.parts["duct_friction"],
                                   -0.5 * RHO * 0.0498 * 0.010 * a * a, rtol=1e-12)
        assert t.parts["duct_lift"] == 0.0
        np.testing.assert_allclose(t.value, t.parts["hull"] + t.parts["duct_friction"],
                                   rtol=1e-12)
    # −0.40 short, −0.66 kg·m extended: about 1 N·m·s at 1.5 m/s on the field vehicle.
    np.testing.assert_allclose([derived[c].coefficients["Kup"] for c in MIDBODY],
                               [-0.403, -0.659], rtol=0.01)
    # With Schoenherr's friction in place of the thesis's datum it follows C_f.
    sch = derive_coefficients(Hull(EXTENDED_MIDBODY), tc, RHO, NU, csf=None)
    ratio = sch.terms["Kup"].parts["hull"] / derived["extended"].terms["Kup"].parts["hull"]
    np.testing.assert_allclose(ratio, sch.terms["Xuu"].parts["c_sf"] / CSF_THESIS, rtol=1e-9)


def test_every_coefficient_has_a_source_and_formula(derived):
    for cfg in MIDBODY:
        terms = derived[cfg].terms
        assert tuple(terms) == COEFF_ORDER
        for key, t in terms.items():
            assert t.source in ("formula", "relation", "zero"), key
            assert t.formula and math.isfinite(t.value), key


# ----------------------------------------------------------------------------- axial drag
def test_axial_drag_form_is_the_one_the_tables_imply(derived):
    # X_u|u| = −½ρ A_f c_d, c_d = c_sf (π l d / A_f) F: the tables' −13.8 and −15.0 kg/m share
    # one c_sf (T4.2, T4.4). Calibrate c_sf on the short hull, predict the extended one.
    def cd_over_csf(cfg):
        p = derived[cfg].terms["Xuu"].parts
        return p["c_d"] / p["c_sf"]

    h_af = 0.5 * RHO * Hull().frontal_area
    csf = -THESIS["short"]["Xuu"] / (h_af * cd_over_csf("short"))
    np.testing.assert_allclose(-h_af * csf * cd_over_csf("extended"), THESIS["extended"]["Xuu"],
                               rtol=0.01)
    # The implied c_sf is Schoenherr's at Re ≈ 1.6e6 (the docstring's claim).
    np.testing.assert_allclose(csf, 0.0040, rtol=0.02)
    np.testing.assert_allclose(schoenherr_cf(1.6e6), csf, rtol=0.02)
    # The true wetted area in place of π l d would change the ratio to ≈ 1.16, not 1.087.
    short, ext = Hull(SHORT_MIDBODY), Hull(EXTENDED_MIDBODY)
    f = {h: 1 + 60 * (h.diameter / h.length) ** 3 + 0.0025 * h.length / h.diameter
         for h in (short, ext)}
    wet_ratio = ext.wetted_area * f[ext] / (short.wetted_area * f[short])
    assert wet_ratio > 1.15 > 1.10 > THESIS["extended"]["Xuu"] / THESIS["short"]["Xuu"]


def test_axial_drag_default_is_the_thesis_csf(derived):
    for cfg in MIDBODY:
        p = derived[cfg].terms["Xuu"].parts
        assert p["c_sf"] == CSF_THESIS == 0.0040
        np.testing.assert_allclose(_ratio(derived, cfg, "Xuu"), 1.0, atol=0.015)  # T4.2, T4.4


def test_axial_drag_with_schoenherr_at_the_field_speed():
    # Schoenherr at U = 1.5 m/s (Re 3.2e6 / 4.5e6) gives less friction than the tables' c_sf:
    # −12.2 and −12.5 kg/m, 12 % and 17 % below T4.2/T4.4: the thesis's c_sf is a datum.
    for cfg, mid in MIDBODY.items():
        d = derive_coefficients(Hull(mid), Tailcone(), RHO, NU, csf=None)
        p = d.terms["Xuu"].parts
        np.testing.assert_allclose(p["Re"], 1.5 * Hull(mid).length / NU, rtol=1e-12)
        assert p["c_sf"] == p["c_sf_schoenherr"] < 0.0037
        assert 0.80 < d.coefficients["Xuu"] / THESIS[cfg]["Xuu"] < 0.90
    with pytest.raises(ValueError, match="skin-friction"):
        derive_coefficients(Hull(), Tailcone(), RHO, NU, csf=0.2)


def test_axial_added_mass_ignores_the_midbody(derived):
    # X_u̇ = −26.2 kg for both hulls (T4.2, T4.4): the spheroid of the 2.134 m base hull.
    for cfg in MIDBODY:
        t = derived[cfg].terms["Xudot"]
        np.testing.assert_allclose(t.parts["k1"], lamb_coefficients(2.134 / 0.533)[0], rtol=1e-12)
        np.testing.assert_allclose(t.value, -26.2, rtol=0.03)
    # A spheroid of the whole streamlined length would shrink with the payload (−21 kg extended).
    assert derived["extended"].terms["Xudot"].parts["full_length_spheroid"] > -22.0


# ----------------------------------------------------------------------------- added mass
def test_strip_integrals_run_from_x_t_to_the_nose(derived):
    # Y_vdot = −ρ ∫_{x_t}^{x_n} π R² dx; with x_t at the tip it is −ρ V exactly (strip theory).
    for cfg, mid in MIDBODY.items():
        hull = Hull(mid)
        x_t = hull.x_tail + TAIL_CUT
        assert derived[cfg].info["x_t_m"] == x_t
        tail = RHO * hull.integrate(lambda x, h=hull: math.pi * float(h.radius_squared(x)),
                                    hi=x_t)
        np.testing.assert_allclose(derived[cfg].coefficients["Yvdot"],
                                   -(RHO * hull.volume - tail), rtol=1e-9)
        assert 0.0 < tail < 2.5  # the thin tail aft of x_t holds < 2.5 kg of added mass
        tip = derive_coefficients(hull, Tailcone(), RHO, NU, tail_cut=0.0)
        np.testing.assert_allclose(tip.coefficients["Yvdot"], -RHO * hull.volume, rtol=1e-9)
    with pytest.raises(ValueError, match="tail cut"):
        derive_coefficients(Hull(), Tailcone(), RHO, NU, tail_cut=1.5)


def test_ring_fin_added_mass_is_not_in_the_tables(derived):
    # The tables' added masses carry no ring-fin part: with the ring fin's 7.6 kg at x_R added,
    # Y_rdot drops by ≈ 30 % and the short hull's M_qdot rises by 10 % (T4.2–T4.5 misses).
    tc = Tailcone()
    for cfg, mid in MIDBODY.items():
        t = derived[cfg].terms
        assert derived[cfg].info["duct_added_mass"] is False
        np.testing.assert_allclose(t["Zwdot"].value, t["Zwdot"].parts["hull"], rtol=1e-12)
        np.testing.assert_allclose(-t["Zwdot"].parts["ring_fin_not_added"], tc.added_mass(RHO),
                                   rtol=1e-12)
        with_duct = derive_coefficients(Hull(mid), tc, RHO, NU, duct_added_mass=True)
        assert 0.65 < with_duct.coefficients["Yrdot"] / THESIS[cfg]["Yrdot"] < 0.8
        np.testing.assert_allclose(with_duct.coefficients["Zwdot"] - t["Zwdot"].value,
                                   -tc.added_mass(RHO), rtol=1e-9)
    with_duct = derive_coefficients(Hull(SHORT_MIDBODY), tc, RHO, NU, duct_added_mass=True)
    assert with_duct.coefficients["Mqdot"] / THESIS["short"]["Mqdot"] > 1.08


def test_first_moment_sign_follows_the_centre_of_volume(derived, physical):
    # x_CV > 0 (forward, T2.2): accelerating in yaw, the forward-heavy added mass pushes back,
    # Y_rdot = −∫ x m_a dx < 0 (the formula, cross_terms="physical"). The tables print +32.4 /
    # +57.1, the sign of a centroid aft of the origin, and so does the default.
    for cfg in MIDBODY:
        c = physical[cfg].coefficients
        assert Hull(MIDBODY[cfg]).x_cv > 0
        assert c["Yrdot"] < 0
        assert c["Yrdot"] == c["Nvdot"] == -c["Zqdot"] == -c["Mwdot"]
        t = derived[cfg].coefficients
        assert {np.sign(t[k]) for k in FIRST_MOMENT_KEYS[:2]} == {np.sign(THESIS[cfg]["Yrdot"])}


@pytest.mark.parametrize("cfg", ["short", "extended"])
def test_default_reproduces_every_table_sign(derived, cfg):
    table = derived[cfg].coefficients
    for key, val in THESIS[cfg].items():
        if val != 0:
            assert np.sign(table[key]) == np.sign(val), key


def _added_mass_coriolis(c, nu):
    """Forces of the cross terms plus the Munk moments −(Z_ẇ − X_u̇)uw, −(X_u̇ − Y_v̇)uv."""
    u, v, w, p, q, r = nu
    munk_m = -(c["Zwdot"] - c["Xudot"])
    munk_n = -(c["Xudot"] - c["Yvdot"])
    return np.array([
        c["Xwq"] * w * q + c["Xqq"] * q * q + c["Xvr"] * v * r + c["Xrr"] * r * r,
        c["Yur"] * u * r + c["Ywp"] * w * p + c["Ypq"] * p * q,
        c["Zuq"] * u * q + c["Zvp"] * v * p + c["Zrp"] * r * p,
        0.0,
        munk_m * u * w + c["Muq"] * u * q + c["Mvp"] * v * p + c["Mrp"] * r * p,
        munk_n * u * v + c["Nur"] * u * r + c["Nwp"] * w * p + c["Npq"] * p * q,
    ])


def test_cross_terms_do_no_work(derived, physical):
    # C_A(ν) is skew-symmetric: the added-mass Coriolis forces never change the kinetic energy.
    # The physical choice's cross terms are C_A's; the tables' are not (the model does not
    # read them, vehicle/model/dynamics.py builds C_A from the added-mass matrix).
    rng = np.random.default_rng(11)
    for cfg in MIDBODY:
        c = physical[cfg].coefficients
        table = derived[cfg].coefficients
        worst_table = 0.0
        for nu in rng.normal(0.0, 1.0, (50, 6)):
            power = float(nu @ _added_mass_coriolis(c, nu))
            np.testing.assert_allclose(power, 0.0, atol=1e-9)
            worst_table = max(worst_table, abs(float(nu @ _added_mass_coriolis(table, nu))))
        assert worst_table > 10.0  # the tables' signs would pump energy in or out


# ----------------------------------------------------------------------------- crossflow drag
def test_crossflow_symmetry_and_duct_parts(derived, bare):
    tc = Tailcone()
    for cfg in MIDBODY:
        c, b = derived[cfg].coefficients, bare[cfg].coefficients
        assert c["Yvv"] == c["Zww"] and c["Nvv"] == -c["Mww"]
        assert c["Yrr"] == -c["Zqq"] and c["Nrr"] == c["Mqq"]
        xr, dd = tc.x_duct(Hull(MIDBODY[cfg])), tc.crossflow_drag(RHO)
        np.testing.assert_allclose(c["Yvv"] - b["Yvv"], -dd, rtol=1e-12)
        np.testing.assert_allclose(c["Nvv"] - b["Nvv"], -dd * xr, rtol=1e-12)
        np.testing.assert_allclose(c["Nrr"] - b["Nrr"], -dd * abs(xr) ** 3, rtol=1e-12)
        assert c["Nrr"] < b["Nrr"] < 0  # rate damping from both ends


def test_small_crossflow_moments_are_cancellations(derived):
    # N_v|v| and Y_r|r| are differences between the forward hull and the aft ring fin, the hull
    # part over twice the total. Run to the Gertler tip, the hull parts lose their forward bias
    # and the two miss T4.2/T4.4 (−16/−33, −8/−34) by far: the aft limit x_t decides them.
    for cfg, mid in MIDBODY.items():
        for key in ("Nvv", "Yrr"):
            t = derived[cfg].terms[key]
            assert np.sign(t.parts["hull"]) != np.sign(t.parts["duct"])
            assert abs(t.parts["hull"]) > 2.0 * abs(t.value) < abs(t.parts["duct"]) * 2.5
        tip = derive_coefficients(Hull(mid), Tailcone(), RHO, NU, tail_cut=0.0).coefficients
        assert tip["Nvv"] / THESIS[cfg]["Nvv"] < 0.55
        assert tip["Yrr"] / THESIS[cfg]["Yrr"] < 0.30
        # The rest of the strip families notice x_t much less (< 7 % between tip and x_t).
        for key in ("Yvv", "Nrr", "Yvdot", "Mqdot"):
            np.testing.assert_allclose(tip[key], derived[cfg].coefficients[key], rtol=0.07)


def test_one_aft_limit_fits_both_hulls():
    # x_t is inferred, not printed: each of N_v|v| and Y_r|r| of each hull (T4.2–T4.5), solved on
    # its own for the aft limit that reproduces it exactly, points to the same x_t within ±1.5 cm
    # (0.13–0.15 m forward of the tip), though the hulls' tails sit 0.525 m apart.
    from scipy.optimize import brentq

    from vehicle.hull.coeffs import crossflow_drag

    tc, cuts = Tailcone(), []
    for cfg, mid in MIDBODY.items():
        hull = Hull(mid)
        for key in ("Nvv", "Yrr"):
            def miss(cut, hull=hull, key=key, cfg=cfg):
                c = crossflow_drag(hull, tc, RHO, x_t=hull.x_tail + cut)[key].value
                return c - THESIS[cfg][key]
            cuts.append(brentq(miss, 0.08, 0.20, xtol=2e-4))
    assert max(cuts) - min(cuts) < 0.03, cuts
    assert min(cuts) < TAIL_CUT < max(cuts)
    np.testing.assert_allclose(np.mean(cuts), TAIL_CUT, atol=0.005)


def test_sensitivity_to_the_aft_limit():
    # d(ratio)/d(x_t) of the ill-conditioned pair, per cm: Y_r|r| short ≈ 16 %, N_v|v| ≈ 4–6 %
    # (why x_t has to be known to a few mm to hold them to 10 %).
    for cfg, mid in MIDBODY.items():
        lo, hi = (derive_coefficients(Hull(mid), Tailcone(), RHO, NU,
                                      tail_cut=TAIL_CUT + dx).coefficients
                  for dx in (-0.005, 0.005))
        slope = {k: (hi[k] - lo[k]) / THESIS[cfg][k] for k in ("Yrr", "Nvv")}
        assert slope["Nvv"] > 0.03 and slope["Yrr"] > 0.05
    assert slope["Yrr"] < slope["Nvv"] * 2  # extended: ≈ 8 % and 5 % per cm


# ----------------------------------------------------------------------------- body lift/moment
def test_body_moment_parts(derived):
    from vehicle.hull.body import slender_body_moment

    for cfg in MIDBODY:
        t = derived[cfg].terms["Muw"]
        hull = Hull(MIDBODY[cfg])
        np.testing.assert_allclose(t.value, 0.5 * RHO * hull.length**2 * hull.diameter
                                   * t.parts["C_M_per_rad"], rtol=1e-12)
        # Slender body with the cut-off: less than the full Munk moment ρ (k2 − k1) V.
        k1, k2, _ = lamb_coefficients(hull.length / hull.diameter)
        sb = slender_body_moment(hull, RHO)
        np.testing.assert_allclose(t.parts["munk_full"], RHO * (k2 - k1) * hull.volume,
                                   rtol=1e-9)
        assert 0.0 < t.parts["slender_body"] == sb["value"] < t.parts["munk_full"]
        assert hull.x_tail < sb["x0"] < sb["x1"] + 0.6 < 0.0 + 0.6
        np.testing.assert_allclose(derived[cfg].coefficients["Nuv"], -t.value, rtol=1e-12)


def test_body_lift_is_linear_in_length(derived):
    # §4.4.1: Y_uv = −½ρ (l d) 0.0023/deg, so Y_uv ∝ l; the tables' ratio is 128/90, and
    # Prestero's −½ρ (π d²/4) 0.003 (l/d) /deg is the same within 3 %.
    ys = {cfg: derived[cfg].coefficients["Yuv"] for cfg in MIDBODY}
    ls = {cfg: Hull(MIDBODY[cfg]).length for cfg in MIDBODY}
    np.testing.assert_allclose(ys["extended"] / ys["short"], ls["extended"] / ls["short"],
                               rtol=1e-12)
    np.testing.assert_allclose(ys["extended"] / ys["short"], 128 / 90, rtol=0.01)
    np.testing.assert_allclose(ys["short"], -0.5 * 1025 * 1.34 * 0.131, rtol=0.005)  # = −90
    for cfg in MIDBODY:
        prestero = derived[cfg].terms["Yuv"].parts["prestero_form"]
        np.testing.assert_allclose(prestero / ys[cfg], 1.0, atol=0.03)
