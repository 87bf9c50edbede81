"""MOOS time: the wall clock times the warp, plus the skew to the MOOSDB's clock.

In core-moos, ``MOOSTime() = gettimeofday() × MOOSTimeWarp + skew``: a warped MOOS community
does not count from zero, its clock is the epoch multiplied by the warp. A client on another
machine corrects its clock by the *skew* it measures against the MOOSDB: the client stamps a
timing message (``T``) with its own time, the MOOSDB answers with its own time, and the
offset of the DB's clock from the midpoint of the exchange is the skew. :class:`SkewEstimate`
keeps the estimate from the exchange with the shortest round trip of the last few, the one
least disturbed by queueing.

The warp of a MOOSDB can be read off its clock: the welcome message carries the DB's MOOS
time, which is the epoch times the warp (:func:`warp_from_db_time`).
"""

from __future__ import annotations

import collections
import time


def warp_from_db_time(db_time: float, wall: float | None = None) -> float:
    """The time warp of a MOOSDB whose MOOS time is ``db_time`` at wall time ``wall``.

    Rounded to three decimals (warps are chosen numbers such as 1, 2.5 or 10); clocks a
    minute apart change the ratio by 4e-8 only. Raises ValueError for a time that is not
    a warped epoch (zero, negative, or a warp outside (0, 1000]).
    """
    wall = time.time() if wall is None else wall
    if not db_time > 0 or not wall > 0:
        raise ValueError(f"MOOSDB time {db_time!r} is not a MOOS clock")
    w = round(db_time / wall, 3)
    if not 0 < w <= 1000:
        raise ValueError(f"MOOSDB time {db_time:.3f} gives a warp of {db_time / wall:.4g}")
    return w


class SkewEstimate:
    """The offset of the MOOSDB's clock from ours (s of MOOS time), from timing exchanges.

    Parameters
    ----------
    window:
        Exchanges kept; the one with the shortest round trip gives the estimate.
    """

    def __init__(self, window: int = 8) -> None:
        self._samples: collections.deque[tuple[float, float]] = collections.deque(maxlen=window)
        self.skew = 0.0
        self.rtt = float("nan")

    def add(self, sent: float, server: float, received: float) -> float:
        """Record one exchange: our clock at sending and at receipt, the DB's clock between.

        All three in the same units (MOOS seconds, unskewed local clock). Returns the estimate.
        """
        rtt = received - sent
        if rtt < 0:
            return self.skew  # our clock stepped back: not a measurement
        self._samples.append((rtt, server - 0.5 * (sent + received)))
        self.rtt, self.skew = min(self._samples)
        return self.skew

    def reset(self) -> None:
        """Forget all exchanges (a new connection)."""
        self._samples.clear()
        self.skew = 0.0
        self.rtt = float("nan")


class MoosClock:
    """MOOS time of this process: ``wall × warp + skew`` (the skew applied only if asked).

    Parameters
    ----------
    warp:
        The MOOS community's time warp.
    """

    def __init__(self, warp: float = 1.0) -> None:
        self.warp = float(warp)
        self.skew = SkewEstimate()
        self.apply_skew = False

    def local(self) -> float:
        """Our MOOS clock without the skew correction (what timing messages carry)."""
        return time.time() * self.warp

    def now(self) -> float:
        """MOOS time now (s)."""
        return self.local() + (self.skew.skew if self.apply_skew else 0.0)
