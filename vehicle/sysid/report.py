"""Reports of an identification: a terminal text (T9.1–T9.10 style tables) and a JSON document.

JSON keys (angles in degrees where the key says so, parameters SI as in the vehicle file):
``plane``, ``U``, ``initial`` / ``fitted`` (dicts keyed ``Yv``, ``Nv`` … as ``auv model
linearize``), ``stderr`` (same keys, None where the data cannot determine the parameter),
``offset_deg`` / ``offset_stderr_deg``, ``heave_force_N`` / ``heave_force_stderr_N`` /
``net_buoyancy_kg`` (pitch: the constant heave force Z0 and −Z0/g), ``tf_initial`` /
``tf_fitted`` (as ``auv model tf``: ``num``, ``den``, ``poles``, ``zeros`` plus the steady state
and stability factor), ``rms_before`` / ``rms_after`` (deg/s: ``overall`` and ``windows``),
``unidentifiable`` (list of directions), ``windows`` (every window found, with ``accepted`` /
``rejected``), ``accel`` (T9.1/T9.2), ``sensitivity`` (T9.6), ``singular_values``,
``identifiability`` (plain statement), ``fit`` (method, evaluations, seconds, message),
``speeds`` (carried sets), ``defaults`` (what the tool chose, one phrase each), ``inputs`` (per
accepted window: ``model`` or ``actual`` and the readback offset taken off a logged angle),
``rates_derived`` (rates differentiated from angles), ``use_velocity``, ``verdict`` (``ok``,
``problems``, ``line``: see :mod:`vehicle.sysid.verdict`).
"""

from __future__ import annotations

import math

import numpy as np

from vehicle.linear.tf import format_poly, format_roots
from vehicle.sysid import model as pm
from vehicle.sysid.problem import (
    DELAY,
    FORCE,
    OFFSET,
    FitSettings,
    Problem,
    is_input,
    is_nuisance,
)
from vehicle.sysid.signals import ACTUAL_VAR

__all__ = ["to_json", "to_text", "identifiability_statement", "window_curves", "SYMBOL"]

#: Printable symbols of the parameters.
SYMBOL = {"Yv": "Y_v", "Nv": "N_v", "Yr": "Y_r", "Nr": "N_r", "Ydr": "Y_δr", "Ndr": "N_δr",
          "Yvdot": "Y_v̇", "Izz": "Izz", "Nrdot": "N_ṙ", "Zw": "Z_w", "Mw": "M_w", "Zq": "Z_q",
          "Mq": "M_q", "Zde": "Z_δe", "Mde": "M_δe", "Zwdot": "Z_ẇ", "zcm": "z_CM", "Iyy": "Iyy",
          "Mqdot": "M_q̇", OFFSET: "offset", DELAY: "delay", FORCE: "Z_0"}
_TF = {"yaw": ("ψ/δr", "r/δr", "steady turn rate r/δr", "rad/s per rad"),
       "pitch": ("θ/δe", "q/δe", "steady pitch θ/δe", "rad/rad")}
_TRANSFER = {"yaw": "psi/delta_r", "pitch": "theta/delta_e"}


def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _tf_dict(summary, plane: str, stderr: dict | None = None) -> dict:
    out = {"transfer_function": _TRANSFER[plane], **summary.tf.as_dict(),
           "steady_state": summary.steady_state, "steady_state_name": summary.steady_state_name,
           "steady_state_units": summary.steady_state_units}
    if summary.stability_factor is not None:
        out["stability_factor"] = summary.stability_factor
    if stderr is not None:
        n_p = len(out["poles"])
        pairs = [[_num(a), _num(b)] for a, b in zip(stderr["real"], stderr["imag"], strict=True)]
        out["poles_stderr"] = pairs[:n_p]
        out["zeros_stderr"] = pairs[n_p:]
    return out


