"""Added mass of a hull from its geometry (§4.3): Lamb/Blevins axial term, strip theory, relations.

Axial X_u̇ from the prolate spheroid without the mid-body (eq. 4.14–4.16, T4.1; Lamb's k1 in
closed form), crossflow terms by strip theory m_a(x) = π ρ R(x)² (eq. 4.18–4.19), no roll added
mass, cross terms from the added-mass matrix (§4.3.4); the ring fin's own added mass is left out
by default (``duct=False``). The two sign choices of the first moments
(:data:`CROSS_TERM_CHOICES`, ``auv model derive --cross-terms``) and why the tables' are the
default: docs/model.md ("Added mass").
"""

from __future__ import annotations

import math

__all__ = ["lamb_coefficients", "spheroid_axial_added_mass", "strip_added_mass",
           "cross_terms", "with_cross_term_choice", "THESIS_TABLE_FLIPS",
           "CROSS_TERM_RELATIONS", "CROSS_TERM_CHOICES", "FIRST_MOMENT_KEYS", "SIGN_CHOICE_KEYS"]

#: Cross terms and the relation that defines each (§4.3.4, N_pq corrected).
CROSS_TERM_RELATIONS = {
    "Xwq": "Z_wdot", "Xqq": "Z_qdot", "Xvr": "-Y_vdot", "Xrr": "-Y_rdot",
    "Yur": "X_udot", "Ywp": "-Z_wdot", "Ypq": "-Z_qdot",
    "Zuq": "-X_udot", "Zvp": "Y_vdot", "Zrp": "Y_rdot",
    "Muq": "-Z_qdot", "Mvp": "-Y_rdot", "Mrp": "K_pdot - N_rdot",
    "Nur": "Y_rdot", "Nwp": "Z_qdot", "Npq": "M_qdot - K_pdot",
}

#: Entries that T4.2–T4.5 print with the opposite sign to the relation (caribou.md §3):
#: Xwq, Xqq, Xvr, Xrr and the roll couplings; Npq follows the misprinted K_ṗ − M_q̇.
THESIS_TABLE_FLIPS = ("Xwq", "Xqq", "Xvr", "Xrr", "Ywp", "Ypq", "Zvp", "Zrp", "Mvp", "Mrp",
                      "Nwp", "Npq")
#: Added-mass terms proportional to ∫ x m_a dx, whose sign T4.2–T4.5 print reversed.
FIRST_MOMENT_KEYS = ("Yrdot", "Nvdot", "Zqdot", "Mwdot")
#: The sign choices of the first moments and cross terms: the tables' (default), the formulas'.
CROSS_TERM_CHOICES = ("tables", "physical")
#: Every coefficient whose sign depends on the choice: the first moments, the u-terms built
#: from them (N_ur = Y_ṙ, M_uq = −Z_q̇) and the table flips that do not involve them. (X_rr,
#: X_qq, Y_pq, Z_rp, M_vp, N_wp come out alike: their relation and the table's reversal cancel.)
SIGN_CHOICE_KEYS = FIRST_MOMENT_KEYS + ("Nur", "Muq", "Xwq", "Xvr", "Ywp", "Zvp", "Mrp", "Npq")


def lamb_coefficients(l_over_d: float) -> tuple[float, float, float]:
    """Lamb's added-mass coefficients (k1, k2, k') of a prolate spheroid.

    k1: axial, k2: lateral, k': rotation about a transverse axis, each as a fraction of the
    displaced mass (k') of the displaced moment of inertia). k1 is Blevins' α of T4.1.

    Parameters
    ----------
    l_over_d : float
        Length / diameter ratio (≥ 1; 1 is a sphere: k1 = k2 = 0.5, k' = 0).

    Returns
    -------
    tuple of float
    """
    if not l_over_d >= 1.0:
        raise ValueError(f"l/d must be >= 1 (prolate spheroid), got {l_over_d}")
    if l_over_d - 1.0 < 1e-6:
        return 0.5, 0.5, 0.0
    e2 = 1.0 - 1.0 / (l_over_d * l_over_d)
    e = math.sqrt(e2)
    g = math.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e2) / (e2 * e) * (0.5 * g - e)
    beta0 = 1.0 / e2 - (1.0 - e2) / (2.0 * e2 * e) * g
    k1 = alpha0 / (2.0 - alpha0)
    k2 = beta0 / (2.0 - beta0)
    d = beta0 - alpha0
    kp = e2 * e2 * d / ((2.0 - e2) * (2.0 * e2 - (2.0 - e2) * d))
    return float(k1), float(k2), float(kp)


