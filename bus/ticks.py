"""How well a real-time app keeps its ticks: late and skipped ticks, the worst lateness.

With the real-time clock an app means to start tick ``k`` at ``t0 + k·period`` (community
seconds). A busy machine starts it later: the *lateness* is how much later. A tick whose
lateness exceeds its period is *late* (the next one was already due when it began). When an app
falls more than :data:`CATCH_UP_TICKS` periods behind it does not run the missed ticks back to
back but resumes from now; those ticks are *skipped*. Lockstep ticks are never late: the clock
waits for the app.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

#: Ticks an app runs back to back to catch up before it skips the rest.
CATCH_UP_TICKS = 5


@dataclass
class TickTiming:
    """Counts of one app's real-time ticks (community seconds).

    Parameters
    ----------
    period:
        The app's tick period (community s), > 0.
    """

    period: float
    ticks: int = 0
    late: int = 0
    skipped: int = 0
    worst_late_s: float = 0.0

    def started(self, now: float, due: float) -> bool:
        """A tick due at ``due`` started at ``now``; True if it is late (the first late tick
        and every later one: the caller raises its warning once)."""
        self.ticks += 1
        lateness = now - due
        if lateness > self.worst_late_s:
            self.worst_late_s = lateness
        if lateness > self.period:
            self.late += 1
            return True
        return False

    def next_due(self, due: float, now: float) -> float:
        """The next tick's time after one due at ``due``, at ``now``: one period on, or
        ``now`` when more than :data:`CATCH_UP_TICKS` periods behind (the rest skipped)."""
        nxt = due + self.period
        if nxt < now - CATCH_UP_TICKS * self.period:
            missed = int((now - nxt) // self.period)
            self.skipped += missed
            return nxt + missed * self.period
        return nxt

    def as_dict(self) -> dict:
        """For APPCAST and summary.json: counts, the worst lateness and the period (s)."""
        return {"ticks": self.ticks, "late": self.late, "skipped": self.skipped,
                "worst_late_s": round(self.worst_late_s, 4), "period_s": self.period}

    @classmethod
    def from_log(cls, text: str) -> TickTiming | None:
        """The last :meth:`line` in an app's log text, read back (None if there is none)."""
        found = None
        for m in _LINE.finditer(text):
            found = m
        if found is None:
            return None
        late, skipped, worst, period, ticks = found.groups()
        return cls(float(period), int(ticks), int(late), int(skipped), float(worst))

    def line(self) -> str:
        """The app's last log line's part: ``ticks: late 0, skipped 0, worst lateness
        0.0040 s of 0.1 s, 3000 ticks``."""
        return (f"ticks: late {self.late}, skipped {self.skipped}, worst lateness "
                f"{self.worst_late_s:.4f} s of {self.period!r} s, {self.ticks} ticks")


_LINE = re.compile(r"ticks: late (\d+), skipped (\d+), worst lateness (-?[\d.]+) s of "
                   r"([\d.e+-]+) s, (\d+) ticks")
