"""Linear plane models of the Caribou (§5, eq. 5.62 and 5.104): state space and transfer functions.

``M ẋ + K x = b δ`` in the yaw plane, states ``[v, r, ψ]`` (m/s, rad/s, rad), input rudder
``δr`` (rad), and the pitch plane, states ``[w, q, θ]``, input elevator ``δe``; the matrices are
written once, in :func:`yaw_matrices` (eq. 5.62) and :func:`pitch_matrices` (eq. 5.104). These
rows are the linearised rigid-body equations about straight and level flight at speed U in the
body frame of :mod:`vehicle` (x forward, y port, z up; θ positive nose down) and reproduce the
published model-A transfer functions of §6.3.

Depth plane: the pitch states plus depth ``d = -z`` (m, positive down) with ``ḋ ≈ U θ``
(§5.8 keeps only this term; the published −z/δe numerator is exactly U times that of θ/δe).
``heave=True`` adds the ``-w`` term of ``ḋ = U sinθ - w cosθ``.

Parameter objects are duck-typed: a linear set needs ``.U``, ``.yaw`` (``Yv, Nv, Yr, Nr, Ydr,
Ndr, Yvdot, Izz, Nrdot``) and ``.pitch`` (``Zw, Mw, Zq, Mq, Zde, Mde, Zwdot, zcm, Iyy, Mqdot``);
the mass object needs ``m, xcm, Yrdot, Nvdot, Zqdot, Mwdot, g`` (see :mod:`vehicle.model.params`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vehicle.linear.tf import TransferFunction

PLANES = ("yaw", "pitch", "depth")


@dataclass(frozen=True)
class StateSpace:
    """SISO state space ``ẋ = A x + B u``, ``y = C x``.

    Attributes
    ----------
    A : numpy.ndarray, shape (n, n)
    B : numpy.ndarray, shape (n,)
    C : numpy.ndarray, shape (n,)
    states : tuple of str
        State names, e.g. ``("v", "r", "psi")``.
    input : str
        Input name (``"delta_r"`` or ``"delta_e"``), radians.
    output : str
        Output name (``"psi"``, ``"theta"`` in rad, ``"depth"`` in m).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    states: tuple[str, ...]
    input: str
    output: str

    def tf(self) -> TransferFunction:
        """Transfer function from the input to the output."""
        return TransferFunction.from_state_space(self.A, self.B, self.C)



# ---------------------------------------------------------------------------- matrices
def yaw_matrices(yaw, U: float, mass) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass matrix M, linear matrix K and input vector b of eq. 5.62.

    Parameters
    ----------
    yaw : YawParams-like
        ``Yv`` (kg/s), ``Nv`` (kg m/s), ``Yr`` (kg m/s), ``Nr`` (kg m²/s), ``Ydr`` (N/rad),
        ``Ndr`` (N m/rad), ``Yvdot`` (kg), ``Izz`` (kg m²), ``Nrdot`` (kg m²).
    U : float
        Forward speed, m/s.
    mass : LinearMass-like
        ``m`` (kg), ``xcm`` (m), ``Yrdot`` (kg m), ``Nvdot`` (kg m).

    Returns
    -------
    M, K : numpy.ndarray, shape (3, 3)
    b : numpy.ndarray, shape (3,)
    """
    m, xg = mass.m, mass.xcm
    M = np.array(
        [
            [m - yaw.Yvdot, m * xg - mass.Yrdot, 0.0],
            [m * xg - mass.Nvdot, yaw.Izz - yaw.Nrdot, 0.0],
            [0.0, 0.0, 1.0],
        ]
    )
    K = np.array(
        [
            [-yaw.Yv, m * U - yaw.Yr, 0.0],
            [-yaw.Nv, m * xg * U - yaw.Nr, 0.0],
            [0.0, -1.0, 0.0],
        ]
    )
    b = np.array([yaw.Ydr, yaw.Ndr, 0.0])
    return M, K, b


def pitch_matrices(pitch, U: float, mass) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass matrix M, linear matrix K and input vector b of eq. 5.104.

    Parameters
    ----------
    pitch : PitchParams-like
        ``Zw`` (kg/s), ``Mw`` (kg m/s), ``Zq`` (kg m/s), ``Mq`` (kg m²/s), ``Zde`` (N/rad),
        ``Mde`` (N m/rad), ``Zwdot`` (kg), ``zcm`` (m, negative = CM below the CB),
        ``Iyy`` (kg m²), ``Mqdot`` (kg m²).
    U : float
        Forward speed, m/s.
    mass : LinearMass-like
        ``m`` (kg), ``xcm`` (m), ``Zqdot`` (kg m), ``Mwdot`` (kg m), ``g`` (m/s²).

    Returns
    -------
    M, K : numpy.ndarray, shape (3, 3)
    b : numpy.ndarray, shape (3,)
    """
    m, xg = mass.m, mass.xcm
    W = m * mass.g
    M = np.array(
        [
            [m - pitch.Zwdot, -(m * xg + mass.Zqdot), 0.0],
            [-(m * xg + mass.Mwdot), pitch.Iyy - pitch.Mqdot, 0.0],
            [0.0, 0.0, 1.0],
        ]
    )
    K = np.array(
        [
            [-pitch.Zw, -(m * U + pitch.Zq), 0.0],
            [-pitch.Mw, m * xg * U - pitch.Mq, -W * pitch.zcm],
            [0.0, -1.0, 0.0],
        ]
    )
    b = np.array([pitch.Zde, pitch.Mde, 0.0])
    return M, K, b