def identifiability_statement(ident) -> str:
    """A plain sentence on what these data can and cannot determine."""
    tr = ident.trust
    plane = ident.options.plane
    n_free = sum(1 for n in ident.free if not is_input(n) and not is_nuisance(n))
    n_struct = sum(1 for u in tr.unidentifiable if u["kind"] == "structural")
    n_data = sum(1 for u in tr.unidentifiable if u["kind"] == "data")
    seen = "rate" + (" and body velocity" if ident.options.use_velocity else "")
    text = (f"With {seen} data the {plane} model shows only its transfer function(s) "
            f"{tr.observed} ({tr.n_coefficients} coefficients"
            + (", the first fixed in advance by the measured initial acceleration because "
               f"{pm.INERTIA[plane]} follows {pm.CONTROL[plane]}" if ident.tied else "")
            + f"); the {n_free} free coefficients enter it through {tr.structural_rank} "
            f"independent combinations, so {n_struct} combination(s) cannot be determined by "
            "any record of this kind")
    text += " (they are seen only faintly, through the initial-state transients)." \
        if n_struct else "."
    if n_data:
        text += (f" {n_data} further direction(s) are measurable in principle but not by these "
                 "data (standard error above 25 %).")
    if n_struct or n_data:
        text += (" Individual coefficients on those directions are therefore not determined; "
                 "the transfer function (poles, zeros, steady state) is. "
                 + ("The prior weight keeps them at the initial model's values."
                    if ident.options.prior_weight > 0 else
                    "Without a prior weight they sit wherever the optimiser left them."))
    return text


def to_json(ident, extra: dict | None = None) -> dict:
    """The JSON document of an identification (see the module docstring)."""
    o = ident.options
    plane = o.plane
    res, tr = ident.result, ident.trust
    names = pm.PLANE_PARAMS[plane]
    initial = {k: float(getattr(getattr(ident.initial_set, plane), k)) for k in names}
    stderr = {k: None for k in names}
    for k, v in tr.stderr.items():
        if not is_input(k):
            stderr[k] = _num(v)
    out = {
        "plane": plane, "U": ident.U, "initial_carried_from_U": None,
        "initial": initial, "fitted": dict(res.params), "stderr": stderr,
        "free": [n for n in ident.free], "inertia_follows_initial_acceleration": ident.tied,
        "initial_velocity_fitted": (ident.options.fit_initial_velocity
                                    or ident.options.fit_initial_state),
        "initial_state_fitted": ident.options.fit_initial_state,
        "initial_states": {"measured": ident.problem.data.x0.tolist(),
                           "fitted": (res.x0.tolist() if res.x0 is not None else None),
                           "states": list(pm.STATES[plane])},
        "offset_deg": math.degrees(res.offset),
        "offset_stderr_deg": (_num(math.degrees(tr.stderr[OFFSET]))
                              if tr.stderr.get(OFFSET) is not None else None),
        "offset_estimated": OFFSET in ident.free,
        "delay_s": res.delay,
        "heave_force_N": res.force if plane == "pitch" else None,
        "heave_force_stderr_N": _num(tr.stderr.get(FORCE)),
        "heave_force_estimated": FORCE in ident.free,
        "net_buoyancy_kg": (-res.force / ident.problem.mass.g if plane == "pitch" else None),
        "delay_stderr_s": _num(tr.stderr.get(DELAY)),
        "delay_estimated": DELAY in ident.free,
        "after_s": o.after_s,
        "tf_initial": _tf_dict(ident.summary_initial, plane),
        "tf_fitted": _tf_dict(ident.summary_fitted, plane, ident.tf_poles_zeros_stderr),
        "rms_before": {"overall": ident.rms_before,
                       "windows": [float(v) for v in ident.rms_windows_before]},
        "rms_after": {"overall": res.rms_after,
                      "windows": [float(v) for v in res.rms_windows_after]},
        "rms_analytic": ident.analytic.as_dict() if ident.analytic is not None else None,
        "rms_units": "deg/s",
        "velocity_rms_before": ident.velocity_rms_before,
        "velocity_rms_after": ident.velocity_rms_after,
        "unidentifiable": [{**u, "singular_value": _num(u["singular_value"]),
                            "stderr": _num(u["stderr"])} for u in tr.unidentifiable],
        "identifiability": identifiability_statement(ident),
        "singular_values": [float(v) for v in tr.singular_values],
        "noise_estimate_dps": tr.s,
        "rate_noise_dps": ident.settings.rate_sigma,
        "windows": [w.as_dict() for w in ident.windows],
        "warnings": list(ident.warnings),
        "accel": ident.accel.as_dict() if ident.accel is not None else None,
        "sensitivity": ident.sensitivity,
        "fit": {"method": res.method, "nfev": res.nfev, "iterations": res.iterations,
                "seconds": res.seconds, "message": str(res.message),
                "prior_weight": o.prior_weight, "prior_weight_dps": ident.problem.prior_weight,
                "use_velocity": o.use_velocity,
                "velocity_weight": ident.settings.velocity_weight},
        "defaults": list(ident.defaults),
        "inputs": [{"window": d.window.label, "input": d.input,
                    "readback_deg": _num(d.readback_deg)} for d in ident.data],
        "rates_derived": {p: {k: {"rate": v.rate_var, "from": v.angle_var,
                                  "half_width": v.half_width, "noise_dps": v.noise}
                              for k, v in per.items()} for p, per in ident.derivations.items()},
        "use_velocity": ident.settings.use_velocity,
        "verdict": ({**ident.verdict.as_dict(), "line": ident.verdict.line(plane)}
                    if ident.verdict is not None else None),
        "speeds": {f"{u:g}": {"U": s.U, "thrust_pct": s.thrust_pct,
                              "yaw": {k: getattr(s.yaw, k) for k in pm.PLANE_PARAMS["yaw"]},
                              "pitch": {k: getattr(s.pitch, k)
                                        for k in pm.PLANE_PARAMS["pitch"]}}
                   for u, s in ident.speed_sets.items()},
    }
    if ident.initial_carried:
        out["initial_carried_from_U"] = ident.initial_source_U
    if ident.accel is not None:
        out["accel"]["implied_inertia_initial"] = ident.accel.implied_inertia(plane, initial)
        out["accel"]["implied_inertia_fitted"] = ident.accel.implied_inertia(plane, res.params)
    if extra:
        out.update(extra)
    return out


