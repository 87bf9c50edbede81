"""The fitting stage of ``auv forward-design``: both planes identified from the step missions.

:func:`identify_planes` fits yaw from the rudder steps, then pitch seeded with the yaw fit, and
writes each fit's report (JSON, PNG) into the report folder; an untrusted fit stops the design
with sysid's advice on what to fly instead.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

from apps.commands.forward_design.missions import STEP_MISSIONS, PipelineError, signals
from apps.jsonutil import jsonable as _jsonable

#: A fit is adequate when its RMS rate error is at most this many times the rate noise
#: (the threshold of H5's model-adequacy warning in :func:`vehicle.sysid.identify.identify`).
ADEQUATE = 2.0

def write_json(path: Path, doc: dict) -> Path:
    """Write ``doc`` as indented JSON to ``path``; returns ``path``."""
    path.write_text(json.dumps(doc, indent=1, default=_jsonable))
    return path


def _window_check(mission, logs, veh, seed, opts, ident, window: float) -> list[str]:
    """The same fit with the other window length (5 or 10 s), as a note."""
    from vehicle.sysid.identify import identify
    from vehicle.sysid.options import SysidError

    other = 10.0 if window < 7.5 else 5.0
    try:
        alt = identify([(mission, signals(logs[mission]))], veh, seed,
                       dataclasses.replace(opts, window_s=other))
    except SysidError as exc:
        return [f"window check: {other:g} s windows do not fit ({exc})"]
    return [f"window check: {window:g} s windows leave an RMS rate error of "
            f"{ident.result.rms_after:.3f} deg/s "
            f"({ident.result.rms_after / ident.settings.rate_sigma:.1f}× the noise), "
            f"{other:g} s windows {alt.result.rms_after:.3f} deg/s "
            f"({alt.result.rms_after / alt.settings.rate_sigma:.1f}×) at U {alt.U:.2f} m/s"]


def identify_planes(logs: dict, veh, start, args, out: Path, say,
                    stepper: tuple[bool, bool] = (False, False)) -> tuple:
    """Yaw from the rudder steps (``STEP_MISSIONS[0]``), then pitch from ``elevator_steps``
    seeded with the yaw fit.

    ``stepper``: the truth's rudder makes the position check (its phase is found by the fit)
    and its navigation data are late (the latency is found by the fit);
    :func:`apps.commands.forward_design.missions.truth_stepper`.

    Returns ``(fitted LinearSet, {plane: summary dict}, [files])``.
    """
    from vehicle.design.forward import needs_rescale, plane_key_numbers, rescale_moment
    from vehicle.sysid.identify import identify
    from vehicle.sysid.options import Options, SysidError
    from vehicle.sysid.report import to_json

    mass = veh.linear_mass
    seed = start
    check, late = stepper
    timing = {"latency_s": None if late else 0.0}
    summaries, files = {}, []
    for plane, mission, window in (("yaw", STEP_MISSIONS[0], args.yaw_window_s),
                                   ("pitch", STEP_MISSIONS[1], args.pitch_window_s)):
        if plane == "yaw":
            estimate = args.estimate_offset or args.offset_deg is None
            opts = Options(plane="yaw", window_s=window, estimate_offset=estimate,
                           offset_deg=None if estimate else args.offset_deg,
                           position_check=check, **timing)
        else:
            # Z_ẇ held at the seed's, the yaw fit's Y_v̇ mirrored (pitch_from_yaw): rate data do
            # not see the heave equation's scale (m − Z_ẇ with Z_w, Z_q, Z_δe), which the
            # depth loop's design does. On the field twin holding set A's −632 kg instead, or
            # freeing it, moves the pitch fit's poles and zero by 1-4 points
            # (docs/field_twin.md, "Why the pitch fit misses T9.3's sets")
            opts = Options(plane="pitch", window_s=window, pitch_from_yaw=True,
                           fix={"Zwdot": None}, **timing)
        say(f"fit: {plane} plane from {mission} ("
            + (f"{window:g} s windows)" if window else "sysid's windows: each step and its "
               "recovery while the record stays linear)"))
        try:
            ident = identify([(mission, signals(logs[mission]))], veh, seed, opts)
        except SysidError as exc:
            raise PipelineError(f"{plane} fit: {exc}") from None
        if ident.verdict is not None and not ident.verdict.ok:  # not trusted: no tuning on it
            from apps.commands.step_advice import refusal_advice

            write_json(out / f"fit_{plane}.json", to_json(ident))
            _, advice = refusal_advice(ident, veh.actuator.limit_deg)
            raise PipelineError(f"{plane} fit: {ident.verdict.line(plane)}; stopped before "
                                f"tuning (the fit's report: {out / f'fit_{plane}.json'}). "
                                f"{advice}")
        fitted = ident.fitted_set
        notes = [d for d in ident.defaults if d.startswith(("position check", "navigation"))]
        notes += list(ident.warnings)
        if window is not None:  # a fixed length, checked against the data: the other one
            notes += _window_check(mission, logs, veh, seed, opts, ident, window)
        inert = "Izz" if plane == "yaw" else "Iyy"
        if needs_rescale(fitted, plane):
            bad = getattr(getattr(fitted, plane), inert)
            target = getattr(getattr(start, plane), inert)
            fitted = rescale_moment(fitted, plane, mass, target)
            notes.append(f"the fit ended at {inert} = {bad:.0f} kg·m² (the moment equation's "
                         "scale is not seen by rate data); moved along that direction to the "
                         f"start model's {inert} = {target:.0f} kg·m² (same responses)")
        key = plane_key_numbers(fitted, mass, plane)
        res = ident.result
        alpha = ident.accel.alpha if ident.accel is not None else float("nan")
        summaries[plane] = {
            "mission": mission, "window_s": window, "U": ident.U,
            "windows": sum(w.accepted for w in ident.windows), "rms_before": ident.rms_before,
            "rms_after": res.rms_after, "rms_windows_after": list(res.rms_windows_after),
            "rate_noise": ident.settings.rate_sigma, "alpha": alpha,
            "adequate": bool(res.rms_after <= ADEQUATE * ident.settings.rate_sigma),
            "offset_deg": math.degrees(res.offset),
            "latency_s": float(ident.options.latency_s or 0.0),
            "params": {k: float(v) for k, v in vars(getattr(fitted, plane)).items()},
            "key": key, "notes": notes}
        doc = to_json(ident, {"pipeline_set": summaries[plane]})
        files.append(write_json(out / f"fit_{plane}.json", doc))
        try:
            from vehicle.sysid.figures import write_png

            files += write_png(ident, out)
        except ImportError:
            pass
        say(f"fit: {plane}: RMS rate error {ident.rms_before:.3f} -> {res.rms_after:.3f} deg/s "
            f"at U {ident.U:.2f} m/s; poles {key['poles']}")
        for n in notes:
            say(f"fit: {plane}: note: {n}")
        seed = fitted
    return seed, summaries, files