def _explicit(M, K, b):
    return -np.linalg.solve(M, K), np.linalg.solve(M, b)


def yaw_state_space(lin, mass) -> StateSpace:
    """Yaw plane ``[v, r, ψ]`` from δr (rad), output ψ (rad)."""
    A, B = _explicit(*yaw_matrices(lin.yaw, lin.U, mass))
    return StateSpace(A, B, np.array([0.0, 0.0, 1.0]), ("v", "r", "psi"), "delta_r", "psi")


def pitch_state_space(lin, mass) -> StateSpace:
    """Pitch plane ``[w, q, θ]`` from δe (rad), output θ (rad, positive nose down)."""
    A, B = _explicit(*pitch_matrices(lin.pitch, lin.U, mass))
    return StateSpace(A, B, np.array([0.0, 0.0, 1.0]), ("w", "q", "theta"), "delta_e", "theta")


def depth_state_space(lin, mass, heave: bool = False) -> StateSpace:
    """Pitch plane plus depth ``d = -z`` (m): states ``[w, q, θ, d]``, output d.

    Parameters
    ----------
    lin : LinearSet-like
    mass : LinearMass-like
    heave : bool
        If true, ``ḋ = U θ - w``; otherwise (thesis, §5.8) ``ḋ = U θ``.
    """
    p = pitch_state_space(lin, mass)
    A = np.zeros((4, 4))
    A[:3, :3] = p.A
    A[3, 2] = lin.U
    if heave:
        A[3, 0] = -1.0
    B = np.r_[p.B, 0.0]
    C = np.array([0.0, 0.0, 0.0, 1.0])
    return StateSpace(A, B, C, ("w", "q", "theta", "depth"), "delta_e", "depth")


def plane_state_space(lin, mass, plane: str, heave: bool = False) -> StateSpace:
    """State space of ``plane`` in :data:`PLANES` (``heave`` only for depth)."""
    if plane == "yaw":
        return yaw_state_space(lin, mass)
    if plane == "pitch":
        return pitch_state_space(lin, mass)
    if plane == "depth":
        return depth_state_space(lin, mass, heave=heave)
    raise ValueError(f"unknown plane {plane!r}; expected one of {', '.join(PLANES)}")


def plane_tf(lin, mass, plane: str, heave: bool = False) -> TransferFunction:
    """ψ/δr (rad/rad), θ/δe (rad/rad) or depth/δe (m/rad) of a linear set."""
    return plane_state_space(lin, mass, plane, heave=heave).tf()


