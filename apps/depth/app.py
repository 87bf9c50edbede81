"""Depth app: DESIRED_DEPTH, NAV_DEPTH → DESIRED_PITCH (while DEPTH_CONTROL)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from apps.control_base import ControllerApp, ControllerConfig
from bus.app import Interface, VarSpec
from vehicle.control import DepthPI
from vehicle.model import frames


@dataclass(frozen=True)
class DepthConfig(ControllerConfig):
    """Depth controller settings."""

    max_pitch_deg: float = field(default=15.0, metadata={
        "range": (0.0, 45.0), "units": "deg", "help": "bound on DESIRED_PITCH (MOOS maxpitch)"})


class DepthApp(ControllerApp):
    """PI on depth error (the outer loop around the pitch loop)."""

    NAME = "depth"
    DESCRIPTION = "depth PI -> DESIRED_PITCH (gains A1/A2/B or numbers; rad of pitch per m)"
    Config = DepthConfig
    LOOP = "depth"
    ENABLE = "DEPTH_CONTROL"
    INPUTS = ("DESIRED_DEPTH", "NAV_DEPTH")
    OUTPUT = "DESIRED_PITCH"
    INTERFACE = Interface(
        subscribes=(
            VarSpec("DESIRED_DEPTH", "double", "m", 4.0, "depth goal, positive down"),
            VarSpec("NAV_DEPTH", "double", "m", 3.9, "measured depth"),
            VarSpec("DEPTH_CONTROL", "string", "", "true", "enable (true/false)"),
        ),
        publishes=(
            VarSpec("DESIRED_PITCH", "double", "deg", -2.0, "pitch goal, nose-up positive"),
            VarSpec("APPCAST", "string", "", "{...}", "status report"),
        ),
    )

    def make_law(self) -> None:
        self.law = DepthPI(self.gains, math.radians(self.config.max_pitch_deg))

    def compute(self, dt: float) -> float:
        v = self.values
        theta_d = self.law.update(v["DESIRED_DEPTH"], v["NAV_DEPTH"], dt)
        return frames.pitch_to_bus(theta_d)
