"""Speed app: DESIRED_SPEED, NAV_SPEED → DESIRED_THRUST (while SPEED_CONTROL).

MOOS-IvP's helm (pHelmIvP, BHV_ConstantSpeed, BHV_Waypoint) asks for a speed in m/s; this app
turns it into the propeller command the simulator (or a vehicle) takes: the propeller model's
steady thrust for that speed (§4.5.2, :func:`vehicle.model.propulsion.thrust_for_speed`) as
feed-forward plus a PI on ``NAV_SPEED`` (:class:`vehicle.control.SpeedPI`), gains from the vehicle
file's ``speed_loop`` (``kp``, ``ki``, ``ki_limit`` override them). Like the other controllers
(:mod:`apps.control_base`) it posts nothing while SPEED_CONTROL is false (the helm enables it in
legs that give ``speed_mps`` and in external legs flown on DESIRED_SPEED) or while an input is
stale.
"""

from __future__ import annotations

from dataclasses import dataclass

from apps.control_base import ControllerApp, ControllerConfig
from bus.app import Interface, VarSpec
from vehicle.control import SpeedPI
from vehicle.model.propulsion import thrust_for_speed


@dataclass(frozen=True)
class SpeedConfig(ControllerConfig):
    """Speed controller settings (``gains`` is not used: the vehicle file's ``speed_loop``)."""


class SpeedApp(ControllerApp):
    """Propeller-model feed-forward plus a PI on the speed error."""

    NAME = "speed"
    DESCRIPTION = ("speed loop: DESIRED_SPEED (m/s) -> DESIRED_THRUST (%), propeller model "
                   "feed-forward + PI on NAV_SPEED (vehicle file speed_loop)")
    Config = SpeedConfig
    ENABLE = "SPEED_CONTROL"
    INPUTS = ("DESIRED_SPEED", "NAV_SPEED")
    OUTPUT = "DESIRED_THRUST"
    INTERFACE = Interface(
        subscribes=(
            VarSpec("DESIRED_SPEED", "double", "m/s", 1.5, "speed goal (pHelmIvP's units)"),
            VarSpec("NAV_SPEED", "double", "m/s", 1.45, "measured speed through the water"),
            VarSpec("SPEED_CONTROL", "string", "", "true", "enable (true/false)"),
        ),
        publishes=(
            VarSpec("DESIRED_THRUST", "double", "%", 60.0, "propeller command, 0-100"),
            VarSpec("APPCAST", "string", "", "{...}", "status report"),
        ),
    )

    @classmethod
    def check_config(cls, config) -> None:
        """The vehicle file loads; ``kd`` is refused (the loop is a PI)."""
        if config.kd is not None:
            raise ValueError("kd: the speed loop is a PI (kp, ki, ki_limit)")
        cls._gain_set(config)

    @classmethod
    def _gain_set(cls, c):
        veh = cls._vehicle(c)
        return veh, veh.speed_loop

    def make_law(self) -> None:
        veh = self.vehicle
        self.law = SpeedPI(self.gains, lambda u: thrust_for_speed(u, veh))

    def reset_law(self) -> None:
        self.law.reset()

    def compute(self, dt: float) -> float:
        v = self.values
        return 100.0 * self.law.update(v["DESIRED_SPEED"], v["NAV_SPEED"], dt)

    def status(self) -> dict:
        return {**super().status(), "gains": {"kp": self.gains.kp, "ki": self.gains.ki,
                                              "ki_limit": self.gains.ki_limit}}
