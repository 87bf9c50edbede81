"""The app base class: configuration, tick loop, mail, status report, interface, shutdown.

An app subclasses :class:`App`, sets ``NAME``, ``Config`` (a frozen dataclass, see
:mod:`bus.config`) and ``INTERFACE`` (its variables as data), and overrides

- ``on_start_up()``: register for variables (config is already validated in ``self.config``);
- ``on_new_mail(msgs)``: store inputs, reject stale or malformed ones — no computation;
- ``iterate(t)``: compute (pure code elsewhere) and ``notify``.

Every ``appcast_interval`` seconds the app posts ``APPCAST`` (JSON text): iterations, mail and
rejection counts, config and run warnings (MOOS AppCast style), and with the real-time clock
how it keeps its ticks (``ticks``: late and skipped ticks, the worst lateness; :mod:`bus.ticks`).
Running an app as its own process (the command line, signals, the real-time and lockstep loops)
is :mod:`bus.process`.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass, field
from typing import Any, ClassVar

from bus.member import Member
from bus.ticks import TickTiming
from bus.wire import Message


@dataclass(frozen=True)
class VarSpec:
    """One variable of an app's interface: name, type, units, example value, meaning."""

    name: str
    type: str  # "double" | "string" | "binary"
    units: str = ""
    example: Any = None
    description: str = ""


@dataclass(frozen=True)
class Interface:
    """What an app subscribes to and publishes."""

    subscribes: tuple[VarSpec, ...] = ()
    publishes: tuple[VarSpec, ...] = ()

    def as_dict(self) -> dict[str, list[dict[str, Any]]]:
        """Plain data for ``--interface --json`` and the README table."""
        return {"subscribes": [asdict(v) for v in self.subscribes],
                "publishes": [asdict(v) for v in self.publishes]}


@dataclass(frozen=True)
class BaseConfig:
    """Settings every app has."""

    app_tick: float = field(default=10.0, metadata={"range": (0.01, 1000.0), "units": "Hz",
                                                    "help": "iterations per community second"})
    appcast_interval: float = field(default=1.0, metadata={"range": (0.0, 3600.0), "units": "s",
                                                           "help": "APPCAST period (0 = off)"})


