"""Typed vehicle description: the frozen dataclasses a vehicle file (``vehicles/NAME.yaml``) is.

The loading, validation and editing of the files is :mod:`vehicle.model.files`; the YAML
machinery is :mod:`vehicle.model.yamlfile`.

Units convention of the files: physical scalars carry their unit in the key name (``_m``,
``_kg``, ``_kgm2``, ``_mps``, ``_pct``, ``_deg``, ``_dps`` = deg/s, ``_s``, ``_rpm``, ``_kgpm3``,
``_m2``, ``_m2ps``, ``_mps2``, ``_prad`` = per radian); hydrodynamic derivatives and gains keep
the thesis symbol as their name (``Xuu`` is X_u|u|, ``Yvdot`` is Y_v̇, ``Muw`` is M_uw ...) and
are in SI with radians (kg/m, kg, kg·m, kg·m², kg/s, ...; gains in rad per rad, depth loop rad
of pitch per metre). Degrees appear only in ``_deg`` / ``_dps`` keys; the dataclasses hold SI
and radians (names without suffix), converting on load.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from vehicle.model.yamlfile import (
    VehicleFileError,
    flag,
    floats,
    num,
    sub,
    table,
    word,
)

__all__ = [
    "VehicleFileError", "Vehicle", "LinearSet", "YawParams", "PitchParams", "LinearMass",
    "GainSet", "PIDGains", "Sensors", "SpeedGains", "COEFFICIENT_NAMES", "OPTIONAL_COEFFICIENTS",
]

_INF = math.inf


@dataclass(frozen=True)
class Water:
    """Sea water and gravity: density (kg/m³), kinematic viscosity (m²/s), g (m/s²)."""

    rho: float = num("rho_kgpm3", 900.0, 1100.0)
    nu: float = num("nu_m2ps", 1e-7, 1e-4)
    g: float = num("g_mps2", 9.7, 9.9)


@dataclass(frozen=True)
class Geometry:
    """Hull: overall length (m), max diameter (m), displaced volume (m³)."""

    length: float = num("length_m", 0.5, 20.0)
    diameter: float = num("diameter_m", 0.05, 3.0)
    volume: float = num("volume_m3", 1e-3, 50.0)


@dataclass(frozen=True)
class MassProps:
    """Mass (kg), centre of mass in body axes (m) and inertia about the body origin (kg·m²)."""

    m: float = num("mass_kg", 1.0, 1e5)
    x_cm: float = num("x_cm_m", -5.0, 5.0)
    y_cm: float = num("y_cm_m", -1.0, 1.0)
    z_cm: float = num("z_cm_m", -1.0, 1.0)
    Ixx: float = num("Ixx_kgm2", 0.0, 1e6, lo_open=True)
    Iyy: float = num("Iyy_kgm2", 0.0, 1e6, lo_open=True)
    Izz: float = num("Izz_kgm2", 0.0, 1e6, lo_open=True)


@dataclass(frozen=True)
class Hydrostatics:
    """Net buoyancy (B − W)/g in kg (positive floats up) and centre of buoyancy (m)."""

    net_buoyancy: float = num("net_buoyancy_kg", -100.0, 100.0)
    x_cv: float = num("x_cv_m", -5.0, 5.0)
    y_cv: float = num("y_cv_m", -1.0, 1.0)
    z_cv: float = num("z_cv_m", -1.0, 1.0)


#: Coefficient names in file order (T4.2–T4.5, and K_up, the roll damping added to T4.5); the
#: field and the YAML key are the same name.
COEFFICIENT_NAMES = _COEFFS = (
    "Xuu", "Xudot", "Xwq", "Xqq", "Xvr", "Xrr",
    "Yvv", "Yrr", "Yvdot", "Yrdot", "Yur", "Ywp", "Ypq", "Yuv",
    "Zww", "Zqq", "Zwdot", "Zqdot", "Zuq", "Zvp", "Zrp", "Zuw",
    "Kpp", "Kpdot", "Kup",
    "Mww", "Mqq", "Mwdot", "Mqdot", "Muq", "Mvp", "Mrp", "Muw",
    "Nvv", "Nrr", "Nvdot", "Nrdot", "Nur", "Nwp", "Npq", "Nuv",
)
#: Coefficients a vehicle file may leave out, with the value they then take: ``Kup`` (not in
#: T4.2–T4.5) is 0, no linear roll damping, as in files written before it existed.
OPTIONAL_COEFFICIENTS = {"Kup": 0.0}

Coefficients = dataclasses.make_dataclass(
    "Coefficients",
    [(name, float, num(name, -1e5, 1e5, default=OPTIONAL_COEFFICIENTS.get(name,
                                                                         dataclasses.MISSING)))
     for name in _COEFFS],
    frozen=True, kw_only=True,
)
Coefficients.__doc__ = (
    "Nonlinear hydrodynamic coefficients (T4.2–T4.5), SI units.\n\n"
    "``Xuu`` = X_u|u| (kg/m), ``Yvdot`` = Y_v̇ (kg), ``Muw`` = M_uw (kg), ``Nrr`` = N_r|r| "
    "(kg·m²/rad²) ... ``Kup`` = K_up (kg·m), the roll damping added to T4.5: K = K_up |u| p "
    "(:mod:`vehicle.hull.roll`). The added-mass cross terms (Xwq ... Npq) are kept for "
    "reference; the model builds them from the added-mass matrix instead (see "
    ":mod:`vehicle.model.dynamics`)."
)


@dataclass(frozen=True)
class Duct:
    """Ducted tailcone as a ring wing (§4.5): position (m), area (m²), lift slope (1/rad) ...

    ``CDc`` (crossflow drag coefficient) is data for the hull coefficients, which carry the
    duct's crossflow drag (½ ρ A_eff C_Dc at x_R in Y_v|v| ...); the model's duct force is its
    lift alone, so that drag is counted once (:mod:`vehicle.model.dynamics`).
    """

    x: float = num("x_m", -10.0, 0.0)
    area_eff: float = num("area_eff_m2", 0.0, 1.0)
    CL_alpha: float = num("CL_alpha_prad", 0.0, 10.0)
    Cd0: float = num("Cd0", 0.0, 1.0)
    e: float = num("oswald_e", 0.1, 1.0)
    AR: float = num("aspect_ratio", 0.1, 20.0)
    CDc: float = num("CDc", 0.0, 2.0)


@dataclass(frozen=True)
class Propeller:
    """Propeller (§4.5.2): T = K_T ρ n² D⁴, K_T = p1 − p2 J, J = u(1 − w)/(n D)."""

    x: float = num("x_m", -10.0, 0.0)
    D: float = num("diameter_m", 0.01, 2.0)
    n_max: float = num("n_max_rpm", 1.0, 1e4)
    wake: float = num("wake_fraction", 0.0, 0.9)
    p1: float = num("p1", 0.0, 2.0)
    p2: float = num("p2", 0.0, 5.0)


@dataclass(frozen=True)
class ChannelTF:
    """One duct axis (§7): lag 1/(a s² + b s + 1) times a 2nd-order Padé-like all-pass.

    All-pass: (1 − a1 T s + a2 (T s)²) / (1 + a1 T s + a2 (T s)²) with T = ``delay`` (s).
    """

    lag_den: tuple = floats("lag_den", 3, 0.0, 100.0)
    delay: float = num("delay_s", 0.0, 5.0)
    allpass_a1: float = num("allpass_a1", 0.0, 5.0)
    allpass_a2: float = num("allpass_a2", 0.0, 5.0)


@dataclass(frozen=True)
class PositionCheck:
    """Stepper position check (§9.2): a ``swing_deg`` excursion every ``period`` s.

    The excursion lasts ``duration`` s (then the stepper corrects it); skipped while the command
    is held constant (see :mod:`vehicle.sim.actuator`).
    """

    enabled: bool = flag("enabled")
    swing_deg: float = num("swing_deg", -30.0, 30.0)
    period: float = num("period_s", 0.1, 3600.0)
    duration: float = num("duration_s", 0.0, 60.0)

    @property
    def swing(self) -> float:
        """Swing of the check (rad)."""
        return math.radians(self.swing_deg)


@dataclass(frozen=True)
class FaultPreset:
    """A named set of actuator faults (e.g. ``field_faults``)."""

    rudder_zero_offset_deg: float = num("rudder_zero_offset_deg", -15.0, 15.0)
    position_check: bool = flag("position_check")


@dataclass(frozen=True)
class ActuatorParams:
    """Tailcone actuator (§7): limits (deg in the file, rad here), two channels, faults."""

    limit_deg: float = num("limit_deg", 0.0, 45.0, lo_open=True)
    rate_limit_dps: float = num("rate_limit_dps", 0.0, 1000.0, lo_open=True)
    rudder: ChannelTF = sub("rudder", ChannelTF)
    elevator: ChannelTF = sub("elevator", ChannelTF)
    rudder_zero_offset_deg: float = num("rudder_zero_offset_deg", -15.0, 15.0)
    position_check: PositionCheck = sub("position_check", PositionCheck)
    presets: dict = table("presets", FaultPreset)
    #: The rudder's zero offset was measured (bench or field): identification holds it at
    #: ``rudder_zero_offset_deg`` instead of fitting it (optional key, default false).
    rudder_zero_offset_measured: bool = flag("rudder_zero_offset_measured", default=False)

    @property
    def limit(self) -> float:
        """Deflection limit (rad)."""
        return math.radians(self.limit_deg)

    @property
    def rate_limit(self) -> float:
        """Rate limit (rad/s)."""
        return math.radians(self.rate_limit_dps)


@dataclass(frozen=True)
class ModelOptions:
    """Switches of the nonlinear model (see :mod:`vehicle.model.dynamics`)."""

    roll_compensation: bool = flag("roll_compensation")
    cos_theta_min: float = num("cos_theta_min", 1e-6, 0.5)


@dataclass(frozen=True)
class Sensors:
    """Navigation data as the autopilot receives it (optional section; default: ideal).

    ``rates``: ``measured`` (body-rate sensors) or ``differenced`` (the yaw and pitch rates
    computed from successive heading and pitch samples, as the 2003 MOOS community did, §12).
    ``sample_hz``: the attitude sample rate (0 = every simulator tick). ``delay_s``: the age of
    every NAV value when it is posted (s). ``duct_angle``: ``measured`` (ACTUAL_RUDDER and
    ACTUAL_ELEVATOR are posted) or ``inferred`` (not posted: the position follows from the
    command, §12). See :mod:`vehicle.sim.sensors`.
    """

    rates: str = word("rates", ("measured", "differenced"), default="measured")
    sample_hz: float = num("sample_hz", 0.0, 1000.0, default=0.0)
    delay: float = num("delay_s", 0.0, 5.0, default=0.0)
    duct_angle: str = word("duct_angle", ("measured", "inferred"), default="measured")

    @property
    def ideal(self) -> bool:
        """True when the sensors change nothing (the simulator's published values as they are)."""
        return (self.rates == "measured" and self.sample_hz == 0.0 and self.delay == 0.0
                and self.duct_angle == "measured")


@dataclass(frozen=True)
class YawParams:
    """Yaw-plane linear coefficients (T9.3): kg/s, kg·m/s, kg·m²/s, N/rad, kg, kg·m²."""

    Yv: float = num("Yv", -1e5, 1e5)
    Nv: float = num("Nv", -1e5, 1e5)
    Yr: float = num("Yr", -1e5, 1e5)
    Nr: float = num("Nr", -1e5, 1e5)
    Ydr: float = num("Ydr", -1e5, 1e5)
    Ndr: float = num("Ndr", -1e5, 1e5)
    Yvdot: float = num("Yvdot", -1e5, 1e5)
    Izz: float = num("Izz", 0.0, 1e6, lo_open=True)
    Nrdot: float = num("Nrdot", -1e5, 1e5)


@dataclass(frozen=True)
class PitchParams:
    """Pitch-plane linear coefficients (T9.3); ``zcm`` in m, ``Iyy`` in kg·m²."""

    Zw: float = num("Zw", -1e5, 1e5)
    Mw: float = num("Mw", -1e5, 1e5)
    Zq: float = num("Zq", -1e5, 1e5)
    Mq: float = num("Mq", -1e5, 1e5)
    Zde: float = num("Zde", -1e5, 1e5)
    Mde: float = num("Mde", -1e5, 1e5)
    Zwdot: float = num("Zwdot", -1e5, 1e5)
    zcm: float = num("zcm", -1.0, 1.0)
    Iyy: float = num("Iyy", 0.0, 1e6, lo_open=True)
    Mqdot: float = num("Mqdot", -1e5, 1e5)


@dataclass(frozen=True)
class LinearSet:
    """One T9.3 parameter set: thrust (%), speed U (m/s), yaw and pitch planes."""

    thrust_pct: float = num("thrust_pct", 0.0, 100.0, lo_open=True)
    U: float = num("U_mps", 0.0, 10.0, lo_open=True)
    yaw: YawParams = sub("yaw", YawParams)
    pitch: PitchParams = sub("pitch", PitchParams)


@dataclass(frozen=True)
class LinearMass:
    """Mass figures the linear models use (§6.3): m (kg), x_CM (m), cross added masses, g."""

    m: float = num("m_kg", 0.0, 1e5, lo_open=True)
    xcm: float = num("xcm_m", -5.0, 5.0)
    Yrdot: float = num("Yrdot", -1e5, 1e5)
    Nvdot: float = num("Nvdot", -1e5, 1e5)
    Zqdot: float = num("Zqdot", -1e5, 1e5)
    Mwdot: float = num("Mwdot", -1e5, 1e5)
    g: float = num("g_mps2", 9.7, 9.9)


@dataclass(frozen=True)
class PIDGains:
    """PID gains in radians; ``ki_limit`` bounds the integral term (0 = none given)."""

    kp: float = num("kp", 0.0, 100.0)
    kd: float = num("kd", 0.0, 100.0)
    ki: float = num("ki", 0.0, 100.0)
    ki_limit: float = num("ki_limit", 0.0, 100.0, default=0.0)


@dataclass(frozen=True)
class GainSet:
    """One T10.1 controller: heading PID, pitch PD, depth PI (rad of pitch per metre)."""

    heading: PIDGains = sub("heading", PIDGains)
    pitch: PIDGains = sub("pitch", PIDGains)
    depth: PIDGains = sub("depth", PIDGains)


@dataclass(frozen=True)
class SpeedGains:
    """Speed loop (``DESIRED_SPEED`` → thrust): a PI on the speed error beside the propeller
    model's feed-forward; thrust as a fraction of full (0-1) per m/s, per m, and a bound on the
    integral (fraction). Not in the thesis (the field vehicle flew fixed thrust, T9.3)."""

    kp: float = num("kp", 0.0, 10.0, default=0.3)
    ki: float = num("ki", 0.0, 10.0, default=0.02)
    ki_limit: float = num("ki_limit", 0.0, 1.0, default=0.1)


@dataclass(frozen=True)
class Vehicle:
    """A whole vehicle file. ``path`` is where it was read from (not a YAML key)."""

    schema: float = num("schema", 1.0, 1.0)
    name: str = word("name")
    description: str = word("description")
    water: Water = sub("water", Water)
    geometry: Geometry = sub("geometry", Geometry)
    mass: MassProps = sub("mass", MassProps)
    hydrostatics: Hydrostatics = sub("hydrostatics", Hydrostatics)
    coefficients: Coefficients = sub("coefficients", Coefficients)
    model: ModelOptions = sub("model", ModelOptions)
    duct: Duct = sub("duct", Duct)
    propeller: Propeller = sub("propeller", Propeller)
    actuator: ActuatorParams = sub("actuator", ActuatorParams)
    linear_sets: dict = table("linear_sets", LinearSet)
    linear_mass: LinearMass = sub("linear_mass", LinearMass)
    gain_sets: dict = table("gain_sets", GainSet)
    sensors: Sensors = sub("sensors", Sensors, default=Sensors())
    speed_loop: SpeedGains = sub("speed_loop", SpeedGains, default=SpeedGains())
    path: str = dataclasses.field(default="", compare=False, metadata={"key": None})

    @property
    def weight(self) -> float:
        """W = m g (N)."""
        return self.mass.m * self.water.g

    @property
    def buoyancy(self) -> float:
        """B = (m + net buoyancy) g (N)."""
        return (self.mass.m + self.hydrostatics.net_buoyancy) * self.water.g

    def _check(self) -> str:
        displaced = self.water.rho * self.geometry.volume
        carried = self.mass.m + self.hydrostatics.net_buoyancy
        if abs(displaced - carried) > 0.005 * carried:
            return (f"geometry.volume_m3 × water.rho_kgpm3 = {displaced:.1f} kg must equal "
                    f"mass.mass_kg + hydrostatics.net_buoyancy_kg = {carried:.1f} kg (±0.5 %)")
        return ""
