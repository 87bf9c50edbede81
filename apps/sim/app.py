"""Simulator app: reads DESIRED_RUDDER/ELEVATOR/THRUST, flies the plant, posts NAV_* and ACTUAL_*.

The plant is :mod:`vehicle.sim.plant` (nonlinear 6-DOF by default, or a linear parameter set); the
physics runs in fixed steps inside each app tick. Commands keep their last value; a command
that is out of range is clamped by the actuator (±15°) or to [0, 100] % of thrust.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bus.app import App, BaseConfig, Interface, VarSpec
from vehicle.model import frames
from vehicle.model.files import load_vehicle
from vehicle.model.propulsion import steady_speed
from vehicle.sim.plant import Noise, make_plant
from vehicle.sim.rounding import round6


@dataclass(frozen=True)
class NoiseConfig:
    """Sensor noise standard deviations."""

    angle_deg: float = field(default=0.0, metadata={"range": (0.0, 10.0), "units": "deg"})
    rate_deg_s: float = field(default=0.0, metadata={"range": (0.0, 10.0), "units": "deg/s"})
    depth_m: float = field(default=0.0, metadata={"range": (0.0, 5.0), "units": "m"})
    velocity_mps: float = field(default=0.0, metadata={"range": (0.0, 2.0), "units": "m/s"})
    position_m: float = field(default=0.0, metadata={"range": (0.0, 100.0), "units": "m"})


@dataclass(frozen=True)
class SimConfig(BaseConfig):
    """Simulator settings."""

    vehicle: str = field(default="caribou_extended",
                         metadata={"help": "vehicle name or path of a vehicle file"})
    model: str = field(default="nonlinear", metadata={"choices": ("nonlinear", "linear",
                                                                  "bench")})
    set: str = field(default="", metadata={"help": "linear parameter set (model: linear)"})
    physics_step: float = field(default=0.01, metadata={"range": (0.001, 0.1), "units": "s"})
    start_depth_m: float = field(default=0.0, metadata={"range": (0.0, 500.0), "units": "m"})
    start_heading_deg: float = field(default=0.0, metadata={"range": (0.0, 360.0),
                                                            "units": "deg"})
    start_speed_mps: float = field(default=-1.0, metadata={
        "range": (-1.0, 5.0), "units": "m/s", "help": "-1: the steady speed at start_thrust"})
    start_thrust_pct: float = field(default=0.0, metadata={"range": (0.0, 100.0), "units": "%"})
    start_x_m: float = 0.0
    start_y_m: float = 0.0
    faults: str = field(default="none", metadata={
        "help": "actuator fault preset of the vehicle file (none, field_faults)"})
    rudder_offset_deg: float | None = field(default=None, metadata={"range": (-15.0, 15.0),
                                                                    "units": "deg"})
    position_check: bool | None = None
    sensors: str = field(default="vehicle", metadata={
        "choices": ("vehicle", "ideal"),
        "help": "vehicle: the vehicle file's sensor model (rates, delay, duct angle); ideal: "
                "every NAV value fresh each tick, rates measured, duct angles posted"})
    roll_compensation: bool = False
    seed: int = field(default=0, metadata={"range": (0, 2**32 - 1)})
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    bench_amplitudes_deg: tuple[float, ...] = field(default=(10.0, 20.0, 30.0), metadata={
        "range": (0.0, 60.0), "units": "deg", "help": "model: bench, peak-to-peak"})
    bench_periods_s: tuple[float, ...] = field(default=(40.0, 20.0, 10.0, 5.0, 2.0, 1.0, 0.5),
                                               metadata={"range": (0.05, 1000.0), "units": "s"})
    bench_cycles: int = field(default=2, metadata={"range": (1, 1000)})
    command_timeout_s: float = field(default=3.0, metadata={
        "range": (0.0, 3600.0), "units": "s",
        "help": "a command older than this falls back to neutral (0): fail safe; 0 = hold"})

    def __post_init__(self) -> None:
        if self.model == "linear" and not self.set:
            raise ValueError("model: linear needs set: NAME (a linear parameter set)")


def _v(name: str, units: str, example: float, desc: str) -> VarSpec:
    return VarSpec(name, "double", units, example, desc)


NAV_VARS = (
    _v("NAV_X", "m", 12.0, "east of the datum"),
    _v("NAV_Y", "m", -3.5, "north of the datum"),
    _v("NAV_DEPTH", "m", 4.0, "depth, positive down"),
    _v("NAV_Z", "m", -4.0, "= -NAV_DEPTH"),
    _v("NAV_HEADING", "deg", 280.0, "[0, 360), clockwise from north"),
    _v("NAV_PITCH", "deg", 1.2, "nose-up positive"),
    _v("NAV_ROLL", "deg", 0.3, "starboard-down positive"),
    _v("NAV_SPEED", "m/s", 1.5, "speed through the water"),
    _v("NAV_YAW_RATE", "deg/s", 0.5, "positive when heading increases"),
    _v("NAV_PITCH_RATE", "deg/s", -0.1, "positive pitching nose up"),
    _v("NAV_ROLL_RATE", "deg/s", 0.0, "body roll rate"),
    _v("NAV_U", "m/s", 1.5, "body forward velocity (DVL)"),
    _v("NAV_V", "m/s", 0.02, "body starboard velocity (DVL)"),
    _v("NAV_W", "m/s", 0.01, "body downward velocity (DVL)"),
    _v("ACTUAL_RUDDER", "deg", -6.0, "duct rudder angle (zero offset included)"),
    _v("ACTUAL_ELEVATOR", "deg", 0.0, "duct elevator angle"),
    _v("ACTUAL_THRUST", "%", 58.0, "propeller command in use"),
)


class SimApp(App):
    """The Caribou vehicle simulator."""

    NAME = "sim"
    DESCRIPTION = "vehicle simulator: 6-DOF nonlinear Caribou or a linear plane-model set"
    Config = SimConfig
    INTERFACE = Interface(
        subscribes=(
            _v("DESIRED_RUDDER", "deg", 5.0, "commanded rudder (positive: heading increases)"),
            _v("DESIRED_ELEVATOR", "deg", 3.0, "commanded elevator (positive: nose up)"),
            _v("DESIRED_THRUST", "%", 58.0, "propeller command, 0-100"),
        ),
        publishes=NAV_VARS + (
            VarSpec("SIM_FAILSAFE", "string", "", "stale commands set to 0: DESIRED_THRUST",
                    "commands that timed out (fail safe), or cleared"),
            VarSpec("APPCAST", "string", "", "{...}", "status report"),
        ),
    )

    @classmethod
    def check_config(cls, config) -> None:
        """The vehicle loads and has the linear set and fault preset named."""
        cls._vehicle(config)

    @staticmethod
    def _vehicle(c):
        try:
            veh = load_vehicle(c.vehicle)
        except (OSError, ValueError) as exc:
            raise ValueError(f"vehicle: {exc}") from None
        if c.model == "linear" and c.set not in veh.linear_sets:
            raise ValueError(f"set: unknown linear set {c.set!r} in {veh.name} "
                             f"(known: {', '.join(veh.linear_sets)})")
        if c.faults != "none" and c.faults not in veh.actuator.presets:
            raise ValueError(f"faults: unknown preset {c.faults!r} in {veh.name} (known: none, "
                             f"{', '.join(veh.actuator.presets)})")
        return veh

    def on_start_up(self) -> None:
        c = self.config
        self.vehicle = self._vehicle(c)
        speed = c.start_speed_mps
        if speed < 0:
            speed = steady_speed(c.start_thrust_pct / 100.0, self.vehicle) if c.start_thrust_pct \
                else 0.0
        state0 = frames.initial_state(depth=c.start_depth_m, heading_deg=c.start_heading_deg,
                                      speed=speed, x=c.start_x_m, y=c.start_y_m)
        preset = None if c.faults == "none" else c.faults
        n = c.noise
        self.plant = make_plant(
            self.vehicle, c.model, set_name=c.set or None, state0=state0, h=c.physics_step,
            preset=preset, rudder_offset_deg=c.rudder_offset_deg,
            position_check=c.position_check, sensors=c.sensors == "vehicle",
            noise=Noise(n.angle_deg, n.rate_deg_s, n.depth_m, n.velocity_mps, n.position_m),
            roll_compensation=c.roll_compensation, amplitudes_deg=c.bench_amplitudes_deg,
            periods_s=c.bench_periods_s, cycles=c.bench_cycles)
        self.rng = np.random.default_rng(c.seed)
        round6([0.0])  # load the compiled rounding now (as the plant its step): not at tick 1
        self.cmd = {"DESIRED_RUDDER": 0.0, "DESIRED_ELEVATOR": 0.0,
                    "DESIRED_THRUST": c.start_thrust_pct}
        self.cmd_t: dict[str, float] = {}
        self.failsafe: list[str] = []
        self.dt = self.plant.h * max(1, round(1.0 / (c.app_tick * self.plant.h)))
        for v in self.INTERFACE.subscribes:
            self.register(v.name)
        self._last_t: float | None = None

    def on_new_mail(self, msgs) -> None:
        for m in msgs:
            if m.name in self.cmd and m.kind == "D":
                self.cmd[m.name] = float(m.value)
                self.cmd_t[m.name] = m.time

    def commands(self, t: float) -> dict[str, float]:
        """The commands in force at ``t``: stale ones (older than command_timeout_s) are 0."""
        limit = self.config.command_timeout_s
        out = dict(self.cmd)
        stale = [n for n, tc in self.cmd_t.items() if limit and t - tc > limit]
        for n in stale:
            out[n] = 0.0
        if stale != self.failsafe:
            self.failsafe = stale
            if stale:
                self.run_warning("FAILSAFE", f"stale commands set to 0: {', '.join(stale)}")
                self.notify("SIM_FAILSAFE", f"stale commands set to 0: {', '.join(stale)}")
            else:
                self.retract_run_warning("FAILSAFE")
                self.notify("SIM_FAILSAFE", "cleared")
        return out

    def iterate(self, t: float) -> None:
        cmd = self.commands(t)
        if self._last_t is not None:  # the physics advances one tick per iteration
            self.plant.step(self.dt, cmd["DESIRED_THRUST"] / 100.0,
                            frames.deflection_to_model(cmd["DESIRED_RUDDER"]),
                            frames.deflection_to_model(cmd["DESIRED_ELEVATOR"]))
        self._last_t = t
        nav = self.plant.nav(self.rng)
        # round(v, 6) of each (the posted values' decimals), compiled: the same doubles
        self.notify_many(zip(nav, round6(list(nav.values())), strict=True))

    def status(self) -> dict:
        return {"model": self.config.model, "sim_t": round(self.plant.t, 3),
                "commands": dict(self.cmd)}
