"""Root-locus figures of ``auv design --plot``: one PNG per loop, whole locus and a zoom on the
slow poles (matplotlib, optional)."""

from __future__ import annotations

from pathlib import Path

from vehicle.plotting import pyplot


def root_locus_pngs(res, outdir: str, title: str) -> list[Path]:
    """Write ``rootlocus_<loop>.png`` into ``outdir`` for each loop of ``res`` (a dict of
    :class:`vehicle.design.analysis.LoopAnalysis`); returns the paths."""
    from apps.errors import UsageError

    plt = pyplot()
    if plt is None:
        raise UsageError("--plot needs matplotlib (pip install 'caribou-autopilot[plot]')")
    import numpy as np

    from vehicle.design.analysis import root_locus

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, a in res.items():
        L = a.loop.open_loop
        _, roots = root_locus(L, np.logspace(-3, 2, 1500))
        fig, axes = plt.subplots(1, 2, figsize=(11, 5))
        slow = [p for p in a.poles if abs(p) > 1e-12]
        zoom = 2.5 * max(min(abs(p) for p in slow) if slow else 0.1, 0.2)
        zoom = max(zoom, 1.5 * max(abs(a.dominant), 0.1)) if a.dominant is not None else zoom
        for ax, lim in ((axes[0], None), (axes[1], zoom)):
            r = roots[np.isfinite(roots)]
            ax.plot(r.real, r.imag, ".", ms=1.2, color="0.55", label="locus (gain × 1e-3…1e2)")
            ax.plot(L.poles().real, L.poles().imag, "x", color="k", ms=8, label="open-loop poles")
            z = L.zeros()
            ax.plot(z.real, z.imag, "o", mfc="none", color="k", ms=7, label="open-loop zeros")
            ax.plot(a.poles.real, a.poles.imag, "s", color="tab:red", ms=6,
                    label="closed loop, chosen gains")
            ax.axhline(0, color="0.8", lw=0.8)
            ax.axvline(0, color="0.8", lw=0.8)
            if lim is None:
                span = max(12.0, 1.2 * float(np.max(np.abs(a.poles))))
                right = max(0.25 * span, 1.0 + float(np.max(z.real, initial=0.0)))
                ax.set_xlim(-span, right)
                ax.set_ylim(-0.75 * span, 0.75 * span)
                ax.set_title(f"{name} loop: root locus")
            else:
                ax.set_xlim(-lim, 0.3 * lim)
                ax.set_ylim(-lim * 0.8, lim * 0.8)
                ax.set_title("zoom on the slow poles")
            ax.set_xlabel("Re s [rad/s]")
            ax.set_ylabel("Im s [rad/s]")
            ax.grid(True, alpha=0.3)
        axes[0].legend(loc="upper left", fontsize=8)
        fig.suptitle(f"{title}: {name}")
        fig.tight_layout()
        p = out / f"rootlocus_{name}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths
