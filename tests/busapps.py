"""Small apps used by the bus tests, run as real processes: ``python tests/busapps.py KIND ...``.

- ``pinger``: posts ``PING_N`` (double, its iteration count), ``PING_S`` (text with spaces and
  commas) and ``PING_B`` (bytes) every iteration; with ``echo: true`` it instead answers every
  ``PING_N`` it receives with ``PONG_N``; ``sleep_s`` makes each iteration take that long.
- ``recorder``: registers for ``patterns`` and appends every message it gets to ``out`` as
  JSON lines (time, name, value, source), flushing each line.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bus.app import App, BaseConfig, Interface, VarSpec
from bus.process import run_app


@dataclass(frozen=True)
class PingerConfig(BaseConfig):
    """Pinger settings."""

    count: int = field(default=0, metadata={"range": (0, 10**9), "help": "stop posting after"})
    prefix: str = "PING"
    listen_to: str = ""
    sleep_s: float = field(default=0.0, metadata={"range": (0.0, 10.0), "units": "s",
                                                  "help": "wall seconds each iterate takes"})


class Pinger(App):
    """Posts a double, a string and bytes every iteration."""

    NAME = "pinger"
    Config = PingerConfig
    INTERFACE = Interface(publishes=(VarSpec("PING_N", "double", "", 1.0, "iteration"),))

    def on_start_up(self) -> None:
        if self.config.listen_to:
            self.register(self.config.listen_to)
        self.got = 0

    def on_new_mail(self, msgs):
        self.got += len(msgs)

    def iterate(self, t: float) -> None:
        if self.config.sleep_s:  # a deliberately slow app: its ticks fall behind
            time.sleep(self.config.sleep_s)
        n = self.iterations + 1
        if self.config.count and n > self.config.count:
            return
        p = self.config.prefix
        self.notify(f"{p}_N", float(n))
        self.notify(f"{p}_S", f"n={n}, t={t:.3f}, from {self.name}")
        self.notify(f"{p}_B", bytes([n % 256, 0, 255]))
        if self.config.listen_to:
            self.notify(f"{p}_GOT", float(self.got))


@dataclass(frozen=True)
class RecorderConfig(BaseConfig):
    """Recorder settings."""

    patterns: tuple[str, ...] = ("*",)
    out: str = "recorder.jsonl"
    allow_nonfinite: bool = False


class Recorder(App):
    """Writes every message it receives as a JSON line."""

    NAME = "recorder"
    Config = RecorderConfig

    def on_start_up(self) -> None:
        self.f = open(self.config.out, "a", buffering=1, encoding="utf-8")  # noqa: SIM115
        for p in self.config.patterns:
            self.register(p, allow_nonfinite=self.config.allow_nonfinite)

    def on_new_mail(self, msgs) -> None:
        for m in msgs:
            v = m.value.hex() if isinstance(m.value, bytes) else m.value
            self.f.write(json.dumps({"t": m.time, "name": m.name, "v": v, "k": m.kind,
                                     "src": m.source, "aux": m.aux, "at": self.t}) + "\n")

    def iterate(self, t: float) -> None:
        self.f.write(json.dumps({"stats": dict(self.community.stats), "at": t}) + "\n")

    def on_shutdown(self) -> None:
        self.f.close()


class LateRecorder(Recorder):
    """A recorder that takes its mail after the tick (``MAIL_AFTER_TICK``, as the logger)."""

    NAME = "late_recorder"
    MAIL_AFTER_TICK = True


if __name__ == "__main__":
    kind = sys.argv.pop(1)
    raise SystemExit(run_app({"pinger": Pinger, "recorder": Recorder,
                              "late_recorder": LateRecorder}[kind]))
