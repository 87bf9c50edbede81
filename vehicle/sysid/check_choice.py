"""Whether a yaw fit models the rudder stepper's position check: decided by the data.

The Caribou's stepper swung the rudder about −10° every 10 s and corrected it (§11.1,
Fig. 11.1–11.2), an input the logged command does not show. A yaw fit without it leaves the
swings' yaw rate in its error and is bent by them (on the field twin: 1.01 deg/s left, 5.8×
the noise, the inertia driven to its floor, refused). Modelling a check the vehicle does not
make costs nothing but a second fit. So :func:`identify_choosing_check` fits without it first
and, when that fit is refused or leaves well above the noise, fits again with the vehicle
file's check (its phase found by the fit) and keeps whichever explains the record better.
"""

from __future__ import annotations

import dataclasses

from vehicle.sysid.data import noise_levels

__all__ = ["IMPROVEMENT", "TRY_ABOVE_NOISE", "describes_check", "identify_choosing_check"]

#: The first fit is tried again with the check when it leaves more than this many times the
#: rate noise (or is refused).
TRY_ABOVE_NOISE = 1.5
#: The fit with the check is kept when its RMS rate error is at most this fraction of the
#: fit without it: a model with one more input (its phase fitted) always fits a little better.
IMPROVEMENT = 0.7


def describes_check(vehicle) -> bool:
    """Whether the vehicle file describes a position check (a swing at a period), whether or
    not it flies with it: what the second fit would model."""
    pc = getattr(getattr(vehicle, "actuator", None), "position_check", None)
    return pc is not None and pc.swing_deg != 0.0 and pc.period > 0.0


def identify_choosing_check(identify, logs, vehicle, initial_set, options, progress=None):
    """``(Identification, phrase)``: ``identify``'s fit, with the position check modelled when
    the data show it.

    Parameters
    ----------
    identify : callable
        :func:`vehicle.sysid.identify.identify` (passed in: this module sits below it).
    logs, vehicle, initial_set, options, progress
        As :func:`vehicle.sysid.identify.identify`. Only a yaw fit with
        ``options.position_check`` false and a vehicle file that :func:`describes_check` is
        ever fitted twice.

    Returns
    -------
    ident : Identification
        The fit kept; a phrase on the choice is added to its ``defaults``.
    phrase : str or None
        That phrase (None when only one fit was made).
    """
    say = progress or (lambda stage, info: None)
    first = identify(logs, vehicle, initial_set, options, progress)
    if options.plane != "yaw" or options.position_check or not describes_check(vehicle):
        return first, None
    rate_sigma, _ = noise_levels(first.data)
    rms1 = float(first.result.rms_after)
    noisy = rate_sigma > 0 and rms1 > TRY_ABOVE_NOISE * rate_sigma
    if first.verdict.ok and not noisy:
        return first, None
    pc = vehicle.actuator.position_check
    say("scan", {"what": "the fit with the rudder stepper's position check"})
    try:
        second = identify(logs, vehicle, initial_set,
                          dataclasses.replace(options, position_check=True), progress)
    except ValueError:  # a SysidError: the check's windows do not work out
        return first, None
    rms2 = float(second.result.rms_after)
    what = (f"the rudder stepper's position check ({pc.swing_deg:g}° every {pc.period:g} s, "
            f"§11.1)")
    better = rms2 <= IMPROVEMENT * rms1 and (second.verdict.ok or not first.verdict.ok)
    if better:
        phrase = (f"position check: modelled, as the data show it: {what} brings the rate "
                  f"error from {rms1:.3g} to {rms2:.3g} deg/s (--no-position-check fits "
                  f"without it)")
        second.defaults.insert(0, phrase)
        return second, phrase
    phrase = (f"position check: not modelled: {what} moved the rate error from {rms1:.3g} "
              f"to {rms2:.3g} deg/s only (--position-check models it anyway)")
    first.defaults.insert(0, phrase)
    return first, phrase
