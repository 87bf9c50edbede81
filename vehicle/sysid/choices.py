"""What the data decide when ``auv sysid`` is given no option for it: the rudder stepper's
position check, the navigation latency, and, for a fit still refused, the windows.

Two inputs of the 2003 Caribou that no log line states (docs/sysid.md, "Position check and
latency"): the stepper swung the rudder about −10° every 10 s and corrected it (§11.1,
Fig. 11.1–11.2), and the navigation data were posted late (§12, Chapter 7). A fit without them
leaves their response in its error and is bent by it: on the field twin the yaw fit without
the check leaves 1.01 deg/s (5.8× the noise, the inertia at its floor) and is refused.
Modelling either costs only more fits, so :func:`identify_choosing_timings` fits without them
first and, when that fit is refused or leaves well above the noise, fits again with each in
turn (the check the vehicle file describes, its phase found by the fit; the latency found over
0–0.4 s) and keeps what explains the record clearly better.

A fit still refused is then tried on the steps alone, without their closed-loop recoveries:
§9.3's own windows (the clean first seconds of each step). The recoveries pin a linear fit
better when the record stays linear, but a slow closed-loop tail the model cannot follow can
draw it to a slow pole–zero pair that nearly cancels (a perturbed twin: pole −0.014, zero
−0.021, poles ±206 %, refused; the steps alone −0.53, −0.37, zero −0.43, trusted).
"""

from __future__ import annotations

import dataclasses

__all__ = ["IMPROVEMENT", "TRY_ABOVE_NOISE", "describes_check", "identify_choosing_timings"]

#: A fit is tried again when it leaves more than this many times the rate noise (or is
#: refused).
TRY_ABOVE_NOISE = 1.5
#: The refit is kept when its RMS rate error is at most this fraction of the fit before it
#: (one more input, fitted, always fits a little better), or when it is trusted where the fit
#: before it was refused and leaves less.
IMPROVEMENT = 0.7


def describes_check(vehicle) -> bool:
    """Whether the vehicle file describes a position check (a swing at a period), whether or
    not it flies with it: what the refit would model."""
    pc = getattr(getattr(vehicle, "actuator", None), "position_check", None)
    return pc is not None and pc.swing_deg != 0.0 and pc.period > 0.0


def _poor(ident) -> bool:
    rate_sigma = float(ident.settings.rate_sigma)  # the noise the fit measured
    rms = float(ident.result.rms_after)
    return not ident.verdict.ok or (rate_sigma > 0 and rms > TRY_ABOVE_NOISE * rate_sigma)


def _better(second, first) -> bool:
    rms1, rms2 = float(first.result.rms_after), float(second.result.rms_after)
    if first.verdict.ok and not second.verdict.ok:
        return False
    return rms2 <= IMPROVEMENT * rms1 or (second.verdict.ok and not first.verdict.ok
                                          and rms2 < rms1)


def identify_choosing_timings(identify, logs, vehicle, initial_set, options, progress=None, *,
                              check: bool = True, latency: bool = True, windows: bool = True):
    """``(Identification, phrases)``: ``identify``'s fit, with the position check and the
    navigation latency modelled when the data show them.

    Parameters
    ----------
    identify : callable
        :func:`vehicle.sysid.identify.identify` (passed in: this module sits below it).
    logs, vehicle, initial_set, options, progress
        As :func:`vehicle.sysid.identify.identify`.
    check : bool
        The check is the data's to decide: only for a yaw fit, with ``options.position_check``
        false, on a vehicle file that :func:`describes_check`.
    latency : bool
        The latency is the data's to decide (``options.latency_s`` is then the one tried
        first, normally 0).
    windows : bool
        A fit still refused is tried on the steps alone (``after_s`` 0), when the windows are
        the default ones (no ``after_s``, ``window_s`` or windows by hand).

    Returns
    -------
    ident : Identification
        The fit kept; a phrase per choice made is put first in its ``defaults``.
    phrases : list of str
        Those phrases (empty when only one fit was made).
    """
    say = progress or (lambda stage, info: None)
    best = identify(logs, vehicle, initial_set, options, progress)
    phrases: list[str] = []
    tries = []  # (what, short, change, flag without, flag with, tried only when refused)
    if check and options.plane == "yaw" and not options.position_check \
            and describes_check(vehicle):
        pc = vehicle.actuator.position_check
        tries.append((f"the rudder stepper's position check ({pc.swing_deg:g}° every "
                      f"{pc.period:g} s, §11.1)", "position check",
                      {"position_check": True}, "--no-position-check", "--position-check",
                      False))
    if latency and options.latency_s is not None:
        tries.append(("the navigation latency found by the fit over 0-0.4 s (§12)",
                      "navigation latency", {"latency_s": None}, "--latency-s S",
                      "--find-latency", False))
    if windows and options.after_s is None and options.window_s is None \
            and not options.windows:
        tries.append(("the steps alone, without their closed-loop recoveries (§9.3's "
                      "windows)", "windows", {"after_s": 0.0}, "--after-s S",
                      "--after-s 0", True))
    for what, short, change, off_flag, on_flag, refused_only in tries:
        if not _poor(best) or (refused_only and best.verdict.ok):
            continue
        say("scan", {"what": what})
        try:
            refit = identify(logs, vehicle, initial_set,
                             dataclasses.replace(best.options, **change), progress)
        except ValueError:  # a SysidError: the refit's windows do not work out
            continue
        rms1, rms2 = float(best.result.rms_after), float(refit.result.rms_after)
        verdicts = (f"{'trusted' if best.verdict.ok else 'refused'} → "
                    f"{'trusted' if refit.verdict.ok else 'refused'}")
        kept = _better(refit, best)
        if short == "windows":  # not an input: the same model on fewer samples
            phrases.append(f"windows: {'fitted on' if kept else 'tried'} {what}: RMS rate "
                           f"error {rms1:.3g} → {rms2:.3g} deg/s ({verdicts}; "
                           + (f"{off_flag} takes the recoveries)" if kept else
                              f"{on_flag} fits them so)"))
        elif kept:
            phrases.append(f"{short}: modelled, as the data show it: {what} brings the rate "
                           f"error from {rms1:.3g} to {rms2:.3g} deg/s ({verdicts}; "
                           f"{off_flag} fits without it)")
        else:
            phrases.append(f"{short}: not modelled: {what} moved the rate error from "
                           f"{rms1:.3g} to {rms2:.3g} deg/s only ({verdicts}; {on_flag} "
                           f"models it anyway)")
        if kept:
            best = refit
    best.defaults[:0] = phrases
    return best, phrases
