"""The helm's mission plan: legs as frozen dataclasses and a pure sequencer (no bus).

Legs (``leg:`` names the kind; goals left out keep the previous leg's) are the classes of
:data:`LEG_KINDS`; docs/missions.md ("The plan") says what the helm does in each.
:class:`Sequencer` turns (time, navigation) into a :class:`Command` for each helm tick, with the
step markers to post.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from bus.config import ConfigError, from_mapping
from vehicle.model.frames import angle180


def _deg15(default: float = 0.0):
    return field(default=default, metadata={"range": (-15.0, 15.0), "units": "deg"})


@dataclass(frozen=True)
class Goals:
    """The navigation goals in force (bus units)."""

    heading_deg: float | None = field(default=None, metadata={"range": (0.0, 360.0),
                                                              "units": "deg"})
    depth_m: float | None = field(default=None, metadata={"range": (0.0, 1000.0), "units": "m"})
    thrust_pct: float | None = field(default=None, metadata={"range": (0.0, 100.0),
                                                             "units": "%"})
    speed_mps: float | None = field(default=None, metadata={
        "range": (0.0, 5.0), "units": "m/s",
        "help": "speed goal instead of thrust_pct (the speed app turns it into thrust)"})

    def _one_drive(self) -> None:
        if self.thrust_pct is not None and self.speed_mps is not None:
            raise ValueError("give thrust_pct (%) or speed_mps (m/s), not both")


@dataclass(frozen=True)
class Hold(Goals):
    """Hold heading and depth."""

    leg: str = "hold"
    duration_s: float | None = field(default=None, metadata={"range": (0.0, 1e6), "units": "s"})
    until: str = field(default="time", metadata={"choices": ("time", "settled", "forever")})
    tol_depth_m: float = field(default=0.1, metadata={"range": (0.0, 100.0), "units": "m"})
    tol_heading_deg: float = field(default=2.0, metadata={"range": (0.0, 180.0), "units": "deg"})
    settle_s: float = field(default=10.0, metadata={"range": (0.0, 1e5), "units": "s"})
    timeout_s: float = field(default=300.0, metadata={"range": (0.0, 1e6), "units": "s"})

    def __post_init__(self) -> None:
        self._one_drive()
        if self.until == "time" and self.duration_s is None:
            raise ValueError("hold needs duration_s (or until: settled, or until: forever)")
        if self.until == "forever" and self.duration_s is not None:
            raise ValueError("hold until: forever runs until the mission is stopped; leave out "
                             "duration_s")


@dataclass(frozen=True)
class RudderStep(Goals):
    """Open-loop rudder step (heading loop off)."""

    leg: str = "rudder_step"
    rudder_deg: float = _deg15()
    duration_s: float = field(default=10.0, metadata={"range": (0.1, 1e5), "units": "s"})


@dataclass(frozen=True)
class ElevatorStep(Goals):
    """Open-loop elevator step (depth and pitch loops off)."""

    leg: str = "elevator_step"
    elevator_deg: float = _deg15()
    duration_s: float = field(default=10.0, metadata={"range": (0.1, 1e5), "units": "s"})


@dataclass(frozen=True)
class Thrust(Goals):
    """A thrust change."""

    leg: str = "thrust"
    duration_s: float = field(default=0.0, metadata={"range": (0.0, 1e6), "units": "s"})

    def __post_init__(self) -> None:
        self._one_drive()
        if self.thrust_pct is None and self.speed_mps is None:
            raise ValueError("thrust needs thrust_pct (or speed_mps)")


@dataclass(frozen=True)
class PitchUp(Goals):
    """Depth loop off, pitch held nose up."""

    leg: str = "pitch_up"
    pitch_deg: float = field(default=20.0, metadata={"range": (-45.0, 45.0), "units": "deg"})
    duration_s: float = field(default=30.0, metadata={"range": (0.0, 1e5), "units": "s"})


@dataclass(frozen=True)
class Surface(Goals):
    """Thrust off; float up."""

    leg: str = "surface"
    duration_s: float = field(default=120.0, metadata={"range": (0.0, 1e5), "units": "s"})
    until_depth_m: float = field(default=0.2, metadata={"range": (0.0, 100.0), "units": "m"})


@dataclass(frozen=True)
class BenchTest(Goals):
    """Tailcone bench test: heading and pitch loops on (pitch held at ``pitch_deg``), depth
    loop off, thrust 0 unless given."""

    leg: str = "bench"
    pitch_deg: float = field(default=0.0, metadata={"range": (-45.0, 45.0), "units": "deg"})
    duration_s: float = field(default=60.0, metadata={"range": (0.0, 1e6), "units": "s"})


@dataclass(frozen=True)
class External(Goals):
    """Goals from outside: loops on, none of the helm's own goals or thrust."""

    leg: str = "external"
    duration_s: float = field(default=60.0, metadata={"range": (0.0, 1e6), "units": "s"})
    stale_s: float = field(default=2.0, metadata={
        "range": (0.05, 600.0), "units": "s",
        "help": "all-stop while a goal from outside is older than this"})
    wait_s: float = field(default=10.0, metadata={
        "range": (0.0, 600.0), "units": "s",
        "help": "wait this long for the first goals before the stale rule applies (no goals "
                "by then: the mission is aborted)"})

    def __post_init__(self) -> None:
        given = [k for k in ("heading_deg", "depth_m", "thrust_pct", "speed_mps")
                 if getattr(self, k) is not None]
        if given:
            raise ValueError(f"external takes its goals from the bus; {', '.join(given)} "
                             "cannot be set here")


