"""The one way the tree opens matplotlib: figures drawn to files, no display needed.

matplotlib is optional (the ``plot`` extra); every figure writer asks :func:`pyplot` and decides
itself what a missing matplotlib means (no PNG, or a usage error).
"""

from __future__ import annotations

__all__ = ["pyplot"]


def pyplot():
    """``matplotlib.pyplot`` on the ``Agg`` backend (PNG files, works without a display), or
    None when matplotlib is not installed."""
    try:
        import matplotlib
    except ImportError:
        return None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
