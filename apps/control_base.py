"""Shared glue of the three controller apps (heading, pitch, depth): pMarinePID's habits.

A controller app stores its inputs in ``on_new_mail`` (latest value and time of each; older
or out-of-order messages are ignored), and in ``iterate``:

- publishes nothing while its enable variable (``HEADING_CONTROL`` …) is false, and forgets its
  integral so that it starts clean when enabled again;
- publishes nothing, and raises the run warning ``PID_STALE``, while any input is older than
  ``stale_s`` seconds of community time (or has never arrived); recovers by itself when fresh
  data returns;
- otherwise converts the bus values once (:mod:`vehicle.model.frames`), calls the pure control law
  (:mod:`vehicle.control`) and posts the output in bus units.

Gains come from a gain set of the vehicle file by name (``gains: A1``) or as numbers
(``kp``, ``kd``, ``ki``, ``ki_limit`` override single values).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from bus.app import App, BaseConfig
from vehicle.model.files import load_vehicle


@dataclass(frozen=True)
class ControllerConfig(BaseConfig):
    """Settings every controller app has."""

    vehicle: str = field(default="caribou_extended", metadata={"help": "for gain sets"})
    gains: str = field(default="A1", metadata={"help": "gain set of the vehicle file (T10.1)"})
    kp: float | None = field(default=None, metadata={"range": (0.0, 100.0)})
    kd: float | None = field(default=None, metadata={"range": (0.0, 100.0)})
    ki: float | None = field(default=None, metadata={"range": (0.0, 100.0)})
    ki_limit: float | None = field(default=None, metadata={"range": (0.0, 10.0), "units": "rad"})
    stale_s: float = field(default=2.0, metadata={"range": (0.05, 600.0), "units": "s",
                                                  "help": "inputs older than this stop output"})
    start_enabled: bool = field(default=False, metadata={"help": "enabled before the helm says"})


def truthy(value) -> bool | None:
    """The boolean an enable message carries ("true"/"false", "on"/"off", 1/0), else None."""
    if isinstance(value, float):
        return value != 0.0
    if isinstance(value, str):
        v = value.strip().lower()
        if v in ("true", "on", "yes", "1"):
            return True
        if v in ("false", "off", "no", "0"):
            return False
    return None


class ControllerApp(App):
    """Base of the controller apps; subclasses set the class attributes and :meth:`compute`."""

    LOOP = "heading"          #: key of the gain set (GainSet.heading / .pitch / .depth)
    ENABLE = "HEADING_CONTROL"
    INPUTS: tuple[str, ...] = ()
    OUTPUT = "DESIRED_RUDDER"

    @classmethod
    def check_config(cls, config) -> None:
        """The vehicle file loads and names the gain set."""
        cls._gain_set(config)

    @staticmethod
    def _vehicle(c):
        """The vehicle file of config ``c``; a file that does not load is a ValueError."""
        try:
            return load_vehicle(c.vehicle)
        except (OSError, ValueError) as exc:
            raise ValueError(f"vehicle: {exc}") from None

    @classmethod
    def _gain_set(cls, c):
        veh = cls._vehicle(c)
        if c.gains not in veh.gain_sets:
            raise ValueError(f"gains: unknown gain set {c.gains!r} in {veh.name} "
                             f"(known: {', '.join(veh.gain_sets)})")
        return veh, getattr(veh.gain_sets[c.gains], cls.LOOP)

    def on_start_up(self) -> None:
        c = self.config
        veh, g = self._gain_set(c)
        over = {k: getattr(c, k) for k in ("kp", "kd", "ki", "ki_limit")
                if getattr(c, k) is not None}
        self.gains = replace(g, **over)
        self.vehicle = veh
        self.values: dict[str, float] = {}
        self.times: dict[str, float] = {}
        self.enabled = c.start_enabled
        self.outputs = 0
        self.rejected_inputs = 0
        self._last_iter: float | None = None
        for name in (*self.INPUTS, self.ENABLE):
            self.register(name)
        self.make_law()

    def make_law(self) -> None:
        """Create the control law object(s) from ``self.gains``."""
        raise NotImplementedError

    def reset_law(self) -> None:
        """Forget the law's integral state."""
        self.law.reset()

    def on_new_mail(self, msgs) -> None:
        for m in msgs:
            if m.name == self.ENABLE:
                on = truthy(m.value)
                if on is None:
                    self.rejected_inputs += 1
                    self.run_warning("bad_enable", f"{m.name}={m.value!r} is not true/false")
                    continue
                if on and not self.enabled:
                    self.reset_law()
                self.enabled = on
            elif m.name in self.INPUTS:
                if m.kind != "D":
                    self.rejected_inputs += 1
                    continue
                if m.time < self.times.get(m.name, -1e300):
                    continue  # older than what we hold
                self.values[m.name] = float(m.value)
                self.times[m.name] = m.time
                self.on_input(m.name, float(m.value), m.time)

    def on_input(self, name: str, value: float, t: float) -> None:
        """Hook for inputs whose history matters (e.g. the rate of a desired value)."""

    def iterate(self, t: float) -> None:
        dt = 0.0 if self._last_iter is None else t - self._last_iter
        self._last_iter = t
        if not self.enabled:
            self.retract_run_warning("PID_STALE")
            return
        stale = [n for n in self.INPUTS
                 if n not in self.times or t - self.times[n] > self.config.stale_s]
        if stale:
            self.run_warning("PID_STALE", f"stale or missing input: {', '.join(stale)}")
            self.reset_law()
            return
        self.retract_run_warning("PID_STALE")
        out = self.compute(dt)
        if out == out:  # never post NaN
            self.notify(self.OUTPUT, round(out, 6))
            self.outputs += 1

    def compute(self, dt: float) -> float:
        """The output in bus units from ``self.values``; ``dt`` is the time since the last tick."""
        raise NotImplementedError

    def status(self) -> dict:
        return {"enabled": self.enabled, "outputs": self.outputs, "gains": self.config.gains,
                "rejected_inputs": self.rejected_inputs}
