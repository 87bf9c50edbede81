"""Figures censored at a leg's end in ``auv forward-design``'s comparison: a settling time of a
run that never settled within its leg is a lower bound (``>120``), so a ratio with it is a
bound too (``> 9.8×``), and which gain set is better is decided only where the bounds decide it.
A bound is never counted as a win."""

from __future__ import annotations

import math

from vehicle.design import performance as vm


def ratio_text(a: float, b: float, a_censored: bool = False, b_censored: bool = False) -> str:
    """``A1/new`` as text; a figure censored at the leg's end (the true value is larger) makes
    the ratio a bound: ``> 9.8×`` (A1 censored), ``< 0.5×`` (new censored), ``n/a`` (both)."""
    if a_censored and b_censored:
        return "n/a (both unsettled)"
    r = vm.improvement(a, b)
    if math.isinf(r):
        return "inf"
    if a_censored:
        return f"> {r:.2g}×"
    if b_censored:
        return f"< {r:.2g}×"
    return f"{r:.2f}×"


def censored_verdict(a: float, b: float, a_censored: bool, b_censored: bool,
                     floor=None) -> str:
    """:func:`vehicle.design.performance.verdict` for figures that may be lower bounds
    (censored): ``"yes"``/``"no"`` only where the bounds decide it, else ``"unknown"``."""
    if not (a_censored or b_censored):
        return vm.verdict(a, b, floor)
    if a_censored and not b_censored and b <= a:
        return "yes"  # new settled before A1's bound
    if b_censored and not a_censored and a < b:
        return "no"  # A1 settled before new's bound
    return "unknown"


def censored(details: dict, key: str, mission: str, metric: str) -> bool:
    d = details.get(key, {}).get(mission, {})
    return metric == "settling_s" and d.get("settled") is False


def worst_text(doc: dict) -> str:
    """A1's worst figure and what the new gains make of it; a ratio of a censored figure is
    a bound and is not counted as meeting the 3× target."""
    w, det = doc["worst_a1"], doc.get("details", {})
    ca = censored(det, "A1", w["mission"], w["metric"])
    cb = censored(det, "new", w["mission"], w["metric"])
    r = ratio_text(w["A1"], w["new"], ca, cb)
    text = f"{w['mission']} {w['metric']}, A1/new {r}"
    if ca or cb:
        return text + " (a bound: a run did not settle within its leg; not counted as a win)"
    met = w.get("ratio_value") is None or w["ratio_value"] >= 3.0
    return text + f" (target 3×: {'met' if met else 'NOT met'})"
