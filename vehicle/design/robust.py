"""Speed sets and the robustness report of ``auv design --tune`` / ``--robustness``.

Speed sets (``--speeds`` tokens): ``NAME`` (a set of the vehicle file, T9.3), ``U`` (the
nominal set carried to U m/s by the T9.3 speed law, ``<nominal>@U``) or ``buildup:U`` (the
analytic model at U, T5.3/T5.4, ``buildup@U``). Robustness per gain set, speed set and loop:
the figures of :mod:`vehicle.design.analysis` plus the step and trim figures of
:mod:`vehicle.design.polys` (docs/design.md, "Speed sets and robustness").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from vehicle.design import analysis as design
from vehicle.design import polys as tm
from vehicle.design import responses, trim
from vehicle.design.objective import LOOP_ORDER, TuneGoals, goal_delays, loop_polys, plant_polys

__all__ = ["resolve_sets", "buildup_set", "Robust", "robustness", "unstable"]


def buildup_set(vehicle, U: float):
    """The vehicle's analytic build-up linear set at U (m/s) and its trim thrust."""
    from vehicle.linear import buildup as lb

    T, pct = lb.trim_thrust(vehicle, U)
    b = lb.analytic_buildup(lb.inputs_from_vehicle(vehicle), U, T)
    return lb.linear_set_from_buildup(b, vehicle, pct)


def _speed(text: str, token: str) -> float:
    try:
        U = float(text)
    except ValueError:
        raise ValueError(f"speed set {token!r}: expected a set name, a speed in m/s or "
                         f"buildup:<speed>") from None
    if not 0.1 <= U <= 5.0:
        raise ValueError(f"speed set {token!r}: speed {U:g} m/s outside 0.1 … 5 m/s")
    return U


def resolve_sets(vehicle, nominal: str, tokens) -> dict:
    """``{name: LinearSet}``: the nominal set first, then each token (module docstring).

    Raises
    ------
    ValueError
        Unknown set name or a malformed / out-of-range speed (message names the token).
    """
    if nominal not in vehicle.linear_sets:
        known = ", ".join(vehicle.linear_sets)
        raise ValueError(f"no linear set {nominal!r} (available: {known})")
    out = {nominal: vehicle.linear_sets[nominal]}
    for raw in tokens:
        tok = raw.strip()
        if not tok:
            continue
        if tok in vehicle.linear_sets:
            out[tok] = vehicle.linear_sets[tok]
        elif tok.startswith("buildup:"):
            U = _speed(tok.split(":", 1)[1], tok)
            out[f"buildup@{U:g}"] = buildup_set(vehicle, U)
        elif tok[:1].isdigit() or tok[:1] == ".":
            from vehicle.sysid.speeds import carry

            U = _speed(tok, tok)
            out[f"{nominal}@{U:g}"] = carry(vehicle.linear_sets[nominal], vehicle, U)
        else:
            known = ", ".join(vehicle.linear_sets)
            raise ValueError(f"speed set {tok!r}: no such linear set (available: {known}); "
                             f"or give a speed in m/s or buildup:<speed>")
    return out


@dataclass(frozen=True)
class Robust:
    """Figures of one loop of one gain set at one speed set.

    Attributes
    ----------
    gains, set_name, loop : str
    U : float
        m/s.
    analysis : vehicle.design.analysis.LoopAnalysis
        Exact poles, dominant pair, bandwidth, margins (flown reference path).
    sigma : float
        Decay rate of the slowest mode, rad/s (structural origin roots excluded).
    step : LoopStepFigures or None
        Reference step through the flown path (heading, depth).
    steady_error : float or None
        Left by a clamped integral with the stated bias: heading in degrees (rudder bias
        ``rudder_bias_deg``), depth in metres (elevator/pitch trim at this U); 0 if trimmed.
    trim_time : float or None
        Seconds until the error due to that bias stays within the band (§8: 2°, 0.1 m);
        ``inf`` if never (e.g. the steady error exceeds the band).
    zeta_slow, zeta_all : float
        Smallest damping of the slow / of all oscillatory poles (1 if none).
    broken : tuple of str
        The tuner's per-set goals this loop misses here (``stable``, ``zeta_slow``,
        ``zeta_all``, ``gain_margin``, ``phase_margin``, ``overshoot``), from the exact figures.
    """

    gains: str
    set_name: str
    U: float
    loop: str
    analysis: design.LoopAnalysis
    sigma: float
    step: responses.LoopStepFigures | None
    steady_error: float | None
    trim_time: float | None
    zeta_slow: float = 1.0
    zeta_all: float = 1.0
    broken: tuple = ()

    @property
    def stable(self) -> bool:
        """All closed-loop modes decay."""
        return self.analysis.stable and self.sigma > 0.0

    def as_dict(self) -> dict:
        """JSON-ready figures."""
        out = {"gains": self.gains, "set": self.set_name, "U": self.U, "loop": self.loop,
               **self.analysis.as_dict(), "sigma": self.sigma, "stable": self.stable,
               "steady_error": self.steady_error,
               "trim_time": _finite(self.trim_time), "zeta_slow": self.zeta_slow,
               "zeta_all": self.zeta_all, "broken": list(self.broken)}
        if self.step is not None:
            out.update(overshoot=self.step.overshoot,
                       settling_2pct=_finite(self.step.settling_2pct),
                       settling_5pct=_finite(self.step.settling_5pct))
        return out


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _design_loop(name: str, lin, mass, gains, actuator, goals: TuneGoals) -> design.Loop:
    # Exact analysis: heading as flown (reference through Kp s + Ki); pitch and depth with
    # the pitch PD's feedback structure (the thesis's: it sets the depth poles).
    if name == "heading":
        return design.heading_loop(lin, mass, gains.heading, actuator.rudder, goals.ref_path)
    if name == "pitch":
        return design.pitch_loop(lin, mass, gains.pitch, actuator.elevator, goals.pitch_path)
    return design.depth_loop(lin, mass, gains.pitch, gains.depth, actuator.elevator,
                             goals.pitch_path)


