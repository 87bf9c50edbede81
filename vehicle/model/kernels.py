"""The compiled nonlinear plant: 6-DOF right-hand side, RK4 and the surface, as numba kernels.

These functions *are* the model of :mod:`vehicle.model.dynamics` (its docstring states the
equations); the public functions there and in :mod:`vehicle.model.integrate` and
:mod:`vehicle.sim.plant` are thin wrappers that call them. Everything vehicle-specific is in
one flat parameter vector ``p`` (float64) built once per vehicle by :func:`pack`, so the code
is compiled once for every vehicle and cached on disk (``numba.njit(cache=True)``: a fresh
process loads the machine code from ``__pycache__`` instead of compiling it again).

Layout of ``p``: the scalar constants of :data:`CONSTANTS` in that order, then the mass
matrix M (6×6, row-major), then M⁻¹. States are 12-tuples x, y, z, φ, θ, ψ, u, v, w, p, q, r;
the prepared inputs (:func:`prepare`) a 9-tuple a_T, b_T, e_x, e_y, e_z, sinβr, cosβr, sinβe,
cosβe, constant over an RK4 step.

Arithmetic order: each sum is evaluated left to right in the order the equations list its
terms, with dense products over M and M⁻¹ (an exact zero term adds nothing), so the result does
not depend on how a compiler might regroup the terms (numba does not: no ``fastmath``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["CONSTANTS", "pack", "prepare", "rhs", "rk4", "advance", "derivative_rows",
           "rk4_rows", "simulate_schedule", "surface", "advance_held"]

#: Names of the scalar constants at the head of the parameter vector, in order.
CONSTANTS = ("CMIN", "EPS", "WMB", "BMW", "HK1", "HK2", "HM1", "HM2", "HN1", "HN2",
             "XUU", "YVV", "YRR", "YUV", "ZWW", "ZQQ", "ZUW", "KPP", "KUP", "MWW", "MQQ", "MUW",
             "NVV", "NRR", "NUV", "XR", "XP", "KL", "NKL", "NKD0", "KI", "NREV", "KT1", "KT2")
_NC = len(CONSTANTS)
_M = _NC          # M (36 entries) starts here
_MI = _NC + 36    # M⁻¹ (36 entries) starts here
SIZE = _NC + 72


def pack(consts: dict, M: np.ndarray, Minv: np.ndarray) -> np.ndarray:
    """The parameter vector (:data:`SIZE`,) of a vehicle from its constants and mass matrix."""
    p = np.empty(SIZE)
    p[:_NC] = [float(consts[k]) for k in CONSTANTS]
    p[_M:_MI] = np.asarray(M, dtype=float).ravel()
    p[_MI:] = np.asarray(Minv, dtype=float).ravel()
    return p


@njit(cache=True)
def prepare(p, thrust, rudder, elevator):
    """Input terms of an RK4 step: thrust fraction (clipped to [0, 1]), duct angles (rad)."""
    t = 0.0 if thrust < 0.0 else (1.0 if thrust > 1.0 else thrust)
    n = p[31] * t
    aT = p[32] * n * n
    bT = p[33] * n
    cr = math.cos(rudder)
    ce = math.cos(elevator)
    se = math.sin(elevator)
    ex = cr * ce
    ey = math.sin(rudder)
    ez = -cr * se
    hh = ex * ex + ey * ey
    hr = math.sqrt(hh if hh > p[1] else p[1])
    # pitch-plane angle atan2(-ez, ex) = elevator (or elevator + pi if cos(rudder) < 0)
    sg = 1.0 if cr >= 0.0 else -1.0
    return (aT, bT, ex, ey, ez, ey / hr, ex / hr, sg * se, sg * ce)


@njit(cache=True)
def _dot6(p, row, a0, a1, a2, a3, a4, a5):
    """Row ``row`` of the 6×6 block starting at ``p[row]`` times (a0 … a5), left to right."""
    return (p[row] * a0 + p[row + 1] * a1 + p[row + 2] * a2 + p[row + 3] * a3
            + p[row + 4] * a4 + p[row + 5] * a5)


@njit(cache=True)
def rhs(p, s, ip):
    """Time derivative (12-tuple) of the state ``s`` (12-tuple) with prepared inputs ``ip``."""
    phi, th, psi, u, v, w, pr, q, r = s[3], s[4], s[5], s[6], s[7], s[8], s[9], s[10], s[11]
    aT, bT, ex, ey, ez, sbr, cbr, sbe, cbe = ip
    cmin, eps = p[0], p[1]
    sf = math.sin(phi)
    cf = math.cos(phi)
    st = math.sin(th)
    ct = math.cos(th)
    sp = math.sin(psi)
    cp = math.cos(psi)
    # kinematics (ENU world), Euler rates with the guarded cos(theta)
    ctsf = ct * sf
    ctcf = ct * cf
    g = sf * v + cf * w
    fwd = ct * u + st * g
    side = cf * v - sf * w
    dx = cp * fwd - sp * side
    dy = sp * fwd + cp * side
    dz = ct * g - st * u
    cg = ct if ct > cmin else (ct if ct < -cmin else (-cmin if ct < 0.0 else cmin))
    a = q * sf + r * cf
    dpsi = a / cg
    dphi = pr + dpsi * st
    dth = q * cf - r * sf
    # Coriolis-centripetal, rigid body + added mass: -[w x P; w x H + v x Q], Q = P - A v
    # with [P; H] = M nu and, since v x (m v) = 0, Q = M[:3, 3:] omega.
    P0 = _dot6(p, _M, u, v, w, pr, q, r)
    P1 = _dot6(p, _M + 6, u, v, w, pr, q, r)
    P2 = _dot6(p, _M + 12, u, v, w, pr, q, r)
    H0 = _dot6(p, _M + 18, u, v, w, pr, q, r)
    H1 = _dot6(p, _M + 24, u, v, w, pr, q, r)
    H2 = _dot6(p, _M + 30, u, v, w, pr, q, r)
    Q0 = p[_M + 3] * pr + p[_M + 4] * q + p[_M + 5] * r
    Q1 = p[_M + 9] * pr + p[_M + 10] * q + p[_M + 11] * r
    Q2 = p[_M + 15] * pr + p[_M + 16] * q + p[_M + 17] * r
    # duct as a ring wing at XR: in-plane angles of attack via sin/cos of (beta -/+ flow
    # angle); its lift only: its crossflow drag is in the hull's Y_v|v| ... (module notes)
    XR = p[25]
    vR = v + XR * r
    wR = w - XR * q
    sa = sbr * u - cbr * vR
    ca = cbr * u + sbr * vR
    Yd = p[27] * sa * ca
    se = sbe * u + cbe * wR
    ce = cbe * u - sbe * wR
    Zd = p[28] * se * ce
    uu2 = u * u + vR * vR + wR * wR
    Xd = ((p[29] * uu2 - (Yd * Yd + Zd * Zd) * p[30] / (uu2 if uu2 > eps else eps)) * u
          / (math.sqrt(uu2) if uu2 > eps else eps))
    # vectored propeller thrust at XP
    T = aT - bT * u
    Ty = T * ey
    Tz = T * ez
    XP = p[26]
    # hydrostatics (eq. 4.4) + hull crossflow drag and body lift (T4.5) + the above, per row
    uv = u * v
    uw = u * w
    up = abs(u) * pr
    vav = v * abs(v)
    waw = w * abs(w)
    rar = r * abs(r)
    qaq = q * abs(q)
    Fx = p[2] * st + p[10] * (u * abs(u)) + (Xd + T * ex - (q * P2 - r * P1))
    Fy = (p[3] * ctsf + p[11] * vav + p[12] * rar + p[13] * uv
          + (Yd + Ty - (r * P0 - pr * P2)))
    Fz = (p[3] * ctcf + p[14] * waw + p[15] * qaq + p[16] * uw
          + (Zd + Tz - (pr * P1 - q * P0)))
    Fk = (p[4] * ctcf + p[5] * ctsf + p[17] * (pr * abs(pr)) + p[18] * up
          + (r * H1 - q * H2 + w * Q1 - v * Q2))
    Fm = (p[6] * ctcf + p[7] * st + p[19] * waw + p[20] * qaq + p[21] * uw
          + (pr * H2 - r * H0 + u * Q2 - w * Q0 - XR * Zd - XP * Tz))
    Fn = (p[8] * ctsf + p[9] * st + p[22] * vav + p[23] * rar + p[24] * uv
          + (XR * Yd + XP * Ty - (pr * H1 - q * H0 + u * Q1 - v * Q0)))
    return (dx, dy, dz, dphi, dth, dpsi,
            _dot6(p, _MI, Fx, Fy, Fz, Fk, Fm, Fn), _dot6(p, _MI + 6, Fx, Fy, Fz, Fk, Fm, Fn),
            _dot6(p, _MI + 12, Fx, Fy, Fz, Fk, Fm, Fn),
            _dot6(p, _MI + 18, Fx, Fy, Fz, Fk, Fm, Fn),
            _dot6(p, _MI + 24, Fx, Fy, Fz, Fk, Fm, Fn),
            _dot6(p, _MI + 30, Fx, Fy, Fz, Fk, Fm, Fn))


@njit(cache=True)
def _stage(b, k, f):
    """The stage state b + f k (positions are not read by :func:`rhs`: kept at b)."""
    return (b[0], b[1], b[2], b[3] + f * k[3], b[4] + f * k[4], b[5] + f * k[5],
            b[6] + f * k[6], b[7] + f * k[7], b[8] + f * k[8], b[9] + f * k[9],
            b[10] + f * k[10], b[11] + f * k[11])


@njit(cache=True)
def rk4(p, b, ip, h):
    """One classical RK4 step of ``h`` (s) from the state ``b`` (12-tuple), inputs held."""
    k1 = rhs(p, b, ip)
    k2 = rhs(p, _stage(b, k1, 0.5 * h), ip)
    k3 = rhs(p, _stage(b, k2, 0.5 * h), ip)
    k4 = rhs(p, _stage(b, k3, h), ip)
    h6 = h / 6.0
    h3 = h / 3.0
    return (b[0] + (h6 * (k1[0] + k4[0]) + h3 * (k2[0] + k3[0])),
            b[1] + (h6 * (k1[1] + k4[1]) + h3 * (k2[1] + k3[1])),
            b[2] + (h6 * (k1[2] + k4[2]) + h3 * (k2[2] + k3[2])),
            b[3] + (h6 * (k1[3] + k4[3]) + h3 * (k2[3] + k3[3])),
            b[4] + (h6 * (k1[4] + k4[4]) + h3 * (k2[4] + k3[4])),
            b[5] + (h6 * (k1[5] + k4[5]) + h3 * (k2[5] + k3[5])),
            b[6] + (h6 * (k1[6] + k4[6]) + h3 * (k2[6] + k3[6])),
            b[7] + (h6 * (k1[7] + k4[7]) + h3 * (k2[7] + k3[7])),
            b[8] + (h6 * (k1[8] + k4[8]) + h3 * (k2[8] + k3[8])),
            b[9] + (h6 * (k1[9] + k4[9]) + h3 * (k2[9] + k3[9])),
            b[10] + (h6 * (k1[10] + k4[10]) + h3 * (k2[10] + k3[10])),
            b[11] + (h6 * (k1[11] + k4[11]) + h3 * (k2[11] + k3[11])))


@njit(cache=True)
def _tup(a):
    return (a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11])


@njit(cache=True)
def _put(out, s):
    for i in range(12):
        out[i] = s[i]


@njit(cache=True)
def advance(p, state, thrust, rudder, elevator, h, n_steps, out):
    """``n_steps`` (≥ 1) RK4 steps of ``h`` from ``state`` (12,) with inputs held; → ``out``."""
    ip = prepare(p, thrust, rudder, elevator)
    s = _tup(state)
    s = rk4(p, s, ip, h)
    for _ in range(n_steps - 1):
        s = rk4(p, s, ip, h)
    _put(out, s)


@njit(cache=True)
def derivative_rows(p, states, thrust, rudder, elevator, out):
    """:func:`rhs` of each row of ``states`` (N, 12) with inputs (N,) each; → ``out``."""
    for i in range(states.shape[0]):
        _put(out[i], rhs(p, _tup(states[i]), prepare(p, thrust[i], rudder[i], elevator[i])))


@njit(cache=True)
def rk4_rows(p, states, thrust, rudder, elevator, h, n_steps, out):
    """``n_steps`` RK4 steps of each row of ``states`` (N, 12), inputs (N,) held.

    ``out`` is (n_steps + 1, N, 12) to record every step, or (1, N, 12) for the last only.
    """
    record = out.shape[0] > 1
    for i in range(states.shape[0]):
        ip = prepare(p, thrust[i], rudder[i], elevator[i])
        s = _tup(states[i])
        if record:
            _put(out[0, i], s)
        for k in range(n_steps):
            s = rk4(p, s, ip, h)
            if record:
                _put(out[k + 1, i], s)
        if not record:
            _put(out[0, i], s)


@njit(cache=True)
def simulate_schedule(p, state0, schedule, h, out):
    """One vehicle over ``schedule`` (n, 3) of (thrust, rudder, elevator), one row per step;
    ``out`` (n + 1, 12) receives the state at 0, h, ..., n h."""
    s = _tup(state0)
    _put(out[0], s)
    for k in range(schedule.shape[0]):
        s = rk4(p, s, prepare(p, schedule[k, 0], schedule[k, 1], schedule[k, 2]), h)
        _put(out[k + 1], s)


@njit(cache=True)
def surface(s):
    """Keep depth ≥ 0: at the surface remove the upward world velocity (12-tuple)."""
    if s[2] <= 0.0:
        return s
    sf, cf = math.sin(s[3]), math.cos(s[3])
    st, ct = math.sin(s[4]), math.cos(s[4])
    sp, cp = math.sin(s[5]), math.cos(s[5])
    # R = Rz(psi) Ry(theta) Rx(phi), world = R body (vehicle.model.frames)
    r00, r01, r02 = cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf
    r10, r11, r12 = sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf
    r20, r21, r22 = -st, ct * sf, ct * cf
    u, v, w = s[6], s[7], s[8]
    e0 = r00 * u + r01 * v + r02 * w
    e1 = r10 * u + r11 * v + r12 * w
    e2 = r20 * u + r21 * v + r22 * w
    if e2 > 0.0:
        e2 = 0.0
        u = r00 * e0 + r10 * e1 + r20 * e2
        v = r01 * e0 + r11 * e1 + r21 * e2
        w = r02 * e0 + r12 * e1 + r22 * e2
    return (s[0], s[1], 0.0, s[3], s[4], s[5], u, v, w, s[9], s[10], s[11])


@njit(cache=True)
def advance_held(p, state, thrust, rudder, elevator, h, out):
    """The plant's physics steps over one tick: step k holds the mean of the fin's end angles
    ``rudder[k]``, ``rudder[k + 1]`` (and elevator), then the surface applies; (n + 1,)
    angle arrays give n steps of ``h`` from ``state`` (12,) → ``out``. Returns whether every
    component of the result is finite."""
    s = _tup(state)
    for k in range(rudder.shape[0] - 1):
        ip = prepare(p, thrust, 0.5 * (rudder[k] + rudder[k + 1]),
                     0.5 * (elevator[k] + elevator[k + 1]))
        s = rk4(p, s, ip, h)
        if s[2] > 0.0:
            s = surface(s)
    _put(out, s)
    finite = True
    for i in range(12):
        finite = finite and math.isfinite(s[i])
    return finite
