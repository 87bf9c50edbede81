"""Figures of an identification: PNGs (matplotlib) and a Rerun recording.

One PNG per plane: for each accepted window the recorded rate, the initial model and the
fitted model on one plot, the residual and the modelled duct angle below (the thesis's Figs.
9.7–9.10), plus the fit's progress. Both libraries are imported only when called: matplotlib
is optional (:func:`write_png` raises ``ImportError`` without it), rerun costs ≈0.75 s to
import.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from vehicle.plotting import pyplot
from vehicle.sysid.report import window_curves

__all__ = ["write_png", "write_rrd"]

_RATE = {"yaw": "yaw rate NAV_YAW_RATE (deg/s)", "pitch": "pitch rate NAV_PITCH_RATE (deg/s)"}
_DEFL = {"yaw": "duct rudder (deg)", "pitch": "duct elevator (deg)"}


def write_png(ident, outdir: str | Path, progress: bool = True) -> list[Path]:
    """Write ``sysid_<plane>.png`` (and, with ``progress``, ``sysid_<plane>_progress.png``)
    into ``outdir``.

    One figure per plane: for every accepted window the recorded rate, the initial and the
    fitted model (a dotted line where the held step ends and the recovery begins), the
    residual (recorded − fitted) below it against the rate noise, and the duct angle the
    fitted model was driven with (zero offset included).
    """
    plt = pyplot()
    if plt is None:
        raise ImportError("matplotlib is not installed")

    plane = ident.options.plane
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    curves = window_curves(ident)
    n = len(curves)
    cols = min(n, 2)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(3 * rows, cols, figsize=(6.5 * cols, 5.6 * rows), squeeze=False,
                             gridspec_kw={"height_ratios": [3, 1.2, 1] * rows})
    rms = ident.result.rms_windows_after
    sigma = ident.settings.rate_sigma
    for k, c in enumerate(curves):
        r, col = divmod(k, cols)
        ax, axr, axd = axes[3 * r, col], axes[3 * r + 1, col], axes[3 * r + 2, col]
        ax.plot(c["t"], c["recorded"], ".", ms=2.5, color="0.35", label="recorded")
        ax.plot(c["t"], c["initial"], "--", color="tab:blue", lw=1, label="initial model")
        ax.plot(c["t"], c["fitted"], "-", color="tab:red", lw=1.2, label="fitted model")
        ax.set_title(f"{c['label']}: RMS {rms[k]:.3f} deg/s", fontsize=10)
        ax.set_ylabel(_RATE[plane], fontsize=8)
        ax.legend(fontsize=7, loc="best")
        axr.plot(c["t"], c["residual"], "-", color="tab:red", lw=0.8)
        axr.axhspan(-sigma, sigma, color="0.85", zorder=0, label=f"±noise {sigma:.2g}")
        axr.axhline(0.0, color="0.4", lw=0.6)
        axr.set_ylabel("residual (deg/s)", fontsize=8)
        axr.legend(fontsize=7, loc="upper right")
        axd.plot(c["t"], c["deflection_deg"], color="k", lw=1)
        axd.set_ylabel(_DEFL[plane], fontsize=8)
        axd.set_xlabel("time since the step (s)", fontsize=8)
        for a in (ax, axr, axd):
            a.grid(alpha=0.3)
            if c["step_end"] < c["t"][-1] - 1e-9:
                a.axvline(c["step_end"], color="0.5", ls=":", lw=0.8)
    for k in range(n, rows * cols):
        r, col = divmod(k, cols)
        for j in range(3):
            axes[3 * r + j, col].axis("off")
    res = ident.result
    fig.suptitle(f"{plane} plane: RMS rate error {ident.rms_before:.3f} → {res.rms_after:.3f} "
                 f"deg/s ({res.method})", fontsize=11)
    fig.tight_layout()
    paths = [out / f"sysid_{plane}.png"]
    fig.savefig(paths[0], dpi=110)
    plt.close(fig)
    if progress and res.history:
        h = np.asarray(res.history, dtype=float)
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.semilogy(h[:, 1], h[:, 2], ".-")
        ax.set_xlabel("function evaluations")
        ax.set_ylabel("RMS rate error (deg/s)")
        ax.set_title(f"{plane} fit progress ({res.method})")
        ax.grid(alpha=0.3, which="both")
        fig.tight_layout()
        paths.append(out / f"sysid_{plane}_progress.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
    return paths


def write_rrd(ident, path: str | Path) -> Path:
    """A Rerun recording: per window ``/sysid/<plane>/w<k>/{recorded,initial,fitted,deflection}``
    on the timeline ``window_time`` (s since the step), one time-series view per window."""
    import rerun as rr
    import rerun.blueprint as rrb

    plane = ident.options.plane
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream("auv_sysid", recording_id=f"sysid_{plane}")
    rec.set_sinks(rr.FileSink(str(path)))
    rec.send_recording_name(f"sysid {plane}")
    curves = window_curves(ident)
    views = []
    colors = {"recorded": [110, 110, 110], "initial": [31, 119, 180], "fitted": [214, 39, 40],
              "deflection": [0, 0, 0]}
    for k, c in enumerate(curves):
        base = f"/sysid/{plane}/w{k + 1}"
        t = rr.TimeColumn("window_time",
                          duration=np.round(c["t"] * 1e9).astype("timedelta64[ns]"))
        for key, values in (("recorded", c["recorded"]), ("initial", c["initial"]),
                            ("fitted", c["fitted"]), ("deflection", c["deflection_deg"])):
            ent = f"{base}/{key}"
            if key == "recorded":
                rec.log(ent, rr.SeriesPoints(names=key, colors=[colors[key]], marker_sizes=1.5),
                        static=True)
            else:
                rec.log(ent, rr.SeriesLines(names=key if key != "deflection" else _DEFL[plane],
                                            colors=[colors[key]]), static=True)
            rec.send_columns(ent, indexes=[t],
                             columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))
        rec.log(f"{base}/label", rr.TextDocument(c["label"]), static=True)
        views.append(rrb.TimeSeriesView(origin=base, name=c["label"],
                                        contents=[f"{base}/recorded", f"{base}/initial",
                                                  f"{base}/fitted"]))
    rec.send_blueprint(rrb.Blueprint(rrb.Grid(*views)))
    rec.flush()
    rec.disconnect()
    return path
