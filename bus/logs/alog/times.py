"""Checks of an ``.alog``'s times: unusable, before LOGSTART, far outside the log, out of order.

Nothing here changes a time: entries are sorted stably by time afterwards (as ``alogsort``
does), and each oddity is counted in one warning with the line of its first case.
"""

from __future__ import annotations

import numpy as np

from bus.logs.types import WarningSet

#: A time this many spans (at least 60 s each) beyond the bulk of the log's times is an outlier.
OUTLIER_SPANS = 10.0


def bad_times(t: np.ndarray, lines: np.ndarray, names: list[str], warn: WarningSet
              ) -> np.ndarray:
    """Mask of usable (finite) times; each unusable one is counted per variable.

    Parameters
    ----------
    t : numpy.ndarray, shape (m,)
        Times of the entries in file order (s since LOGSTART).
    lines : numpy.ndarray, shape (m,), int
        Line number of each entry.
    names : list of str, length m
        Variable of each entry.
    """
    ok = np.isfinite(t)
    for i in np.flatnonzero(~ok).tolist():
        warn.add("bad_time", int(lines[i]), names[i], repr(float(t[i])))
    return ok


def check_times(t: np.ndarray, lines: np.ndarray, warn: WarningSet) -> None:
    """Count times before LOGSTART, outliers and entries out of time order.

    Parameters
    ----------
    t : numpy.ndarray, shape (m,)
        Finite times of the entries in file order (s since LOGSTART).
    lines : numpy.ndarray, shape (m,), int
        Their line numbers.
    """
    if len(t) == 0:
        return
    neg = np.flatnonzero(t < 0)
    if len(neg):
        lo = float(t.min())
        every = " (every entry: is LOGSTART wrong?)" if len(neg) == len(t) else ""
        warn.add("before_start", int(lines[neg[0]]), count=len(neg),
                 detail=f"earliest {lo:.6g} s{every}")
    q1, q99 = np.percentile(t, [1.0, 99.0])
    margin = OUTLIER_SPANS * max(float(q99 - q1), 60.0)
    far = np.flatnonzero((t < q1 - margin) | (t > q99 + margin))
    if len(far):
        warn.add("time_outlier", int(lines[far[0]]), count=len(far),
                 detail=f"{float(t[far[0]]):.6g} s; most times lie in {q1:.6g} .. {q99:.6g} s")
    back = np.maximum.accumulate(t) - t
    late = np.flatnonzero(back > 0)
    if len(late):
        worst = int(np.argmax(back))
        warn.add("out_of_order", int(lines[late[0]]), count=len(late),
                 detail=f"{float(back[worst]):.6g} s at line {int(lines[worst])}")