def _fmt(v: float | None, digits: int = 4) -> str:
    if v is None or not math.isfinite(v):
        return "—"
    return f"{v:.{digits}g}"


def to_text(ident) -> str:
    """The terminal report."""
    o = ident.options
    plane = o.plane
    res, tr = ident.result, ident.trust
    lines = []
    acc_n = sum(w.accepted for w in ident.windows)
    if o.windows:
        how = "windows given by hand"
    elif o.window_s is None:
        how = "whole steps"
    else:
        how = f"first {o.window_s:g} s of each step"
    if o.after_s is None and not o.windows:
        how += " and their recovery while the record stays linear"
    elif o.after_s:
        how += f" and up to {o.after_s:g} s of the recovery"
    lines.append(f"{plane} plane: {acc_n} of {len(ident.windows)} windows accepted "
                 f"({how}); U = {ident.U:.2f} m/s, sample period {ident.problem.data.h:.3f} s")
    if ident.defaults:
        lines.append("defaults: " + "; ".join(ident.defaults))
    lines.append("")
    lines.append("windows (rule that found each: marker, flag, source, signal, hand):")
    inputs = {d.window: d for d in ident.data}
    for w in ident.windows:
        state = "ok" if w.accepted else f"REJECTED: {w.rejected}"
        span = f"{w.t0:.1f}–{w.t1:.1f} s" if w.t_end is None else \
            f"{w.t0:.1f}–{w.t1:.1f}(–{w.t_end:.1f}) s"
        lines.append(f"  {w.label:<28s} {span:>21s}  [{w.origin}]  {state}")
        extra = [w.note] if w.note else []
        d = inputs.get(w)
        if d is not None and d.input == "actual" and d.readback_deg is not None:
            extra.append(f"input {ACTUAL_VAR[plane]}, which reads {d.readback_deg:+.2f}° off "
                         "the actuator model of the command")
        if extra:
            lines.append("      " + "; ".join(extra))
    for wmsg in ident.warnings:
        lines.append(f"  warning: {wmsg}")
    lines.append(f"  rate noise seen in the data: {ident.settings.rate_sigma:.3g} deg/s")
    init_name = "initial set" + (f" carried from {ident.initial_source_U:g} to {ident.U:.2f} m/s"
                                 f" ({o.speed_law} speed law)" if ident.initial_carried else "")
    off_word = "estimated" if OFFSET in ident.free else "held"
    lines.append(f"{init_name}; deflection zero offset {math.degrees(ident.settings.offset):+.2f}° "
                 f"({off_word})")
    if ident.accel is not None:
        a = ident.accel
        lines.append("")
        table = "T9.1" if plane == "yaw" else "T9.2"
        lines.append(f"initial angular acceleration per deflection ({table}; deg/s² per deg, "
                     "model signs):")
        lines.append(f"  {'window':<28s} {'Δδ deg':>8s} {'accel deg/s²':>13s} {'α':>8s} {'±':>7s}")
        for w in a.windows:
            lines.append(f"  {w.label:<28s} {w.step_deg:8.2f} {w.accel_dps2:13.3f} "
                         f"{w.alpha:8.3f} {_fmt(w.alpha_stderr, 2):>7s}")
        lines.append(f"  mean {a.alpha_mean:.3f}; weighted mean {a.alpha_weighted:.3f} ± "
                     f"{_fmt(a.alpha_weighted_stderr, 2)}; all windows at once {a.alpha:.3f} ± "
                     f"{_fmt(a.alpha_stderr, 2)} (used)")
        inertia, ctrl = pm.INERTIA[plane], pm.CONTROL[plane]
        init_p = {k: getattr(getattr(ident.initial_set, plane), k)
                  for k in pm.PLANE_PARAMS[plane]}
        lines.append(f"  ({inertia} − {SYMBOL[pm.ADDED_INERTIA[plane]]}) = {SYMBOL[ctrl]}/α: "
                     f"initial {SYMBOL[ctrl]} {init_p[ctrl]:.4g} → {inertia} "
                     f"{a.implied_inertia(plane, init_p):.4g}; fitted {SYMBOL[ctrl]} "
                     f"{res.params[ctrl]:.4g} → {inertia} "
                     f"{a.implied_inertia(plane, res.params):.4g} kg·m²")
    lines.append("")
    tie = f"; {pm.INERTIA[plane]} follows {pm.CONTROL[plane]}" if ident.tied else ""
    lines.append(f"fit: {res.method}, free {', '.join(ident.free)}{tie}; prior weight "
                 f"{o.prior_weight:g} × max(noise, RMS left) = "
                 f"{ident.problem.prior_weight:.3g} deg/s"
                 + (f"; with DVL velocity, weight {ident.settings.velocity_weight:.3g} deg/s "
                    "per m/s" if o.use_velocity else ""))
    lines.append(f"  RMS rate error {ident.rms_before:.4f} → {res.rms_after:.4f} deg/s "
                 f"({res.nfev} evaluations, {res.seconds:.2f} s): {res.message}")
    if ident.velocity_rms_after is not None and o.use_velocity:
        lines.append(f"  RMS velocity error {ident.velocity_rms_before:.4f} → "
                     f"{ident.velocity_rms_after:.4f} m/s")
    lines.append("")
    lines.append("parameters (T9.3 style):")
    lines.append(f"  {'':8s} {'initial':>10s} {'fitted':>10s} {'change':>8s} {'± stderr':>12s}")
    for k in pm.PLANE_PARAMS[plane]:
        v0 = getattr(getattr(ident.initial_set, plane), k)
        v1 = res.params[k]
        ch = (v1 / v0 - 1.0) * 100.0 if v0 != 0 else math.nan
        if k in tr.stderr:
            se = tr.stderr[k]
            note = "undetermined" if se is None else f"{se:.3g}"
        elif ident.tied and k == pm.INERTIA[plane]:
            note = f"follows {SYMBOL[pm.CONTROL[plane]]}"
        else:
            note = "fixed"
        lines.append(f"  {SYMBOL[k]:<8s} {v0:10.4g} {v1:10.4g} {ch:7.1f}% {note:>12s}")
    if OFFSET in ident.free:
        se = tr.stderr.get(OFFSET)
        note = f"±{math.degrees(se):.2g}°" if se else "undetermined"
        lines.append(f"  {'offset':<8s} {math.degrees(ident.settings.offset):9.3f}° "
                     f"{math.degrees(res.offset):9.3f}°          {note:>12s}")
    if DELAY in ident.free or res.delay != 0.0:
        se = tr.stderr.get(DELAY)
        note = "held" if DELAY not in ident.free else (f"±{1e3 * se:.2g} ms" if se
                                                       else "undetermined")
        lines.append(f"  {'delay':<8s} {1e3 * ident.problem.delay0:8.2f}ms "
                     f"{1e3 * res.delay:8.2f}ms          {note:>12s}")
    if FORCE in ident.free or res.force != 0.0:
        se = tr.stderr.get(FORCE)
        note = "held" if FORCE not in ident.free else (f"±{se:.2g} N" if se
                                                       else "undetermined")
        lines.append(f"  {'Z_0':<8s} {ident.problem.force0:9.2f}N {res.force:9.2f}N "
                     f"         {note:>12s}")
        kg = -res.force / ident.problem.mass.g
        lines.append(f"  (Z_0 read as net buoyancy (B − W)/g: {kg:+.2f} kg, plus any constant "
                     "heave the trim needs)")
    lines.append("")
    sym, _, ss_name, ss_units = _TF[plane]
    pz_se = ident.tf_poles_zeros_stderr
    n_p = len(ident.summary_fitted.tf.poles())
    se_pairs = list(zip(pz_se["real"], pz_se["imag"], strict=True))
    for label, s, se in (("initial", ident.summary_initial, None),
                         ("fitted", ident.summary_fitted, se_pairs)):
        lines.append(f"{label}: {sym} = ({format_poly(s.tf.num)}) / ({format_poly(s.tf.den)})")
        lines.append(f"  poles {format_roots(s.tf.poles(), se[:n_p] if se else None)}; "
                     f"zeros {format_roots(s.tf.zeros(), se[n_p:] if se else None)}")
        extra = f"  {ss_name} {s.steady_state:.4g} {ss_units}"
        if s.stability_factor is not None:
            verdict = "stable" if s.stability_factor > 0 else "UNSTABLE"
            extra += f"; stability factor C {s.stability_factor:.4g} ({verdict})"
        lines.append(extra)
    lines.append("")
    lines.append("RMS rate error per window (T9.10), deg/s:")
    acc_w = [w for w in ident.windows if w.accepted]
    an = ident.analytic
    for i, (w, b, a) in enumerate(zip(acc_w, ident.rms_windows_before, res.rms_windows_after,
                                      strict=True)):
        tail = f"   (analytic {an.rms_windows[i]:8.4f})" if an is not None else ""
        lines.append(f"  {w.label:<28s} {b:8.4f} → {a:8.4f}{tail}")
    if an is not None:
        lines.append(f"  analytic linearisation (T5.3/T5.4) at U {an.U:.2f} m/s, T_p "
                     f"{an.thrust_N:.1f} N ({an.thrust_pct:g} %, {an.thrust_source}), same "
                     f"input: RMS {an.rms:.4f} deg/s against the fit's {res.rms_after:.4f}")
    lines.append("")
    mse = ident.sensitivity[0]["mse"] if ident.sensitivity else math.nan
    lines.append(f"sensitivity (T9.6): mean squared rate error {mse:.4g} (deg/s)² at the fit; "
                 "its change with each parameter at +10 % / −10 %:")
    for s in ident.sensitivity:
        lines.append(f"  {SYMBOL[s['name']]:<8s} {s['mse_plus'] - s['mse']:+10.4g} "
                     f"{s['mse_minus'] - s['mse']:+10.4g} (deg/s)²   "
                     f"{100 * s['d_plus']:+9.1f}% {100 * s['d_minus']:+9.1f}%")
    lines.append("")
    lines.append("identifiability:")
    lines.append("  singular values of the sensitivity (deg/s RMS per unit relative change): "
                 + ", ".join(f"{v:.3g}" for v in tr.singular_values))
    lines.append("  " + identifiability_statement(ident))
    for u in tr.unidentifiable:
        d = " ".join(f"{c:+.3g}·{SYMBOL.get(n, n)}" for n, c in u["direction"].items())
        head = u["name"] or f"{u['kind']} direction"
        lines.append(f"  - {head}: {d}  (σ {u['singular_value']:.2g}, "
                     f"±{_fmt(u['stderr'], 2)} along it)")
    if ident.speed_sets:
        lines.append("")
        lines.append(f"carried to other speeds ({o.speed_law} law):")
        for u, s in ident.speed_sets.items():
            p = getattr(s, plane)
            vals = ", ".join(f"{SYMBOL[k]} {getattr(p, k):.4g}"
                             for k in pm.PLANE_PARAMS[plane][:6])
            lines.append(f"  U {u:g} m/s ({s.thrust_pct:g} %): {vals}")
    return "\n".join(lines)


