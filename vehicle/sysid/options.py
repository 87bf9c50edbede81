"""Options of an identification, the defaults chosen from the data, the free list, the pitch seed.

:class:`Options` holds the command line's choices; a None (or ``"auto"``) is left to the tool,
and :func:`offset_choice`, :func:`force_choice`, :func:`input_choice` and
:func:`velocity_choice` make those choices
from the vehicle file and the logs, each with the phrase the report's "defaults" line gives.
:func:`free_list` turns ``--free`` / ``--fix`` / the offset and ``--estimate-delay`` into the
unknowns of the fit; :func:`pitch_from_yaw` mirrors a yaw plane onto the pitch plane (§9.3's
seed).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from vehicle.sysid import model as pm
from vehicle.sysid.differentiate import DEFAULT_HALF_WIDTH_S
from vehicle.sysid.extent import AUTO_AFTER_S, LinearRange, ScreenLimits
from vehicle.sysid.problem import DELAY, FORCE, INPUT_PARAMS, OFFSET
from vehicle.sysid.signals import ACTUAL_VAR, DESIRED_VAR, VELOCITY_VAR

__all__ = ["SysidError", "Options", "DEFAULT_FREE", "free_list", "pitch_from_yaw",
           "offset_choice", "force_choice", "input_choice", "velocity_choice",
           "window_phrase"]

#: Parameters adjusted by default (§9.3); the inertia follows from the initial acceleration.
DEFAULT_FREE = {
    "yaw": ("Yv", "Nv", "Yr", "Nr", "Ydr", "Ndr", "Yvdot"),
    "pitch": ("Zw", "Mw", "Zq", "Mq", "Zde", "Mde", "Zwdot", "zcm"),
}


class SysidError(ValueError):
    """The data or the options do not allow an identification (message says why)."""

@dataclass(frozen=True)
class Options:
    """Settings of :func:`identify` (the CLI's options; angles in degrees at this edge).

    Attributes
    ----------
    plane : {"yaw", "pitch"}
    window_s : float or None
        Seconds of each step used; None: the whole step (its first 10 s at least, the rest
        while the record stays in the linear range).
    after_s : float or None
        Seconds of the closed-loop recovery after each step's end also used (0: none; see
        :func:`vehicle.sysid.windows.find_windows`); None: up to 60 s while the record stays
        in the linear range (:mod:`vehicle.sysid.extent`).
    windows : tuple of (float, float)
        Windows given by hand (``--window T0:T1``, s); they replace the step rules.
    method : {"lsq", "nelder-mead"}
    max_iter : int or None
    use_velocity : bool or None
        Add the DVL body velocity to the cost; None: when every window has it, and only if
        the fitted model then explains it (RMS within twice its noise; else the rate alone).
    velocity_weight : float or None
        deg/s per m/s; None: the ratio of the rate and velocity noise levels in the data
        (:func:`vehicle.sysid.data.velocity_weight`).
    free : tuple of str
        Added to the default free list (an inertia here is fitted freely, untied).
    fix : dict of str to float or None
        Removed from the free list; a value (SI, offset in deg) replaces the initial one.
    offset_deg : float or None
        Deflection zero offset held at this (deg): the duct's true zero relative to the
        command.
    estimate_offset : bool or None
        True: fit the offset; False: hold it at ``offset_deg`` or else the vehicle file's
        rudder zero offset (yaw) or 0; None: fit it unless ``offset_deg`` is given or the
        vehicle file marks the rudder's offset measured (``rudder_zero_offset_measured``).
    delay_s : float
        Input latency (s): the duct angle reaches the plant this much later than the log's
        command times say (negative: earlier).
    estimate_delay : bool
        Fit the latency too (see :mod:`vehicle.sysid.fit`).
    prior_weight : float
        Pull toward the initial model, in units of the rate noise seen in the data: a 100 %
        change of every free coefficient costs as much as ``prior_weight × noise`` of RMS
        rate error (0: none). Relative to the noise so that it weighs the same against the
        data whatever their quality; 0.3 leaves every direction the data can see where they
        put it (the transfer function moves < 0.5 %) and holds the ones they cannot.
    input : {"auto", "model", "actual"}
        Duct angle from the logged ``ACTUAL_*`` ("actual"), or the actuator model of the
        command ("model"); "auto": the logged angle when the window has it.
    rate_half_width_s : float
        Half-width (s) of the derivative when a rate is differentiated from an angle
        (:mod:`vehicle.sysid.differentiate`).
    linear : LinearRange
        Limits of the linear range for the default windows.
    fit_speed : float or None
        U of the fit (m/s); None: mean measured forward speed.
    carry_initial : bool
        Carry the initial set to the fit speed with the speed law first.
    speed_law : {"thesis", "buildup"}
    speeds : tuple of float
        Speeds to carry the fitted set to.
    pitch_from_yaw : bool
        Start the pitch fit from the mirror image of the initial set's yaw plane (§9.3: "yaw
        fitted first, its result seeds the pitch fit"), see :func:`pitch_from_yaw`.
    fit_initial_velocity : bool
        Fit each window's initial sway/heave velocity (starting from, and tied by its
        standard error to, the logged one) instead of taking the logged one. Off by default:
        from rate data the initial velocity trades off against the coefficients, and with the
        prior the fit then drifts along that valley toward the initial model.
    fit_initial_state : bool
        Fit each window's whole initial state (v, r or w, q, θ): the velocity and the angle
        tied to their logged values by their standard errors, the rate left to the window's
        own samples. Under a noisy closed loop the rate at the step's start jitters (each
        0.1 s command jump of ~1° moves it by ~0.05 deg/s) more than a line through the
        second before can follow. Overrides ``fit_initial_velocity``.
    limits : ScreenLimits
    position_check : bool
        The rudder's stepper makes the vehicle file's position check (§11.1: a swing every
        ``actuator.position_check.period_s``, not while the command is held): the actuator
        model makes the swings too, at ``check_phase_s`` (yaw plane).
    check_phase_s : float or None
        Log time (s, modulo the period) of the checks; None: found by the fit's RMS
        (:func:`vehicle.sysid.scan.best_phase`).
    about_trim : bool
        Pitch plane: start each window's model about the log's trim (the heave velocity,
        pitch angle and elevator before the steps, :func:`vehicle.sysid.data.operating_point`)
        rather than about w = θ = δe = 0, where the linear model, with no constant force for
        the net buoyancy, is not at rest on a vehicle that trims at an angle of attack. Off by
        default: exact only when every window starts from that one trim (windows that start
        in a recovery then start off it; docs/field_twin.md, "The open-loop check"); the
        fitted heave force Z0 (``estimate_force``) makes any trim a rest point instead.
    estimate_force : bool or None
        Pitch plane: fit a constant heave force Z0 (N: the net buoyancy W − B along body z and
        whatever constant heave the trim needs) beside the elevator offset, so that with the
        two constants any trim (w, θ, δe) is a rest point of the model; None: fitted unless
        ``--fix Z0[=X]`` holds it. Yaw has none.
    latency_s : float or None
        How much later than the commands the navigation data were logged (s, ≥ 0: the
        commands are moved this much later before the actuator model); None: found by the
        fit's RMS over 0-0.4 s (:func:`vehicle.sysid.scan.best_latency`).
    """

    plane: str = "yaw"
    window_s: float | None = None
    after_s: float | None = None
    windows: tuple = ()
    method: str = "lsq"
    max_iter: int | None = None
    use_velocity: bool | None = None
    velocity_weight: float | None = None
    free: tuple = ()
    fix: dict = field(default_factory=dict)
    offset_deg: float | None = None
    estimate_offset: bool | None = None
    delay_s: float = 0.0
    estimate_delay: bool = False
    prior_weight: float = 0.3
    input: str = "auto"
    fit_speed: float | None = None
    carry_initial: bool = True
    speed_law: str = "thesis"
    speeds: tuple = ()
    fit_initial_velocity: bool = False
    fit_initial_state: bool = False
    pitch_from_yaw: bool = False
    limits: ScreenLimits = ScreenLimits()
    rate_half_width_s: float = DEFAULT_HALF_WIDTH_S
    linear: LinearRange = LinearRange()
    position_check: bool = False
    check_phase_s: float | None = None
    latency_s: float | None = 0.0
    about_trim: bool = False
    estimate_force: bool | None = None


def free_list(plane: str, free=(), fix=(), estimate_offset: bool = False,
              estimate_delay: bool = False, estimate_force: bool = False
              ) -> tuple[tuple, bool]:
    """The free unknowns and whether the inertia follows the initial acceleration.

    Parameters
    ----------
    plane : {"yaw", "pitch"}
    free : sequence of str
        Added to :data:`DEFAULT_FREE` (``offset``, ``delay``, pitch ``Z0`` allowed).
    fix : sequence of str
        Removed.
    estimate_offset : bool
        Adds ``offset``.
    estimate_delay : bool
        Adds ``delay``.
    estimate_force : bool
        Adds ``Z0`` (pitch).

    Returns
    -------
    (tuple of str, bool)
        Free names in the plane's order (offset, delay last) and ``tied``.
    """
    names = pm.PLANE_PARAMS[plane]
    inputs = INPUT_PARAMS if plane == "pitch" else tuple(n for n in INPUT_PARAMS
                                                         if n != FORCE)
    allowed = set(names) | set(inputs)
    bad = [n for n in (*free, *fix) if n not in allowed]
    if bad:
        raise SysidError(f"unknown {plane} parameter(s) {', '.join(bad)}; expected some of "
                         f"{', '.join(names + inputs)}")
    both = set(free) & set(fix)
    if both:
        raise SysidError(f"{', '.join(sorted(both))}: both --free and --fix")
    chosen = (set(DEFAULT_FREE[plane]) | set(free)) - set(fix)
    if estimate_offset and OFFSET not in fix:
        chosen.add(OFFSET)
    if estimate_delay and DELAY not in fix:
        chosen.add(DELAY)
    if estimate_force and FORCE not in fix and plane == "pitch":
        chosen.add(FORCE)
    inertia = pm.INERTIA[plane]
    tied = inertia not in chosen and inertia not in fix
    ordered = tuple(n for n in names + inputs if n in chosen)
    return ordered, tied


def pitch_from_yaw(lin):
    """``lin`` with its pitch plane replaced by the mirror image of its yaw plane.

    The hull and the duct are axisymmetric, so rotating the body 90° about x maps the yaw
    plane onto the pitch plane (T9.3 set A and the §5 build-up obey it): Z_w = Y_v,
    M_w = −N_v, Z_q = −Y_r, M_q = N_r, Z_δe = −Y_δr, M_δe = N_δr, Z_ẇ = Y_v̇, Iyy = Izz,
    M_q̇ = N_ṙ. z_CM (no yaw counterpart) is kept.
    """
    y = lin.yaw
    pitch = dataclasses.replace(lin.pitch, Zw=y.Yv, Mw=-y.Nv, Zq=-y.Yr, Mq=y.Nr, Zde=-y.Ydr,
                                Mde=y.Ndr, Zwdot=y.Yvdot, Iyy=y.Izz, Mqdot=y.Nrdot)
    return dataclasses.replace(lin, pitch=pitch)


def offset_choice(o: Options, vehicle) -> tuple[bool, float, str]:
    """Whether to fit the zero offset, its start (rad) and, when that was a default, why.

    ``--fix offset[=X]`` and ``--offset-deg X`` hold it; ``--estimate-offset`` fits it;
    otherwise it is fitted unless the vehicle file marks the rudder's offset measured.
    """
    act = vehicle.actuator
    start = math.radians(act.rudder_zero_offset_deg) if o.plane == "yaw" else 0.0
    if OFFSET in o.fix:
        value = o.fix[OFFSET]
        return False, (start if value is None else math.radians(value)), ""
    if o.offset_deg is not None:
        return False, math.radians(o.offset_deg), ""
    if o.estimate_offset is not None:
        return bool(o.estimate_offset), start, ""
    if o.plane == "yaw" and getattr(act, "rudder_zero_offset_measured", False):
        return False, start, (f"zero offset held at the vehicle file's measured "
                              f"{act.rudder_zero_offset_deg:+g}° (--estimate-offset fits it)")
    return True, start, ("zero offset estimated (--offset-deg X holds it; the vehicle file "
                         "does not mark it measured)")


def force_choice(o: Options) -> tuple[bool, float, str]:
    """Whether to fit the pitch plane's constant heave force Z0, its start (N) and, when that
    was a default, why. ``--fix Z0[=X]`` holds it (at X N, else 0); yaw: never."""
    if o.plane != "pitch":
        return False, 0.0, ""
    if FORCE in o.fix:
        value = o.fix[FORCE]
        return False, (0.0 if value is None else float(value)), ""
    if o.estimate_force is not None:
        return bool(o.estimate_force), 0.0, ""
    return True, 0.0, ("constant heave force Z0 estimated with the offset, so that the trim "
                       "is a rest point of the model (--fix Z0 holds it at 0 N: a neutral "
                       "vehicle)")


def input_choice(o: Options, plane: str, signals: dict, t0: float, t1: float) -> str:
    """"model" or "actual" for a window [t0, t1] of a log (``o.input`` unless "auto")."""
    if o.input != "auto":
        return o.input
    act = signals.get(ACTUAL_VAR[plane])
    cmd = signals.get(DESIRED_VAR[plane])
    if act is not None and len(act) and act.times[0] <= t0 - 1.0 and act.times[-1] >= t1:
        return "actual"
    if cmd is None or len(cmd) == 0:
        return "actual"
    return "model"


def velocity_choice(o: Options, data) -> tuple[bool, str]:
    """Whether the fit uses the DVL velocity, and the default's phrase."""
    if o.use_velocity is not None:
        return bool(o.use_velocity), ""
    have = all(d.velocity is not None for d in data)
    name = VELOCITY_VAR[o.plane]
    if have:
        return True, f"DVL velocity {name} fitted with the rate (--no-velocity: the rate alone)"
    return False, f"rate only ({name} is not logged in every window)"


def window_phrase(o: Options) -> str:
    """The default windows' phrase ('' when the user chose them)."""
    if o.windows:
        return ""
    parts = []
    if o.window_s is None:
        parts.append("whole steps")
    if o.after_s is None:
        lim = o.linear
        parts.append(f"up to {AUTO_AFTER_S:g} s of recovery while the record stays linear "
                     f"(speed within {100 * lim.speed_fraction:g} %, fin off its limit "
                     f"< {lim.saturated_s:g} s, deeper than {lim.min_depth_m:g} m, roll < "
                     f"{lim.max_roll_deg:g}°)")
    if not parts:
        return ""
    return "windows: " + " and ".join(parts) + " (--window-s, --after-s, --window T0:T1)"
