"""The packaged vehicles are what ``auv model derive`` writes for their geometries (issue 19).

Every coefficient of caribou_short.yaml and caribou_extended.yaml is either the derived value
exactly or a published one (T4.2–T4.5) within 10 % of it, sign included, and then its line says
so ("derive <value> (<difference>)"). The mass properties are the published ones (T2.2, T2.3,
§6.3); the derived homogeneous body agrees with them within a few per cent.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from test_hull_coeffs import THESIS

from vehicle.hull.derive import derive_vehicle
from vehicle.hull.geometry import EXTENDED_MIDBODY, SHORT_MIDBODY
from vehicle.model.files import load_vehicle, vehicle_path
from vehicle.model.params import COEFFICIENT_NAMES

CONFIGS = {"short": SHORT_MIDBODY, "extended": EXTENDED_MIDBODY}


@pytest.fixture(scope="module")
def derived():
    return {cfg: derive_vehicle(mid) for cfg, mid in CONFIGS.items()}


def _coefficient_lines(cfg: str) -> dict[str, str]:
    text = vehicle_path(f"caribou_{cfg}").read_text(encoding="utf-8")
    block = text[text.index("\ncoefficients:"):text.index("\nmodel:")]
    return {m.group(1): m.group(2) for m in re.finditer(r"^  (\w+): [^#\n]+(?:#(.*))?$",
                                                        block, flags=re.M)}


@pytest.mark.parametrize("cfg", list(CONFIGS))
def test_every_coefficient_is_derived_or_a_published_value_within_10pct(derived, cfg):
    veh = load_vehicle(f"caribou_{cfg}")
    lines = _coefficient_lines(cfg)
    assert set(lines) == set(COEFFICIENT_NAMES)
    dc = derived[cfg].derivation.coefficients
    kept = []
    for key in COEFFICIENT_NAMES:
        val, der = getattr(veh.coefficients, key), dc[key]
        if val == der:
            continue
        kept.append(key)
        # a published value: T4.2–T4.5's, within 10 % of the derived one, same sign ...
        assert val == THESIS[cfg][key], key
        np.testing.assert_allclose(der / val, 1.0, atol=0.10, err_msg=key)
        # ... and the line says which, with the derived value
        comment = lines[key] or ""
        m = re.search(r"derive (\S+) \(([+-][\d.]+) %\)", comment)
        assert m, f"{key}: no 'derive <value> (<diff> %)' comment"
        np.testing.assert_allclose(float(m.group(1)), der, rtol=5e-4, err_msg=key)
        np.testing.assert_allclose(float(m.group(2)), (der / val - 1) * 100, atol=0.051)
    # 38 published, 2 zeros alike (K_pp, K_pdot), K_up the derived value itself
    assert len(kept) == 38 and "Kup" not in kept
    assert veh.coefficients.Kup == dc["Kup"] < 0.0


@pytest.mark.parametrize("cfg", list(CONFIGS))
def test_mass_properties_agree_with_the_derived_body(derived, cfg):
    # T2.2/T2.3 (short) and §6.3/T9.3 (extended) against the water-density solid of the hull
    veh, dv = load_vehicle(f"caribou_{cfg}"), derived[cfg].vehicle
    np.testing.assert_allclose(dv.mass.m, veh.mass.m, rtol=0.02)
    np.testing.assert_allclose([dv.mass.Iyy, dv.mass.Izz], [veh.mass.Iyy, veh.mass.Izz],
                               rtol=0.02)
    np.testing.assert_allclose(dv.mass.x_cm, veh.mass.x_cm, atol=0.01)
    np.testing.assert_allclose([dv.duct.x, dv.propeller.x], [veh.duct.x, veh.propeller.x],
                               atol=0.006)
    assert dv.mass.z_cm == veh.mass.z_cm == -0.021
