"""Did the helm fly its plan? The time each leg spent in all-stop, and the verdict (pure).

A run that did not fly its plan must not end as a success: a leg that spent more than
``MAX_ALLSTOP_FRACTION`` of its time in all-stop (the cause released it now and then, but the
plan was not flown) ends the mission as ``MISSION_DONE = aborted: …`` when the leg ends.
(A leg whose goals never came is aborted by the helm at once, when its ``wait_s`` runs out.)
"""

from __future__ import annotations

#: A leg with more of its time than this in all-stop was not flown.
MAX_ALLSTOP_FRACTION = 0.5


class LegAudit:
    """All-stop time of the leg in progress (community seconds)."""

    def __init__(self) -> None:
        self.index = -1
        self.t0 = 0.0
        self.allstop_s = 0.0
        self.reason = ""
        self._last: float | None = None

    def start(self, index: int, t: float) -> None:
        """A new leg begins at ``t``."""
        self.index, self.t0, self.allstop_s, self.reason = index, t, 0.0, ""

    def tick(self, t: float, allstop: str | None) -> None:
        """Count the time since the last tick as all-stop when ``allstop`` (its reason) is set."""
        if self._last is not None and allstop and t > self._last:
            self.allstop_s += t - self._last
            self.reason = allstop
        self._last = t

    def verdict(self, t: float, kind: str) -> str | None:
        """Why the leg that ends at ``t`` was not flown (None: it was)."""
        span = t - self.t0
        if self.index < 0 or span <= 0.0 or self.allstop_s <= MAX_ALLSTOP_FRACTION * span:
            return None
        return (f"leg {self.index + 1} ({kind}) spent {self.allstop_s:.1f} of its {span:.1f} s "
                f"in all-stop ({self.reason})")
