"""Helm app: flies the plan (:mod:`apps.helm.plan`) and keeps the vehicle safe.

Each tick it posts the goals, the loop enables and the step markers of the leg in progress;
HELM_UPDATE changes the goals of a leg live (:mod:`apps.helm.update`); too deep, a lost app,
stale navigation or stale goals from outside put it in ALLSTOP (thrust 0, loops off, fins 0).
The rules, the speed loop and the external legs are written out in docs/apps.md ("The helm").
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field

from apps.helm.audit import LegAudit
from apps.helm.external import external_problem
from apps.helm.plan import (
    EXTERNAL_GOALS,
    Command,
    External,
    Sequencer,
    parse_plan,
)
from bus.app import App, BaseConfig, Interface, VarSpec


@dataclass(frozen=True)
class HelmConfig(BaseConfig):
    """Helm settings."""

    plan: tuple = field(default=(), metadata={"parse": parse_plan,
                                              "help": "list of legs (see apps.helm.plan)"})
    max_depth_m: float = field(default=100.0, metadata={"range": (0.5, 6000.0), "units": "m"})
    nav_stale_s: float = field(default=2.0, metadata={"range": (0.05, 600.0), "units": "s"})
    nav_abort_s: float = field(default=30.0, metadata={
        "range": (0.1, 1e6), "units": "s",
        "help": "an all-stop for stale navigation that lasts this long aborts the mission "
                "(MISSION_DONE aborted), so a run whose navigation is gone ends; a shorter "
                "one ends when navigation returns"})
    required_apps: tuple[str, ...] = field(default=(), metadata={
        "help": "apps whose death is an all-stop (names on the bus)"})
    speed_app: str = field(default="", metadata={
        "help": "the speed loop's name on the bus (its DESIRED_THRUST is not a goal from "
                "outside); set by the mission when it has a speed app"})
    app_tick: float = field(default=10.0, metadata={"range": (0.01, 1000.0), "units": "Hz"})

    def __post_init__(self) -> None:
        if not self.plan:
            raise ValueError("plan: missing (a list of legs)")


def _b(x: bool) -> str:
    return "true" if x else "false"


class HelmApp(App):
    """Mission sequencer and safety supervisor."""

    NAME = "helm"
    DESCRIPTION = "helm: flies the mission plan, marks SYSID steps, all-stop on faults"
    Config = HelmConfig
    INTERFACE = Interface(
        subscribes=(
            VarSpec("HELM_UPDATE", "string", "", "heading=320,depth=6,thrust=60",
                    "change the current leg's goals (heading deg, depth m, thrust % or speed m/s)"),
            VarSpec("NAV_DEPTH", "double", "m", 4.0, "for settling, safety and staleness"),
            VarSpec("NAV_HEADING", "double", "deg", 280.0, "for settling"),
            VarSpec("DESIRED_HEADING", "double", "deg", 300.0,
                    "from outside, in external legs (checked for staleness)"),
            VarSpec("DESIRED_DEPTH", "double", "m", 5.0,
                    "from outside, in external legs (staleness, max depth)"),
            VarSpec("DESIRED_SPEED", "double", "m/s", 1.5,
                    "from outside, in external legs (or DESIRED_THRUST; staleness)"),
            VarSpec("DESIRED_THRUST", "double", "%", 58.0,
                    "from outside, in external legs (staleness; answered with 0 in ALLSTOP)"),
        ),
        publishes=(
            VarSpec("DESIRED_HEADING", "double", "deg", 280.0, "heading goal"),
            VarSpec("DESIRED_DEPTH", "double", "m", 4.0, "depth goal"),
            VarSpec("DESIRED_THRUST", "double", "%", 58.0, "propeller command"),
            VarSpec("DESIRED_SPEED", "double", "m/s", 1.5, "speed goal in speed_mps legs"),
            VarSpec("SPEED_CONTROL", "string", "", "true",
                    "speed loop enable (plans with speed or external legs)"),
            VarSpec("DESIRED_PITCH", "double", "deg", 20.0, "pitch goal in pitch_up legs"),
            VarSpec("DESIRED_RUDDER", "double", "deg", -10.0, "held rudder in rudder steps"),
            VarSpec("DESIRED_ELEVATOR", "double", "deg", 5.0, "held elevator in elevator steps"),
            VarSpec("HEADING_CONTROL", "string", "", "true", "heading loop enable"),
            VarSpec("DEPTH_CONTROL", "string", "", "true", "depth loop enable"),
            VarSpec("PITCH_CONTROL", "string", "", "true", "pitch loop enable"),
            VarSpec("SYSID_STEP", "string", "",
                    "event=start,plane=yaw,index=1,deflection_deg=-10,duration_s=10",
                    "identification step markers"),
            VarSpec("HELM_LEG", "string", "", "index=2,leg=hold,heading_deg=280,...",
                    "start of each leg"),
            VarSpec("HELM_STATE", "string", "", "DRIVE", "WAITING, DRIVE, DONE, ALLSTOP"),
            VarSpec("HELM_ALLSTOP", "string", "", "nav stale", "all-stop reason"),
            VarSpec("MISSION_DONE", "string", "", "true", "true, or aborted: reason"),
            VarSpec("APPCAST", "string", "", "{...}", "status report"),
        ),
    )

    def on_start_up(self) -> None:
        self.seq = Sequencer(self.config.plan)
        self.register("HELM_UPDATE")
        self.pending_updates: list = []
        self.update_counts = {"accepted": 0, "rejected": 0, "last": ""}
        self.nav: dict[str, float] = {}
        self.nav_t: dict[str, float] = {}
        self.state = ""
        self.allstop: str | None = None   # latched (mission aborted)
        self.holding: str | None = None   # an all-stop that ends with its cause
        self.dead: set[str] = set()
        self.lost_at: dict[str, float] = {}
        self.register("NAV_DEPTH")
        self.register("NAV_HEADING")
        #: external legs: the newest goal from outside, name -> (value, community time);
        #: written on the bus's thread (one dict store each), read in iterate
        self.outside: dict[str, tuple[float, float]] = {}
        self.outside_src: dict[str, str] = {}
        self.loop_thrust_t: float | None = None  # the speed loop's newest DESIRED_THRUST
        self.speed_on_since: float | None = None  # the speed loop enabled since (None: off)
        self.audit = LegAudit()
        self.external_drive = ""
        self._last_t: float | None = None
        self.uses_speed = bool(self.config.speed_app) or any(
            isinstance(leg, External) or leg.speed_mps is not None for leg in self.config.plan)
        self._post_lock = threading.Lock()  # the main thread and the answering thread post
        self._answer_at: float | None = None
        self._answer = threading.Event()
        if any(isinstance(leg, External) for leg in self.config.plan):
            if not self.community.frame_mode:
                threading.Thread(target=self._answer_loop, name="helm-answer",
                                 daemon=True).start()
            for name in EXTERNAL_GOALS:
                self.register(name, callback=self.on_goal)
        if self.config.required_apps:
            self.community.watch_alive(self._on_alive)

    def on_goal(self, m) -> None:
        """A goal posted by someone else (on Zenoh's thread): keep the newest; in ALLSTOP,
        answer a thrust at once with 0, stamped just after it (see the module docstring).

        Nothing here blocks: no lock, no post to Zenoh in real time.
        """
        if m.source == self.name:
            return
        if m.kind != "D":
            self.community.stats["rejected_goal_type"] += 1
            return
        if m.name == "DESIRED_THRUST" and m.source == self.config.speed_app:
            self.loop_thrust_t = m.time  # our speed loop's answer, not a goal from outside
            return
        if m.time >= self.outside.get(m.name, (0.0, -math.inf))[1]:
            self.outside[m.name] = (float(m.value), m.time)
            self.outside_src[m.name] = f"{m.source}:{m.aux}" if m.aux else m.source
        if m.name == "DESIRED_THRUST" and self.state == "ALLSTOP" and m.value != 0.0:
            t = math.nextafter(max(m.time, self.t), math.inf)
            if self.community.frame_mode:  # lockstep: into this tick's frame, no network
                self.community.notify("DESIRED_THRUST", 0.0, t)
            else:
                self._answer_at = t
                self._answer.set()

    def _answer_loop(self) -> None:
        while True:
            self._answer.wait()
            self._answer.clear()
            t, self._answer_at = self._answer_at, None
            if t is not None:
                with self._post_lock:
                    self.community.notify("DESIRED_THRUST", 0.0, t)

    def notify(self, name: str, value, aux: str = "") -> bool:
        with self._post_lock:  # never taken on Zenoh's thread: it cannot hang the app
            return super().notify(name, value, aux)

    def notify_many(self, items) -> int:
        with self._post_lock:
            return super().notify_many(items)

    def _external_problem(self, t: float, leg: External) -> tuple[str | None, bool | None]:
        """(reason, latch) of :func:`apps.helm.external.external_problem`; keeps the drive."""
        v = external_problem(t, leg, self.seq.index, self.seq.leg_t0, dict(self.outside),
                             self.outside_src, self.config.speed_app, self.speed_on_since,
                             self.loop_thrust_t, self.config.max_depth_m)
        self.external_drive = v.drive
        return v.problem, v.latch

    def _on_alive(self, app: str, alive: bool, _t: float) -> None:
        if app in self.config.required_apps:  # acted on in iterate (main thread)
            if alive:
                self.dead.discard(app)
            else:
                self.dead.add(app)

    def on_new_mail(self, msgs) -> None:
        for m in msgs:
            if m.name == "HELM_UPDATE":
                self.pending_updates.append(m)
            elif m.kind == "D" and m.time >= self.nav_t.get(m.name, -1e300):
                self.nav[m.name] = float(m.value)
                self.nav_t[m.name] = m.time

    def _set_state(self, s: str) -> None:
        if s != self.state:
            self.state = s
            self.notify("HELM_STATE", s)

    def _all_stop(self, reason: str, latch: bool) -> None:
        if latch and self.allstop is None:
            self.allstop = reason
            self.notify("MISSION_DONE", f"aborted: {reason}")
        if reason != self.holding:
            self.holding = reason
            self.run_warning("ALLSTOP", reason)
            self.notify("HELM_ALLSTOP", reason)
            self._end_open_step()
        self._set_state("ALLSTOP")
        self._post(Command(thrust_pct=0.0, rudder_deg=0.0, elevator_deg=0.0), goals=False)

    def _clear(self) -> None:
        if self.holding is not None:
            self.holding = None
            self.retract_run_warning("ALLSTOP")
            self.notify("HELM_ALLSTOP", "cleared")

    def _end_open_step(self) -> None:
        cmd = Command()
        self.seq._end_marker(cmd)
        for e in cmd.events:
            self.notify("SYSID_STEP", e)

    def _post(self, cmd: Command, goals: bool = True, speed_on: bool = False) -> None:
        if goals:
            if cmd.heading_deg is not None:
                self.notify("DESIRED_HEADING", cmd.heading_deg)
            if cmd.depth_m is not None:
                self.notify("DESIRED_DEPTH", cmd.depth_m)
            if cmd.speed_mps is not None:
                self.notify("DESIRED_SPEED", cmd.speed_mps)
                speed_on = True
        if not cmd.external and (cmd.speed_mps is None or not goals):
            self.notify("DESIRED_THRUST", cmd.thrust_pct)
        if self.uses_speed:
            if speed_on and self.speed_on_since is None:
                self.speed_on_since = self.t
            elif not speed_on:
                self.speed_on_since = None
            self.notify("SPEED_CONTROL", _b(speed_on))
        self.notify("HEADING_CONTROL", _b(cmd.heading_control))
        self.notify("DEPTH_CONTROL", _b(cmd.depth_control))
        self.notify("PITCH_CONTROL", _b(cmd.pitch_control))
        if cmd.rudder_deg is not None:
            self.notify("DESIRED_RUDDER", cmd.rudder_deg)
        if cmd.elevator_deg is not None:
            self.notify("DESIRED_ELEVATOR", cmd.elevator_deg)
        if cmd.pitch_deg is not None:
            self.notify("DESIRED_PITCH", cmd.pitch_deg)

    def _take_updates(self) -> None:
        """Apply the HELM_UPDATE texts received (in order); a bad one changes nothing."""
        import sys

        from apps.helm.update import apply_update, parse_update

        msgs, self.pending_updates = self.pending_updates, []
        for m in msgs:
            text = m.value if m.kind == "S" else repr(m.value)
            self.update_counts["last"] = text
            try:
                marker = apply_update(self.seq, parse_update(text, self.config.max_depth_m),
                                      self.config.speed_app)
            except ValueError as exc:  # ConfigError is a ValueError
                self.update_counts["rejected"] += 1
                self.run_warning("HELM_UPDATE", f"{text!r} from {m.source}: {exc}; "
                                 "nothing changed")
                continue
            self.update_counts["accepted"] += 1
            self.retract_run_warning("HELM_UPDATE")
            print(f"{self.name}: HELM_UPDATE {text!r} from {m.source} at t={self.t:.2f}: "
                  f"{marker}", file=sys.stderr, flush=True)
            self.notify("HELM_LEG", marker)

    def iterate(self, t: float) -> None:
        c = self.config
        self.audit.tick(t, self.holding if self.state == "ALLSTOP" else None)
        if self.pending_updates:
            self._take_updates()
        if self.allstop is not None:
            self._all_stop(self.allstop, latch=True)
            return
        over = self.seq.done  # the plan is done: apps leaving and nav ending are the run's end
        if self.dead and not over:
            self._all_stop(f"app lost: {', '.join(sorted(self.dead))}", latch=False)
            return
        if "NAV_DEPTH" not in self.nav_t:
            self._set_state("WAITING")
            self._post(Command(thrust_pct=0.0), goals=False)
            return
        age = t - self.nav_t["NAV_DEPTH"]
        if age > c.nav_stale_s + c.nav_abort_s and not over:
            self._all_stop(f"nav lost: no NAV_DEPTH for {age:.1f} s (nav_stale_s "
                           f"{c.nav_stale_s:g} + nav_abort_s {c.nav_abort_s:g})", latch=True)
            return
        if age > c.nav_stale_s and not over:
            self._all_stop("nav stale: no NAV_DEPTH for more than "
                           f"{c.nav_stale_s:g} s", latch=False)
            return
        if self.nav["NAV_DEPTH"] > c.max_depth_m:
            self._all_stop(f"depth {self.nav['NAV_DEPTH']:.2f} m beyond max_depth_m "
                           f"{c.max_depth_m:g}", latch=True)
            return
        was_done = self.seq.done
        cmd = self.seq.update(t, self.nav)
        for e in cmd.events:
            self.notify("SYSID_STEP", e)
        if cmd.leg_started:
            self.notify("HELM_LEG", cmd.leg_started)
        if self.seq.index != self.audit.index:  # a leg ended: was it flown?
            ended = self.audit.index
            why = self.audit.verdict(t, self.seq.legs[ended].leg) if ended >= 0 else None
            self.audit.start(self.seq.index, t)
            if why:
                self._all_stop(why, latch=True)
                return
        problem, latch = (self._external_problem(t, self.seq.leg) if cmd.external
                          else (None, False))
        if problem and latch is None:  # an external leg waiting for its first goals
            self._clear()
            self._set_state("WAITING")
            self._post(cmd)
            return
        if problem:
            self._all_stop(problem, latch=latch)
            return
        self._clear()
        if cmd.done:
            self._set_state("DONE")
            self._post(cmd, goals=False)
            if not was_done:
                self.notify("MISSION_DONE", "true")
            return
        self._set_state("DRIVE")
        self._post(cmd, speed_on=cmd.external and self.external_drive == "DESIRED_SPEED")

    def status(self) -> dict:
        leg = self.seq.leg
        g = self.seq.goals
        return {"state": self.state, "leg": f"{self.seq.index + 1}/{len(self.seq.legs)} "
                f"{leg.leg if leg else ''}", "allstop": self.allstop or self.holding,
                "goals": {"heading_deg": g.heading_deg, "depth_m": g.depth_m,
                          "thrust_pct": g.thrust_pct,
                          **({"speed_mps": g.speed_mps} if g.speed_mps is not None else {})},
                "updates": dict(self.update_counts)}
