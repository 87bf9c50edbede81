"""Control laws of the Caribou autopilot (§8, T8.1, T10.1) as small stateful classes.

Frames and signs (caribou.md §1): every input is in the *model* frame of :mod:`vehicle`, SI units
and radians: yaw ψ positive to port (ψ = −compass heading), yaw rate r positive to port, pitch θ
positive nose down (θ = −MOOS pitch), pitch rate q = θ̇, depth d = −z positive down (m). The
apps convert the MOOS bus values once (``vehicle.model.frames``) before calling these laws.

- :class:`HeadingPID`: error ``e = wrap(ψ_d − ψ)``, ``ė = ψ̇_d − r`` (derivative on the measured
  yaw rate, no derivative kick on a heading step), rudder ``δr = −(Kp e + Kd ė + I)`` clamped to
  ±15°. The minus sign: N_δr < 0, so positive rudder turns the nose to starboard (ψ decreases);
  ψ/δr has negative gain and the field controllers command ``deflection = −PID(desired −
  measured)``.
- :class:`PitchPD`: ``e = θ_d − θ``, ``ė = θ̇_d − q``, elevator ``δe = −(Kp e + Kd ė)`` clamped to
  ±15° (M_δe < 0: positive elevator pitches the nose up).
- :class:`DepthPI`: ``e = d_d − d``, desired pitch ``θ_d = Kp e + Kd ė + I`` clamped to ±max pitch
  (positive θ is nose down and makes the vehicle dive). The thesis gains have Kd = 0.

Integral term ("Ki limit bounds the integral term", §8). The limit bounds the accumulated
*term* ``I = ∫ Ki e dt`` in output units (rad of deflection, rad of pitch), not ``∫ e dt``:

- The numbers: heading A1 has Ki = 0.001 /s and Ki limit = 0.01 rad. If the limit clamped
  ``∫e dt`` to 0.01 rad·s the integral could add at most 1e-5 rad (0.0006°) of rudder — no
  effect at all; clamped as a term it allows 0.57°. Controller B (Ki = 0.01, limit 0.1 rad =
  5.7°) was redesigned after the field days revealed the −6° rudder zero offset (§9.2): a
  bound on the term of 5.7° is just what is needed to trim most of it out. Depth A1/B: limits
  0.004 and 0.05 rad (0.23°, 2.9° of pitch) are likewise plausible only as term bounds.
- The MOOS ScalarPID of the field autopilot accumulates ``Ki·e·dt`` and clamps that sum to
  the integral limit (and zeroes it when Ki ≤ 0); this module does the same.

Desired-pitch rate (apps/pitch): the rate of θ_d is a finite difference of successive depth-app
outputs (every depth tick, 0.2 s); ~1 cm of depth noise becomes ~1° of elevator jitter through
it. :func:`lowpass_step` is the optional first-order low-pass on that rate (time constant
``desired_rate_tau_s`` of the pitch app; 0 = none, the thesis's structure).

Stale-input handling (pMarinePID-like) belongs to the apps; each class offers :meth:`reset`.
"""

from __future__ import annotations

import math

from vehicle.model.frames import wrap_pi

#: Rudder and elevator deflection limit (§4, §7): ±15°.
DEFLECTION_LIMIT = math.radians(15.0)
#: Default bound on the desired pitch of the depth loop. Not a thesis figure: the apps should
#: pass their configured value.
DEFAULT_MAX_PITCH = math.radians(20.0)


def clamp(x: float, lo: float, hi: float) -> float:
    """``x`` limited to ``[lo, hi]``; raises ``ValueError`` if ``lo > hi``. NaN stays NaN."""
    if lo > hi:
        raise ValueError(f"clamp: lower bound {lo} above upper bound {hi}")
    if x != x:  # NaN: let the caller see it rather than hide it at a bound
        return x
    return lo if x < lo else hi if x > hi else x


def clamp_symmetric(x: float, limit: float) -> float:
    """``x`` limited to ``[-|limit|, |limit|]``."""
    a = abs(limit)
    return clamp(x, -a, a)


def lowpass_step(y: float, x: float, dt: float, tau: float) -> float:
    """One step of a first-order low-pass ``τ ẏ = x − y`` with ``x`` held over ``dt``.

    Exact for a piecewise-constant input: ``y ← y + (1 − e^{−dt/τ}) (x − y)``.

    Parameters
    ----------
    y : float
        Previous output.
    x : float
        Input over the step (same units).
    dt : float
        Step, s; ``dt <= 0`` leaves ``y`` unchanged.
    tau : float
        Time constant, s; ``tau <= 0`` passes ``x`` through (no filter).

    Returns
    -------
    float
        The new output.
    """
    if tau <= 0.0:
        return x
    if dt <= 0.0:
        return y
    return y + (1.0 - math.exp(-dt / tau)) * (x - y)


def integrate_clamped(term: float, ki: float, error: float, dt: float, limit: float) -> float:
    """One step of the integral term ``I ← clamp(I + Ki e dt, ±limit)`` (MOOS ScalarPID rule).

    Parameters
    ----------
    term : float
        Current integral term, output units (rad).
    ki : float
        Integral gain (output units per error unit per second). ``ki <= 0`` resets the term.
    error : float
        Current error.
    dt : float
        Time step, s; ``dt <= 0`` leaves the term unchanged.
    limit : float
        Bound on ``|I|`` (output units).

    Returns
    -------
    float
        The new integral term.
    """
    if ki <= 0.0:
        return 0.0
    if dt > 0.0:
        term += ki * error * dt
    return clamp_symmetric(term, limit)


