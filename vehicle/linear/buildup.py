"""Analytic build-up of the linear plane coefficients from the nonlinear model (§5, T5.3/T5.4).

At forward speed U (straight and level) each linear coefficient is a sum of parts:

=========  ==================  ======================  =====================  ==============
coeff      crossflow           body lift / added mass  tailcone (duct)        thrust
=========  ==================  ======================  =====================  ==============
Y_v        Y_v|v| c_v          Y_uv U                  −k U                   —
Y_r        Y_r|r| c_r          Y_ur U                  −x_R k U               —
Y_δr       —                   —                       k U²                   T_p
N_v        N_v|v| c_v          N_uv U                  −x_R k U               —
N_r        N_r|r| c_r          N_ur U                  −x_R² k U              —
N_δr       —                   —                       x_R k U²               x_p T_p
Z_w        Z_w|w| c_v          Z_uw U                  −k U                   —
Z_q        Z_q|q| c_r          Z_uq U                  x_R k U                —
Z_δe       —                   —                       −k U²                  −T_p
M_w        M_w|w| c_v          M_uw U                  x_R k U                —
M_q        M_q|q| c_r          M_uq U                  −x_R² k U              —
M_δe       —                   —                       x_R k U²               x_p T_p
=========  ==================  ======================  =====================  ==============

with ``k = ½ ρ A_eff C_Lα`` (duct as a ring wing; ≈ 130 N/(rad·(m/s)²)), x_R the duct and x_p
the propeller position (m, negative aft). The tailcone terms follow from the duct angle of
attack α ≈ δr − (v + x_R r)/U with the lift along +y (yaw) and α ≈ δe + (w − x_R q)/U with the
lift along −z (pitch); the thrust terms from ``F = T_p [1, δr, −δe]`` at ``(x_p, 0, 0)``
(N = x_p F_y, M = −x_p F_z).

Crossflow drag ``Y_v|v| v|v|`` has **no slope at v = 0**; the thesis tables linearise it at
characteristic speeds ``c_v ≈ 0.12 m/s`` (sway, heave) and ``c_r ≈ 0.06 rad/s`` (yaw, pitch
rates), i.e. ``Y_v|v| v|v| ≈ (Y_v|v| c_v) v``. A numerical linearisation of the nonlinear model
about v = r = 0 has none of these parts (see :mod:`vehicle.linear.numeric`).

The "added mass" parts are the u-terms of the added-mass Coriolis matrix (Y_ur = X_u̇,
N_ur = Y_ṙ, Z_uq = −X_u̇, M_uq = −Z_q̇); the Munk moment is inside the body-lift moments
N_uv, M_uw (Hoerner), as in :mod:`vehicle.model.dynamics`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

#: Characteristic sway/heave speed of the crossflow linearisation, m/s (§5).
C_V = 0.12
#: Characteristic yaw/pitch rate of the crossflow linearisation, rad/s (§5).
C_R = 0.06

YAW_KEYS = ("Yv", "Nv", "Yr", "Nr", "Ydr", "Ndr")
PITCH_KEYS = ("Zw", "Mw", "Zq", "Mq", "Zde", "Mde")
KEYS = YAW_KEYS + PITCH_KEYS
#: Parts that depend on the crossflow linearisation (absent from a numerical slope at 0).
CROSSFLOW = "crossflow"


@dataclass(frozen=True)
class BuildupInputs:
    """The nonlinear numbers the build-up needs (SI; see :func:`inputs_from_vehicle`).

    Attributes
    ----------
    coeffs : dict
        ``Yvv, Yrr, Yuv, Yur, Nvv, Nrr, Nuv, Nur, Zww, Zqq, Zuw, Zuq, Mww, Mqq, Muw, Muq``
        (T4.4/T4.5 symbols, SI units).
    rho : float
        Water density, kg/m³.
    duct_area : float
        Effective duct area A_eff, m².
    duct_cla : float
        Duct lift slope C_Lα, 1/rad.
    duct_x : float
        Duct (lift) position x_R, m.
    prop_x : float
        Propeller position x_p, m.
    """

    coeffs: dict
    rho: float
    duct_area: float
    duct_cla: float
    duct_x: float
    prop_x: float


_NEEDED = ("Yvv", "Yrr", "Yuv", "Yur", "Nvv", "Nrr", "Nuv", "Nur",
           "Zww", "Zqq", "Zuw", "Zuq", "Mww", "Mqq", "Muw", "Muq")


def inputs_from_vehicle(veh) -> BuildupInputs:
    """Collect :class:`BuildupInputs` from a :class:`vehicle.model.params.Vehicle`."""
    c = veh.coefficients
    return BuildupInputs(
        coeffs={k: float(getattr(c, k)) for k in _NEEDED},
        rho=veh.water.rho,
        duct_area=veh.duct.area_eff,
        duct_cla=veh.duct.CL_alpha,
        duct_x=veh.duct.x,
        prop_x=veh.propeller.x,
    )


@dataclass(frozen=True)
class Buildup:
    """Linear coefficients as sums of named parts.

    Attributes
    ----------
    U : float
        Speed, m/s.
    thrust : float
        Propeller thrust T_p used in the control derivatives, N.
    c_v, c_r : float
        Crossflow linearisation speeds (m/s, rad/s).
    parts : dict
        ``{coeff: {part: value}}`` with coeff in :data:`KEYS`, parts among ``crossflow``,
        ``body_lift``, ``added_mass``, ``tailcone``, ``thrust``.
    """

    U: float
    thrust: float
    c_v: float
    c_r: float
    parts: dict = field(default_factory=dict)

    def total(self, key: str, crossflow: bool = True) -> float:
        """Sum of the parts of ``key``; ``crossflow=False`` leaves the crossflow part out."""
        return float(sum(v for p, v in self.parts[key].items() if crossflow or p != CROSSFLOW))

    def totals(self, crossflow: bool = True) -> dict[str, float]:
        """``{coeff: total}`` for every coefficient in :data:`KEYS`."""
        return {k: self.total(k, crossflow) for k in KEYS}


def duct_lift_gain(inp: BuildupInputs) -> float:
    """``k = ½ ρ A_eff C_Lα``, N per rad per (m/s)²."""
    return 0.5 * inp.rho * inp.duct_area * inp.duct_cla


def analytic_buildup(inp: BuildupInputs, U: float, thrust: float,
                     c_v: float = C_V, c_r: float = C_R) -> Buildup:
    """Linear yaw and pitch coefficients at speed U from the nonlinear model (T5.3/T5.4).

    Parameters
    ----------
    inp : BuildupInputs
        Nonlinear coefficients, duct and propeller data.
    U : float
        Forward speed, m/s (> 0).
    thrust : float
        Propeller thrust T_p, N (at trim it equals the surge drag at U).
    c_v, c_r : float
        Crossflow linearisation speed (m/s) and rate (rad/s).

    Returns
    -------
    Buildup
    """
    if not U > 0.0:
        raise ValueError(f"speed U must be positive, got {U}")
    c = inp.coeffs
    k = duct_lift_gain(inp)
    xR, xp = inp.duct_x, inp.prop_x
    parts = {
        "Yv": {"crossflow": c["Yvv"] * c_v, "body_lift": c["Yuv"] * U, "tailcone": -k * U},
        "Yr": {"crossflow": c["Yrr"] * c_r, "added_mass": c["Yur"] * U,
               "tailcone": -xR * k * U},
        "Ydr": {"tailcone": k * U * U, "thrust": thrust},
        "Nv": {"crossflow": c["Nvv"] * c_v, "body_lift": c["Nuv"] * U,
               "tailcone": -xR * k * U},
        "Nr": {"crossflow": c["Nrr"] * c_r, "added_mass": c["Nur"] * U,
               "tailcone": -xR * xR * k * U},
        "Ndr": {"tailcone": xR * k * U * U, "thrust": xp * thrust},
        "Zw": {"crossflow": c["Zww"] * c_v, "body_lift": c["Zuw"] * U, "tailcone": -k * U},
        "Zq": {"crossflow": c["Zqq"] * c_r, "added_mass": c["Zuq"] * U,
               "tailcone": xR * k * U},
        "Zde": {"tailcone": -k * U * U, "thrust": -thrust},
        "Mw": {"crossflow": c["Mww"] * c_v, "body_lift": c["Muw"] * U,
               "tailcone": xR * k * U},
        "Mq": {"crossflow": c["Mqq"] * c_r, "added_mass": c["Muq"] * U,
               "tailcone": -xR * xR * k * U},
        "Mde": {"tailcone": xR * k * U * U, "thrust": xp * thrust},
    }
    parts = {key: {p: float(v) for p, v in d.items()} for key, d in parts.items()}
    return Buildup(U=float(U), thrust=float(thrust), c_v=c_v, c_r=c_r, parts=parts)


def quadratic_drag_thrust(veh, U: float) -> float:
    """Thrust that balances the straight-line surge drag at U (N).

    ``c U|U|`` with ``c = −X_u|u| + ½ ρ A_eff C_d0`` (hull plus duct profile drag), the surge
    drag of :mod:`vehicle.model.dynamics` (:func:`vehicle.model.propulsion.surge_drag_coefficient`).
    """
    from vehicle.model.propulsion import surge_drag_coefficient

    return float(surge_drag_coefficient(veh) * U * abs(U))


def propeller_thrust(veh, thrust_pct: float, U: float) -> float:
    """Propeller thrust (N) at ``thrust_pct`` % of n_max and forward speed U (m/s), §4.5.2."""
    from vehicle.model.propulsion import propeller_thrust as thrust_at

    return float(thrust_at(U, thrust_pct / 100.0, veh))


def trim_thrust(veh, U: float) -> tuple[float, float]:
    """Thrust (N) and thrust % for straight and level flight at U: thrust = surge drag.

    Solves ``a_T(n) − b_T(n) U = c U²`` (``a_T ∝ n²``, ``b_T ∝ n``, see
    :func:`vehicle.model.propulsion.thrust_terms`) for the shaft speed fraction.
    """
    from vehicle.model.propulsion import thrust_terms

    T = quadratic_drag_thrust(veh, U)
    a1, b1 = thrust_terms(1.0, veh)  # at 100 %: a_T = a1 f², b_T = b1 f
    f = (b1 * U + ((b1 * U) ** 2 + 4.0 * a1 * T) ** 0.5) / (2.0 * a1)
    return T, float(100.0 * f)


def linear_set_from_buildup(b: Buildup, veh, thrust_pct: float, crossflow: bool = True):
    """A :class:`vehicle.model.params.LinearSet` from a build-up and the vehicle's added masses.

    Yaw: ``Yvdot``, ``Nrdot`` from the coefficients, ``Izz`` from the mass properties; pitch:
    ``Zwdot``, ``Mqdot``, ``Iyy`` and ``zcm = z_CM`` likewise (the hydrostatic restoring of
    eq. 5.104 with z_CV = 0).
    """
    from vehicle.model.params import LinearSet, PitchParams, YawParams

    t = b.totals(crossflow)
    c, mp = veh.coefficients, veh.mass
    yaw = YawParams(Yv=t["Yv"], Nv=t["Nv"], Yr=t["Yr"], Nr=t["Nr"], Ydr=t["Ydr"],
                    Ndr=t["Ndr"], Yvdot=c.Yvdot, Izz=mp.Izz, Nrdot=c.Nrdot)
    pitch = PitchParams(Zw=t["Zw"], Mw=t["Mw"], Zq=t["Zq"], Mq=t["Mq"], Zde=t["Zde"],
                        Mde=t["Mde"], Zwdot=c.Zwdot, zcm=mp.z_cm - veh.hydrostatics.z_cv,
                        Iyy=mp.Iyy, Mqdot=c.Mqdot)
    return LinearSet(thrust_pct=float(thrust_pct), U=b.U, yaw=yaw, pitch=pitch)