def _trim(name: str, loop: tm.LoopPolys, gains, U: float, goals: TuneGoals):
    if name == "heading":
        bias = math.radians(goals.rudder_bias_deg)
        g = gains.heading
        need = trim.heading_integral_need(bias)
        err = trim.steady_error(need, g.ki_limit, g.kp, g.ki)
        band = math.radians(goals.heading_band_deg)
        tt = responses.trim_figures(loop, bias, band, t_end=600.0).trim_time
        return math.degrees(err), (math.inf if err > band else tt)
    if name == "depth":
        scale = (goals.trim_speed / U) ** 2
        de = math.radians(goals.elevator_trim_deg) * scale
        need = trim.depth_integral_need(gains.pitch.kp, de,
                                      math.radians(goals.pitch_trim_deg) * scale)
        g = gains.depth
        err = trim.steady_error(need, g.ki_limit, g.kp, g.ki)
        tt = responses.trim_figures(loop, de, goals.depth_band, t_end=600.0).trim_time
        return err, (math.inf if err > goals.depth_band else tt)
    return None, None


#: Relative slack before a goal counts as missed in the report (the search's grid margins
#: and 200 s step horizon differ from the exact figures by up to ~1 %).
REPORT_SLACK = 0.01


def _broken(name: str, pf, ana, step, goals: TuneGoals) -> tuple:
    if pf.sigma <= 0.0:
        return ("stable",)
    lo, hi = 1.0 - REPORT_SLACK, 1.0 + REPORT_SLACK
    os_max = goals.overshoot.get(name)
    checks = (
        ("zeta_slow", pf.zeta_slow < goals.zeta_slow * lo),
        ("zeta_all", pf.zeta_all < goals.zeta_all * lo),
        ("gain_margin", ana.gain_margin is not None and ana.gain_margin < goals.gain_margin * lo),
        ("phase_margin", ana.phase_margin is not None
         and ana.phase_margin < goals.phase_margin_deg * lo),
        ("overshoot", step is not None and os_max is not None and step.overshoot > os_max * hi),
    )
    return tuple(k for k, bad in checks if bad)


def robustness(vehicle, gains: dict, sets: dict, goals: TuneGoals | None = None
               ) -> list[Robust]:
    """Figures of every loop of every gain set at every set.

    Parameters
    ----------
    vehicle : vehicle.model.params.Vehicle
        Supplies ``linear_mass`` and ``actuator``.
    gains : dict of str to GainSet
    sets : dict of str to LinearSet
    goals : TuneGoals, optional
        Reference paths, biases and bands.

    Returns
    -------
    list of Robust
        Ordered by gain set, then set, then loop (heading, pitch, depth).
    """
    goals = goals or TuneGoals()
    mass, act = vehicle.linear_mass, vehicle.actuator
    rows = []
    for gname, g in gains.items():
        for sname, lin in sets.items():
            inner, outer = goal_delays(goals)
            plants = plant_polys(lin, mass, act, inner)
            for name in LOOP_ORDER:
                lp = loop_polys(name, plants, g, goals.pitch_path, goals.ref_path, outer,
                                goals.desired_rate_tau_s)
                pf = tm.pole_figures(tm.closed_loop_roots(lp), goals.slow_band)
                ana = design.analyse_loop(_design_loop(name, lin, mass, g, act, goals))
                stable = pf.sigma > 0.0
                step = (responses.loop_step_figures(lp, t_end=600.0, n=4096)
                        if stable and name != "pitch" else None)
                err, tt = _trim(name, lp, g, lin.U, goals) if stable else (None, None)
                rows.append(Robust(gname, sname, float(lin.U), name, ana, float(pf.sigma), step,
                                   err, tt, pf.zeta_slow, pf.zeta_all,
                                   _broken(name, pf, ana, step, goals)))
    return rows


def unstable(rows: list[Robust]) -> list[Robust]:
    """The rows whose loop is not stable."""
    return [r for r in rows if not r.stable]
