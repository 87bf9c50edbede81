"""Synthetic step missions: what a logged rudder/elevator step identification would look like.

A known "truth" linear set (e.g. T9.3 C1_3) is flown through the §9 step procedure: the plane
models integrated exactly (zero-order hold), the tailcone with the field's −6° rudder zero
offset, the T10.1 loops between the steps acting on noisy measurements, and the bus variables
in MOOS units with the helm's ``SYSID_STEP`` markers (the full list: docs/sysid.md,
"Synthetic step missions"). The result is a ``dict`` of :class:`vehicle.sysid.signals.Signal`;
:func:`messages` flattens it into time-ordered ``(t, name, value, source)`` tuples for a log
writer. Disturbances exercise the window screens.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vehicle.control import DepthPI, HeadingPID, PitchPD
from vehicle.linear.lti import zoh
from vehicle.linear.plane import depth_state_space, yaw_state_space
from vehicle.model import frames as F
from vehicle.sim.actuator import Tailcone
from vehicle.sysid.model import PLANE_PARAMS, force_input
from vehicle.sysid.signals import Signal

__all__ = ["Step", "Disturbance", "simulate_mission", "messages", "RUDDER_STEPS",
           "ELEVATOR_STEPS", "HELM", "CONTROLLER", "NAVIGATOR"]

#: Source names used for the synthetic posts.
HELM, CONTROLLER, NAVIGATOR = "pHelm", "pMarinePID", "uSimMarine"


@dataclass(frozen=True)
class Step:
    """One identification step: plane, held deflection (deg, bus sign), duration (s)."""

    plane: str
    deflection_deg: float
    duration_s: float = 10.0


@dataclass(frozen=True)
class Disturbance:
    """Extra command (deg) added to ``plane``'s posted command during [t0, t1) s."""

    plane: str
    t0: float
    t1: float
    extra_deg: float


#: The rudder_steps mission of §9 and the elevator steps (3°, 5°; 10°, 15°).
RUDDER_STEPS = tuple(Step("yaw", d) for d in (-10.0, 10.0, -15.0, 15.0))
ELEVATOR_STEPS = tuple(Step("pitch", d) for d in (3.0, 5.0, 10.0, 15.0))


