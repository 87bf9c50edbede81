"""How far past a step's first seconds the record stays in the range a linear plane model covers.

:func:`linear_until` finds the first moment the record leaves it, and says why: **speed** off by
more than 10 %, **fin saturation** longer than a step, near the **surface**, or too much
**roll** (the thresholds, :class:`LinearRange`, and why each: docs/sysid.md, "The linear
range"). Variables missing from the log are not checked. The thresholds of the other-plane
screen (:class:`ScreenLimits`, applied by :func:`vehicle.sysid.windows.screen_windows`) are here
too: both limit what a record may hold for one linear plane model to describe it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vehicle.sysid.signals import DESIRED_VAR, Signal

__all__ = ["LinearRange", "ScreenLimits", "linear_until", "MIN_STEP_S", "AUTO_AFTER_S"]

#: Seconds of a step always used (the thesis's windows, §9.3: the first 5–10 s), in or out of
#: the linear range.
MIN_STEP_S = 10.0
#: Longest recovery the default windows use after a step's end (s).
AUTO_AFTER_S = 60.0


@dataclass(frozen=True)
class LinearRange:
    """Limits of the linear range (bus units; see the module docstring).

    Attributes
    ----------
    speed_fraction : float
        Largest relative change of the forward speed from the step's start.
    saturated_s : float
        Longest stretch (s) of the command at the fin's limit.
    fin_limit_deg : float
        The fin's limit (deg): the vehicle file's ``actuator.limit_deg``.
    min_depth_m : float
        Shallowest depth (m).
    max_roll_deg : float
        Largest |roll| (deg).
    """

    speed_fraction: float = 0.10
    saturated_s: float = 10.0
    fin_limit_deg: float = 15.0
    min_depth_m: float = 0.5
    max_roll_deg: float = 5.0


@dataclass(frozen=True)
class ScreenLimits:
    """Thresholds of :func:`screen_windows` (bus units: deg, deg/s, m/s, s).

    Attributes
    ----------
    min_length_fraction : float
        A window shorter than this fraction of ``window_s`` is rejected.
    held_tolerance_deg : float
        Largest span of the plane's own command inside the window.
    max_cross_rate_dps : float
        Largest RMS (about its mean) of the other plane's rate, after a 1 s mean (rates
        differenced from attitude carry 1–2 deg/s of noise at 10 Hz).
    max_cross_deflection_deg : float
        Largest span of the other plane's command (the loops that stay on do work: the pitch
        loop moves the elevator ~5° while the vehicle turns at full rudder).
    max_roll_deg : float
        Largest |NAV_ROLL|.
    max_speed_change_mps : float
        Span of NAV_U (or NAV_SPEED) above which :func:`warnings` speaks.
    """

    min_length_fraction: float = 0.5
    held_tolerance_deg: float = 0.5
    max_cross_rate_dps: float = 2.0
    max_cross_deflection_deg: float = 8.0
    max_roll_deg: float = 10.0
    max_speed_change_mps: float = 0.3


def _span(sig: Signal | None, t0: float, t1: float):
    if sig is None or len(sig) == 0:
        return None, None
    sel = (sig.times >= t0) & (sig.times <= t1)
    if not sel.any():
        return None, None
    return sig.times[sel].astype(float), sig.values[sel].astype(float)


def _first(t: np.ndarray, bad: np.ndarray) -> float | None:
    return float(t[int(np.argmax(bad))]) if bad.any() else None


def _speed(signals, t_ref, t0, t1, lim):
    sig = signals.get("NAV_U", signals.get("NAV_SPEED"))
    t, u = _span(sig, t_ref - 1.0, t1)
    if t is None or t.size < 3:
        return None
    ref_sel = t <= t_ref + 1e-9
    ref = float(np.mean(u[ref_sel])) if ref_sel.any() else float(u[0])
    if not ref > 0.0:
        return None
    # a 1 s moving mean: one noisy sample does not end the range
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.1
    k = max(1, int(round(1.0 / dt))) if dt > 0 else 1
    box = np.ones(min(k, u.size))
    smooth = np.convolve(u, box, mode="same") / np.convolve(np.ones_like(u), box, mode="same")
    bad = (t >= t0) & (np.abs(smooth - ref) > lim.speed_fraction * ref)
    when = _first(t, bad)
    if when is None:
        return None
    now = float(smooth[int(np.argmax(bad))])
    return when, (f"speed {now:.2f} m/s, {100 * abs(now / ref - 1):.0f} % off the step's "
                  f"{ref:.2f} (limit {100 * lim.speed_fraction:g} %)")


def _saturation(signals, plane, t0, t1, lim):
    t, v = _span(signals.get(DESIRED_VAR[plane]), t0, t1)
    if t is None:
        return None
    pinned = np.abs(v) >= lim.fin_limit_deg - 0.01
    start = None
    for k in range(t.size):
        if pinned[k] and (start is None or np.sign(v[k]) != np.sign(v[start])):
            start = k
        elif not pinned[k]:
            start = None
        if start is not None and t[k] - t[start] > lim.saturated_s:
            return (float(t[start]) + lim.saturated_s,
                    f"fin at its {lim.fin_limit_deg:g}° limit for more than "
                    f"{lim.saturated_s:g} s (from {t[start]:.1f} s)")
    return None


def _threshold(signals, name, t0, t1, test, what):
    t, v = _span(signals.get(name), t0, t1)
    if t is None:
        return None
    bad = test(v)
    when = _first(t, bad)
    return None if when is None else (when, what(float(v[int(np.argmax(bad))])))


def linear_until(signals: dict[str, Signal], plane: str, t_ref: float, t0: float, t1: float,
                 limits: LinearRange = LinearRange(), saturation: bool = True
                 ) -> tuple[float, str]:
    """First time in [t0, t1] where the record leaves the linear range, and why.

    Parameters
    ----------
    signals : dict of str to Signal
    plane : {"yaw", "pitch"}
    t_ref : float
        The step's start: the speed is compared with its value in the second before (s).
    t0, t1 : float
        Span checked (s).
    limits : LinearRange
    saturation : bool
        Check the fin's saturation (not inside a held step, whose fin is held on purpose).

    Returns
    -------
    (float, str)
        The time (``t1`` when the record stays linear) and the reason ('' when it does).
    """
    lim = limits
    found = [
        _speed(signals, t_ref, t0, t1, lim),
        _saturation(signals, plane, t0, t1, lim) if saturation else None,
        _threshold(signals, "NAV_DEPTH", t0, t1, lambda d: d < lim.min_depth_m,
                   lambda d: f"depth {d:.2f} m (surface; limit {lim.min_depth_m:g} m)"),
        _threshold(signals, "NAV_ROLL", t0, t1, lambda r: np.abs(r) > lim.max_roll_deg,
                   lambda r: f"roll {r:+.1f}° (limit {lim.max_roll_deg:g}°)"),
    ]
    hits = [f for f in found if f is not None and math.isfinite(f[0])]
    if not hits:
        return t1, ""
    return min(hits, key=lambda f: f[0])
