"""Heading app: DESIRED_HEADING, NAV_HEADING, NAV_YAW_RATE → DESIRED_RUDDER.

Active while HEADING_CONTROL is true.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from apps.control_base import ControllerApp, ControllerConfig
from bus.app import Interface, VarSpec
from vehicle.control import HeadingPID
from vehicle.model import frames


@dataclass(frozen=True)
class HeadingConfig(ControllerConfig):
    """Heading controller settings."""

    max_rudder_deg: float = field(default=15.0, metadata={"range": (0.0, 15.0), "units": "deg"})


class HeadingApp(ControllerApp):
    """PID on the wrapped heading error, derivative on the measured yaw rate."""

    NAME = "heading"
    DESCRIPTION = "heading PID -> DESIRED_RUDDER (deflection = -PID, gains A1/A2/B or numbers)"
    Config = HeadingConfig
    LOOP = "heading"
    ENABLE = "HEADING_CONTROL"
    INPUTS = ("DESIRED_HEADING", "NAV_HEADING", "NAV_YAW_RATE")
    OUTPUT = "DESIRED_RUDDER"
    INTERFACE = Interface(
        subscribes=(
            VarSpec("DESIRED_HEADING", "double", "deg", 280.0, "heading goal, clockwise from N"),
            VarSpec("NAV_HEADING", "double", "deg", 281.5, "measured heading"),
            VarSpec("NAV_YAW_RATE", "double", "deg/s", 0.4, "measured yaw rate"),
            VarSpec("HEADING_CONTROL", "string", "", "true", "enable (true/false)"),
        ),
        publishes=(
            VarSpec("DESIRED_RUDDER", "double", "deg", 2.5, "rudder command, +/-15"),
            VarSpec("APPCAST", "string", "", "{...}", "status report"),
        ),
    )

    def make_law(self) -> None:
        self.law = HeadingPID(self.gains, math.radians(self.config.max_rudder_deg))

    def compute(self, dt: float) -> float:
        v = self.values
        psi_d = frames.psi_from_heading_deg(v["DESIRED_HEADING"])
        psi = frames.psi_from_heading_deg(v["NAV_HEADING"])
        r = frames.rate_to_model(v["NAV_YAW_RATE"])
        return frames.deflection_to_bus(self.law.update(psi_d, psi, r, dt))