#: The goals an ``external`` leg takes from the bus: heading, depth, and speed or thrust.
EXTERNAL_GOALS = ("DESIRED_HEADING", "DESIRED_DEPTH", "DESIRED_SPEED", "DESIRED_THRUST")
#: Of those, the ones that drive the propeller (exactly one of them from outside).
EXTERNAL_DRIVES = ("DESIRED_SPEED", "DESIRED_THRUST")

LEG_KINDS: dict[str, type] = {"bench": BenchTest, "hold": Hold, "rudder_step": RudderStep,
                              "elevator_step": ElevatorStep, "thrust": Thrust,
                              "pitch_up": PitchUp, "surface": Surface, "external": External}


def parse_plan(items: Any, source: str = "plan", path: tuple = ()) -> tuple:
    """Legs from a list of mappings; :class:`ConfigError` names ``plan[i].key``."""
    if not isinstance(items, (list, tuple)) or not items:
        raise ConfigError(f"{source}: expected a non-empty list of legs", path)
    legs = []
    for i, item in enumerate(items):
        where = f"{source}[{i}]"
        if not isinstance(item, dict) or "leg" not in item:
            raise ConfigError(f"{where}: expected a mapping with 'leg: KIND' "
                              f"({', '.join(LEG_KINDS)})", (*path, i))
        kind = item["leg"]
        if not isinstance(kind, str) or kind not in LEG_KINDS:
            raise ConfigError(f"{where}: leg: unknown kind {kind!r} (known: "
                              f"{', '.join(LEG_KINDS)})", (*path, i, "leg"))
        leg = from_mapping(LEG_KINDS[kind], item, where, (*path, i))
        try:
            leg._one_drive()
        except ValueError as exc:
            raise ConfigError(f"{where}: {exc}", (*path, i, "speed_mps")) from None
        legs.append(leg)
    return tuple(legs)


@dataclass
class Command:
    """What the helm posts this tick (bus units; None = do not post)."""

    heading_deg: float | None = None
    depth_m: float | None = None
    thrust_pct: float = 0.0
    #: A speed goal (m/s) instead of thrust: posted as DESIRED_SPEED for the speed loop.
    speed_mps: float | None = None
    heading_control: bool = False
    depth_control: bool = False
    pitch_control: bool = False
    rudder_deg: float | None = None
    elevator_deg: float | None = None
    pitch_deg: float | None = None
    events: list[str] = field(default_factory=list)
    leg_started: str | None = None
    done: bool = False
    #: An ``external`` leg: post neither goals nor thrust (someone else does).
    external: bool = False


#: Tolerance of time comparisons (s): ticks are sums of floats.
_EPS = 1e-6