# ---------------------------------------------------------------------------- closed forms
def stability_factor(yaw, U: float, mass) -> float:
    """Yaw stability factor ``C = Y_v (N_r - m x_CM U) + N_v (m U - Y_r)`` (§9.4).

    ``C > 0`` means the sway–yaw subsystem is open-loop stable (straight-line stable). Units
    kg² m²/s². ``C`` equals the determinant of the ``[v, r]`` block of K in eq. 5.62.
    """
    m = mass.m
    return yaw.Yv * (yaw.Nr - m * mass.xcm * U) + yaw.Nv * (m * U - yaw.Yr)


def steady_turn_rate(yaw, U: float, mass) -> float:
    """Steady turn rate per rudder ``r/δr`` (rad/s per rad) from the closed form.

    ``r/δr = (-Y_v N_δr + N_v Y_δr) / C`` with C the :func:`stability_factor`. Caribou.md §6
    prints the denominator as ``Y_v (m x_CM U - N_r) + (m U - Y_r) N_v``; that has the wrong
    sign on the first term (for model A it gives +0.68 instead of −1.51 rad/s per rad, while the
    state space and the §6.3 transfer function give −0.4325/0.2891 = −1.50). Solving the
    ``[v, r]`` rows of eq. 5.62 at ``v̇ = ṙ = 0`` by Cramer's rule gives the form used here.
    """
    return (-yaw.Yv * yaw.Ndr + yaw.Nv * yaw.Ydr) / stability_factor(yaw, U, mass)


def steady_pitch(pitch, mass) -> float:
    """Steady pitch per elevator ``θ/δe = (-Z_w M_δe + M_w Z_δe) / (Z_w W z_CM)`` (rad/rad).

    Holds with q = 0 and ẇ = q̇ = 0 in eq. 5.104 (independent of U).
    """
    W = mass.m * mass.g
    return (-pitch.Zw * pitch.Mde + pitch.Mw * pitch.Zde) / (pitch.Zw * W * pitch.zcm)


def steady_depth_rate(lin, mass, heave: bool = False) -> float:
    """Steady depth rate per elevator ``ḋ/δe`` (m/s per rad): ``U θ/δe`` (minus ``w/δe``).

    With ``heave`` the steady heave ``w/δe = -Z_δe/Z_w`` is subtracted as in ``ḋ = Uθ - w``.
    """
    p = lin.pitch
    rate = lin.U * steady_pitch(p, mass)
    if heave:
        rate -= -p.Zde / p.Zw
    return rate


@dataclass(frozen=True)
class PlaneSummary:
    """What ``auv model tf`` reports for one plane.

    Attributes
    ----------
    plane : str
    tf : TransferFunction
        From the deflection (rad) to ψ (rad), θ (rad) or depth (m).
    steady_state : float
        Yaw: r/δr (rad/s per rad); pitch: θ/δe (rad/rad); depth: ḋ/δe (m/s per rad).
    steady_state_name : str
    steady_state_units : str
    stability_factor : float or None
        Yaw only (kg² m²/s²).
    """

    plane: str
    tf: TransferFunction
    steady_state: float
    steady_state_name: str
    steady_state_units: str
    stability_factor: float | None


def plane_summary(lin, mass, plane: str, heave: bool = False) -> PlaneSummary:
    """Transfer function, poles, zeros and steady-state gain of one plane."""
    tf = plane_tf(lin, mass, plane, heave=heave)
    if plane == "yaw":
        return PlaneSummary(
            plane,
            tf,
            steady_turn_rate(lin.yaw, lin.U, mass),
            "r/delta_r",
            "rad/s per rad",
            stability_factor(lin.yaw, lin.U, mass),
        )
    if plane == "pitch":
        return PlaneSummary(plane, tf, steady_pitch(lin.pitch, mass), "theta/delta_e",
                            "rad/rad", None)
    return PlaneSummary(plane, tf, steady_depth_rate(lin, mass, heave=heave),
                        "depth_rate/delta_e", "m/s per rad", None)
