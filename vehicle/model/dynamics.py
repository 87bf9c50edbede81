"""Six-degree-of-freedom nonlinear Caribou model (§6.1, eq. 6.7–6.18): ``derivative(state, ...)``.

State (12,): x, y, z, φ, θ, ψ, u, v, w, p, q, r in the frames of :mod:`vehicle.model.frames`
(body x forward, y port, z up; world ENU). Inputs: thrust fraction in [0, 1] (of n_max), actual
rudder δr and elevator δe duct angles (rad).

Equations
    M ν̇ = τ_hydrostatic + τ_hull + τ_coriolis + τ_duct + τ_thrust, with

    * M = M_RB + M_A constant and symmetric: M_RB with the m·x_CM, m·z_CM (and m·y_CM)
      couplings, M_A = −diag-ish(X_u̇, Y_v̇, Z_ẇ, K_ṗ, M_q̇, N_ṙ) plus Y_ṙ = N_v̇, Z_q̇ = M_ẇ.
      Inverted once when the model is built.
    * τ_hydrostatic: eq. 4.4 with W = m g, B = (m + net buoyancy) g.
    * τ_hull: crossflow drag X_u|u| u|u|, Y_v|v| v|v|, Y_r|r| r|r|, ... and Hoerner body lift
      Y_uv uv, Z_uw uw, M_uw uw, N_uv uv (T4.5); roll damping K_up |u| p + K_p|p| p|p| (K_up
      is the addition to T4.5 of :mod:`vehicle.hull.roll`: skin friction of hull and duct).
    * τ_coriolis = −[ω × P ; ω × H + v × (P − A v)] with [P; H] = M ν (Kirchhoff's equations;
      Fossen's C_RB(ν) + C_A(ν) in this right-handed frame), A = diag(−X_u̇, −Y_v̇, −Z_ẇ).
    * τ_duct, τ_thrust: :mod:`vehicle.model.propulsion` (ring-wing duct lift at its local
      angle of attack, profile and induced drag; vectored propeller thrust).

Duct crossflow drag, counted once
    T4.2–T4.5's crossflow coefficients (Y_v|v|, N_v|v|, Y_r|r|, N_r|r| and their pitch
    mirrors) contain the ring fin's crossflow drag ½ ρ A_eff C_Dc at x_R (the derivation,
    :func:`vehicle.hull.coeffs.crossflow_drag`, needs it to reproduce N_v|v| and Y_r|r|). So the
    duct force here is its lift alone, C_Lα sin α cos α, not the C_Lα + C_Dc |sin α| of a ring
    wing in isolation; ``duct.CDc`` enters only the coefficients. (The crossflow drag of a
    deflected duct in straight flow, C_Dc sin²δ ≈ 4 % of its lift at 15°, is not modelled.)

Added-mass Coriolis decision (caribou.md §3)
    The published cross terms X_wq, X_qq, X_vr, X_rr, Y_wp, Y_pq, Z_vp, Z_rp, M_vp, M_rp, N_wp
    have signs opposite to the §4.3.4 relations (with them a turn costs no speed, contrary to the
    1.5 → 1.3 m/s seen in the field). The model does not use any of the table's added-mass cross
    terms: it builds C_A(ν) from the added-mass matrix, which reproduces the §4.3.4 relations
    (and the table's Y_ur, Z_uq, M_uq, N_ur) except N_pq: C_A gives N_pq = M_q̇ − K_ṗ (= −458,
    the added-inertia form of Euler's (I_x − I_y) p q, as in Prestero 2001), where §4.3.4 and
    the table have K_ṗ − M_q̇ = +458 — a sign slip there, overridden too. C_A is skew-symmetric,
    so without damping,
    lift, restoring forces and thrust ½ νᵀ M ν is conserved. C_A's Munk moment −v × (A v)
    (u·w in M, u·v in N, v·w in K) is left out because the Hoerner body-lift moments M_uw, N_uv
    already contain it; those are used as published.

Kinematics
    Euler z-y-x; |cos θ| is floored at ``vehicle.model.cos_theta_min`` in tan θ and 1/cos θ
    (clip, not a switch to quaternions): near θ = ±90° the split of yaw and roll rates is
    wrong but finite, and no NaN can appear. The Caribou's pitch restoring keeps it far away.

Speed
    The right-hand side is one Python function (:data:`_RHS`) compiled twice from the same
    source: with :mod:`math` on plain floats for a single vehicle (no numpy overhead; a few µs
    per call) and with numpy ufuncs on (N,) arrays for batches. The sparse products with M and
    M⁻¹ are generated from the numbers, dropping exact zeros.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from vehicle.model.frames import guard_cos

__all__ = ["Model", "build_model", "derivative", "mass_matrix", "prepare_inputs",
           "kinetic_energy", "added_mass_matrix", "compile_function"]

_EPS = 1e-12

# The right-hand side, written once for floats and numpy arrays. It reads the stage state
# x ... r and the prepared inputs aT ... cbe and leaves the 12 derivatives dx ... dr.
# CAPITAL names are constants of the model, replaced by their values; FORCES, MOMENTUM, ACCEL
# by generated sums/products without their exact zeros; GUARD / FMAX by the variant's guard.
_BODY = """
sf = sin(phi); cf = cos(phi); st = sin(th); ct = cos(th); sp = sin(psi); cp = cos(psi)
# kinematics (ENU world), Euler rates with the guarded cos(theta)
ctsf = ct * sf; ctcf = ct * cf
g = sf * v + cf * w; fwd = ct * u + st * g; side = cf * v - sf * w
dx = cp * fwd - sp * side
dy = sp * fwd + cp * side
dz = ct * g - st * u
cg = GUARD(ct)
a = q * sf + r * cf
dpsi = a / cg
dphi = p + dpsi * st
dth = q * cf - r * sf
# Coriolis-centripetal, rigid body + added mass: -[w x P; w x H + v x Q], Q = P - A v
MOMENTUM
# duct as a ring wing at XR: in-plane angles of attack via sin/cos of (beta -/+ flow angle);
# its lift only: its crossflow drag is in the hull's Y_v|v| ... (see the module notes)
vR = v + XR * r; wR = w - XR * q
sa = sbr * u - cbr * vR; ca = cbr * u + sbr * vR
Yd = KL * sa * ca
se = sbe * u + cbe * wR; ce = cbe * u - sbe * wR
Zd = NKL * se * ce
U2 = u * u + vR * vR + wR * wR
Xd = (NKD0 * U2 - (Yd * Yd + Zd * Zd) * KI / FMAX(U2)) * u / FMAX(sqrt(U2))
# vectored propeller thrust at XP
T = aT - bT * u
Ty = T * ey; Tz = T * ez
# hydrostatics (eq. 4.4) + hull crossflow drag and body lift (T4.5) + the above, per row
uv = u * v; uw = u * w; up = ABS(u) * p
FORCES
ACCEL
"""

# Input terms, constant over an RK4 step: propeller T = aT - bT u, thrust direction e (eq. 3.28)
# and the sin/cos of the duct axis's yaw-plane and pitch-plane angles beta_r, beta_e.
_PREP = """
t = CLIP01(thrust)
n = NREV * t
aT = KT1 * n * n
bT = KT2 * n
cr = cos(rudder); ce = cos(elevator); se = sin(elevator)
ex = cr * ce; ey = sin(rudder); ez = -cr * se
hr = sqrt(FMAXH(ex * ex + ey * ey))
sbr = ey / hr; cbr = ex / hr
# pitch-plane angle atan2(-ez, ex) = elevator (or elevator + pi if cos(rudder) < 0)
sg = SGN(cr); sbe = sg * se; cbe = sg * ce
"""

# Force rows: hull terms (constant, expression) — dropped where the constant is 0 — then the
# Coriolis, duct and thrust terms. SQ(u) and vav mean u|u|, v|v| ...
_FORCES = (
    ("Fx", (("WMB", "st"), ("XUU", "SQ(u)")), "Xd + T * ex - (q * P2 - r * P1)"),
    ("Fy", (("BMW", "ctsf"), ("YVV", "vav"), ("YRR", "rar"), ("YUV", "uv")),
     "Yd + Ty - (r * P0 - p * P2)"),
    ("Fz", (("BMW", "ctcf"), ("ZWW", "waw"), ("ZQQ", "qaq"), ("ZUW", "uw")),
     "Zd + Tz - (p * P1 - q * P0)"),
    ("Fk", (("HK1", "ctcf"), ("HK2", "ctsf"), ("KPP", "SQ(p)"), ("KUP", "up")),
     "r * H1 - q * H2 + w * Q1 - v * Q2"),
    ("Fm", (("HM1", "ctcf"), ("HM2", "st"), ("MWW", "waw"), ("MQQ", "qaq"), ("MUW", "uw")),
     "p * H2 - r * H0 + u * Q2 - w * Q0 - XR * Zd - XP * Tz"),
    ("Fn", (("HN1", "ctsf"), ("HN2", "st"), ("NVV", "vav"), ("NRR", "rar"), ("NUV", "uv")),
     "XR * Yd + XP * Ty - (p * H1 - q * H0 + u * Q1 - v * Q0)"),
)
_SQUARES = (("vav", "v"), ("waw", "w"), ("rar", "r"), ("qaq", "q"))
_STATE = ("x", "y", "z", "phi", "th", "psi", "u", "v", "w", "p", "q", "r")
_INPUTS = ("aT", "bT", "ex", "ey", "ez", "sbr", "cbr", "sbe", "cbe")
_DERIVS = ("dx", "dy", "dz", "dphi", "dth", "dpsi", "du", "dv", "dw", "dp", "dq", "dr")
_GUARDS = {
    # floats: inline conditionals (no calls); arrays: numpy functions.
    "float": {"GUARD(ct)": "(ct if ct > CMIN else (ct if ct < -CMIN else "
                           "(-CMIN if ct < 0.0 else CMIN)))",
              "CLIP01(thrust)": "(0.0 if thrust < 0.0 else (1.0 if thrust > 1.0 else thrust))",
              "FMAX(U2)": "(U2 if U2 > EPS else EPS)",
              "FMAXH(ex * ex + ey * ey)": "(ex * ex + ey * ey if ex * ex + ey * ey > EPS else EPS)",
              "SGN(cr)": "(1.0 if cr >= 0.0 else -1.0)",
              "FMAX(sqrt(U2))": "(sqrt(U2) if U2 > EPS else EPS)"},
    "array": {"GUARD(ct)": "guard(ct, CMIN)", "FMAX(U2)": "fmax(U2, EPS)",
              "CLIP01(thrust)": "clip(thrust, 0.0, 1.0)",
              "FMAXH(ex * ex + ey * ey)": "fmax(ex * ex + ey * ey, EPS)",
              "SGN(cr)": "where(cr >= 0.0, 1.0, -1.0)",
              "FMAX(sqrt(U2))": "fmax(sqrt(U2), EPS)"},
}


def added_mass_matrix(vehicle) -> np.ndarray:
    """M_A (6, 6) from the published added masses; requires Y_ṙ = N_v̇ and Z_q̇ = M_ẇ."""
    c = vehicle.coefficients
    if abs(c.Yrdot - c.Nvdot) > 1e-9 or abs(c.Zqdot - c.Mwdot) > 1e-9:
        raise ValueError(f"{vehicle.path}: added-mass matrix must be symmetric: need "
                         f"Yrdot = Nvdot ({c.Yrdot}, {c.Nvdot}) and Zqdot = Mwdot "
                         f"({c.Zqdot}, {c.Mwdot})")
    ma = np.zeros((6, 6))
    ma[np.diag_indices(6)] = [-c.Xudot, -c.Yvdot, -c.Zwdot, -c.Kpdot, -c.Mqdot, -c.Nrdot]
    ma[1, 5] = ma[5, 1] = -c.Yrdot
    ma[2, 4] = ma[4, 2] = -c.Zqdot
    return ma


def mass_matrix(vehicle) -> np.ndarray:
    """M = M_RB + M_A (6, 6), symmetric; M_RB = [[m I, −m S(r_g)], [m S(r_g), I_o]]."""
    mp = vehicle.mass
    m = mp.m
    rg = (mp.x_cm, mp.y_cm, mp.z_cm)
    skew = np.array([[0.0, -rg[2], rg[1]], [rg[2], 0.0, -rg[0]], [-rg[1], rg[0], 0.0]])
    mrb = np.zeros((6, 6))
    mrb[:3, :3] = m * np.eye(3)
    mrb[:3, 3:] = -m * skew
    mrb[3:, :3] = m * skew
    mrb[3:, 3:] = np.diag([mp.Ixx, mp.Iyy, mp.Izz])
    return mrb + added_mass_matrix(vehicle)


def _lin(out: list[str], mat: np.ndarray, names: list[str]) -> str:
    """Source lines ``out_i = a_ij * names_j + ...`` skipping exact zeros."""
    lines = []
    for i, o in enumerate(out):
        terms = [f"{float(mat[i, j])!r} * {n}" for j, n in enumerate(names) if mat[i, j] != 0.0]
        lines.append(f"{o} = " + (" + ".join(terms) if terms else "0.0"))
    return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class Model:
    """A vehicle prepared for integration (build with :func:`build_model`).

    Attributes
    ----------
    vehicle : Vehicle
    M, Minv : ndarray, shape (6, 6)
        Mass matrix (rigid body + added mass) and its inverse, computed once.
    rhs_float, rhs_array : callable
        ``rhs(state_sequence, prepared_inputs) -> tuple of 12``; floats or (N,) arrays.
    prepare_float, prepare_array : callable
        ``prepare(thrust, rudder, elevator) -> prepared_inputs`` (see :func:`prepare_inputs`).
    body_float, prep_float : str
        Source of the float right-hand side's body and input terms (used by
        :mod:`vehicle.model.integrate`).
    consts : dict
        The model constants substituted into the source (for inspection).
    """

    vehicle: Any
    M: np.ndarray
    Minv: np.ndarray
    rhs_float: Any
    rhs_array: Any
    prepare_float: Any
    prepare_array: Any
    body_float: str
    prep_float: str
    consts: dict


def _constants(vehicle) -> dict[str, float]:
    mp, hs, c, d = vehicle.mass, vehicle.hydrostatics, vehicle.coefficients, vehicle.duct
    W, B = vehicle.weight, vehicle.buoyancy
    prop, rho = vehicle.propeller, vehicle.water.rho
    half = 0.5 * rho * d.area_eff
    return {
        "CMIN": vehicle.model.cos_theta_min, "EPS": _EPS,
        "WMB": W - B, "BMW": B - W,
        "HK1": -W * mp.y_cm + B * hs.y_cv, "HK2": W * mp.z_cm - B * hs.z_cv,
        "HM1": W * mp.x_cm - B * hs.x_cv, "HM2": W * mp.z_cm - B * hs.z_cv,
        "HN1": -W * mp.x_cm + B * hs.x_cv, "HN2": -W * mp.y_cm + B * hs.y_cv,
        "XUU": c.Xuu, "YVV": c.Yvv, "YRR": c.Yrr, "YUV": c.Yuv, "ZWW": c.Zww, "ZQQ": c.Zqq,
        "ZUW": c.Zuw, "KPP": c.Kpp, "KUP": c.Kup, "MWW": c.Mww, "MQQ": c.Mqq, "MUW": c.Muw,
        "NVV": c.Nvv, "NRR": c.Nrr, "NUV": c.Nuv,
        "XR": d.x, "XP": vehicle.propeller.x, "KL": half * d.CL_alpha,
        "KD0": half * d.Cd0, "NKL": -half * d.CL_alpha, "NKD0": -half * d.Cd0,
        "KI": 1.0 / (math.pi * d.e * d.AR * half) if half > 0 else 0.0,
        "NREV": prop.n_max / 60.0, "KT1": rho * prop.D**4 * prop.p1,
        "KT2": rho * prop.D**3 * prop.p2 * (1.0 - prop.wake),
    }


def _substitute(src: str, consts: dict, kind: str) -> str:
    """Variant guards, SQ(a) = a|a|, constants as literals; comment lines dropped."""
    for key, text in _GUARDS[kind].items():
        src = src.replace(key, text)
    # SQ(a) is a|a|, ABS(a) is |a|: a conditional on floats (no call), abs() on arrays.
    square = r"(\1 * (\1 if \1 > 0.0 else -\1))" if kind == "float" else r"(\1 * abs(\1))"
    src = re.sub(r"SQ\((\w+)\)", square, src)
    absolute = r"(\1 if \1 > 0.0 else -\1)" if kind == "float" else r"abs(\1)"
    src = re.sub(r"ABS\((\w+)\)", absolute, src)
    for name in sorted(consts, key=len, reverse=True):
        src = re.sub(rf"\b{name}\b", f"({float(consts[name])!r})", src)
    return "\n".join(ln for ln in src.strip().splitlines() if not ln.lstrip().startswith("#"))


def _body_source(consts: dict, M: np.ndarray, Minv: np.ndarray, kind: str) -> str:
    """The right-hand side body for ``kind`` "float" or "array", constants as literals."""
    forces = [f"{n} = SQ({x})" for n, x in _SQUARES]
    for row, terms, rest in _FORCES:
        parts = [f"{c} * {e}" for c, e in terms if consts[c] != 0.0]
        forces.append(f"{row} = " + " + ".join(parts + [f"({rest})"]))
    nu = list(_STATE[6:])
    momentum = "\n".join([
        _lin(["P0", "P1", "P2", "H0", "H1", "H2"], M, nu),
        # Q = P − A v; v × (m v) = 0, so only the ω part of P matters: Q = M[:3, 3:] ω.
        _lin(["Q0", "Q1", "Q2"], M[:3, 3:], nu[3:]),
    ])
    accel = _lin(list(_DERIVS[6:]), Minv, ["Fx", "Fy", "Fz", "Fk", "Fm", "Fn"])
    src = _BODY.replace("FORCES", "\n".join(forces)).replace("MOMENTUM", momentum)
    return _substitute(src.replace("ACCEL", accel), consts, kind)


#: Names the compiled functions may use, per variant.
NAMESPACES = {
    "float": {"sin": math.sin, "cos": math.cos, "sqrt": math.sqrt, "range": range},
    "array": {"sin": np.sin, "cos": np.cos, "sqrt": np.sqrt, "fmax": np.maximum,
              "guard": guard_cos, "clip": np.clip, "where": np.where},
}


def compile_function(lines: list[str], kind: str, label: str, name: str):
    """Compile generated source ``lines`` defining ``name`` in the ``kind`` namespace."""
    glb = {"__builtins__": {"abs": abs}, **NAMESPACES[kind]}
    exec(compile("\n".join(lines), label, "exec"), glb)  # our template, our numbers
    return glb[name]


def _compile(body: str, prep: str, kind: str, label: str):
    rhs = ["def rhs(s, ip):", f"    {', '.join(_STATE)} = s", f"    {', '.join(_INPUTS)} = ip"]
    rhs += ["    " + ln for ln in body.splitlines()]
    rhs.append(f"    return ({', '.join(_DERIVS)})")
    pre = ["def prepare(thrust, rudder, elevator):"] + ["    " + ln for ln in prep.splitlines()]
    pre.append(f"    return ({', '.join(_INPUTS)})")
    return (compile_function(rhs, kind, label, "rhs"),
            compile_function(pre, kind, label + " inputs", "prepare"))


def build_model(vehicle) -> Model:
    """Precompute constants, M, M⁻¹ and compile the right-hand side for ``vehicle``."""
    M = mass_matrix(vehicle)
    Minv = np.linalg.inv(M)
    consts = _constants(vehicle)
    body_f = _body_source(consts, M, Minv, "float")
    body_a = _body_source(consts, M, Minv, "array")
    prep_f, prep_a = (_substitute(_PREP, consts, k) for k in ("float", "array"))
    rhs_f, pre_f = _compile(body_f, prep_f, "float", f"<rhs of {vehicle.name}>")
    rhs_a, pre_a = _compile(body_a, prep_a, "array", f"<batched rhs of {vehicle.name}>")
    return Model(vehicle, M, Minv, rhs_f, rhs_a, pre_f, pre_a, body_f, prep_f, consts)


def prepare_inputs(thrust, rudder, elevator, model: Model) -> tuple:
    """Per-step input terms (a_T, b_T, e_x, e_y, e_z, sinβr, cosβr, sinβe, cosβe).

    Thrust fraction (clipped to [0, 1]) and actual duct angles (rad); floats give floats,
    arrays (N,) give arrays. Constant over the stages of an RK4 step.
    """
    if np.ndim(thrust) == 0 and np.ndim(rudder) == 0 and np.ndim(elevator) == 0:
        return model.prepare_float(float(thrust), float(rudder), float(elevator))
    return model.prepare_array(np.asarray(thrust, dtype=float), np.asarray(rudder, dtype=float),
                               np.asarray(elevator, dtype=float))


def derivative(state, inputs, model: Model) -> np.ndarray:
    """Time derivative of the state.

    Parameters
    ----------
    state : array_like, shape (12,) or (N, 12)
        x, y, z (m), φ, θ, ψ (rad), u, v, w (m/s), p, q, r (rad/s).
    inputs : tuple (thrust, rudder, elevator)
        Thrust fraction in [0, 1]; actual duct angles δr, δe (rad). Scalars or (N,) arrays.
    model : Model

    Returns
    -------
    ndarray, same shape as ``state``
    """
    s = np.asarray(state, dtype=float)
    thrust, rudder, elevator = inputs
    if s.ndim == 1:
        ip = model.prepare_float(float(thrust), float(rudder), float(elevator))
        return np.array(model.rhs_float(s.tolist(), ip))
    n = s.shape[:1]
    ip = model.prepare_array(*(np.broadcast_to(np.asarray(a, dtype=float), n)
                               for a in (thrust, rudder, elevator)))
    return np.stack(np.broadcast_arrays(*model.rhs_array(s.T, ip)), axis=-1)


def kinetic_energy(state, model: Model) -> float:
    """½ νᵀ M ν (J) of a state (12,), rigid body plus added mass."""
    nu = np.asarray(state, dtype=float)[6:12]
    return 0.5 * float(nu @ model.M @ nu)
