"""Numerical steps of the forward design loop (``auv forward-design``), as pure functions.

Between the steps of the command (:mod:`apps.commands.forward_design`):
:func:`rescale_moment` (a fit moved along the direction rate data cannot see, to a chosen
inertia), :func:`tuning_sets` (the fit carried to the tuning speeds, T9.3),
:func:`robustness_set` (a poorly fitted plane replaced by the start model's),
:func:`plane_key_numbers` (the report's figures of a plane) and :func:`speed_robustness`
(stability and margins per gain set and speed, 1.0–2.0 m/s). Why each: docs/forward_design.md
("The numerical steps").
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from vehicle.linear.plane import plane_summary
from vehicle.sysid import speeds as sp

__all__ = ["MOMENT_TERMS", "rescale_moment", "needs_rescale", "tuning_sets", "robustness_set",
           "plane_key_numbers", "speed_set_name", "speed_robustness", "THESIS_SPEED_SETS"]

#: The thesis's speed sets (T9.3) the robustness report adds when the vehicle file has them.
THESIS_SPEED_SETS = ("C1_0", "C1_3", "C1_5", "C2_0")

#: The moment-equation coefficients of each plane: (sway/heave term, rate damping, control,
#: inertia, added inertia, restoring arm or None).
MOMENT_TERMS = {
    "yaw": ("Nv", "Nr", "Ndr", "Izz", "Nrdot", None),
    "pitch": ("Mw", "Mq", "Mde", "Iyy", "Mqdot", "zcm"),
}


def needs_rescale(lin, plane: str) -> bool:
    """True when the plane's inertia is not positive (the fit ended off the physical side)."""
    _, _, _, inertia, _, _ = MOMENT_TERMS[plane]
    return not getattr(getattr(lin, plane), inertia) > 0.0


def rescale_moment(lin, plane: str, mass, inertia: float):
    """``lin`` with its ``plane`` moment equation scaled so that the inertia becomes ``inertia``.

    With ``k = (inertia − I_added)/(I − I_added)``: ``N_v → k N_v``, ``N_δ → k N_δ``,
    ``N_r → m x_CM U − k (m x_CM U − N_r)`` (the rate column of the moment row is
    ``m x_CM U − N_r``), pitch ``z_CM → k z_CM``, ``I → inertia``; ``I_added`` (N_ṙ, M_q̇), the
    force equation and the other plane are kept.

    Parameters
    ----------
    lin : vehicle.model.params.LinearSet
    plane : {"yaw", "pitch"}
    mass : vehicle.model.params.LinearMass
    inertia : float
        Target inertia (kg·m²) with ``inertia − I_added > 0``.

    Returns
    -------
    vehicle.model.params.LinearSet

    Raises
    ------
    ValueError
        ``I − I_added`` of ``lin`` or of the target is not positive (no positive ``k``).
    """
    if plane not in MOMENT_TERMS:
        raise ValueError(f"unknown plane {plane!r}; expected yaw or pitch")
    side, damp, ctrl, inert, added, arm = MOMENT_TERMS[plane]
    p = getattr(lin, plane)
    total = getattr(p, inert) - getattr(p, added)
    target = inertia - getattr(p, added)
    if not (total > 0.0 and target > 0.0):
        raise ValueError(f"{plane}: I − I_added must be positive before ({total:g}) and after "
                         f"({target:g}) the rescale (kg·m²)")
    k = target / total
    mxu = mass.m * mass.xcm * lin.U
    new = {side: k * getattr(p, side), ctrl: k * getattr(p, ctrl),
           damp: mxu - k * (mxu - getattr(p, damp)), inert: float(inertia)}
    if arm is not None:
        new[arm] = k * getattr(p, arm)
    return dataclasses.replace(lin, **{plane: dataclasses.replace(p, **new)})


def speed_set_name(base: str, U: float) -> str:
    """``base`` with the speed to 0.01 m/s: ``fit_1_44``."""
    return f"{base}_{U:.2f}".replace(".", "_").replace("-", "m")


