"""Closed-loop analysis of the heading, pitch and depth loops (§8): poles, damping,
bandwidth and stability margins, from a linear set, the actuator fits and a gain set.

Heading ψ/δr (eq. 5.62) and pitch θ/δe (eq. 5.104) with the §7 actuator fits and
``deflection = −PID(desired − measured)``; pitch kept in PID form with Ki = 0; depth a PI around
the closed pitch loop with the pitch derivative on the error (``reference_path="error"``, the
structure that gives the thesis's A1 depth poles); bandwidth the −3 dB frequency of the closed
loop, margins the ones nearest instability. Why each choice, and how it reproduces §8:
docs/design.md ("The loop structure of the analysis"). ``auv design --tune`` scores
:func:`analyse_loops`'s :class:`LoopAnalysis` objects against design goals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from vehicle.linear.plane import pitch_state_space, yaw_state_space
from vehicle.linear.tf import TransferFunction, roots_as_pairs

REFERENCE_PATHS = ("error", "measurement", "integral")
#: Frequency grid for crossings and bandwidth, rad/s.
_W = np.logspace(-6, 4, 6001)


# ---------------------------------------------------------------------------- building blocks
def actuator_tf(channel) -> TransferFunction:
    """Tailcone channel of §7: ``1/(a s² + b s + 1)`` times a 2nd-order all-pass delay fit.

    Parameters
    ----------
    channel : ChannelTF-like
        ``lag_den`` = (a, b, 1) (s², s, 1), ``delay`` T (s), ``allpass_a1``, ``allpass_a2``:
        all-pass ``(1 − a1 T s + a2 (T s)²)/(1 + a1 T s + a2 (T s)²)``.

    Returns
    -------
    TransferFunction
        Unit DC gain, 4 poles, 2 right-half-plane zeros.
    """
    T = channel.delay
    a1, a2 = channel.allpass_a1, channel.allpass_a2
    num = [a2 * T * T, -a1 * T, 1.0]
    den = np.polymul(channel.lag_den, [a2 * T * T, a1 * T, 1.0])
    return TransferFunction.make(num, den)


def pid_tf(gains, reference_path: str = "error") -> TransferFunction:
    """Controller ``(Kd s² + Kp s + Ki)/s`` (always with the 1/s; see module docstring).

    ``reference_path`` selects the numerator seen by the *reference*: ``"error"`` the whole
    PID, ``"measurement"`` ``Kp s + Ki`` (derivative on the measured rate), ``"integral"`` ``Ki``.
    The feedback path (and so the closed-loop poles) is the whole PID in every case.
    """
    if reference_path == "error":
        num = [gains.kd, gains.kp, gains.ki]
    elif reference_path == "measurement":
        num = [0.0, gains.kp, gains.ki]
    elif reference_path == "integral":
        num = [0.0, 0.0, gains.ki]
    else:
        raise ValueError(f"reference_path {reference_path!r}: expected one of "
                         f"{', '.join(REFERENCE_PATHS)}")
    return TransferFunction(num=np.asarray(num, dtype=float), den=np.array([1.0, 0.0]))


@dataclass(frozen=True)
class Loop:
    """A unity-feedback loop: ``1 + L = 0``; reference-to-output ``T = R/(1 + L)``.

    Attributes
    ----------
    name : str
    open_loop : TransferFunction
        Loop transfer function L(s) (positive at low frequency for a stable design).
    reference : TransferFunction
        ``R(s)``: the reference-to-output path before closing the loop (equal to L when the
        whole controller acts on the error).
    """

    name: str
    open_loop: TransferFunction
    reference: TransferFunction

    def characteristic(self) -> np.ndarray:
        """Closed-loop characteristic polynomial (descending powers)."""
        return self.open_loop.characteristic()

    def closed_loop(self) -> TransferFunction:
        """``T = R / (1 + L)`` on the common denominator (no cancellation)."""
        L, R = self.open_loop, self.reference
        # R and L share the same denominator by construction.
        if R.den.size != L.den.size or not np.allclose(R.den, L.den):
            raise ValueError("reference path must share the loop's denominator")
        return TransferFunction.make(R.num, self.characteristic())


def _plant(tf: TransferFunction, act: TransferFunction) -> TransferFunction:
    return act * tf


def heading_loop(lin, mass, gains, rudder, reference_path: str = "error") -> Loop:
    """Heading loop ``L = −C G_r ψ/δr`` (gains: heading ``PIDGains``; rudder: ``ChannelTF``)."""
    gp = _plant(yaw_state_space(lin, mass).tf(), actuator_tf(rudder))
    return Loop("heading", -(pid_tf(gains) * gp), -(pid_tf(gains, reference_path) * gp))


def pitch_loop(lin, mass, gains, elevator, reference_path: str = "error") -> Loop:
    """Pitch loop ``L = −C G_e θ/δe`` (C in PID form even with Ki = 0)."""
    gp = _plant(pitch_state_space(lin, mass).tf(), actuator_tf(elevator))
    return Loop("pitch", -(pid_tf(gains) * gp), -(pid_tf(gains, reference_path) * gp))


def depth_loop(lin, mass, pitch_gains, depth_gains, elevator,
               reference_path: str = "error") -> Loop:
    """Depth loop ``L = C_d T_θ U/s`` around the closed pitch loop ``T_θ`` (θ_d → θ).

    ``reference_path`` applies to both the pitch and the depth controller.
    """
    inner = pitch_loop(lin, mass, pitch_gains, elevator, reference_path).closed_loop()
    kin = TransferFunction.make([lin.U], [1.0, 0.0])
    plant = inner * kin
    return Loop("depth", pid_tf(depth_gains) * plant,
                pid_tf(depth_gains, reference_path) * plant)


# ---------------------------------------------------------------------------- analysis
@dataclass(frozen=True)
class LoopAnalysis:
    """Figures of one closed loop.

    Attributes
    ----------
    loop : Loop
    poles : numpy.ndarray, complex
        Closed-loop poles, sorted by real part.
    dominant : complex or None
        Slowest oscillatory pair (upper member; largest real part among complex poles).
    damping, natural_frequency : float or None
        ζ and ω_n (rad/s) of ``dominant``.
    slowest_pole : float
        Smallest ``|p|`` among non-zero closed-loop poles, rad/s.
    bandwidth : float or None
        −3 dB frequency of the reference-to-output loop relative to its DC gain, rad/s.
    gain_margin : float or None
        Ratio (not dB); None when the phase never crosses −180°.
    phase_crossover : float or None
        rad/s.
    phase_margin : float or None
        Degrees; None when |L| never crosses 1.
    gain_crossover : float or None
        rad/s.
    """

    loop: Loop
    poles: np.ndarray
    dominant: complex | None
    damping: float | None
    natural_frequency: float | None
    slowest_pole: float
    bandwidth: float | None
    gain_margin: float | None
    phase_crossover: float | None
    phase_margin: float | None
    gain_crossover: float | None

    @property
    def gain_margin_db(self) -> float | None:
        """Gain margin in dB."""
        return None if self.gain_margin is None else float(20.0 * np.log10(self.gain_margin))

    @property
    def stable(self) -> bool:
        """All closed-loop poles in the closed left half plane (poles at 0 allowed)."""
        return bool(np.all(self.poles.real <= 1e-9))

    def as_dict(self) -> dict:
        """JSON-ready figures (roots as ``[re, im]``)."""
        return {
            "poles": roots_as_pairs(self.poles),
            "dominant": None if self.dominant is None else roots_as_pairs([self.dominant])[0],
            "damping": self.damping,
            "natural_frequency": self.natural_frequency,
            "slowest_pole": self.slowest_pole,
            "bandwidth": self.bandwidth,
            "gain_margin": self.gain_margin,
            "gain_margin_db": self.gain_margin_db,
            "phase_crossover": self.phase_crossover,
            "phase_margin": self.phase_margin,
            "gain_crossover": self.gain_crossover,
            "stable": self.stable,
        }


def closed_loop_poles(loop: Loop) -> np.ndarray:
    """Roots of ``1 + L(s) = 0``, sorted by real part."""
    return TransferFunction.make([1.0], loop.characteristic()).poles()


def dominant_pair(poles: np.ndarray, tol: float = 1e-9) -> complex | None:
    """The slowest oscillatory pole (largest real part with Im > 0), or None."""
    osc = [p for p in poles if p.imag > tol * max(1.0, abs(p))]
    if not osc:
        return None
    return complex(max(osc, key=lambda p: (p.real, -p.imag)))


def bandwidth(T: TransferFunction, drop_db: float = 3.0) -> float | None:
    """First ω (rad/s) where ``|T(jω)|`` is ``drop_db`` below ``|T(0)|``; None if never.

    ``T(0)`` is the DC limit (common roots at the origin cancel in the limit). 3 dB means
    ``10^(−3/20) = 70.79 %`` of the DC gain, as MATLAB's ``bandwidth`` (not exactly 1/√2).
    """
    dc = abs(T.dc_gain())
    if not np.isfinite(dc) or dc == 0.0:
        return None
    level = dc * 10.0 ** (-drop_db / 20.0)
    mag = np.abs(T.freqresp(_W))
    below = np.nonzero(mag < level)[0]
    if below.size == 0:
        return None
    i = int(below[0])
    if i == 0:
        return float(_W[0])
    f = lambda w: abs(T.freqresp(w)) - level  # noqa: E731
    return float(brentq(f, _W[i - 1], _W[i], xtol=1e-14, rtol=1e-12))


def _refine(f, w: np.ndarray, idx: np.ndarray) -> list[float]:
    out = []
    for i in idx:
        a, b = w[i], w[i + 1]
        if f(a) == 0.0:
            out.append(float(a))
        else:
            out.append(float(brentq(f, a, b, xtol=1e-14, rtol=1e-12)))
    return out


def margins(L: TransferFunction) -> tuple[float | None, float | None, float | None,
                                          float | None]:
    """Gain margin (ratio), its phase crossover (rad/s), phase margin (deg), gain crossover.

    Crossings are searched on a log grid 1e-6 … 1e4 rad/s and refined by root finding.
    Phase crossovers are the zeros of Im L(jω) with Re L(jω) < 0.
    """
    if not np.any(L.num):
        return None, None, None, None
    Lw = L.freqresp(_W)
    im = Lw.imag
    s = np.nonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0)[0]
    pcs = [w for w in _refine(lambda w: L.freqresp(w).imag, _W, s) if L.freqresp(w).real < 0]
    gm = wpc = None
    if pcs:
        gms = [(-1.0 / L.freqresp(w).real, w) for w in pcs]
        gm, wpc = min(gms, key=lambda t: abs(np.log(t[0])))
    lm = np.log(np.abs(Lw))
    s = np.nonzero(np.sign(lm[:-1]) * np.sign(lm[1:]) < 0)[0]
    gcs = _refine(lambda w: np.log(abs(L.freqresp(w))), _W, s)
    pm = wgc = None
    if gcs:
        pms = [(float(np.degrees(np.angle(-L.freqresp(w)))), w) for w in gcs]
        # 180° + ∠L wrapped to (−180°, 180°] is the angle of −L.
        pm, wgc = min(pms, key=lambda t: abs(t[0]))
    return (None if gm is None else float(gm), None if wpc is None else float(wpc),
            None if pm is None else float(pm), None if wgc is None else float(wgc))


def analyse_loop(loop: Loop) -> LoopAnalysis:
    """All figures of :class:`LoopAnalysis` for one loop."""
    poles = closed_loop_poles(loop)
    dom = dominant_pair(poles)
    zeta = wn = None
    if dom is not None:
        wn = float(abs(dom))
        zeta = float(-dom.real / wn)
    nz = np.abs(poles[np.abs(poles) > 1e-12])
    slow = float(nz.min()) if nz.size else 0.0
    gm, wpc, pm, wgc = margins(loop.open_loop)
    return LoopAnalysis(loop, poles, dom, zeta, wn, slow, bandwidth(loop.closed_loop()),
                        gm, wpc, pm, wgc)


def analyse_loops(lin, mass, gains, actuator, reference_path: str = "error"
                  ) -> dict[str, LoopAnalysis]:
    """Heading, pitch and depth analysis for one linear set and one gain set.

    Parameters
    ----------
    lin : LinearSet-like
    mass : LinearMass-like
    gains : GainSet-like
        ``.heading``, ``.pitch``, ``.depth`` PID gains.
    actuator : ActuatorParams-like
        ``.rudder`` and ``.elevator`` channels.
    reference_path : str
        See :func:`pid_tf`; ``"error"`` is the thesis's method.

    Returns
    -------
    dict
        ``{"heading": LoopAnalysis, "pitch": ..., "depth": ...}``.
    """
    loops = (
        heading_loop(lin, mass, gains.heading, actuator.rudder, reference_path),
        pitch_loop(lin, mass, gains.pitch, actuator.elevator, reference_path),
        depth_loop(lin, mass, gains.pitch, gains.depth, actuator.elevator, reference_path),
    )
    return {lp.name: analyse_loop(lp) for lp in loops}


def root_locus(L: TransferFunction, k: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop roots of ``1 + k L = 0`` for loop-gain factors ``k`` (k = 1: chosen gains).

    Returns
    -------
    k : numpy.ndarray, shape (n,)
    roots : numpy.ndarray, complex, shape (n, order)
    """
    if k is None:
        k = np.logspace(-3, 2, 600)
    k = np.asarray(k, dtype=float)
    n = L.den.size - 1
    out = np.empty((k.size, n), dtype=complex)
    for i, kk in enumerate(k):
        r = np.roots(np.polyadd(L.den, kk * L.num))
        out[i, : r.size] = r
        out[i, r.size :] = np.nan
    return k, out