def simulate_mission(vehicle, truth, steps=RUDDER_STEPS, *, hold_s: float = 40.0,
                     settle_s: float = 40.0, dt: float = 0.01, sample_dt: float = 0.1,
                     rudder_offset_deg: float = -6.0, rate_noise_dps: float = 0.1,
                     velocity_noise_mps: float = 0.005, angle_noise_deg: float = 0.02,
                     gains: str = "B", heading_deg: float = 280.0, depth_m: float = 4.0,
                     disturbances=(), rng=None, markers: bool = True,
                     position_check: bool = False,
                     heave_force_N: float = 0.0) -> dict[str, Signal]:
    """Fly a step mission with a known linear model; return the bus variables.

    Parameters
    ----------
    vehicle : vehicle.model.params.Vehicle
        Supplies ``linear_mass``, the actuator and the gain sets.
    truth : vehicle.model.params.LinearSet
        The "true" plane coefficients (``truth.U`` is the speed flown).
    steps : sequence of Step
        In order; each followed by ``hold_s`` under control.
    hold_s, settle_s : float
        Seconds under control after each step / before the first.
    dt, sample_dt : float
        Integration step and bus sample period, s (``sample_dt`` a multiple of ``dt``).
    rudder_offset_deg : float
        True zero of the rudder (the field's −6°, §9.2).
    rate_noise_dps, velocity_noise_mps, angle_noise_deg : float
        Standard deviations of the white measurement noise.
    gains : str
        Gain set of ``vehicle.gain_sets`` for the closed loops.
    heading_deg, depth_m : float
        Held heading and depth.
    disturbances : sequence of Disturbance
    rng : numpy.random.Generator, optional
        Noise source (default: seeded with 0).
    markers : bool
        Post ``SYSID_STEP`` markers (False: only flags and command sources tell the steps).
    position_check : bool
        The rudder's stepper makes the vehicle file's position check (§11.1), its clock
        started at t = 0.
    heave_force_N : float
        Constant heave force Z0 of the truth's pitch plane, N (body z, down positive; the
        net buoyancy W − B of a vehicle that is not neutral): the vehicle then trims at an
        angle of attack, which the depth loop's integral holds.

    Returns
    -------
    dict of str to Signal
    """
    rng = np.random.default_rng(0) if rng is None else rng
    sub = int(round(sample_dt / dt))
    if sub < 1 or abs(sub * dt - sample_dt) > 1e-9:
        raise ValueError(f"sample_dt {sample_dt} must be a multiple of dt {dt}")
    mass = vehicle.linear_mass
    U = truth.U
    ys, ps = yaw_state_space(truth, mass), depth_state_space(truth, mass)
    Py, Gy = zoh(ys.A, ys.B, dt)
    Pp, Gp = zoh(ps.A, ps.B, dt)
    Gy, Gp = Gy[:, 0], Gp[:, 0]
    # the constant force enters the heave row: M⁻¹ e Z0 in (w, q, θ), nothing in depth
    fz = np.r_[force_input("pitch", {k: getattr(truth.pitch, k) for k in PLANE_PARAMS["pitch"]},
                           U, mass)[0], 0.0]
    Gf = zoh(ps.A, fz[:, None], dt)[1][:, 0] * float(heave_force_N)
    g = vehicle.gain_sets[gains]
    hpid, ppd, dpi = HeadingPID(g.heading), PitchPD(g.pitch), DepthPI(g.depth)
    act = Tailcone(vehicle.actuator, dt, rudder_zero_offset_deg=rudder_offset_deg,
                   position_check=position_check)
    psi_d = F.psi_from_heading_deg(heading_deg)
    xy = np.array([0.0, 0.0, psi_d])
    xp = np.array([0.0, 0.0, 0.0, depth_m])

    # Schedule: (start, end, step) in sample ticks.
    sched, k, count = [], int(round(settle_s / sample_dt)), {}
    for st in steps:
        n = int(round(st.duration_s / sample_dt))
        count[st.plane] = count.get(st.plane, 0) + 1
        sched.append((k, k + n, st, count[st.plane]))
        k += n + int(round(hold_s / sample_dt))
    n_ticks = k
    out: dict[str, list] = {}

    def post(name, t, value, src):
        out.setdefault(name, []).append((t, value, src))

    active = None
    for tick in range(n_ticks + 1):
        t = tick * sample_dt
        # ---- measurement (state at t)
        v, r, psi = xy
        w, q, theta, depth = xp
        nz = rng.normal(size=9)
        meas = {
            "NAV_YAW_RATE": F.rate_to_bus(r) + rate_noise_dps * nz[0],
            "NAV_PITCH_RATE": F.rate_to_bus(q) + rate_noise_dps * nz[1],
            "NAV_ROLL_RATE": rate_noise_dps * nz[2],
            "NAV_HEADING": float(F.wrap_360_deg(F.heading_deg_from_psi(psi)
                                                + angle_noise_deg * nz[3])),
            "NAV_PITCH": F.pitch_to_bus(theta) + angle_noise_deg * nz[4],
            "NAV_ROLL": angle_noise_deg * nz[5],
            "NAV_DEPTH": depth + 0.01 * nz[6],
            "NAV_V": F.velocity_to_bus(v) + velocity_noise_mps * nz[7],
            "NAV_W": F.velocity_to_bus(w) + velocity_noise_mps * nz[8],
            "NAV_U": U,
            "NAV_SPEED": math.sqrt(U * U + v * v + w * w),
        }
        for name, val in meas.items():
            post(name, t, float(val), NAVIGATOR)
        if tick == n_ticks:
            break
        # ---- helm: step schedule
        for start, end, st, index in sched:
            if tick == start:
                active = st
                if markers:
                    post("SYSID_STEP", t, f"event=start,plane={st.plane},index={index},"
                         f"deflection_deg={st.deflection_deg:g},duration_s={st.duration_s:g}",
                         HELM)
                if st.plane == "yaw":
                    post("HEADING_CONTROL", t, "false", HELM)
                else:
                    post("PITCH_CONTROL", t, "false", HELM)
                    post("DEPTH_CONTROL", t, "false", HELM)
            if tick == end:
                if markers:
                    post("SYSID_STEP", t, f"event=end,plane={st.plane},index={index}", HELM)
                post("HEADING_CONTROL" if st.plane == "yaw" else "PITCH_CONTROL", t, "true", HELM)
                if st.plane == "pitch":
                    post("DEPTH_CONTROL", t, "true", HELM)
                active = None
        if tick == 0:
            for flag in ("HEADING_CONTROL", "PITCH_CONTROL", "DEPTH_CONTROL"):
                post(flag, t, "true", HELM)
            post("DESIRED_THRUST", t, float(truth.thrust_pct), HELM)
        # ---- controllers on the measured values (model frame)
        psi_m = F.psi_from_heading_deg(meas["NAV_HEADING"])
        r_m = F.rate_to_model(meas["NAV_YAW_RATE"])
        th_m = F.pitch_to_model(meas["NAV_PITCH"])
        q_m = F.rate_to_model(meas["NAV_PITCH_RATE"])
        if active is not None and active.plane == "yaw":
            rud, rud_src = F.deflection_to_model(active.deflection_deg), HELM
        else:
            rud, rud_src = hpid.update(psi_d, psi_m, r_m, sample_dt), CONTROLLER
        if active is not None and active.plane == "pitch":
            elev, elev_src = F.deflection_to_model(active.deflection_deg), HELM
        else:
            th_d = dpi.update(depth_m, meas["NAV_DEPTH"], sample_dt)
            elev, elev_src = ppd.update(th_d, th_m, q_m), CONTROLLER
        for d in disturbances:
            if d.t0 <= t < d.t1:
                if d.plane == "yaw":
                    rud += F.deflection_to_model(d.extra_deg)
                else:
                    elev += F.deflection_to_model(d.extra_deg)
        post("DESIRED_RUDDER", t, F.deflection_to_bus(rud), rud_src)
        post("DESIRED_ELEVATOR", t, F.deflection_to_bus(elev), elev_src)
        post("ACTUAL_RUDDER", t, F.deflection_to_bus(act.rudder - act.rudder_offset), "iActuator")
        post("ACTUAL_ELEVATOR", t, F.deflection_to_bus(act.elevator), "iActuator")
        # ---- plant
        for _ in range(sub):
            r_prev, e_prev = act.rudder, act.elevator
            d_r, d_e = act.step(rud, elev)
            # The duct angle over the substep: the mean of its ends (error O(dt²)).
            xy = Py @ xy + Gy * (0.5 * (r_prev + d_r))
            xp = Pp @ xp + Gp * (0.5 * (e_prev + d_e)) + Gf
    signals = {}
    for name, rows in out.items():
        t, vals, srcs = zip(*rows, strict=True)
        kind = float if isinstance(vals[0], float) else object
        signals[name] = Signal(np.asarray(t, dtype=float), np.asarray(vals, dtype=kind),
                               np.asarray(srcs, dtype=object))
    return signals


def messages(signals: dict[str, Signal]) -> list[tuple[float, str, float | str, str]]:
    """All samples as ``(t, name, value, source)``, ordered by time (stable by variable)."""
    rows = []
    for name, s in signals.items():
        srcs = s.sources if s.sources is not None else ["sim"] * len(s)
        for t, v, src in zip(s.times.tolist(), s.values.tolist(), srcs, strict=True):
            rows.append((t, name, v, src))
    rows.sort(key=lambda row: row[0])
    return rows
