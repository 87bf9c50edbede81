"""Hull geometry (vehicle.hull.geometry) and the Lamb/Blevins and Schoenherr building blocks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vehicle.hull.added_mass import lamb_coefficients, spheroid_axial_added_mass
from vehicle.hull.coeffs import schoenherr_cf
from vehicle.hull.geometry import (
    BASE_LENGTH,
    EXTENDED_MIDBODY,
    GERTLER_4154,
    MAX_DIAMETER,
    SHORT_MIDBODY,
    Hull,
)
from vehicle.hull.tailcone import Tailcone

RHO = 1025.0


@pytest.fixture(scope="module")
def short():
    return Hull(SHORT_MIDBODY)


@pytest.fixture(scope="module")
def extended():
    return Hull(EXTENDED_MIDBODY)


# ----------------------------------------------------------------------------- profile
def test_profile_peak_midbody_and_ends(short):
    d = MAX_DIAMETER
    aft, fwd = short.x_midbody
    np.testing.assert_allclose(fwd, short.x_nose - 0.4 * BASE_LENGTH, atol=1e-12)
    np.testing.assert_allclose(fwd - aft, SHORT_MIDBODY, atol=1e-12)
    # Constant D/2 over the mid-body, continuous at both joins, closed at the nose.
    xs = np.linspace(aft, fwd, 7)
    np.testing.assert_allclose(short.radius(xs), d / 2, rtol=1e-5)  # offsets are rounded
    for x in (aft, fwd):
        r = short.radius([x - 1e-7, x, x + 1e-7])
        np.testing.assert_allclose(r, r[1], rtol=1e-6)
    assert float(short.radius(short.x_nose)) == 0.0
    # The Gertler polynomial nearly closes at the tail: R(ξ = 1) = D √(Σ a) ≈ 2 mm.
    np.testing.assert_allclose(float(short.radius(short.x_tail)),
                               d * math.sqrt(sum(GERTLER_4154)), rtol=1e-9)
    assert float(short.radius(short.x_tail)) < 0.003
    assert float(short.radius(short.x_nose + 0.01)) == 0.0  # outside the hull
    rng = np.random.default_rng(7)
    xs = rng.uniform(short.x_tail, short.x_nose, 200)
    assert np.all(short.radius(xs) <= float(short.radius(short.x_midbody[1])) + 1e-12)


def test_streamlined_and_overall_lengths(short, extended):
    tc = Tailcone()
    np.testing.assert_allclose(short.length, 2.511, atol=1e-9)  # §2
    np.testing.assert_allclose(tc.overall_length(short), 2.58, atol=1e-9)  # §2, with ring fin
    np.testing.assert_allclose(tc.overall_length(extended), 3.63, atol=1e-9)  # §2


def test_invalid_hulls():
    with pytest.raises(ValueError, match="mid-body length must be a finite number >= 0"):
        Hull(-0.1)
    with pytest.raises(ValueError, match="R = D/2 at xi = 0.4"):
        Hull(0.3, offsets=(1.0, 0.0, 0.0, 0.0, 0.0, 0.0))


# ----------------------------------------------------------------------------- integrals
def _peak_area():
    """π R² on the mid-body: D² P(0.4) (= D²/4 to the offsets' 7 digits)."""
    return math.pi * MAX_DIAMETER**2 * sum(a * 0.4 ** (i + 1) for i, a in enumerate(GERTLER_4154))


def test_volume_matches_closed_form(short):
    # R² is a polynomial in ξ: V = π D² L Σ a_i/(i+1) + (π R²)_max × mid-body.
    poly = sum(a / (i + 2) for i, a in enumerate(GERTLER_4154))
    exact = math.pi * MAX_DIAMETER**2 * BASE_LENGTH * poly + _peak_area() * SHORT_MIDBODY
    np.testing.assert_allclose(short.volume, exact, rtol=1e-9)


def test_short_hull_published_geometry(short):
    np.testing.assert_allclose(short.volume, 0.394, rtol=0.03)  # §2: 0.394 m³
    np.testing.assert_allclose(short.wetted_area, 3.378, rtol=0.03)  # §2: 3.378 m²
    # The thesis's 3.378 m² is ∫ 2π R dx (the slope term left out): closer still.
    np.testing.assert_allclose(short.wetted_area_strip, 3.378, rtol=0.005)
    np.testing.assert_allclose(short.planform_area, 1.34, rtol=0.03)  # §2: l·d = 1.34 m²
    np.testing.assert_allclose(short.x_cv, 0.082, atol=0.003)  # T2.2: x_CV = 8.2 cm
    assert short.projected_planform_area < short.planform_area
    assert short.wetted_area > short.wetted_area_strip


def test_midbody_adds_a_cylinder(short, extended):
    d, extra = MAX_DIAMETER, EXTENDED_MIDBODY - SHORT_MIDBODY
    np.testing.assert_allclose(extended.volume - short.volume, _peak_area() * extra, rtol=1e-9)
    np.testing.assert_allclose(extended.wetted_area - short.wetted_area, math.pi * d * extra,
                               rtol=1e-5)
    np.testing.assert_allclose(extended.projected_planform_area
                               - short.projected_planform_area, d * extra, rtol=1e-5)


def test_inertia_short_config(short):
    inert = short.inertia(RHO)
    np.testing.assert_allclose(inert.Ixx, 12.0, rtol=0.03)  # T2.3
    np.testing.assert_allclose(inert.Iyy_cv, 133.0, rtol=0.03)  # T2.3 (about the centre)
    np.testing.assert_allclose(inert.Iyy_origin, inert.Iyy_cv + inert.mass * short.x_cv**2,
                               rtol=1e-12)
    np.testing.assert_allclose(inert.mass, RHO * short.volume, rtol=1e-12)


def test_inertia_extended_and_displaced_mass(extended):
    inert = extended.inertia(RHO)
    np.testing.assert_allclose(inert.Iyy_cv, 469.0, rtol=0.03)  # T9.3 set A: Iyy = Izz = 469
    # The extended hull displaces ρV ≈ 644 kg: with 2.2 kg net buoyancy m ≈ 641 kg, 1.5 % above
    # the m ≈ 632 kg the published linear models imply (§6.3).
    m = inert.mass - 2.2
    assert 632.0 * 1.01 < m < 632.0 * 1.02


def test_inertia_against_independent_grid(extended):
    # Trapezoid on a fine grid (clustered towards the √ξ nose) as an independent check.
    s = np.linspace(0.0, 1.0, 400001) ** 2
    xs = extended.x_nose - s * extended.length
    r2 = extended.radius_squared(xs)
    integ = lambda f: -np.trapezoid(f, xs)  # noqa: E731  (xs runs nose → tail)
    ixx = integ(0.5 * RHO * np.pi * r2**2)
    iyy = integ(RHO * np.pi * r2 * (xs**2 + r2 / 4))
    inert = extended.inertia(RHO)
    np.testing.assert_allclose([ixx, iyy], [inert.Ixx, inert.Iyy_origin], rtol=1e-6)


def test_wetted_area_by_cone_frusta(short):
    # Sum of cone frusta π (r1 + r2) √(Δx² + Δr²) converges to the surface of revolution.
    s = np.linspace(0.0, 1.0, 200001) ** 2
    xs = short.x_nose - s * short.length
    r = short.radius(xs)
    area = np.sum(np.pi * (r[1:] + r[:-1]) * np.hypot(np.diff(xs), np.diff(r)))
    np.testing.assert_allclose(short.wetted_area, area, rtol=1e-6)


def test_steepest_tail_station_is_an_inflection(short):
    x1 = short.steepest_tail_station()
    xi = (short.x_nose - x1 - short.midbody) / BASE_LENGTH
    # d²(R²)/dξ² = 0 there (R R' extremal) and it is on the tail.
    d2 = sum((i + 1) * i * a * xi ** (i - 1) for i, a in enumerate(GERTLER_4154) if i > 0)
    np.testing.assert_allclose(d2, 0.0, atol=1e-3)
    assert short.x_tail < x1 < short.x_midbody[0]


# ----------------------------------------------------------------------------- Lamb / Blevins
# Lamb, Hydrodynamics §373, to three figures (the axial column is Blevins' ellipsoid α, the
# thesis's T4.1): l/d, k1 (axial), k2 (lateral)
LAMB_TABLE = [
    (1.0, 0.500, 0.500), (1.5, 0.304, 0.621), (2.0, 0.210, 0.702), (3.0, 0.122, 0.803),
    (4.0, 0.082, 0.860), (5.0, 0.059, 0.895), (6.0, 0.045, 0.918), (7.0, 0.036, 0.933),
    (8.0, 0.029, 0.945), (10.0, 0.021, 0.960),
]


@pytest.mark.parametrize("ld, k1, k2", LAMB_TABLE)
def test_lamb_coefficients_reproduce_table(ld, k1, k2):
    got1, got2, _ = lamb_coefficients(ld)
    # The printed table lists l/d to three figures (1.99, 2.99 ...): 0.0025 covers that.
    np.testing.assert_allclose(got1, k1, atol=0.0025)
    np.testing.assert_allclose(got2, k2, atol=0.0025)


def test_lamb_limits_and_errors():
    np.testing.assert_allclose(lamb_coefficients(1.0), (0.5, 0.5, 0.0), atol=1e-12)
    k1, k2, kp = lamb_coefficients(1000.0)
    assert k1 < 1e-4 and 0.999 < k2 < 1.0 and 0.99 < kp < 1.0
    ks = [lamb_coefficients(r)[0] for r in np.linspace(1.01, 12.0, 50)]
    assert np.all(np.diff(ks) < 0)  # monotone: interpolation in l/d is well posed
    with pytest.raises(ValueError, match="l/d must be >= 1"):
        lamb_coefficients(0.5)


def test_axial_added_mass_of_a_sphere():
    # Sphere: half the displaced mass.
    r = 0.3
    np.testing.assert_allclose(spheroid_axial_added_mass(2 * r, 2 * r, RHO),
                               0.5 * RHO * 4 / 3 * math.pi * r**3, rtol=1e-9)


# ----------------------------------------------------------------------------- Schoenherr
@pytest.mark.parametrize("re, cf", [(1e6, 0.004410), (1e7, 0.002934), (1e8, 0.002072)])
def test_schoenherr_line(re, cf):
    # Schoenherr (ATTC 1947) line, tabulated values (e.g. PNA, Vol. II).
    got = schoenherr_cf(re)
    np.testing.assert_allclose(got, cf, rtol=0.005)
    np.testing.assert_allclose(0.242 / math.sqrt(got), math.log10(re * got), atol=1e-9)


def test_schoenherr_rejects_tiny_reynolds():
    with pytest.raises(ValueError, match="Reynolds number must be > 1e4"):
        schoenherr_cf(100.0)
