"""The residuals of the fit: one plane's model over stacked windows, for batches of unknowns.

:class:`Problem` maps an unknown vector (relative parameter changes, the input's offset and
latency, the windows' initial states) to the least-squares vector whose squared norm is the
cost of :mod:`vehicle.sysid.fit` — read that module's docstring for the method. Everything is
batched: P unknown vectors are simulated at once (:func:`vehicle.sysid.model.simulate`), so a
forward-difference Jacobian costs one call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vehicle.model.frames import rate_to_bus, velocity_to_bus
from vehicle.sysid import model as pm

__all__ = ["OFFSET", "DELAY", "FORCE", "INPUT_PARAMS", "FitSettings", "Problem", "X0_SCALE",
           "X0_SCALES", "DELAY_UNIT", "DELAY_LIMIT", "FORCE_UNIT", "FORCE_LIMIT", "is_nuisance",
           "is_input"]

#: Name of the deflection zero-offset parameter (rad inside, degrees in the unknown vector).
OFFSET = "offset"
#: Name of the input latency parameter (s inside, units of :data:`DELAY_UNIT` in the vector).
DELAY = "delay"
#: Name of the pitch plane's constant heave force (N; the net buoyancy W − B along body z and
#: whatever constant heave the trim needs), in units of :data:`FORCE_UNIT` in the vector.
FORCE = "Z0"
#: Parameters of the input rather than of the plane model.
INPUT_PARAMS = (OFFSET, DELAY, FORCE)
#: Unit of the latency in the unknown vector (s) and its bound (s): the input shift is
#: modelled to second order, which holds for a few sample periods at most.
DELAY_UNIT = 0.01
DELAY_LIMIT = 0.05
#: Unit of the constant heave force in the unknown vector (N, ~1 kg of net buoyancy) and its
#: bound (N): the vehicle files allow ±100 kg of net buoyancy; 500 N is ~50 kg.
FORCE_UNIT = 10.0
FORCE_LIMIT = 500.0
_FD_STEP = 1e-6
_REL_BOUNDS = (-0.95, 9.0)  # p/p0 in [0.05, 10]: each parameter keeps its sign
_OFFSET_LIMIT_DEG = 15.0
_BIG = 1e6
#: Unit of the nuisance initial velocities in the unknown vector (m/s) and their bound.
X0_SCALE = 0.01
#: Units of the initial-state unknowns by state (SI: m/s, rad/s, rad) and their bounds.
X0_SCALES = {"v": X0_SCALE, "w": X0_SCALE, "r": 1e-3, "q": 1e-3, "theta": 1e-3}
_X0_LIMITS = {"v": 0.5, "w": 0.5, "r": 0.3, "q": 0.3, "theta": 0.5}


@dataclass(frozen=True)
class FitSettings:
    """How a fit's residuals are formed besides the plane parameters: the input's zero offset
    and latency, the DVL velocity, the windows' initial states, the pull toward the initial
    model. :func:`vehicle.sysid.identify.identify` makes one per fit and hands it to the fit's
    :class:`Problem` and to its α fits (:func:`vehicle.sysid.accel.initial_acceleration`).

    Attributes
    ----------
    offset : float
        Initial (or held) deflection zero offset, rad; fitted when :data:`OFFSET` is free.
    delay : float
        Initial (or held) input latency, s, within ±:data:`DELAY_LIMIT`; fitted when
        :data:`DELAY` is free. Not 0, or free, needs ``data.deflection_rate``.
    force : float
        Initial (or held) constant heave force Z0 of the pitch plane, N (body z, down
        positive: a vehicle 1 kg buoyant has Z0 ≈ −9.8 N); fitted when :data:`FORCE` is free.
    use_velocity : bool
        Add the DVL body velocity (NAV_V / NAV_W) residuals to the vector.
    velocity_weight : float
        Weight of those residuals, deg/s per m/s (10: 0.1 m/s weighs like 1 deg/s).
    prior_weight : float
        Pull toward the initial model, deg/s per unit relative change of each free coefficient
        (not of the offset or the latency); 0: none.
    free_x0 : {False, True, "all"}
        Also fit each window's initial sway (yaw) or heave (pitch) velocity (True), or its
        whole initial state (``"all"``: v, r or w, q, θ), starting from the measured one: the
        rate alone sees the velocity in its first second (ṙ = N_v/I v + …), and a DVL
        reading of ±5 mm/s noise is not good enough at low rate noise; under a noisy closed
        loop the rate and angle at the step's start also jitter more than a line through the
        second before can follow. These nuisance unknowns are named ``v0:1``, ``r0:1``,
        ``v0:2`` … (``w0``, ``q0``, ``theta0`` for pitch), in units of :data:`X0_SCALES`, and
        come after the parameters in the unknown vector, window by window.
    x0_sigma : float, sequence or None
        Standard error of the measured initial states: a float for the velocity (m/s), or
        one per state (SI, None entries: no tie). Each fitted state then also answers to its
        measurement, ``(x0 − x0_measured)/σ`` in units of ``rate_sigma``. None: no such rows
        (the data alone decide).
    rate_sigma : float
        Rate noise, deg/s: scales the rows of ``x0_sigma``.
    """

    offset: float = 0.0
    delay: float = 0.0
    force: float = 0.0
    use_velocity: bool = False
    velocity_weight: float = 10.0
    prior_weight: float = 0.0
    free_x0: bool | str = False
    x0_sigma: float | tuple | list | None = None
    rate_sigma: float = 0.1

    def __post_init__(self) -> None:
        if self.free_x0 not in (False, True, "all"):
            raise ValueError(f"free_x0 must be False, True or 'all', got {self.free_x0!r}")


class Problem:
    """Residuals of one plane over stacked windows, for batches of unknown vectors.

    Parameters
    ----------
    plane : {"yaw", "pitch"}
    data : vehicle.sysid.data.Stacked
        The windows (:func:`vehicle.sysid.data.stack`).
    base : dict of str to float
        All plane parameters of the initial model (SI), see :data:`model.PLANE_PARAMS`.
    free : sequence of str
        Free parameter names; may include the input's :data:`OFFSET` and :data:`DELAY`.
    U : float
        Forward speed, m/s.
    mass : LinearMass-like
    settings : FitSettings, optional
        How the residuals are formed besides the parameters (default ``FitSettings()``).
    tie_alpha : float or None
        Initial angular acceleration per deflection (rad/s² per rad, model signs); when given,
        the inertia is ``I_added + N_δ/α`` (and must not be free).
    """

    def __init__(self, plane: str, data, base: dict, free, U: float, mass,
                 settings: FitSettings | None = None, tie_alpha: float | None = None) -> None:
        settings = FitSettings() if settings is None else settings
        offset, delay, free_x0 = settings.offset, settings.delay, settings.free_x0
        x0_sigma, use_velocity = settings.x0_sigma, settings.use_velocity
        names = pm.PLANE_PARAMS[plane]
        free = tuple(free)
        unknown = [f for f in free if f not in names and f not in INPUT_PARAMS]
        if unknown:
            raise ValueError(f"unknown {plane} parameter(s) {', '.join(unknown)}; expected "
                             f"some of {', '.join(names + INPUT_PARAMS)}")
        if (DELAY in free or delay != 0.0) and data.deflection_rate is None:
            raise ValueError("a latency (delay) needs the deflection's time derivatives in "
                             "the data")
        if (FORCE in free or settings.force != 0.0) and plane != "pitch":
            raise ValueError(f"{FORCE} is the pitch plane's constant heave force; the yaw "
                             "plane has none")
        if len(set(free)) != len(free):
            raise ValueError("a free parameter is listed twice")
        inertia = pm.INERTIA[plane]
        if tie_alpha is not None and inertia in free:
            raise ValueError(f"{inertia} cannot be free while it follows the initial "
                             "acceleration (tie_alpha)")
        if use_velocity and data.velocity is None:
            raise ValueError("use_velocity needs the body velocity in every window")
        self.plane, self.data, self.U, self.mass = plane, data, float(U), mass
        self.base = {k: float(base[k]) for k in names}
        self.physical = free
        self.n_physical = len(free)
        self._prior_cols = np.array([j for j, f in enumerate(free) if f not in INPUT_PARAMS],
                                    dtype=int)
        W = data.x0.shape[0]
        states = pm.STATES[plane]
        fx = (() if not free_x0 else tuple(range(len(states))) if free_x0 == "all"
              else (pm.VELOCITY_INDEX,))
        #: (window, state index) of each initial-state unknown, in vector order.
        self.x0_index = tuple((k, i) for k in range(W) for i in fx)
        nuisance = tuple(f"{states[i]}0:{k + 1}" for k, i in self.x0_index)
        self.free = free + nuisance
        if x0_sigma is None or np.ndim(x0_sigma) == 0:
            sig = [None] * len(states)
            sig[pm.VELOCITY_INDEX] = None if x0_sigma is None else float(x0_sigma)
        else:
            sig = [None if v is None else float(v) for v in x0_sigma]
            if len(sig) != len(states):
                raise ValueError(f"x0_sigma: expected {len(states)} values, got {len(sig)}")
        self.x0_sigma = x0_sigma
        self._x0_units = np.array([X0_SCALES[states[i]] for _, i in self.x0_index])
        self._x0_tie = np.array([i for i, (_, s) in enumerate(self.x0_index)
                                 if sig[s] is not None], dtype=int)
        self._x0_tie_sigma = np.array([sig[self.x0_index[j][1]] for j in self._x0_tie])
        #: Rows of :meth:`vectors` that tie fitted initial states to their measurements.
        self.n_tie_rows = int(self._x0_tie.size)
        self.settings = settings
        self.rate_sigma = float(settings.rate_sigma)
        self.offset0 = float(offset)
        self.delay0 = float(delay)
        self.force0 = float(settings.force)
        self.tie_alpha = tie_alpha
        self.use_velocity = use_velocity
        self.velocity_weight = float(settings.velocity_weight)
        self.prior_weight = float(settings.prior_weight)
        self.scale = np.array([1.0 if f == OFFSET else DELAY_UNIT if f == DELAY
                               else FORCE_UNIT if f == FORCE
                               else _scale(self.base[f]) for f in free]
                              + list(self._x0_units))
        self.n_data = int(data.mask.sum())
        self._mask = data.mask

        def bound(f, sign):
            if f == OFFSET:
                return sign * _OFFSET_LIMIT_DEG - math.degrees(self.offset0)
            if f == DELAY:
                return (sign * DELAY_LIMIT - self.delay0) / DELAY_UNIT
            if f == FORCE:
                return (sign * FORCE_LIMIT - self.force0) / FORCE_UNIT
            return _REL_BOUNDS[0 if sign < 0 else 1]

        lim = [_X0_LIMITS[states[i]] / X0_SCALES[states[i]] for _, i in self.x0_index]
        lo = [bound(f, -1) for f in free] + [-v for v in lim]
        hi = [bound(f, 1) for f in free] + lim
        self.bounds = (np.array(lo, dtype=float), np.array(hi, dtype=float))
        self._tie_bounds()

    def _tie_bounds(self) -> None:
        """A tied inertia obeys the bounds of every parameter (5 % to 10× its initial value):
        through ``I − I_added = N_δ/α`` they bound the free control derivative. Without this
        a record one linear model does not describe pulled the moment equation down to
        I = −293 kg·m² (I − I_added > 0 but the rigid body's inertia negative)."""
        control = pm.CONTROL[self.plane]
        if self.tie_alpha is None or control not in self.physical:
            return
        inertia, added = pm.INERTIA[self.plane], pm.ADDED_INERTIA[self.plane]
        i0, ia, c0 = self.base[inertia], self.base[added], self.base[control]
        if not (i0 > 0 and self.tie_alpha != 0.0 and c0 != 0.0):
            return
        lo_i, hi_i = (1.0 + _REL_BOUNDS[0]) * i0, (1.0 + _REL_BOUNDS[1]) * i0
        # N_δ = α (I − I_added) (the thesis's form; the cross added masses move it by ~1e-4)
        ends = sorted((self.tie_alpha * (lo_i - ia) / c0 - 1.0,
                       self.tie_alpha * (hi_i - ia) / c0 - 1.0))
        j = self.physical.index(control)
        lo, hi = self.bounds
        lo[j], hi[j] = max(lo[j], ends[0] + 1e-6), min(hi[j], ends[1] - 1e-6)
        if lo[j] >= hi[j]:  # α disagrees in sign with N_δ: leave it to the verdict
            lo[j], hi[j] = _REL_BOUNDS

    # ------------------------------------------------------------------ parameters
    def values(self, X: np.ndarray) -> tuple[dict, np.ndarray]:
        """Plane parameters (dict of (P,) arrays) and offsets (P,) rad for unknowns X (P, n)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        P = X.shape[0]
        out = {k: np.full(P, v) for k, v in self.base.items()}
        off = np.full(P, self.offset0)
        for j, f in enumerate(self.physical):
            if f == OFFSET:
                off = self.offset0 + np.radians(X[:, j])
            elif f not in (DELAY, FORCE):
                out[f] = self.base[f] + self.scale[j] * X[:, j]
        if self.tie_alpha is not None:
            plane = self.plane
            out[pm.INERTIA[plane]] = pm.tied_inertia(plane, out, self.tie_alpha, self.mass)
        return out, off

    def _constants(self, X: np.ndarray, name: str, base: float, unit: float) -> np.ndarray:
        """``base`` plus ``unit`` times unknown ``name`` of each unknown vector (``base`` when
        it is held), shape (P,)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        out = np.full(X.shape[0], base)
        if name in self.physical:
            out = out + unit * X[:, self.physical.index(name)]
        return out

    def delays(self, X: np.ndarray) -> np.ndarray:
        """Input latency (s) of each unknown vector, shape (P,)."""
        return self._constants(X, DELAY, self.delay0, DELAY_UNIT)

    def delay(self, x: np.ndarray) -> float:
        """Input latency (s) of one unknown vector."""
        return float(self.delays(np.asarray(x, dtype=float)[None, :])[0])

    def forces(self, X: np.ndarray) -> np.ndarray:
        """Constant heave force Z0 (N) of each unknown vector, shape (P,)."""
        return self._constants(X, FORCE, self.force0, FORCE_UNIT)

    def force(self, x: np.ndarray) -> float:
        """Constant heave force Z0 (N) of one unknown vector."""
        return float(self.forces(np.asarray(x, dtype=float)[None, :])[0])

    def params(self, x: np.ndarray) -> tuple[dict, float]:
        """Plane parameters (floats) and offset (rad) of one unknown vector."""
        vals, off = self.values(np.asarray(x, dtype=float)[None, :])
        return {k: float(v[0]) for k, v in vals.items()}, float(off[0])

    def initial_states(self, X: np.ndarray) -> np.ndarray:
        """Initial states (P, W, n) of the windows for unknowns X (P, n_unknowns)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        x0 = np.repeat(self.data.x0[None, :, :], X.shape[0], axis=0)
        for j, (k, i) in enumerate(self.x0_index):
            x0[:, k, i] += self._x0_units[j] * X[:, self.n_physical + j]
        return x0

    # ------------------------------------------------------------------ simulation
    def simulate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Simulated bus rate (deg/s) and body velocity (m/s), each (P, W, N); the rate
        smoothed like the data's where those were differentiated from an angle."""
        vals, off = self.values(X)
        A, B = pm.continuous(self.plane, vals, self.U, self.mass)
        bias = None
        if FORCE in self.physical or self.force0 != 0.0:
            # the force is constant: its zero-order-hold matrix is the whole of its input
            Phi, G0, G1, Gf = pm.discretize(
                A, B, self.data.h, pm.force_input(self.plane, vals, self.U, self.mass))
            bias = Gf * self.forces(X)[:, None]
        else:
            Phi, G0, G1 = pm.discretize(A, B, self.data.h)
        u = self.data.deflection[None, :, :] + off[:, None, None]
        if DELAY in self.physical or self.delay0 != 0.0:
            tau = self.delays(X)[:, None, None]
            u = u - tau * self.data.deflection_rate[None] \
                + 0.5 * tau ** 2 * self.data.deflection_accel[None]
        S = pm.simulate(Phi, G0, G1, self.initial_states(X), u, bias)
        rate = self._smooth(rate_to_bus(S[..., pm.RATE_INDEX]))
        return rate, velocity_to_bus(S[..., pm.VELOCITY_INDEX])

    def _smooth(self, rate: np.ndarray) -> np.ndarray:
        """The model's rate (P, W, N) through each window's ``rate_kernel`` (a rate
        differentiated from an angle is that smoothing of the true rate; see
        :mod:`vehicle.sysid.differentiate`); unchanged without kernels."""
        c = self.data.rate_kernel
        if c is None:
            return rate
        K = c.shape[1]
        m, N = K // 2, rate.shape[-1]
        padded = np.concatenate([np.repeat(rate[..., :1], m, axis=-1), rate,
                                 np.repeat(rate[..., -1:], m, axis=-1)], axis=-1)
        out = np.zeros_like(rate)
        for i in range(K):
            out += c[None, :, i, None] * padded[..., i:i + N]
        return out

    def errors(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Rate error (deg/s) and velocity error (m/s), (P, W, N), zero on padding."""
        rate, vel = self.simulate(X)
        er = np.where(self._mask, rate - self.data.rate, 0.0)
        ev = None
        if self.data.velocity is not None:
            ev = np.where(self._mask, vel - self.data.velocity, 0.0)
        return er, ev

    def vectors(self, X: np.ndarray) -> np.ndarray:
        """Least-squares vectors (P, m): their squared norm is the cost (mean square + prior)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        er, ev = self.errors(X)
        P = X.shape[0]
        parts = [er.reshape(P, -1) / math.sqrt(self.n_data)]
        if self.use_velocity:
            parts.append(self.velocity_weight * ev.reshape(P, -1) / math.sqrt(self.n_data))
        if self.n_tie_rows:
            j = self._x0_tie
            dv = self._x0_units[j] * X[:, self.n_physical + j]
            parts.append(self.rate_sigma * dv / (self._x0_tie_sigma * math.sqrt(self.n_data)))
        if self.prior_weight > 0.0 and self._prior_cols.size:
            # the input's offset and latency are not pulled: they are not the initial
            # model's, and a pull of this weight moved a 5 ms latency halfway to zero
            parts.append(self.prior_weight * X[:, self._prior_cols]
                         / math.sqrt(self._prior_cols.size))
        out = np.concatenate(parts, axis=1)
        # a parameter set whose model blows up gets a large, finite residual
        return np.clip(np.nan_to_num(out, nan=_BIG, posinf=_BIG, neginf=-_BIG), -_BIG, _BIG)

    def vector(self, x: np.ndarray) -> np.ndarray:
        """:meth:`vectors` of one unknown vector, shape (m,)."""
        return self.vectors(np.asarray(x, dtype=float)[None, :])[0]

    def jacobian(self, x: np.ndarray, step: float = _FD_STEP) -> np.ndarray:
        """Forward-difference Jacobian of :meth:`vector`, (m, n), one batched simulation."""
        x = np.asarray(x, dtype=float)
        n = x.size
        X = np.repeat(x[None, :], n + 1, axis=0)
        X[1:] += step * np.eye(n)
        V = self.vectors(X)
        return ((V[1:] - V[0]) / step).T

    def cost(self, x: np.ndarray) -> float:
        """Cost = squared norm of :meth:`vector` ((deg/s)²)."""
        v = self.vector(x)
        return float(v @ v)

    def rms(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """RMS rate error (deg/s) overall and per window (W,)."""
        er, _ = self.errors(np.asarray(x, dtype=float)[None, :])
        e2 = er[0] ** 2
        n = self._mask.sum(axis=1)
        return (float(math.sqrt(e2.sum() / self.n_data)),
                np.sqrt(e2.sum(axis=1) / np.maximum(n, 1)))

    def velocity_rms(self, x: np.ndarray) -> float | None:
        """RMS body-velocity error (m/s), or None without velocity data."""
        _, ev = self.errors(np.asarray(x, dtype=float)[None, :])
        return None if ev is None else float(math.sqrt((ev[0] ** 2).sum() / self.n_data))


def is_input(name: str) -> bool:
    """True for the parameters of the input (offset, latency) and the constant heave force,
    not of the plane model."""
    return name in INPUT_PARAMS


def is_nuisance(name: str) -> bool:
    """True for the per-window initial-velocity unknowns (``v0:3``)."""
    return ":" in name


def _scale(value: float) -> float:
    """Signed scale: x = p/p0 − 1, so the bounds on x keep the sign of every parameter."""
    return value if value != 0.0 else 1.0
