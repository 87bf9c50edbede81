"""Times the log does not state, found by the fit's own RMS: the stepper's check phase, the
navigation latency.

The 2003 Caribou (§11.1, §12) had two timings no log line records: the rudder stepper's
position check swings the duct every ``period`` s on its own clock, and the navigation data
reached the controllers late. A linear fit that models neither leaves several times the
noise (the swings are a −10° input the command does not show). Both are found here by
fitting at each candidate value and keeping the one that leaves the least RMS rate error: the
swing's phase on a coarse grid of the swing's own length, then to 0.1 s around the best; the
latency over 0–0.4 s at the 10 Hz loops' 0.1 s (docs/sysid.md, "Position check and latency").
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

__all__ = ["best_phase", "best_latency", "find_timings", "LATENCIES_S", "FINE_S"]

#: Latencies tried (s): up to four 10 Hz loop periods.
LATENCIES_S = (0.0, 0.1, 0.2, 0.3, 0.4)
#: Resolution of the phase (s): one 10 Hz tick.
FINE_S = 0.1


def best_phase(rms_at, period_s: float, duration_s: float) -> tuple[float, float]:
    """The check phase in ``[0, period_s)`` (s) with the least ``rms_at(phase)``, and that RMS.

    A coarse pass at steps of the swing's length (at least 0.5 s, so a swing cannot fall
    between two tries unseen), then :data:`FINE_S` steps over ± half a coarse step.
    """
    coarse = max(0.5, float(duration_s))
    n = max(1, int(math.ceil(period_s / coarse - 1e-9)))
    tried = {}

    def at(phase: float) -> float:
        key = round(phase % period_s, 6)
        if key not in tried:
            tried[key] = float(rms_at(key))
        return tried[key]

    best = min((k * period_s / n for k in range(n)), key=at)
    fine = np.arange(-0.5 * coarse, 0.5 * coarse + 1e-9, FINE_S)
    best = min((best + f for f in fine), key=at)
    key = round(best % period_s, 6)
    return key, tried[key]


def best_latency(rms_at, latencies=LATENCIES_S) -> tuple[float, float]:
    """The latency (s) of ``latencies`` with the least ``rms_at(latency)``, and that RMS."""
    got = {float(L): float(rms_at(float(L))) for L in latencies}
    best = min(got, key=got.get)
    return best, got[best]


def find_timings(identify, logs, vehicle, initial_set, o, say):
    """``(o, phrases)``: the options with the check phase and the latency they leave to the
    tool found by ``identify``'s RMS (:func:`vehicle.sysid.identify.identify`, passed in),
    and the defaults' phrases; ``o`` unchanged when it leaves neither."""
    phrases = []
    check = o.position_check and o.plane == "yaw"
    if not (check and o.check_phase_s is None) and o.latency_s is not None:
        return o, phrases
    # the rate alone and no prior: the RMS only has to rank the timings (half the time)
    quick = dataclasses.replace(o, use_velocity=False, prior_weight=0.0,
                                check_phase_s=o.check_phase_s or 0.0,
                                latency_s=o.latency_s or 0.0)

    def rms(**change) -> float:
        try:
            return identify(logs, vehicle, initial_set,
                            dataclasses.replace(quick, **change)).result.rms_after
        except ValueError:  # a SysidError too
            return math.inf

    if check and o.check_phase_s is None:
        pc = vehicle.actuator.position_check
        say("scan", {"what": "position-check phase"})
        phase, level = best_phase(lambda p: rms(check_phase_s=p), pc.period, pc.duration)
        quick = dataclasses.replace(quick, check_phase_s=phase)
        phrases.append(f"position check: the rudder's {pc.swing_deg:g}° swing every "
                       f"{pc.period:g} s at {phase:.1f} s past each period (found by the fit: "
                       f"RMS {level:.3g} deg/s; --check-phase-s holds it)")
    if o.latency_s is None:
        say("scan", {"what": "navigation latency"})
        # the swings stay where the fit found them in the navigation record
        base = quick.check_phase_s if check else None
        lat, level = best_latency(lambda L: rms(latency_s=L, check_phase_s=(
            None if base is None else base - L)))
        quick = dataclasses.replace(quick, latency_s=lat, check_phase_s=(
            None if base is None else base - lat))
        phrases.append(f"navigation latency {lat:.1f} s (found by the fit over 0-0.4 s: RMS "
                       f"{level:.3g} deg/s; --latency-s holds it)")
    return dataclasses.replace(o, check_phase_s=quick.check_phase_s,
                               latency_s=quick.latency_s), phrases
