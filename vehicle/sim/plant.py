"""The simulator core: vehicle + tailcone actuator + integrator + surface + sensor noise.

Two plants behind one interface (:class:`NonlinearPlant`, :class:`LinearPlant`):

- ``step(dt, thrust, rudder_cmd, elevator_cmd)`` advances ``dt`` seconds in fixed physics
  steps ``h`` (the actuator and the integrator both run at ``h``; commands are held over
  ``dt``) — inputs in model units: thrust fraction [0, 1], commanded duct angles (rad);
- ``nav(rng)`` returns the bus NAV_* values (MOOS units, :func:`vehicle.model.frames.state_to_nav`)
  with seeded Gaussian sensor noise, plus ACTUAL_RUDDER/ELEVATOR (deg) and ACTUAL_THRUST (%).

The surface: depth never goes negative. When the vehicle reaches it, the upward component of
its velocity is removed (it floats there; positive buoyancy keeps it up).

The linear plant flies the yaw (v, r, ψ) and pitch (w, q, θ) plane models of a parameter set
at the set's speed U (thrust is then ignored: the set fixes the speed), with position from
ẋ = U cos ψ, ẏ = U sin ψ (ENU, ψ counter-clockwise from east) and depth rate U sin θ − w cos θ
(§5.8). It is what the identification tests fly when the "true" plant is a known set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vehicle.linear.lti import zoh
from vehicle.linear.plane import pitch_state_space, yaw_state_space
from vehicle.model import frames, kernels
from vehicle.model.dynamics import build_model
from vehicle.sim.actuator import Tailcone, actual_angles
from vehicle.sim.sensors import make_sensors


@dataclass(frozen=True)
class Noise:
    """Standard deviations of the sensor noise added to published values.

    Attributes: ``angle_deg`` (heading, pitch, roll), ``rate_deg_s`` (body rates), ``depth_m``,
    ``velocity_mps`` (NAV_U/V/W, NAV_SPEED), ``position_m`` (NAV_X/Y).
    """

    angle_deg: float = 0.0
    rate_deg_s: float = 0.0
    depth_m: float = 0.0
    velocity_mps: float = 0.0
    position_m: float = 0.0


def surface_clamp(state: np.ndarray) -> np.ndarray:
    """Keep depth ≥ 0: at the surface remove the upward world velocity (model state (12,);
    :func:`vehicle.model.kernels.surface`)."""
    if state[2] <= 0.0:
        return state
    return np.array(kernels.surface(tuple(np.asarray(state, dtype=float).tolist())))


_NOISY = (("NAV_HEADING", "angle_deg"), ("NAV_PITCH", "angle_deg"), ("NAV_ROLL", "angle_deg"),
          ("NAV_YAW_RATE", "rate_deg_s"), ("NAV_PITCH_RATE", "rate_deg_s"),
          ("NAV_ROLL_RATE", "rate_deg_s"), ("NAV_U", "velocity_mps"), ("NAV_V", "velocity_mps"),
          ("NAV_W", "velocity_mps"), ("NAV_SPEED", "velocity_mps"), ("NAV_X", "position_m"),
          ("NAV_Y", "position_m"), ("NAV_DEPTH", "depth_m"))


_NOISY_NAMES = tuple(k for k, _attr in _NOISY)


def _sds(noise: Noise) -> tuple[float, ...]:
    """The standard deviation of each of :data:`_NOISY`, in its order (cached per noise
    object: a dataclass's hash is slow to compute every tick)."""
    entry = _SDS.get(id(noise))
    if entry is None or entry[0] is not noise:
        if len(_SDS) >= 64:
            _SDS.clear()
        entry = _SDS[id(noise)] = (noise, tuple(getattr(noise, attr) for _k, attr in _NOISY))
    return entry[1]


_SDS: dict[int, tuple[Noise, tuple[float, ...]]] = {}


def add_noise(nav: dict[str, float], noise: Noise, rng: np.random.Generator | None) -> dict:
    """Bus values with Gaussian noise (heading re-wrapped into [0, 360))."""
    if rng is None:
        return nav
    sds = _sds(noise)
    out = dict(nav)
    if any(sds):  # (no noise: no draw, which nothing else reads; the same values)
        z = rng.standard_normal(len(_NOISY)).tolist()  # one draw per tick: same order every run
        for k, sd, zi in zip(_NOISY_NAMES, sds, z, strict=True):
            if sd:
                out[k] += sd * zi
    out["NAV_DEPTH"] = max(0.0, out["NAV_DEPTH"])
    out["NAV_Z"] = -out["NAV_DEPTH"]
    out["NAV_HEADING"] = frames.wrap_360_deg(out["NAV_HEADING"])
    return out


class _Plant:
    """Shared part: the tailcone, the step, noise and the published values."""

    def __init__(self, vehicle, h: float, preset: str | None, rudder_offset_deg: float | None,
                 position_check: bool | None, noise: Noise, sensors: bool = True) -> None:
        if not (0.0 < h <= 0.1):
            raise ValueError(f"physics step h must be in (0, 0.1] s, got {h}")
        self.vehicle = vehicle
        self.h = h
        self.tailcone = Tailcone(vehicle.actuator, h, preset=preset,
                                 rudder_zero_offset_deg=rudder_offset_deg,
                                 position_check=position_check)
        # load the compiled step now (numba's cached machine code, ~1 s in a fresh process):
        # the first tick must not stall the clock's thread with it
        self.tailcone.run(0, 0.0, 0.0)
        self.noise = noise
        # the vehicle file's sensor model (vehicle.sim.sensors); sensors=False: ideal sensors
        self.sensors = make_sensors(vehicle.sensors) if sensors else None
        self.thrust = 0.0
        self.t = 0.0
        self._last_dt, self._last_n = None, 0

    def _substeps(self, dt: float) -> int:
        if dt == self._last_dt:
            return self._last_n
        n = round(dt / self.h)
        if n < 1 or abs(n * self.h - dt) > 1e-9 * max(1.0, dt):
            raise ValueError(f"step dt = {dt} s is not a whole number of physics steps "
                             f"h = {self.h} s")
        self._last_dt, self._last_n = dt, n
        return n

    def nav(self, rng: np.random.Generator | None = None) -> dict[str, float]:
        """Bus values: NAV_* (noisy if ``rng``), ACTUAL_RUDDER/ELEVATOR (deg), ACTUAL_THRUST (%)."""
        out = add_noise(frames.state_to_nav(self.state), self.noise, rng)
        out["ACTUAL_RUDDER"] = frames.deflection_to_bus(self.tailcone.rudder)
        out["ACTUAL_ELEVATOR"] = frames.deflection_to_bus(self.tailcone.elevator)
        out["ACTUAL_THRUST"] = 100.0 * self.thrust
        return out if self.sensors is None else self.sensors.publish(self.t, out)


class NonlinearPlant(_Plant):
    """The 6-DOF nonlinear vehicle (:mod:`vehicle.model.dynamics`) with RK4 at step ``h``.

    Parameters
    ----------
    vehicle : vehicle.model.params.Vehicle
    state0 : array_like, shape (12,)
        Initial model state (see :func:`vehicle.model.frames.initial_state`).
    h : float
        Physics step (s).
    preset, rudder_offset_deg, position_check :
        Tailcone fault options (see :class:`vehicle.actuator.Tailcone`).
    noise : Noise
    sensors : bool
        Fly the vehicle file's sensor model (:mod:`vehicle.sim.sensors`); False: ideal.
    roll_compensation : bool
        Apply eq. 3.40 to the commanded angles (also on when the vehicle file's
        ``model.roll_compensation`` is).
    """

    def __init__(self, vehicle, state0, h: float = 0.01, preset: str | None = None,
                 rudder_offset_deg: float | None = None, position_check: bool | None = None,
                 noise: Noise = Noise(), roll_compensation: bool = False,
                 sensors: bool = True) -> None:
        super().__init__(vehicle, h, preset, rudder_offset_deg, position_check, noise, sensors)
        self.model = _compiled(vehicle)
        self.state = np.array(state0, dtype=float)
        self.roll_compensation = roll_compensation or vehicle.model.roll_compensation
        rest = np.zeros(1)  # no step: only loads the compiled plant (see _Plant)
        kernels.advance_held(self.model.params, self.state, 0.0, rest, rest, h, np.empty(12))

    def step(self, dt: float, thrust: float, rudder_cmd: float, elevator_cmd: float) -> None:
        """Advance ``dt`` s with thrust fraction and commanded duct angles (rad) held."""
        n = self._substeps(dt)
        self.thrust = thrust = min(max(float(thrust), 0.0), 1.0)
        if self.roll_compensation:
            from vehicle.model.propulsion import roll_compensate

            elevator_cmd, rudder_cmd = roll_compensate(elevator_cmd, rudder_cmd, self.state[3])
        angles = actual_angles(self.tailcone, n, rudder_cmd, elevator_cmd)
        # the fin moves during a physics step: the step holds the mean of its end values
        # (holding the end value would lead the logged angle by half a physics step)
        out = np.empty(12)
        if not kernels.advance_held(self.model.params,
                                    np.ascontiguousarray(self.state, dtype=float), thrust,
                                    angles[0], angles[1], self.h, out):
            raise FloatingPointError(f"nonlinear model state is not finite at t={self.t:.2f} s")
        self.state = out
        self.t += n * self.h


#: repr(vehicle) -> its model (the kernels' parameter vector), built once per process.
_MODELS: dict[str, object] = {}


def _compiled(vehicle):
    """The vehicle's model, built once per vehicle in a process (a batch flies one vehicle
    often); the kernels themselves are compiled once for all vehicles and cached on disk."""
    key = repr(vehicle)
    model = _MODELS.get(key)
    if model is None:
        if len(_MODELS) >= 8:
            _MODELS.clear()
        model = _MODELS[key] = build_model(vehicle)
    return model


class LinearPlant(_Plant):
    """The linear yaw and pitch plane models of a parameter set, flown at its speed U.

    Parameters
    ----------
    vehicle : vehicle.model.params.Vehicle
    set_name : str
        A key of ``vehicle.linear_sets``.
    state0 : array_like, shape (12,)
        Initial model state; only position, θ and ψ are used (the set fixes u = U).
    """

    def __init__(self, vehicle, set_name: str, state0, h: float = 0.01,
                 preset: str | None = None, rudder_offset_deg: float | None = None,
                 position_check: bool | None = None, noise: Noise = Noise(),
                 sensors: bool = True) -> None:
        super().__init__(vehicle, h, preset, rudder_offset_deg, position_check, noise, sensors)
        if set_name not in vehicle.linear_sets:
            known = ", ".join(vehicle.linear_sets)
            raise ValueError(f"unknown linear set {set_name!r} (known: {known})")
        lin = vehicle.linear_sets[set_name]
        self.U = lin.U
        self.set_name = set_name
        mass = vehicle.linear_mass
        self._yaw = self._discrete(yaw_state_space(lin, mass))
        self._pitch = self._discrete(pitch_state_space(lin, mass))
        s0 = np.asarray(state0, dtype=float)
        self.pos = np.array([s0[0], s0[1], s0[2]])
        self.xy = np.array([0.0, 0.0, s0[5]])     # v, r, ψ
        self.xp = np.array([0.0, 0.0, s0[4]])     # w, q, θ

    def _discrete(self, ss):
        Ad, Bd = zoh(ss.A, ss.B.reshape(-1, 1), self.h)
        return Ad, Bd[:, 0]

    @property
    def state(self) -> np.ndarray:
        """The equivalent 12-state model vector (u = U, roll 0)."""
        v, r, psi = self.xy
        w, q, theta = self.xp
        return np.array([*self.pos, 0.0, theta, psi, self.U, v, w, 0.0, q, r])

    def step(self, dt: float, thrust: float, rudder_cmd: float, elevator_cmd: float) -> None:
        """Advance ``dt`` s; thrust is recorded but does not change the set's speed."""
        n = self._substeps(dt)
        self.thrust = min(max(float(thrust), 0.0), 1.0)
        (Ay, By), (Ap, Bp) = self._yaw, self._pitch
        U, h = self.U, self.h
        rud, elev = actual_angles(self.tailcone, n, rudder_cmd, elevator_cmd).tolist()
        for k in range(n):
            # the mean of the fin's end values over the step, as in NonlinearPlant.step
            self.xy = Ay @ self.xy + By * (0.5 * (rud[k] + rud[k + 1]))
            self.xp = Ap @ self.xp + Bp * (0.5 * (elev[k] + elev[k + 1]))
            psi, theta, w = self.xy[2], self.xp[2], self.xp[0]
            self.pos[0] += U * math.cos(psi) * h
            self.pos[1] += U * math.sin(psi) * h
            self.pos[2] -= (U * math.sin(theta) - w * math.cos(theta)) * h
            self.pos[2] = min(self.pos[2], 0.0)
        self.t += n * h


class BenchTestPlant(_Plant):
    """The tailcone bench test (§7.1): the vehicle does not move; heading and pitch are fake.

    The published NAV_HEADING and NAV_PITCH are sinusoids about the start heading and level,
    stepping through every (peak-to-peak amplitude, period) pair for ``cycles`` periods each;
    a P-only controller then drives the real actuator model, and ACTUAL_RUDDER/ELEVATOR record
    its response (compare them with the commands for a Bode plot).

    Parameters
    ----------
    amplitudes_deg : sequence of float
        Peak-to-peak amplitudes (deg), e.g. (10, 20, 30).
    periods_s : sequence of float
        Periods (s), e.g. (40, 20, 10, 5, 2, 1, 0.5).
    cycles : int
        Periods flown at each pair.
    """

    def __init__(self, vehicle, state0, amplitudes_deg=(10.0, 20.0, 30.0),
                 periods_s=(40.0, 20.0, 10.0, 5.0, 2.0, 1.0, 0.5), cycles: int = 2,
                 h: float = 0.01, preset: str | None = None,
                 rudder_offset_deg: float | None = None, position_check: bool | None = None,
                 noise: Noise = Noise()) -> None:
        super().__init__(vehicle, h, preset, rudder_offset_deg, position_check, noise, False)
        s0 = np.asarray(state0, dtype=float).copy()
        s0[6:] = 0.0
        self._state0 = s0
        self.heading0 = frames.heading_deg_from_psi(s0[5])
        self.schedule = [(float(a), float(p), float(p) * cycles)
                         for a in amplitudes_deg for p in periods_s]
        self.duration = sum(d for _a, _p, d in self.schedule)

    def fake(self, t: float) -> tuple[float, float, float]:
        """(offset deg, rate deg/s, amplitude p-p) of the fake angle at bench time ``t`` (s)."""
        for amp, period, dur in self.schedule:
            if t < dur:
                w = 2.0 * math.pi / period
                return 0.5 * amp * math.sin(w * t), 0.5 * amp * w * math.cos(w * t), amp
            t -= dur
        return 0.0, 0.0, 0.0

    @property
    def state(self) -> np.ndarray:
        """The fixed vehicle state."""
        return self._state0

    def step(self, dt: float, thrust: float, rudder_cmd: float, elevator_cmd: float) -> None:
        """Advance the actuator ``dt`` s; the vehicle stays put."""
        n = self._substeps(dt)
        self.thrust = min(max(float(thrust), 0.0), 1.0)
        actual_angles(self.tailcone, n, rudder_cmd, elevator_cmd)
        self.t += n * self.h

    def nav(self, rng: np.random.Generator | None = None) -> dict[str, float]:
        """The fixed position with the fake heading and pitch sinusoids."""
        out = super().nav(rng)
        off, rate, _amp = self.fake(self.t)
        out["NAV_HEADING"] = frames.wrap_360_deg(self.heading0 + off)
        out["NAV_YAW_RATE"] = rate
        out["NAV_PITCH"] = off
        out["NAV_PITCH_RATE"] = rate
        return out


def make_plant(vehicle, model: str = "nonlinear", set_name: str | None = None, **kw):
    """A :class:`NonlinearPlant`, :class:`LinearPlant` or :class:`BenchTestPlant` by ``model``."""
    if model == "bench":
        kw.pop("roll_compensation", None)
        kw.pop("sensors", None)  # the bench fakes heading and pitch itself: ideal sensors
        return BenchTestPlant(vehicle, **kw)
    for k in ("amplitudes_deg", "periods_s", "cycles"):
        kw.pop(k, None)
    if model == "nonlinear":
        kw.pop("set_name", None)
        return NonlinearPlant(vehicle, **kw)
    if model == "linear":
        if not set_name:
            raise ValueError("model: linear needs a parameter set name (set: C1_3, ...)")
        kw.pop("roll_compensation", None)
        return LinearPlant(vehicle, set_name, **kw)
    raise ValueError(f"model must be 'nonlinear' or 'linear', got {model!r}")
