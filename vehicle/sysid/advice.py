"""What to fly instead when a fit is refused: step sizes and lengths derived from what the data
lacked.

:func:`advise` reads off the record and the fit how long each window should last (``3 τ`` of
the slowest pole), how large a step may be to stay in the linear range (``δ √(t / T)``), and
how large it must be to stand :data:`MIN_SNR` times above the rate noise; the reasoning is in
docs/sysid.md ("Advice after a refusal"). The command layer (``auv sysid``) names the missions
whose steps meet the advice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["StepAdvice", "advise", "LENGTH_TAUS", "MIN_LONG_WINDOWS", "MIN_SNR"]

#: Window length, in time constants of the slowest pole, that shows its gain (95 %).
LENGTH_TAUS = 3.0
#: Windows at least that long needed for a fit.
MIN_LONG_WINDOWS = 2
#: Least ratio of a step's rate response (RMS) to the rate noise.
MIN_SNR = 3.0
_WORD = {"yaw": "rudder", "pitch": "elevator"}


@dataclass(frozen=True)
class StepAdvice:
    """Steps that would pin a plane.

    Attributes
    ----------
    plane : str
    min_duration_s : float
        Each step and its recovery at least this long (s).
    max_step_deg : float or None
        Largest effective deflection (command plus ``offset_deg``; deg), None: no bound seen.
    offset_deg : float
        Zero offset the effective deflection is taken with (deg, the fit's).
    reasons : tuple of str
        What the record lacked, one phrase each (empty: nothing found to change).
    min_step_deg : float or None
        Smallest effective deflection (deg) whose response stands above the noise; None: no
        bound seen.
    """

    plane: str
    min_duration_s: float
    max_step_deg: float | None
    offset_deg: float
    reasons: tuple
    min_step_deg: float | None = None

    def admits(self, command_deg: float, duration_s: float) -> bool:
        """Whether a step of ``command_deg`` held ``duration_s`` meets the advice."""
        eff = abs(command_deg + self.offset_deg)
        size_ok = ((self.max_step_deg is None or eff <= self.max_step_deg + 1e-9)
                   and (self.min_step_deg is None or eff >= self.min_step_deg - 1e-9))
        return size_ok and duration_s >= self.min_duration_s - 1e-9

    def line(self) -> str:
        """One sentence: what to fly and why."""
        word = _WORD[self.plane]
        lo = "" if self.min_step_deg is None else f"at least {self.min_step_deg:.0f}°"
        hi = "" if self.max_step_deg is None else f"at most {self.max_step_deg:.0f}°"
        size = "" if not (lo or hi) else (
            f" of {' and '.join(x for x in (lo, hi) if x)} (command with the "
            f"{self.offset_deg:+.1f}° zero offset)")
        why = ("; ".join(self.reasons) if self.reasons else
               "the steps' length, size and response look adequate — fly more of them")
        if (self.min_step_deg is not None and self.max_step_deg is not None
                and self.min_step_deg > self.max_step_deg):
            return (f"no single {word} step pins the {self.plane} plane: one large enough to "
                    f"stand above the rate noise (at least {self.min_step_deg:.0f}°) leaves "
                    f"the linear range (at most {self.max_step_deg:.0f}°, command with the "
                    f"{self.offset_deg:+.1f}° zero offset) — fly many more steps of at most "
                    f"{self.max_step_deg:.0f}° held {self.min_duration_s:.0f} s or more, or log "
                    f"a measured rate: {why}")
        return (f"to pin the {self.plane} plane, fly {word} steps{size} held "
                f"{self.min_duration_s:.0f} s or more: {why}")

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {"plane": self.plane, "min_duration_s": self.min_duration_s,
                "max_step_deg": self.max_step_deg, "min_step_deg": self.min_step_deg,
                "offset_deg": self.offset_deg, "reasons": list(self.reasons)}


def _slowest_tau(*pole_sets) -> tuple[float, complex] | None:
    best = None
    for poles in pole_sets:
        for p in np.atleast_1d(np.asarray(poles, dtype=complex)):
            if abs(p) > 1e-9 and p.real < 0.0 and (best is None or -p.real < -best.real):
                best = p
    return None if best is None else (1.0 / -best.real, best)


def advise(ident, fin_limit_deg: float = 15.0) -> StepAdvice:
    """:class:`StepAdvice` for an :class:`vehicle.sysid.identify.Identification`.

    Parameters
    ----------
    ident : Identification
        A fit (trusted or not); its windows, data, offset and plane summaries are read.
    fin_limit_deg : float
        The fin's deflection limit (deg, the vehicle file's actuator limit).
    """
    plane = ident.options.plane
    offset = math.degrees(float(ident.result.offset))
    reasons = []
    slow = _slowest_tau(ident.summary_initial.tf.poles(), ident.summary_fitted.tf.poles())
    tau = slow[0] if slow is not None else 0.0
    need = max(5.0, 5.0 * math.ceil(LENGTH_TAUS * tau / 5.0))
    used = [w for w in ident.windows if not w.rejected]
    lengths = [float(w.end - w.t0) for w in used]
    long_enough = sum(x >= need - 1e-9 for x in lengths)
    if slow is not None and long_enough < MIN_LONG_WINDOWS:
        p = slow[1]
        pole = f"{p.real:.3g}" + ("" if abs(p.imag) < 1e-9 else f" ± {abs(p.imag):.3g}i")
        reasons.append(
            f"{len(lengths) - long_enough} of {len(lengths)} windows are shorter than "
            f"{need:.0f} s (longest {max(lengths, default=0.0):.1f} s), {LENGTH_TAUS:g}× the "
            f"time constant {tau:.1f} s of the slowest pole ({pole} rad/s), whose gain only "
            "shows after that")
    sizes = []
    for w in used:
        if w.deflection_deg is None:
            continue
        eff = abs(w.deflection_deg + offset)
        if eff > fin_limit_deg + 0.05:
            sizes.append(fin_limit_deg)
            reasons.append(f"the {w.deflection_deg:+g}° step asks for {eff:.1f}° with the "
                           f"zero offset, past the {fin_limit_deg:g}° limit (saturated)")
        if w.left_linear_s is not None and w.left_linear_s > 0.0:
            ok = eff * math.sqrt(min(1.0, w.left_linear_s / need))
            sizes.append(ok)
            reasons.append(f"the {w.deflection_deg:+g}° step ({eff:.1f}° with the offset) "
                           f"left the linear range {w.left_linear_s:.1f} s in")
    noise = float(getattr(ident, "rate_noise", 0.0) or 0.0)
    weak = []
    for d in getattr(ident, "data", ()):
        w = d.window
        if w.rejected or w.deflection_deg is None or d.rate.size < 3 or not noise > 0.0:
            continue
        signal = math.sqrt(max(0.0, float(np.var(d.rate)) - noise ** 2))
        if signal < MIN_SNR * noise:
            eff = abs(w.deflection_deg + offset)
            weak.append(eff * MIN_SNR * noise / max(signal, 1e-3 * noise))
            reasons.append(f"the {w.deflection_deg:+g}° step ({eff:.1f}° with the offset) moves "
                           f"the rate by {signal:.2f} deg/s RMS against {noise:.2f} deg/s of "
                           "noise")
    min_step = float(math.ceil(max(weak))) if weak else None
    max_step = math.floor(min(sizes)) if sizes else None
    if max_step is not None and max_step < 1.0:
        max_step = 1.0
    if min_step is not None:
        min_step = min(min_step, fin_limit_deg)
    return StepAdvice(plane, need, None if max_step is None else float(max_step), offset,
                      tuple(reasons), min_step)
