"""Command-line value types with ranges, for argparse: a bad number is refused at the border.

``type=number(1, 65535, integer=True)`` makes argparse reject ``--port 0``, ``--port 99999``,
``--warp nan`` or ``--seed -1`` with its usual one-line error and exit status 2, instead of a
traceback from deep inside the tool. Both bounds are inclusive; ``None`` leaves a side open.
Non-finite values (NaN, ±inf) are always refused.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def number(lo: float | None = None, hi: float | None = None, *, integer: bool = False,
           units: str = "", above: bool = False) -> Callable[[str], float | int]:
    """An argparse ``type`` accepting a finite number in ``[lo, hi]``.

    Parameters
    ----------
    lo, hi:
        Inclusive bounds (``None``: unbounded on that side).
    integer:
        Accept whole numbers only (returns ``int``).
    units:
        Units named in the error message (e.g. ``"s"``).
    above:
        ``lo`` is exclusive (e.g. a time warp must be above 0).
    """
    def parse(text: str) -> float | int:
        try:
            value: float | int = int(text, 10) if integer else float(text)
        except ValueError:
            kind = "a whole number" if integer else "a number"
            raise argparse.ArgumentTypeError(f"expected {kind}, got {text!r}") from None
        if not integer and not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
        low_bad = lo is not None and (value <= lo if above else value < lo)
        if low_bad or (hi is not None and value > hi):
            left = "(" if above else "["
            span = f"{left}{'-inf' if lo is None else _fmt(lo)}, " \
                   f"{'inf' if hi is None else _fmt(hi)}]"
            raise argparse.ArgumentTypeError(f"{text} is out of range {span}"
                                             + (f" {units}" if units else ""))
        return value

    parse.__name__ = "integer" if integer else "number"  # argparse names the type in errors
    return parse


def _fmt(v: float) -> str:
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e15 else repr(v)


#: A TCP port.
PORT = number(1, 65535, integer=True)
#: A TCP port, or 0 for "any free one".
PORT_OR_ANY = number(0, 65535, integer=True)
#: A seed of numpy's generators.
SEED = number(0, 2**32 - 1, integer=True)
#: A count of one or more.
COUNT = number(1, None, integer=True)
