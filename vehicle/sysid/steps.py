"""Where the identification steps of a log are: the rules that find them.

A step is a stretch where one plane's loop was open and its fin held at a constant deflection.
The rules, in order of preference (the first that finds any step of the plane wins): the helm's
``marker`` (``SYSID_STEP``), the control ``flag``, the command ``source``, or the ``signal``
alone (:func:`from_signals`, for logs of other vehicles); each in full: docs/sysid.md ("Where
the steps are"). Each rule returns plain dicts ``{"start", "end", "index", "deflection_deg",
"duration_s", "origin"}`` (times in s; ``end`` None when the log stops inside the step).
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from vehicle.sysid.signals import ACTUAL_VAR, CONTROL_FLAG, DESIRED_VAR, Signal

__all__ = ["MARKER_VAR", "HELD_S", "JUMP_DEG", "parse_marker", "from_markers", "from_flags",
           "from_sources", "from_signals", "find_steps", "OTHER_PLANE"]

#: The helm's step marker variable.
MARKER_VAR = "SYSID_STEP"
OTHER_PLANE = {"yaw": "pitch", "pitch": "yaw"}
#: Signal rule: shortest hold (s) of the deflection that counts as a step.
HELD_S = 3.0
#: Source rule: a run of other posts shorter than this (s) is a blip, not a step (the helm
#: zeroing the fins at the mission's end).
BLIP_S = 0.5
#: Signal rule: smallest jump (deg) into the held value.
JUMP_DEG = 1.0
#: Signal rule: seconds before the jump in which the command must have been moving (a working
#: loop), and after it in which the other plane's command must move.
LOOK_S = 2.0
#: Signal rule: a command counts as held while it stays within this of its first value (deg);
#: a measured deflection within 4 of its noise levels (at least 0.05°).
HELD_TOL_DEG = 0.01


def parse_marker(text: str) -> dict[str, str]:
    """``"event=start,plane=yaw,index=1"`` → ``{"event": "start", "plane": "yaw", ...}``.

    Keys are lower-cased and stripped; parts without ``=`` are ignored.
    """
    out = {}
    for part in str(text).split(","):
        key, sep, value = part.partition("=")
        if sep:
            out[key.strip().lower()] = value.strip()
    return out


def _float(text: str | None) -> float | None:
    try:
        return None if text is None else float(text)
    except ValueError:
        return None


def from_markers(sig: Signal, plane: str) -> list[dict]:
    """Steps of ``plane`` from the ``SYSID_STEP`` markers ``sig``."""
    steps: dict[int, dict] = {}
    order: list[int] = []
    for t, text in zip(sig.times.tolist(), sig.values.tolist(), strict=True):
        m = parse_marker(text)
        if m.get("plane", "").lower() != plane:
            continue
        try:
            idx = int(m.get("index", len(order) + 1))
        except ValueError:
            idx = len(order) + 1
        event = m.get("event", "").lower()
        if event == "start":
            steps[idx] = {"start": t, "end": None, "index": idx,
                          "deflection_deg": _float(m.get("deflection_deg")),
                          "duration_s": _float(m.get("duration_s")), "origin": "marker"}
            order.append(idx)
        elif event == "end" and idx in steps and steps[idx]["end"] is None:
            steps[idx]["end"] = t
    return [steps[i] for i in dict.fromkeys(order)]


def _flag_intervals(sig: Signal) -> list[tuple[float, float | None]]:
    out, start = [], None
    for t, v in zip(sig.times.tolist(), sig.values.tolist(), strict=True):
        off = str(v).strip().lower() == "false"
        if off and start is None:
            start = t
        elif not off and start is not None:
            out.append((start, t))
            start = None
    if start is not None:
        out.append((start, None))
    return out


def _controller_source(cmd: Signal) -> str | None:
    if cmd.sources is None or len(cmd) == 0:
        return None
    return Counter(cmd.sources.tolist()).most_common(1)[0][0]


def from_flags(signals: dict[str, Signal], plane: str) -> list[dict]:
    """Steps of ``plane`` from its control flag (see the module docstring)."""
    name = next((f for f in CONTROL_FLAG[plane] if f in signals), None)
    if name is None:
        return []
    cmd = signals.get(DESIRED_VAR[plane])
    ctrl = _controller_source(cmd) if cmd is not None else None
    steps = []
    for k, (start, end) in enumerate(_flag_intervals(signals[name])):
        if ctrl is not None:
            sel = (cmd.times >= start) & (cmd.sources != ctrl)
            if end is not None:
                sel &= cmd.times < end
            if sel.any():
                start = float(cmd.times[np.argmax(sel)])
        steps.append({"start": start, "end": end, "index": k + 1, "deflection_deg": None,
                      "duration_s": None, "origin": "flag"})
    return steps


def from_sources(signals: dict[str, Signal], plane: str) -> list[dict]:
    """Steps of ``plane`` from the posting apps of its command (see the module docstring)."""
    cmd = signals.get(DESIRED_VAR[plane])
    ctrl = _controller_source(cmd) if cmd is not None else None
    if ctrl is None:
        return []
    other = cmd.sources != ctrl
    # a race of posts: the controller's last post logged at the step's first time stamp,
    # after the step's own, does not split the step
    same = np.concatenate([[False], np.diff(cmd.times) == 0.0])
    other = other | (same & np.concatenate([[False], other[:-1]]))
    steps, k, n = [], 0, len(cmd)
    while k < n:
        if not other[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and other[j + 1]:
            j += 1
        end = float(cmd.times[j + 1]) if j + 1 < n else float(cmd.times[j])
        if j > k and end - float(cmd.times[k]) >= BLIP_S:  # not the helm's last word
            steps.append({"start": float(cmd.times[k]), "end": end, "index": len(steps) + 1,
                          "deflection_deg": None, "duration_s": None, "origin": "source"})
        k = j + 1
    return steps


def _runs(v: np.ndarray, tol: float) -> list[tuple[int, int]]:
    """Maximal runs ``[i, j)`` of samples within ``tol`` of the run's first sample."""
    out, i, n = [], 0, v.size
    while i < n:
        j = i + 1
        while j < n and abs(v[j] - v[i]) <= tol:
            j += 1
        out.append((i, j))
        i = j
    return out