class App:
    """Base class of every app (see the module docstring)."""

    NAME: ClassVar[str] = "app"
    Config: ClassVar[type] = BaseConfig
    INTERFACE: ClassVar[Interface] = Interface()
    DESCRIPTION: ClassVar[str] = ""
    #: Lockstep: deliver the mail in :meth:`after_tick`'s turn instead of before ``iterate``
    #: (for an app whose posts never depend on its mail, such as the logger: the clock then
    #: need not wait for it to read the tick's mail).
    MAIL_AFTER_TICK: ClassVar[bool] = False

    def __init__(self, config: Any, community: Member, name: str | None = None) -> None:
        self.config = config
        self.community = community
        self.name = name or self.NAME
        self.t = 0.0
        self.iterations = 0
        self.mail_count = 0
        self.config_warnings: list[str] = []
        self.run_warnings: dict[str, str] = {}
        self._last_appcast = -1e18
        self._lockstep_t = 0.0  # the last lockstep tick (s)
        #: Wall-clock epoch (s) of community time 0 (set by :func:`bus.process.run_app`).
        self.time_origin = time.time()
        #: The real-time clock's warp (community s per wall s; set by :func:`run_app`).
        self.warp = 1.0
        #: Real time: how the app keeps its ticks (set by the real-time loop; None in
        #: lockstep, where the clock waits for the app).
        self.tick_timing: TickTiming | None = None

    # -- hooks ---------------------------------------------------------------------------
    @classmethod
    def check_config(cls, config: Any) -> None:
        """Checks beyond the dataclass (files exist, names resolve); raise ValueError.

        Called before any session is opened (by :func:`bus.process.run_app` and by the
        launcher), so that a bad configuration starts no process.
        """

    def on_start_up(self) -> None:
        """Register for variables; called once the session is open."""

    def on_new_mail(self, msgs: list[Message]) -> None:
        """Store inputs (messages arrive sorted by time)."""

    def iterate(self, t: float) -> None:
        """Do one tick's work at community time ``t`` (s)."""

    def on_shutdown(self) -> None:
        """Called once before the session closes (SIGTERM, SIGINT or end of run)."""

    def after_tick(self) -> None:
        """Work that posts nothing, done after the tick's posts are sent (e.g. writing logs).

        In lockstep it runs on the main thread while the community goes on with the next
        tick, off the clock's critical path; the app's next :meth:`step` waits for it. With
        the real-time clock it runs right after each step. It must not ``notify``.
        """

    def status(self) -> dict[str, Any]:
        """Extra app-specific fields for the APPCAST report."""
        return {}

    # -- helpers -------------------------------------------------------------------------
    def notify(self, name: str, value: float | str | bytes, aux: str = "") -> bool:
        """Post a variable at the current community time."""
        return self.community.notify(name, value, self.t, aux)

    def notify_many(self, items) -> int:
        """Post each ``(name, value)`` of ``items`` (doubles, mostly) at the current community
        time, in order (:meth:`bus.member.Member.notify_many`); returns how many were posted."""
        return self.community.notify_many(items, self.t)

    def register(self, pattern: str, **kw: Any) -> None:
        """Register for a variable name or pattern (see
        :meth:`bus.community.Community.register`)."""
        self.community.register(pattern, **kw)

    def run_warning(self, key: str, text: str) -> None:
        """Raise (or update) a run warning shown in APPCAST until retracted."""
        if self.run_warnings.get(key) != text:
            print(f"{self.name}: warning: {text}", file=sys.stderr, flush=True)
        self.run_warnings[key] = text

    def retract_run_warning(self, key: str) -> None:
        """Retract a run warning once its cause is gone."""
        self.run_warnings.pop(key, None)

    def appcast(self) -> dict[str, Any]:
        """The status report posted as ``APPCAST``."""
        st = self.community.stats
        return {
            "app": self.name,
            "t": self.t,
            "iterations": self.iterations,
            "mail": self.mail_count,
            "sent": st.get("sent", 0),
            "rejected": {k[9:]: v for k, v in st.items() if k.startswith("rejected_")},
            "config_warnings": list(self.config_warnings),
            "run_warnings": dict(self.run_warnings),
            **({"ticks": self.tick_timing.as_dict()} if self.tick_timing else {}),
            **self.status(),
        }

    # -- one step ------------------------------------------------------------------------
    @property
    def lockstep_deferred(self) -> bool:
        """Lockstep: whether this app has work after its tick's frame is sent (its mail
        taken after the tick, or an :meth:`after_tick`)."""
        return self.MAIL_AFTER_TICK or type(self).after_tick is not App.after_tick

    def lockstep_tick(self, t: float, dt: float) -> list:
        """One lockstep tick at ``t`` (s), ticks of ``dt`` s: the mail posted before the tick
        (unless ``MAIL_AFTER_TICK``), :meth:`step`; returns the tick's frame of posts. The one
        implementation of an app's tick, for processes (:mod:`bus.process`) and in one
        process (:mod:`bus.local`)."""
        com = self.community
        self._lockstep_t = t
        self.step(t, [] if self.MAIL_AFTER_TICK else com.fetch_mail(until=t - dt / 2))
        return com.take_frame()

    def lockstep_after(self, dt: float) -> None:
        """The work of a lockstep tick after its frame is sent: with ``MAIL_AFTER_TICK`` the
        mail posted before that tick, then :meth:`after_tick`."""
        if self.MAIL_AFTER_TICK:
            msgs = self.community.fetch_mail(until=self._lockstep_t - dt / 2)
            if msgs:
                self.mail_count += len(msgs)
                self.on_new_mail(msgs)
        self.after_tick()

    def step(self, t: float, msgs: list[Message]) -> None:
        """Deliver ``msgs`` and iterate at ``t``; post APPCAST when due."""
        self.t = t
        if msgs:
            self.mail_count += len(msgs)
            self.on_new_mail(msgs)
        self.iterate(t)
        self.iterations += 1
        ci = getattr(self.config, "appcast_interval", 0.0)
        if ci and t - self._last_appcast >= ci:
            self._last_appcast = t
            self.notify("APPCAST", json.dumps(self.appcast(), default=str))