class HeadingPID:
    """Heading PID → rudder (rad). Holds only its integral term.

    Parameters
    ----------
    gains : PIDGains-like
        ``kp`` (rad/rad), ``kd`` (rad per rad/s), ``ki`` (rad per rad·s), ``ki_limit`` (rad).
    deflection_limit : float
        Rudder saturation, rad (±15° by default).
    """

    def __init__(self, gains, deflection_limit: float = DEFLECTION_LIMIT) -> None:
        self.gains = gains
        self.deflection_limit = deflection_limit
        self.integral = 0.0

    def reset(self) -> None:
        """Forget the integral term (after stale inputs or a mode change)."""
        self.integral = 0.0

    def update(self, psi_desired: float, psi: float, r: float, dt: float,
               psi_desired_rate: float = 0.0) -> float:
        """One control step.

        Parameters
        ----------
        psi_desired, psi : float
            Desired and measured yaw, rad (model frame, positive to port).
        r : float
            Measured yaw rate, rad/s.
        dt : float
            Time since the previous step, s (integral only).
        psi_desired_rate : float
            Rate of the desired yaw, rad/s (0 for a held heading).

        Returns
        -------
        float
            Rudder command δr, rad, within ±``deflection_limit``.
        """
        g = self.gains
        e = wrap_pi(psi_desired - psi)
        self.integral = integrate_clamped(self.integral, g.ki, e, dt, g.ki_limit)
        pid = g.kp * e + g.kd * (psi_desired_rate - r) + self.integral
        return clamp_symmetric(-pid, self.deflection_limit)


class PitchPD:
    """Pitch PD → elevator (rad). Stateless apart from its gains.

    Parameters
    ----------
    gains : PIDGains-like
        ``kp`` (rad/rad), ``kd`` (rad per rad/s); ``ki`` is ignored (the thesis pitch loop has
        no integral).
    deflection_limit : float
        Elevator saturation, rad.
    """

    def __init__(self, gains, deflection_limit: float = DEFLECTION_LIMIT) -> None:
        self.gains = gains
        self.deflection_limit = deflection_limit

    def reset(self) -> None:
        """Nothing to forget; present for a uniform interface."""

    def update(self, theta_desired: float, theta: float, q: float,
               theta_desired_rate: float = 0.0) -> float:
        """Elevator command δe (rad) for desired/measured pitch θ (rad) and pitch rate q (rad/s)."""
        g = self.gains
        e = wrap_pi(theta_desired - theta)
        pd = g.kp * e + g.kd * (theta_desired_rate - q)
        return clamp_symmetric(-pd, self.deflection_limit)


class DepthPI:
    """Depth PI → desired pitch (rad). Holds only its integral term.

    Parameters
    ----------
    gains : PIDGains-like
        ``kp`` (rad/m), ``kd`` (rad per m/s, 0 in the thesis), ``ki`` (rad per m·s),
        ``ki_limit`` (rad).
    max_pitch : float
        Bound on ``|θ_d|``, rad.
    """

    def __init__(self, gains, max_pitch: float = DEFAULT_MAX_PITCH) -> None:
        self.gains = gains
        self.max_pitch = max_pitch
        self.integral = 0.0

    def reset(self) -> None:
        """Forget the integral term."""
        self.integral = 0.0

    def update(self, depth_desired: float, depth: float, dt: float,
               depth_rate: float = 0.0) -> float:
        """Desired pitch θ_d (rad, positive nose down) for desired/measured depth (m, down).

        ``depth_rate`` (m/s) is used only when ``kd`` is non-zero (derivative on the measured
        depth rate).
        """
        g = self.gains
        e = depth_desired - depth
        self.integral = integrate_clamped(self.integral, g.ki, e, dt, g.ki_limit)
        out = g.kp * e - g.kd * depth_rate + self.integral
        return clamp_symmetric(out, self.max_pitch)


class SpeedPI:
    """Speed loop: thrust fraction from the desired and measured speed (not in the thesis).

    ``f = f_ff(U_d) + Kp e + I``, ``e = U_d − U``, clamped to [0, 1]; the feed-forward
    ``f_ff`` is the propeller model's steady thrust for ``U_d``
    (:func:`vehicle.model.propulsion.thrust_for_speed`, §4.5.2), so the PI only trims what the
    model misses (turns, pitch, a fouled propeller). The integral term is clamped to
    ±``ki_limit`` (MOOS ScalarPID rule, :func:`integrate_clamped`), and it stops growing while
    the output is saturated (no wind-up at full thrust or at 0).

    Parameters
    ----------
    gains : SpeedGains-like
        ``kp`` (fraction per m/s), ``ki`` (fraction per m), ``ki_limit`` (fraction).
    feed_forward : callable
        Desired speed (m/s) → thrust fraction.
    """

    def __init__(self, gains, feed_forward) -> None:
        self.gains = gains
        self.feed_forward = feed_forward
        self.integral = 0.0

    def reset(self) -> None:
        """Forget the integral term."""
        self.integral = 0.0

    def update(self, speed_desired: float, speed: float, dt: float) -> float:
        """Thrust fraction in [0, 1] for the desired and measured speed (m/s), ``dt`` in s."""
        g = self.gains
        e = speed_desired - speed
        base = self.feed_forward(speed_desired) + g.kp * e
        trial = integrate_clamped(self.integral, g.ki, e, dt, g.ki_limit)
        out = base + trial
        if 0.0 <= out <= 1.0 or abs(trial) < abs(self.integral):
            self.integral = trial
        if speed_desired <= 0.0:
            self.integral = 0.0
            return 0.0
        return clamp(base + self.integral, 0.0, 1.0)
