"""Logger app (pLogger's role): records every variable to a MOOS ``.alog`` and a Rerun ``.rrd``.

The ``.alog`` is written in whole lines straight to the kernel, each tick's mail in one write
(a killed logger leaves whole lines only, up to its last line); the ``.rrd`` is streamed in the
layout of :mod:`apps.logger.recording` (a clean stop writes its footer). On SIGTERM/SIGINT the
logger first takes every message still queued, writes it to both files, then closes them.

MOOS time, as pLogger: the ``.alog``'s ``LOGSTART`` is the MOOS time of community time 0, the
epoch of time 0 times the warp (MOOS time is wall time × ``MOOSTimeWarp``), so a pLogger log of
the same run lines up with ours by it (lockstep runs have no wall clock: the epoch of the run's
start). Nothing in the ``.alog`` is before ``LOGSTART`` (MOOS-IvP's readers drop such lines): a
message stamped before time 0 (a MOOS value relayed with its MOOS time, posted before the
mission began) is written at the time it reached the logger (0 at the earliest) with its own
time kept in the source's aux, ``src:aux;t=-25.900``; APPCAST counts them (``before_t0``). The
``.rrd`` keeps every message at its own time.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from bus.app import App, BaseConfig, Interface, VarSpec
from bus.logs.alog.write import AlogWriter


@dataclass(frozen=True)
class LoggerConfig(BaseConfig):
    """Logger settings."""

    out_dir: str = field(default=".", metadata={"help": "run folder for the log files"})
    stem: str = field(default="run", metadata={"help": "file name without extension"})
    rrd: bool = field(default=True, metadata={"help": "also write the Rerun recording"})
    viewer_url: str | None = field(default=None, metadata={
        "help": "also stream to a running Rerun viewer (rerun+http://127.0.0.1:9876/proxy; "
                "auv launch --view starts one and sets this); a viewer that does not answer "
                "stops the live view only, reported in APPCAST"})
    patterns: tuple[str, ...] = ("*",)
    rrd_flush_s: float = field(default=1.0, metadata={
        "range": (0.05, 60.0), "units": "s",
        "help": "wall time between .rrd sends: each send adds a chunk per variable, and the "
                "file's footer index (held in memory) grows with the chunks; a killed logger "
                "loses up to this much of the .rrd (never of the .alog)"})
    app_tick: float = field(default=20.0, metadata={"range": (0.01, 1000.0), "units": "Hz"})


class LoggerApp(App):
    """Registers for everything and writes it down."""

    NAME = "logger"
    DESCRIPTION = "logger: every variable to .alog (pLogger layout) and .rrd (Rerun)"
    Config = LoggerConfig
    MAIL_AFTER_TICK = True  # it posts nothing that depends on its mail
    INTERFACE = Interface(
        subscribes=(VarSpec("*", "any", "", None, "every variable of the community"),),
        publishes=(
            VarSpec("LOGGER_DIRECTORY", "string", "", "runs/rudder_steps-1", "the run folder"),
            VarSpec("APPCAST", "string", "", "{...}", "status report"),
        ),
    )

    @classmethod
    def check_config(cls, config) -> None:
        """The viewer URL, if any, is one Rerun takes (``viewer_url: ...``)."""
        if config.viewer_url is not None:
            from apps.logger.viewer import viewer_address

            try:
                viewer_address(config.viewer_url)
            except ValueError as exc:
                raise ValueError(f"viewer_url: {exc}") from None

    def on_start_up(self) -> None:
        from apps.logger import recording  # Rerun: imported here, not by the launcher
        from apps.logger.viewer import ViewerFeed

        c = self.config
        out = Path(c.out_dir)
        out.mkdir(parents=True, exist_ok=True)
        self.alog_path = out / f"{c.stem}.alog"
        self.alog: AlogWriter | None = None  # opened at the first tick: LOGSTART is time 0,
        # which the launcher may set only once every app is up (bus.clock.wait_origin)
        run_id = f"{self.community.community}-{c.stem}"
        self.rec = recording.open(out / f"{c.stem}.rrd", run_id=run_id,
                                  buffer_s=c.rrd_flush_s) if c.rrd else None
        # the live view is a stream of its own: the files are the same with or without it
        self.view = ViewerFeed(c.viewer_url, run_id, buffer_s=min(c.rrd_flush_s, 0.5)) \
            if c.viewer_url else None
        self._viewer_warning()
        self.logged = 0
        self.before_t0 = 0
        self._pending: list = []  # this tick's mail, written by after_tick
        self._early: dict[int, float] = {}  # id of a message stamped before 0 -> arrival time
        for p in c.patterns:
            self.register(p, allow_nonfinite=True)
        self.notify("LOGGER_DIRECTORY", str(out))

    def on_new_mail(self, msgs) -> None:
        self._pending.extend(msgs)
        self.logged += len(msgs)
        if not msgs or msgs[0].time >= 0.0:
            return  # the mail is sorted by time: nothing stamped before 0 (the common case)
        for m in msgs:
            if m.time < 0.0:
                now = self.t if self.community.frame_mode else \
                    (time.time() - self.time_origin) * self.warp
                self._early[id(m)] = max(0.0, now)

    def _alog_item(self, m) -> tuple:
        if m.time >= 0.0:
            return (m.name, m.time, m.value, m.source, m.aux or None)
        t = self._early.pop(id(m), 0.0)
        aux = f"{m.aux};t={m.time:.3f}" if m.aux else f"t={m.time:.3f}"
        self.before_t0 += 1
        return (m.name, t, m.value, m.source, aux)

    def after_tick(self) -> None:
        """Write the tick's mail to both files (after the tick: off the lockstep's path)."""
        msgs, self._pending = self._pending, []
        if self.alog is None:
            self.alog = AlogWriter(self.alog_path, logstart=self.time_origin * self.warp)
        if self._early:
            self.alog.write_many([self._alog_item(m) for m in msgs])
        else:  # nothing stamped before time 0 (every message but a relayed MOOS one's)
            self.alog.write_many([(m.name, m.time, m.value, m.source, m.aux or None)
                                  for m in msgs])
        if self.rec is None and self.view is None:
            return
        items = [(m.name, m.time, m.value, f"{m.source}:{m.aux}" if m.aux else m.source)
                 for m in msgs]
        if self.rec is not None:
            self.rec.log_many(items)
        if self.view is not None:
            self.view.log_many(items, items[-1][1] if items else 0.0)
            self._viewer_warning()

    def _viewer_warning(self) -> None:
        if self.view is not None and self.view.problem:
            self.run_warning("viewer", self.view.problem)

    def on_shutdown(self) -> None:
        self.on_new_mail(self.community.fetch_mail())  # everything that arrived before the stop
        self.after_tick()
        self.alog.close()
        if self.rec is not None:
            self.rec.close()
        if self.view is not None:
            self.view.close()

    def status(self) -> dict:
        out = {"logged": self.logged, "alog": os.fspath(self.alog_path)}
        if self.before_t0:
            out["before_t0"] = self.before_t0
        return out