def window_curves(ident) -> list[dict]:
    """Per accepted window: time (s), recorded rate, initial and fitted model rate, their
    residual (recorded − fitted, NaN where the fit gives a sample no weight) in deg/s, and the
    modelled duct angle with the fitted zero offset (deg)."""
    init = {k: float(getattr(getattr(ident.initial_set, ident.options.plane), k))
            for k in pm.PLANE_PARAMS[ident.options.plane]}
    p0 = Problem(ident.options.plane, ident.problem.data, init, (), ident.U, ident.problem.mass,
                 FitSettings(offset=ident.settings.offset, delay=ident.settings.delay,
                             force=ident.settings.force))
    r0, _ = p0.simulate(np.zeros((1, 0)))
    r1, _ = ident.problem.simulate(ident.result.x[None, :])
    st = ident.problem.data
    out = []
    for i, (w, d) in enumerate(zip(st.windows, ident.data, strict=True)):
        n = len(d.t)
        resid = np.where(st.mask[i, :n], st.rate[i, :n] - r1[0, i, :n], np.nan)
        out.append({"label": w.label, "t": st.t[:n], "recorded": st.rate[i, :n],
                    "initial": r0[0, i, :n], "fitted": r1[0, i, :n], "residual": resid,
                    "step_end": w.t1 - w.t0,
                    # the duct angle the fitted model was driven with: zero offset included
                    "deflection_deg": np.degrees(st.deflection[i, :n] + ident.result.offset)})
    return out