def spheroid_axial_added_mass(length: float, diameter: float, rho: float) -> float:
    """m11 = k1(l/d) ρ (4/3) π (l/2)(d/2)², kg (eq. 4.14; Blevins' α = Lamb's k1)."""
    k1 = lamb_coefficients(length / diameter)[0]
    return k1 * rho * 4.0 / 3.0 * math.pi * (0.5 * length) * (0.5 * diameter) ** 2


def strip_added_mass(hull, tailcone, rho: float, x_t: float | None = None,
                     duct: bool = False) -> dict:
    """Crossflow added masses by strip theory over the hull, x_t … x_n (eq. 4.18–4.19).

    Parameters
    ----------
    hull : vehicle.hull.geometry.Hull
    tailcone : vehicle.hull.tailcone.Tailcone or None
        The ring fin (``None``: none).
    rho : float
        Water density, kg/m³.
    x_t : float, optional
        Aft limit of the strip integrals, m (body x; default the hull's tip ``hull.x_tail``).
    duct : bool
        Add the ring fin's own added mass (not in the thesis's tables; default False).

    Returns
    -------
    dict
        ``Yvdot, Zwdot, Yrdot, Nvdot, Zqdot, Mwdot, Nrdot, Mqdot`` (kg, kg·m, kg·m²) and
        ``parts``: ``{"hull": (m0, m1, m2), "duct": (m0, m1, m2)}`` with m_k = ∫ x^k m_a dx;
        ``duct`` holds the ring fin's moments whether or not they were added.
    """
    lo = hull.x_tail if x_t is None else x_t
    hull_m = tuple(rho * hull.integrate(
        lambda x, k=k: x**k * math.pi * float(hull.radius_squared(x)), lo=lo) for k in (0, 1, 2))
    duct_m = tailcone.added_mass_moments(hull, rho) if tailcone is not None else (0.0, 0.0, 0.0)
    added = duct_m if duct else (0.0, 0.0, 0.0)
    m0, m1, m2 = (h + d for h, d in zip(hull_m, added, strict=True))
    return {
        "Yvdot": -m0, "Zwdot": -m0,
        "Yrdot": -m1, "Nvdot": -m1,
        "Zqdot": m1, "Mwdot": m1,
        "Nrdot": -m2, "Mqdot": -m2,
        "parts": {"hull": hull_m, "duct": duct_m},
    }


def cross_terms(c: dict) -> dict:
    """Added-mass cross terms (§4.3.4 relations, N_pq corrected) from the added masses.

    Parameters
    ----------
    c : dict
        ``Xudot, Yvdot, Zwdot, Kpdot, Mqdot, Nrdot, Yrdot, Zqdot`` (SI).

    Returns
    -------
    dict
        The keys of :data:`CROSS_TERM_RELATIONS`.
    """
    return {
        "Xwq": c["Zwdot"], "Xqq": c["Zqdot"], "Xvr": -c["Yvdot"], "Xrr": -c["Yrdot"],
        "Yur": c["Xudot"], "Ywp": -c["Zwdot"], "Ypq": -c["Zqdot"],
        "Zuq": -c["Xudot"], "Zvp": c["Yvdot"], "Zrp": c["Yrdot"],
        "Muq": -c["Zqdot"], "Mvp": -c["Yrdot"], "Mrp": c["Kpdot"] - c["Nrdot"],
        "Nur": c["Yrdot"], "Nwp": c["Zqdot"], "Npq": c["Mqdot"] - c["Kpdot"],
    }


def with_cross_term_choice(coeffs: dict, choice: str, given: str = "physical") -> dict:
    """Coefficients with the added-mass first moments and cross terms of ``choice``.

    Parameters
    ----------
    coeffs : dict
        Coefficients with the signs of ``given``; must hold ``Xudot, Yvdot, Zwdot, Kpdot, Mqdot,
        Nrdot, Yrdot, Zqdot``.
    choice, given : str
        ``"tables"`` or ``"physical"`` (:data:`CROSS_TERM_CHOICES`): the signs wanted and the
        signs ``coeffs`` has.

    Returns
    -------
    dict
        A copy. ``"physical"``: the first moments of eq. 4.19 and every cross term from its
        relation (:func:`cross_terms`); ``"tables"``: the first moments reversed, the cross
        terms re-derived from them and :data:`THESIS_TABLE_FLIPS` reversed — every sign of
        T4.2–T4.5.
    """
    for what in (choice, given):
        if what not in CROSS_TERM_CHOICES:
            raise ValueError(f"cross-term choice must be one of {', '.join(CROSS_TERM_CHOICES)}, "
                             f"got {what!r}")
    out = dict(coeffs)
    if choice == given:
        return out
    for k in FIRST_MOMENT_KEYS:
        out[k] = -coeffs[k]
    flips = THESIS_TABLE_FLIPS if choice == "tables" else ()
    for k, v in cross_terms(out).items():
        out[k] = -v if k in flips else v
    return out
