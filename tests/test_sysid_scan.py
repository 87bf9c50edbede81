"""The stepper's position check in sysid's actuator model, and the timing scans (§11.1, §12)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vehicle.model.files import load_vehicle
from vehicle.sim.actuator import Tailcone
from vehicle.sysid.data import actuator_response
from vehicle.sysid.scan import best_latency, best_phase

VEH = load_vehicle("caribou_field")
H = 0.01
DEG = math.pi / 180.0


def _history():
    """A loop at work (a slow sine) to 40 s, a step held 40-70 s, then the loop again."""
    t = H * np.arange(10000)  # the command at t[k] is held over the step to t[k + 1]
    cmd = 7 * DEG + 2 * DEG * np.sin(2 * math.pi * t / 13.0)
    cmd[(t >= 40.0) & (t < 70.0)] = 12 * DEG
    return t, cmd


def test_the_modelled_check_is_the_simulators_when_its_phase_is_known():
    t, cmd = _history()
    # the simulator's stepper, its clock started at t = 0 (checks at 10, 20, ... s)
    act = Tailcone(VEH.actuator, H, rudder_zero_offset_deg=0.0, position_check=True)
    act.reset(rudder=float(cmd[0]))
    sim = np.array([act.rudder] + [act.step(float(c), 0.0)[0] for c in cmd[:-1]])
    grid = t[(t >= 35.0) & (t <= 90.0)]
    got = actuator_response(VEH.actuator, "yaw", t, cmd, 23.0, grid, check_phase_s=0.0)
    want = sim[(t >= 35.0) & (t <= 90.0)]
    np.testing.assert_allclose(got / DEG, want / DEG, atol=0.05)
    # the swings are there: at 40 s (the loop moved) and 50 s (the step moved it), not at
    # 60 s (held since 50 s), and again at 80 s
    err = (got - actuator_response(VEH.actuator, "yaw", t, cmd, 23.0, grid)) / DEG
    for at, swung in ((40.0, True), (50.0, True), (60.0, False), (80.0, True)):
        sel = (grid > at) & (grid < at + 1.5)
        assert (err[sel].min() < -8.0) == swung, (at, err[sel].min())
    # a phase 0.5 s off is off by the swing's size for half a second
    off = actuator_response(VEH.actuator, "yaw", t, cmd, 23.0, grid, check_phase_s=0.5)
    assert np.abs(off - want).max() / DEG > 8.0
    # the elevator has no check
    np.testing.assert_array_equal(
        actuator_response(VEH.actuator, "pitch", t, cmd, 23.0, grid, check_phase_s=0.0),
        actuator_response(VEH.actuator, "pitch", t, cmd, 23.0, grid))


def test_the_scans_find_the_least_rms_on_their_grids():
    calls = []

    def rms(phase):  # a narrow dip at 3.7 s, periodic in 10 s
        calls.append(phase)
        d = min(abs(phase - 3.7), 10.0 - abs(phase - 3.7))
        return 0.3 + min(d, 1.2)

    phase, level = best_phase(rms, 10.0, 1.0)
    assert phase == pytest.approx(3.7) and level == pytest.approx(0.3)
    assert len(calls) == len(set(calls)) <= 10 + 11  # each phase fitted once
    # across the period's end: 9.95 s is 0.05 s from 0 (= 10) s
    phase, level = best_phase(lambda p: min(abs(p - 9.95), 10.0 - abs(p - 9.95)), 10.0, 1.0)
    assert phase in (pytest.approx(9.9), pytest.approx(0.0)) and level == pytest.approx(0.05)
    lat, level = best_latency(lambda L: (L - 0.28) ** 2)
    assert lat == pytest.approx(0.3) and level == pytest.approx(0.0004)
