"""What one log holds that another does not: the check that a converted copy lost nothing.

:func:`differences` compares two :class:`~bus.logs.types.Log` objects variable by variable --
samples, kind, sources (in order of first appearance), and the times and values themselves --
and words each difference for a person. ``auv replay --save`` runs it on the ``.alog`` it read
and the ``.rrd`` it wrote, read back.
"""

from __future__ import annotations

import numpy as np

from bus.logs.types import Log, Series


def _same_values(a: Series, b: Series) -> bool:
    if a.numeric:
        return bool(np.array_equal(a.values, b.values, equal_nan=True))
    return a.values.tolist() == b.values.tolist()


def differences(want: Log, got: Log, *, atol_t: float = 1e-9) -> list[str]:
    """Differences between ``want`` (the original) and ``got`` (a copy), one line each.

    Parameters
    ----------
    want, got : Log
        The original log and the copy read back.
    atol_t : float
        Times within this many seconds are the same (the ``.rrd`` timeline holds ns).

    Returns
    -------
    list of str
        Empty when the copy holds every variable with the same samples, kind and sources.
    """
    out = []
    for name, a in want.series.items():
        b = got.series.get(name)
        if b is None:
            out.append(f"{name}: missing ({len(a)} {a.kind} samples)")
            continue
        if len(b) != len(a):
            out.append(f"{name}: {len(b)} of {len(a)} samples")
            continue
        if b.kind != a.kind:
            out.append(f"{name}: {b.kind} instead of {a.kind}")
        elif not _same_values(a, b):
            out.append(f"{name}: values differ")
        if b.unique_sources() != a.unique_sources():
            out.append(f"{name}: sources {b.unique_sources()} instead of {a.unique_sources()}")
        if not np.allclose(a.times, b.times, rtol=0, atol=atol_t):
            worst = float(np.max(np.abs(a.times - b.times)))
            out.append(f"{name}: times differ by up to {worst:.3g} s")
    out += [f"{name}: not in the original" for name in got.series if name not in want.series]
    return out
