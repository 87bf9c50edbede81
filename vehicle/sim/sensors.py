"""Navigation sensing as the autopilot receives it: sampling, posting delay, differenced rates.

The simulator's published values (:meth:`vehicle.sim.plant._Plant.nav`) are the vehicle's state
with Gaussian noise, fresh every tick. The 2003 MOOS community of the field tests gave the
autopilot something else (§12, Chapter 7's opening):

* the yaw and pitch rates were *computed* from successive heading and pitch samples, not read
  from the rate sensors: ``rate_k = (angle_k − angle_{k−1}) / Δt`` (heading difference wrapped
  to ±180°). This lags by half a sample and carries the angle noise amplified by √2/Δt
  (0.1° of heading noise at 10 Hz is 1.4 °/s of rate noise);
* the attitude was sampled by the 10 Hz loops (``sample_hz``) and every NAV value reached the
  controllers ``delay_s`` late (the "significant delay times in posting data for other clients");
* the duct angle was not measured: ACTUAL_RUDDER and ACTUAL_ELEVATOR are not posted
  (``duct_angle: inferred``), so identification goes through the actuator model from the
  commands (:func:`vehicle.sysid.data.actuator_response`).

:class:`NavSensors` holds only its own state (the recent samples); :meth:`NavSensors.publish`
turns the simulator's values at time ``t`` into what is posted. ``vehicle.sensors`` (a
:class:`vehicle.model.params.Sensors`) sets it up; its default changes nothing.
"""

from __future__ import annotations

import math
from collections import deque

__all__ = ["NavSensors", "make_sensors", "MEASURED_DUCT"]

#: The duct-angle values a vehicle without a duct-angle measurement does not post.
MEASURED_DUCT = ("ACTUAL_RUDDER", "ACTUAL_ELEVATOR")
_EPS = 1e-9


def _wrap_deg(a: float) -> float:
    """Angle difference wrapped into [−180, 180) degrees."""
    return (a + 180.0) % 360.0 - 180.0


class NavSensors:
    """Samples, delays and differences the published navigation values.

    Parameters
    ----------
    params : vehicle.model.params.Sensors
        ``rates`` (measured | differenced), ``sample_hz`` (0 = every call), ``delay`` (s),
        ``duct_angle`` (measured | inferred).
    """

    def __init__(self, params) -> None:
        self.params = params
        self.period = 1.0 / params.sample_hz if params.sample_hz > 0.0 else 0.0
        self.delay = float(params.delay)
        self.differenced = params.rates == "differenced"
        self.drop = MEASURED_DUCT if params.duct_angle == "inferred" else ()
        self.reset()

    def reset(self) -> None:
        """Forget every sample (the next call starts afresh)."""
        self._queue: deque[tuple[float, dict]] = deque()  # (sample time s, posted values)
        self._next_t = -math.inf
        self._prev: tuple[float, float, float] | None = None  # (t, heading deg, pitch deg)

    def _sample(self, t: float, nav: dict) -> dict:
        out = dict(nav)
        if self.differenced:
            prev = self._prev
            if prev is None:  # no earlier sample: no rate yet
                out["NAV_YAW_RATE"] = out["NAV_PITCH_RATE"] = 0.0
            else:
                dt = t - prev[0]
                out["NAV_YAW_RATE"] = _wrap_deg(nav["NAV_HEADING"] - prev[1]) / dt
                out["NAV_PITCH_RATE"] = (nav["NAV_PITCH"] - prev[2]) / dt
            self._prev = (t, nav["NAV_HEADING"], nav["NAV_PITCH"])
        for k in self.drop:
            out.pop(k, None)
        return out

    def publish(self, t: float, nav: dict[str, float]) -> dict[str, float]:
        """What the autopilot receives at time ``t`` (s) from the simulator's values ``nav``.

        A new sample is taken when ``t`` reaches the next sample time (every call with
        ``sample_hz`` 0); the values posted are those of the newest sample at least ``delay``
        seconds old (the oldest one until there is such a sample).
        """
        q = self._queue
        if t >= self._next_t - _EPS:
            q.append((t, self._sample(t, nav)))
            self._next_t = t + self.period if self.period else t
        cutoff = t - self.delay + _EPS
        while len(q) > 1 and q[1][0] <= cutoff:
            q.popleft()
        return dict(q[0][1])


def make_sensors(params) -> NavSensors | None:
    """A :class:`NavSensors` for ``params``, or None when they change nothing (ideal)."""
    if params is None or params.ideal:
        return None
    return NavSensors(params)
