"""The PNG of ``auv reproduce t11``: one flown mission in the layout of Fig. 11.3/11.4.

Three panels over mission time: (1) thrust (%), rudder and elevator (deg, the commands: the
field vehicle had no duct-angle measurement, §12, so the figures of the thesis show what was
commanded; the actual angles are drawn too where the log has them) and depth × 10 (m);
(2) attitude: heading error from the leg's goal, pitch and roll (deg); (3) rates: yaw, pitch and
roll rate as the autopilot received them (deg/s).
"""

from __future__ import annotations

from pathlib import Path


def _xy(log, name: str):
    import numpy as np

    if name not in log:
        return None
    s = log[name]
    return s.times, np.asarray(s.values, dtype=float)


def t11_png(log, path: Path, title: str) -> Path:
    """Write the figure of the recorded flight ``log`` to ``path``; returns the path.

    Raises
    ------
    apps.errors.UsageError
        matplotlib is not installed.
    """
    from apps.errors import UsageError

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise UsageError("the figure needs matplotlib (pip install 'caribou-autopilot[plot]'; "
                         "or --no-png)") from None
    from apps.commands.forward_design.report import _goal, legs
    from vehicle.design.performance import angle_error_deg

    fig, axes = plt.subplots(3, 1, figsize=(11, 9), sharex=True)
    ax = axes[0]
    for name, label, scale in (("DESIRED_THRUST", "thrust (%)", 1.0),
                               ("DESIRED_RUDDER", "rudder command (deg)", 1.0),
                               ("ACTUAL_RUDDER", "rudder actual (deg)", 1.0),
                               ("DESIRED_ELEVATOR", "elevator command (deg)", 1.0),
                               ("ACTUAL_ELEVATOR", "elevator actual (deg)", 1.0),
                               ("NAV_DEPTH", "depth × 10 (m)", 10.0)):
        xy = _xy(log, name)
        if xy is not None:
            ax.plot(xy[0], scale * xy[1], lw=0.8, label=label)
    ax.set_ylabel("deg, %, m × 10")
    ax2 = axes[1]
    head = _xy(log, "NAV_HEADING")
    if head is not None and "HELM_LEG" in log:
        goal = _goal(legs(log), "heading_deg", head[0])
        ax2.plot(head[0], angle_error_deg(head[1], goal), lw=0.8, label="heading error (deg)")
    for name, label in (("NAV_PITCH", "pitch (deg)"), ("NAV_ROLL", "roll (deg)")):
        xy = _xy(log, name)
        if xy is not None:
            ax2.plot(*xy, lw=0.8, label=label)
    ax2.set_ylabel("deg")
    ax3 = axes[2]
    for name, label in (("NAV_YAW_RATE", "yaw rate"), ("NAV_PITCH_RATE", "pitch rate"),
                        ("NAV_ROLL_RATE", "roll rate")):
        xy = _xy(log, name)
        if xy is not None:
            ax3.plot(*xy, lw=0.6, label=f"{label} (deg/s)")
    ax3.set_ylabel("deg/s")
    ax3.set_xlabel("mission time (s)")
    for a in axes:
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right", fontsize=7, ncol=3)
    axes[0].set_title(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