def _moving(sig: Signal | None, t0: float, t1: float, tol: float) -> bool | None:
    """Whether ``sig`` takes at least three distinct values (beyond ``tol``) in [t0, t1);
    None without samples there."""
    if sig is None or len(sig) == 0:
        return None
    sel = (sig.times >= t0) & (sig.times < t1)
    vals = sig.values[sel].astype(float)
    if vals.size < 3:
        return None
    return bool(np.ptp(vals) > tol and np.unique(np.round(vals / max(tol, 1e-9))).size >= 3)


def _noise(v: np.ndarray) -> float:
    d3 = np.diff(v, 3)
    if d3.size < 3:
        return 0.0
    return float(1.4826 * np.median(np.abs(d3 - np.median(d3))) / np.sqrt(20.0))


def from_signals(signals: dict[str, Signal], plane: str, held_s: float = HELD_S,
                 jump_deg: float = JUMP_DEG) -> list[dict]:
    """Steps of ``plane`` from the deflection signals alone (rule 4 of the module docstring).

    A step is a run of the plane's command ``DESIRED_*`` (or, when the log has none, the
    measured ``ACTUAL_*``) that

    - stays within :data:`HELD_TOL_DEG` of its first value (a measured deflection: within
      four noise levels, at least 0.05°) for ``held_s`` seconds or more;
    - starts with a jump of at least ``jump_deg`` from the sample before it;
    - jumps out of a working loop: in the :data:`LOOK_S` seconds before the jump the command
      moved (three distinct values or more) — this is what keeps a controller pinned at the
      fin's limit during the recovery after a step from counting as a new step;
    - is not an all-stop: the other plane's command keeps moving during the first
      :data:`LOOK_S` seconds of the hold (when the log has it).

    A measured deflection reaches the held value only after the actuator's lag: the step
    then starts at the last sample (at most 3 s back) still as far from it as the fin was
    before it set off.
    """
    var = DESIRED_VAR[plane]
    sig = signals.get(var)
    if sig is None or len(sig) < 3:
        var = ACTUAL_VAR[plane]
        sig = signals.get(var)
        if sig is None or len(sig) < 3:
            return []
    measured = var == ACTUAL_VAR[plane]
    t = sig.times.astype(float)
    v = sig.values.astype(float)
    tol = max(4.0 * _noise(v), 0.05) if measured else HELD_TOL_DEG
    other = signals.get(DESIRED_VAR[OTHER_PLANE[plane]])
    if other is None or len(other) < 3:
        other = signals.get(ACTUAL_VAR[OTHER_PLANE[plane]])
    other_tol = HELD_TOL_DEG if other is not None and \
        other is signals.get(DESIRED_VAR[OTHER_PLANE[plane]]) else tol
    steps = []
    for i, j in _runs(v, tol):
        end = float(t[j]) if j < t.size else None
        last = float(t[j - 1]) if j >= t.size else float(t[j])
        if i == 0 or last - float(t[i]) < held_s - 1e-9:
            continue
        level = float(np.median(v[i:j]))
        k = i - 1  # the sample before the step
        if measured:  # where the fin set off: the last sample (≤ 3 s back) still at the
            # distance from the new value it started from (ramp, lag and overshoot between)
            back = np.flatnonzero((t >= t[i] - 3.0) & (np.arange(t.size) < i))
            d = np.abs(v[back] - level)
            near = d >= d.max() - max(tol, 0.03 * d.max())
            k = int(back[np.flatnonzero(near)[-1]])
        else:  # a race of posts: the held value may share the time stamp before it
            group = np.flatnonzero(t == t[k])
            if np.any(np.abs(v[group] - v[i]) <= tol):
                k = int(group[0]) - 1
                if k < 0:
                    continue
        if abs(level - v[k]) < jump_deg:
            continue
        t0 = float(t[k] if measured else t[k + 1])
        if not _moving(sig, t0 - LOOK_S, t0 - 1e-9, tol):
            continue
        if _moving(other, t0, t0 + LOOK_S, other_tol) is False:
            continue
        steps.append({"start": t0, "end": end, "index": len(steps) + 1,
                      "deflection_deg": round(level, 6), "duration_s": None,
                      "origin": "signal"})
    return steps


def find_steps(signals: dict[str, Signal], plane: str) -> list[dict]:
    """Steps of ``plane`` by the first rule that finds any (module docstring order)."""
    steps = from_markers(signals[MARKER_VAR], plane) if MARKER_VAR in signals else []
    if not steps:
        steps = from_flags(signals, plane)
    if not steps:
        steps = from_sources(signals, plane)
    if not steps:
        steps = from_signals(signals, plane)
    return steps
