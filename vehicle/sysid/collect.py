"""The windows of every log and the fit's data for them (stage 1 of :func:`.identify`).

:func:`gather` differentiates the rates a log lacks from its angles
(:mod:`~vehicle.sysid.differentiate`), finds and screens the windows
(:mod:`~vehicle.sysid.windows`), picks each window's input (the logged duct angle, else the
actuator model of the command) and prepares the arrays (:mod:`~vehicle.sysid.data`);
:func:`input_phrase` says which input the defaults chose.
"""

from __future__ import annotations

import dataclasses

from vehicle.sysid.data import (
    WindowData,
    actual_departure,
    common_period,
    operating_point,
    prepare_window,
)
from vehicle.sysid.differentiate import with_derived_rates
from vehicle.sysid.options import Options, SysidError, input_choice
from vehicle.sysid.signals import ACTUAL_VAR, DESIRED_VAR
from vehicle.sysid.windows import find_windows, screen_windows
from vehicle.sysid.windows import warnings as window_warnings

__all__ = ["gather", "input_phrase"]


def gather(logs, vehicle, o: Options, say):
    """Windows of every log, screened; the accepted ones' data; the rates made from angles.

    Returns ``(windows, good, data, h, warnings, derivations)``: every window (rejected
    ones too), the accepted ones with their signals, their
    :class:`~vehicle.sysid.data.WindowData`, the grid step (s), warnings, and
    ``{plane: {label: Derivation}}``.
    """
    plane = o.plane
    lin = dataclasses.replace(o.linear, fin_limit_deg=vehicle.actuator.limit_deg)
    windows, owners, derivations = [], [], {}
    for label, raw in logs:
        signals, made = with_derived_rates(raw, o.rate_half_width_s)
        for p, d in made.items():
            derivations.setdefault(p, {})[label] = d
        try:
            found = find_windows(signals, plane, o.window_s, label, o.after_s,
                                 hand=o.windows, linear=lin)
        except ValueError as exc:
            raise SysidError(f"{label}: {exc}") from None
        ws = screen_windows(signals, found, o.window_s, o.limits)
        windows.extend(ws)
        owners.extend([(label, signals)] * len(ws))
    say("windows", {"windows": windows})
    good = [(w, s) for w, s in zip(windows, owners, strict=True) if w.accepted]
    if not good:
        found = "no step windows were found" if not windows else \
            "every window was rejected: " + "; ".join(f"{w.label}: {w.rejected}"
                                                      for w in windows)
        raise SysidError(f"nothing to identify the {plane} plane from ({found})")
    h = common_period([s for _, (_, s) in good], [w for w, _ in good])
    data, warnings = [], []
    trims = {}  # pitch: each log's trim (data.operating_point), keyed by its signals
    if plane == "pitch" and o.about_trim:
        for _, (_, s) in good:
            if id(s) not in trims:
                trims[id(s)] = operating_point(s, [w for w, (_, g) in good if g is s])
    for w, (label, s) in good:
        inp = input_choice(o, plane, s, w.t0 - 5.0, w.end)
        deriv = derivations.get(plane, {}).get(label)
        try:
            d = prepare_window(s, w, vehicle.actuator, h, input=inp, derivation=deriv,
                               check_phase_s=o.check_phase_s if o.position_check else None,
                               latency_s=o.latency_s or 0.0, trim=trims.get(id(s)))
        except (KeyError, ValueError) as exc:
            raise SysidError(f"{w.label}: cannot prepare the window ({exc})") from None
        data.append(d)
        notes = window_warnings(s, w, o.limits)
        if inp == "model":
            notes.append(actual_departure(s, d, plane))
        warnings.extend(f"{w.label}: {n}" for n in notes if n)
    good = [(w, s) for w, (_, s) in good]
    return windows, good, data, h, warnings, derivations


def input_phrase(o: Options, data: list[WindowData]) -> str:
    """The input's phrase for the defaults line ('' when ``--input`` chose it)."""
    plane = o.plane
    if o.input != "auto":
        return ""
    used = {d.input for d in data}
    act, cmd = ACTUAL_VAR[plane], DESIRED_VAR[plane]
    if used == {"actual"}:
        ref = "referred to the command's zero" if all(d.readback_deg is not None
                                                     for d in data) else "no command logged"
        return f"input: the logged duct angle {act} ({ref}; --input model: {cmd} through " \
               "the actuator model)"
    if used == {"model"}:
        return f"input: {cmd} through the actuator model ({act} not logged over the windows)"
    return f"input: {act} where logged, else {cmd} through the actuator model"
