"""Carrying an identified parameter set to other speeds with the nominal model's speed law.

T9.3's rule (C1_3 identified at 1.3 m/s, C1_0, C1_5, C2_0 extrapolated): every speed-dependent
coefficient is the fitted value times the nominal model's ratio between the speeds, ``p(U) =
p_fit · (c + s U/U0)/(c + s)`` with ``c`` the crossflow (and thrust) part and ``s`` the rest of
the build-up at U0 (:mod:`vehicle.linear.buildup`); mass terms are kept. It reproduces C1_0,
C1_5, C2_0 from C1_3 within about 1 % (tested); ``law="buildup"`` takes the full build-up at
each speed instead. How the rule was read off T9.3: docs/sysid.md ("Carrying a fit to other
speeds"). The thrust of a carried set is the trim thrust at U
(:func:`vehicle.linear.buildup.trim_thrust`).
"""

from __future__ import annotations

import dataclasses

from vehicle.linear import buildup as lb

__all__ = ["SPEED_DEPENDENT", "CONSTANT_PARTS", "LAWS", "nominal", "speed_ratios", "carry"]

#: Coefficients that change with speed (the rest of a plane's parameters are carried as is).
SPEED_DEPENDENT = {"yaw": ("Yv", "Nv", "Yr", "Nr", "Ydr", "Ndr"),
                   "pitch": ("Zw", "Mw", "Zq", "Mq", "Zde", "Mde")}
#: Build-up parts taken as independent of U by the T9.3 law.
CONSTANT_PARTS = ("crossflow", "thrust")
LAWS = ("thesis", "buildup")


def nominal(vehicle, U: float, U0: float, law: str = "thesis") -> dict[str, float]:
    """Nominal linear coefficients at U (m/s) under ``law`` (see the module docstring).

    Parameters
    ----------
    vehicle : vehicle.model.params.Vehicle
    U : float
        Speed, m/s.
    U0 : float
        Reference speed of the identified set (thesis law: the split into parts is made here).
    law : {"thesis", "buildup"}

    Returns
    -------
    dict of str to float
        Yv … Ndr, Zw … Mde.
    """
    if law not in LAWS:
        raise ValueError(f"unknown speed law {law!r}; expected one of {', '.join(LAWS)}")
    if not (U > 0.0 and U0 > 0.0):
        raise ValueError(f"speeds must be positive, got U={U}, U0={U0}")
    inp = lb.inputs_from_vehicle(vehicle)
    if law == "buildup":
        return lb.analytic_buildup(inp, U, lb.trim_thrust(vehicle, U)[0]).totals()
    b = lb.analytic_buildup(inp, U0, lb.trim_thrust(vehicle, U0)[0])
    out = {}
    for key, parts in b.parts.items():
        const = sum(v for p, v in parts.items() if p in CONSTANT_PARTS)
        moving = sum(v for p, v in parts.items() if p not in CONSTANT_PARTS)
        out[key] = const + moving * U / U0
    return out


def speed_ratios(vehicle, U: float, U0: float, law: str = "thesis") -> dict[str, float]:
    """``p_nom(U) / p_nom(U0)`` for every speed-dependent coefficient."""
    a, b = nominal(vehicle, U, U0, law), nominal(vehicle, U0, U0, law)
    return {k: a[k] / b[k] for k in a}


def carry(lin, vehicle, U: float, law: str = "thesis", thrust_pct: float | None = None):
    """A parameter set carried from its speed ``lin.U`` to U.

    Parameters
    ----------
    lin : vehicle.model.params.LinearSet
    vehicle : vehicle.model.params.Vehicle
        Supplies the nominal model.
    U : float
        Target speed, m/s.
    law : {"thesis", "buildup"}
    thrust_pct : float, optional
        Thrust setting to record (default: trim thrust % at U, rounded to 0.1).

    Returns
    -------
    vehicle.model.params.LinearSet
    """
    ratio = speed_ratios(vehicle, U, lin.U, law)
    yaw = dataclasses.replace(lin.yaw, **{k: getattr(lin.yaw, k) * ratio[k]
                                          for k in SPEED_DEPENDENT["yaw"]})
    pitch = dataclasses.replace(lin.pitch, **{k: getattr(lin.pitch, k) * ratio[k]
                                              for k in SPEED_DEPENDENT["pitch"]})
    if thrust_pct is None:
        thrust_pct = round(lb.trim_thrust(vehicle, U)[1], 1)
    return dataclasses.replace(lin, U=float(U), thrust_pct=float(thrust_pct), yaw=yaw,
                               pitch=pitch)