def tuning_sets(fitted, vehicle, mission_speed: float, speeds=(1.0, 2.0), base: str = "fit",
                law: str = "thesis") -> dict:
    """The sets the gains are tuned on: the nominal one first, then the robustness sets.

    Parameters
    ----------
    fitted : vehicle.model.params.LinearSet
        The identified set (at its fit speed).
    vehicle : vehicle.model.params.Vehicle
        For the nominal speed law.
    mission_speed : float
        Speed of the closed-loop missions (m/s): the nominal set is the fit carried there.
    speeds : sequence of float
        Other speeds (m/s) the design must also hold at; the fit speed itself is added.
    base : str
        Name stem.
    law : {"thesis", "buildup"}

    Returns
    -------
    dict of str to LinearSet
        ``{base_<U>: set}``, nominal first, then by speed; no two within 0.05 m/s.
    """
    if not mission_speed > 0.0:
        raise ValueError(f"mission speed must be positive, got {mission_speed}")
    out = {speed_set_name(base, mission_speed): sp.carry(fitted, vehicle, mission_speed, law)}
    used = [mission_speed]
    for U in sorted({float(fitted.U), *map(float, speeds)}):
        if not U > 0.0 or any(abs(U - u) < 0.05 for u in used):
            continue
        used.append(U)
        out[speed_set_name(base, U)] = (fitted if abs(U - fitted.U) < 1e-9
                                        else sp.carry(fitted, vehicle, U, law))
    return out


def _roots(r: np.ndarray) -> list:
    return [complex(x) if abs(x.imag) > 1e-12 else float(x.real) for x in np.asarray(r)]


def plane_key_numbers(lin, mass, plane: str) -> dict:
    """Poles, zeros and steady gain of a plane model (for the report).

    Returns
    -------
    dict
        ``U`` (m/s), ``poles``, ``zeros`` (rad/s; complex as ``[re, im]``), ``steady_state``
        and its name/units (yaw r/δr rad/s per rad, pitch θ/δe rad/rad), and for yaw the
        stability factor.
    """
    s = plane_summary(lin, mass, plane)

    def js(r):
        return [[x.real, x.imag] if isinstance(x, complex) else x for x in _roots(r)]

    out = {"U": float(lin.U), "poles": js(s.tf.poles()), "zeros": js(s.tf.zeros()),
           "steady_state": float(s.steady_state), "steady_state_name": s.steady_state_name,
           "steady_state_units": s.steady_state_units}
    if s.stability_factor is not None:
        out["stability_factor"] = float(s.stability_factor)
    if not all(math.isfinite(v) for v in (out["steady_state"],)):
        raise ValueError(f"{plane}: non-finite steady state")
    return out


def robustness_set(fitted, start, vehicle, U: float, planes, law: str = "thesis"):
    """The fit carried to ``U`` with ``planes`` taken from the start set carried to ``U``.

    For a plane the identification does not describe well (a large residual against the
    noise) the design must also meet its goals with the start model's plane: the truth is
    taken to lie between the two.

    Parameters
    ----------
    fitted, start : vehicle.model.params.LinearSet
    vehicle : vehicle.model.params.Vehicle
    U : float
        m/s.
    planes : sequence of {"yaw", "pitch"}
    law : {"thesis", "buildup"}
    """
    bad = [p for p in planes if p not in MOMENT_TERMS]
    if bad:
        raise ValueError(f"unknown plane(s) {', '.join(bad)}; expected yaw or pitch")
    fit_u = sp.carry(fitted, vehicle, U, law)
    start_u = sp.carry(start, vehicle, U, law)
    return dataclasses.replace(fit_u, **{p: getattr(start_u, p) for p in planes})


def speed_robustness(vehicle, sets: dict, gains: dict, goals: dict) -> list[dict]:
    """One row per gain set and linear set: stability and the smallest margins of the loops.

    Parameters
    ----------
    vehicle : vehicle.model.params.Vehicle
        Mass and actuator.
    sets : dict of str to LinearSet
    gains : dict of str to GainSet
    goals : dict of str to TuneGoals
        Per gain set (the pitch app's desired-rate filter it flies with, the delays).

    Returns
    -------
    list of dict
        ``gains``, ``set``, ``U`` (m/s), ``stable`` (every loop), ``sigma`` (slowest decay
        rate over the loops, rad/s), ``gain_margin_db`` and ``phase_margin`` (smallest over the
        loops; None where undefined), ``overshoot_heading`` and ``overshoot_depth`` (reference
        steps through the flown path, fractions).
    """
    from vehicle.design.robust import robustness

    out = []
    for name, g in gains.items():
        rows = robustness(vehicle, {name: g}, sets, goals[name])
        for sname in sets:
            rs = [r for r in rows if r.set_name == sname]
            gm = [r.analysis.as_dict().get("gain_margin_db") for r in rs]
            pm = [r.analysis.as_dict().get("phase_margin") for r in rs]
            step = {r.loop: r.step.overshoot for r in rs if r.step is not None}
            out.append({"gains": name, "set": sname, "U": float(rs[0].U),
                        "stable": all(r.stable for r in rs),
                        "sigma": float(min(r.sigma for r in rs)),
                        "gain_margin_db": min((x for x in gm if x is not None), default=None),
                        "phase_margin": min((x for x in pm if x is not None), default=None),
                        "overshoot_heading": step.get("heading"),
                        "overshoot_depth": step.get("depth")})
    return out