class Sequencer:
    """Flies a plan leg by leg.

    Parameters
    ----------
    legs : tuple
        From :func:`parse_plan`.
    initial : Goals
        Goals before the first leg (defaults for heading/depth/thrust).
    """

    def __init__(self, legs: tuple, initial: Goals = Goals()) -> None:
        self.legs = legs
        self.goals = initial
        self.index = -1
        self.leg_t0 = 0.0
        self.settled_since: float | None = None
        self.step_count = {"yaw": 0, "pitch": 0}
        self.done = False
        #: Live goal changes accepted (:mod:`apps.helm.update`).
        self.updates = 0

    @property
    def leg(self):
        """The leg in progress (None before the start and after the end)."""
        return self.legs[self.index] if 0 <= self.index < len(self.legs) else None

    def _start(self, i: int, t: float, cmd: Command) -> None:
        if self.leg is not None:
            self._end_marker(cmd)
        self.index = i
        self.leg_t0 = t
        self.settled_since = None
        if i >= len(self.legs):
            self.done = True
            return
        leg = self.legs[i]
        over = {k: getattr(leg, k) for k in ("heading_deg", "depth_m", "thrust_pct", "speed_mps")
                if getattr(leg, k) is not None}
        if "speed_mps" in over:  # one drive at a time: a speed goal replaces the thrust
            over["thrust_pct"] = None
        elif "thrust_pct" in over:
            over["speed_mps"] = None
        self.goals = replace(self.goals, **over)
        g = self.goals
        cmd.leg_started = (f"index={i + 1},leg={leg.leg},heading_deg={g.heading_deg},"
                           f"depth_m={g.depth_m},thrust_pct={g.thrust_pct}")
        if g.speed_mps is not None:
            cmd.leg_started += f",speed_mps={g.speed_mps:g}"
        if isinstance(leg, External):
            cmd.leg_started = (f"index={i + 1},leg=external,goals=bus,stale_s={leg.stale_s:g},"
                               f"wait_s={leg.wait_s:g}")
        if isinstance(leg, (RudderStep, ElevatorStep)):
            plane = "yaw" if isinstance(leg, RudderStep) else "pitch"
            self.step_count[plane] += 1
            defl = leg.rudder_deg if plane == "yaw" else leg.elevator_deg
            cmd.events.append(f"event=start,plane={plane},index={self.step_count[plane]},"
                              f"deflection_deg={defl:g},duration_s={leg.duration_s:g}")

    def _end_marker(self, cmd: Command) -> None:
        leg = self.leg
        if isinstance(leg, (RudderStep, ElevatorStep)):
            plane = "yaw" if isinstance(leg, RudderStep) else "pitch"
            cmd.events.append(f"event=end,plane={plane},index={self.step_count[plane]}")

    def _finished(self, leg, t: float, nav: dict[str, float]) -> bool:
        el = t - self.leg_t0
        if isinstance(leg, Hold):
            if leg.until == "forever":
                return False
            if leg.until == "time":
                return el >= leg.duration_s - _EPS
            ok = True
            if self.goals.depth_m is not None and "NAV_DEPTH" in nav:
                ok &= abs(nav["NAV_DEPTH"] - self.goals.depth_m) <= leg.tol_depth_m
            if self.goals.heading_deg is not None and "NAV_HEADING" in nav:
                ok &= abs(angle180(nav["NAV_HEADING"] - self.goals.heading_deg)) \
                    <= leg.tol_heading_deg
            if not ok:
                self.settled_since = None
            elif self.settled_since is None:
                self.settled_since = t
            settled = (self.settled_since is not None
                       and t - self.settled_since >= leg.settle_s - _EPS)
            return settled or el >= leg.timeout_s - _EPS
        if isinstance(leg, Surface):
            return el >= leg.duration_s - _EPS or nav.get("NAV_DEPTH", 1e9) < leg.until_depth_m
        return el >= leg.duration_s - _EPS

    def update(self, t: float, nav: dict[str, float]) -> Command:
        """The command for community time ``t`` given the latest navigation values (bus units)."""
        cmd = Command()
        if self.index < 0:
            self._start(0, t, cmd)
        while not self.done and self._finished(self.leg, t, nav):
            self._start(self.index + 1, t, cmd)
        g = self.goals
        cmd.heading_deg, cmd.depth_m = g.heading_deg, g.depth_m
        cmd.thrust_pct = g.thrust_pct or 0.0
        cmd.speed_mps = g.speed_mps
        if self.done:
            cmd.speed_mps = None
            cmd.done = True
            cmd.thrust_pct = 0.0
            cmd.rudder_deg = cmd.elevator_deg = 0.0
            return cmd
        leg = self.leg
        cmd.heading_control = cmd.depth_control = cmd.pitch_control = True
        if isinstance(leg, RudderStep):
            cmd.heading_control = False
            cmd.rudder_deg = leg.rudder_deg
        elif isinstance(leg, ElevatorStep):
            cmd.depth_control = cmd.pitch_control = False
            cmd.elevator_deg = leg.elevator_deg
        elif isinstance(leg, (PitchUp, BenchTest)):
            cmd.depth_control = False
            cmd.pitch_deg = leg.pitch_deg
        elif isinstance(leg, Surface):
            cmd.depth_control = cmd.pitch_control = False
            cmd.thrust_pct = 0.0
            cmd.speed_mps = None
            cmd.elevator_deg = 0.0
        elif isinstance(leg, External):
            cmd.external = True
            cmd.heading_deg = cmd.depth_m = cmd.speed_mps = None
        return cmd
