"""Pitch app: DESIRED_PITCH, NAV_PITCH, NAV_PITCH_RATE → DESIRED_ELEVATOR (while PITCH_CONTROL).

The derivative acts on the pitch error: the rate of the desired pitch (from the depth loop) is
estimated from successive DESIRED_PITCH values and the measured pitch rate subtracted. That is
the structure that reproduces the thesis's depth-loop poles (see :mod:`vehicle.design.analysis`).
``desired_rate_tau_s`` > 0 passes that estimated rate through a first-order low-pass
(:func:`vehicle.control.lowpass_step`): the finite difference of a noisy depth loop output over
one depth tick is mostly noise above the depth loop's bandwidth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from apps.control_base import ControllerApp, ControllerConfig
from bus.app import Interface, VarSpec
from vehicle.control import PitchPD, lowpass_step
from vehicle.model import frames


@dataclass(frozen=True)
class PitchConfig(ControllerConfig):
    """Pitch controller settings."""

    max_elevator_deg: float = field(default=15.0, metadata={"range": (0.0, 15.0),
                                                            "units": "deg"})
    desired_rate: bool = field(default=True, metadata={
        "help": "use the rate of DESIRED_PITCH in the derivative (error derivative)"})
    desired_rate_tau_s: float = field(default=0.0, metadata={
        "range": (0.0, 10.0), "units": "s",
        "help": "time constant of a first-order low-pass on that rate (0: none)"})


class PitchApp(ControllerApp):
    """PD on the pitch error (no integral, as the thesis's pitch loop)."""

    NAME = "pitch"
    DESCRIPTION = "pitch PD -> DESIRED_ELEVATOR (deflection = -PD, gains A1/A2/B or numbers)"
    Config = PitchConfig
    LOOP = "pitch"
    ENABLE = "PITCH_CONTROL"
    INPUTS = ("DESIRED_PITCH", "NAV_PITCH", "NAV_PITCH_RATE")
    OUTPUT = "DESIRED_ELEVATOR"
    INTERFACE = Interface(
        subscribes=(
            VarSpec("DESIRED_PITCH", "double", "deg", 2.0, "pitch goal, nose-up positive"),
            VarSpec("NAV_PITCH", "double", "deg", 1.5, "measured pitch"),
            VarSpec("NAV_PITCH_RATE", "double", "deg/s", 0.1, "measured pitch rate"),
            VarSpec("PITCH_CONTROL", "string", "", "true", "enable (true/false)"),
        ),
        publishes=(
            VarSpec("DESIRED_ELEVATOR", "double", "deg", -1.0, "elevator command, +/-15"),
            VarSpec("APPCAST", "string", "", "{...}", "status report"),
        ),
    )

    def make_law(self) -> None:
        self.law = PitchPD(self.gains, math.radians(self.config.max_elevator_deg))
        self._prev_desired: tuple[float, float] | None = None
        self.desired_rate = 0.0  # rad/s of θ_d

    def on_input(self, name: str, value: float, t: float) -> None:
        if name != "DESIRED_PITCH" or not self.config.desired_rate:
            return
        theta_d = frames.pitch_to_model(value)
        if self._prev_desired is not None and t > self._prev_desired[1]:
            dt = t - self._prev_desired[1]
            raw = (theta_d - self._prev_desired[0]) / dt
            self.desired_rate = lowpass_step(self.desired_rate, raw, dt,
                                             self.config.desired_rate_tau_s)
        self._prev_desired = (theta_d, t)

    def reset_law(self) -> None:
        self._prev_desired = None
        self.desired_rate = 0.0

    def compute(self, dt: float) -> float:
        v = self.values
        theta_d = frames.pitch_to_model(v["DESIRED_PITCH"])
        theta = frames.pitch_to_model(v["NAV_PITCH"])
        q = frames.rate_to_model(v["NAV_PITCH_RATE"])
        return frames.deflection_to_bus(self.law.update(theta_d, theta, q, self.desired_rate))
