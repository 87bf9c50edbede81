"""The forward design's identification on the field twin (issue 25 item 3), reduced for CI.

``auv forward-design --truth caribou_field`` flies its step missions on the twin (the −6°
rudder zero, the stepper's position check every 10 s, rates differenced from 10 Hz attitude
posted 0.2 s late, no duct angle) and fits them as the command does: the rates made again from
the angles, the rudder steps flown ±2.5° about the straight-running rudder, the swing's phase
and the navigation latency found by the fit, the zero offset fitted (not given). Both fits
must be trusted and near T9.3's day-2 sets, which the twin was built to linearise to. The
whole command (tuning and the comparison with A1) is the benchmark in docs/forward_design.md.
"""

from __future__ import annotations

import argparse
import math
import re

import numpy as np
import pytest

from apps.commands.forward_design.missions import (
    STEP_MISSIONS,
    approach_mean,
    elevator_step_sizes,
    fly,
    load,
    steps_about_trim,
)
from apps.commands.forward_design.pipeline import (
    AUTO_TRIM_STEP_DEG,
    USABLE_ELEVATOR_STEPS_DEG,
    identify_planes,
)
from vehicle.linear.plane import plane_tf
from vehicle.model.files import load_vehicle
from vehicle.sysid import speeds as sp

EXT = load_vehicle("caribou_extended")
TWIN = load_vehicle("caribou_field")


def _worst(fitted, plane, name):
    """Largest relative error of the poles and zeros of ``fitted`` carried to T9.3 set
    ``name``'s speed against that set's (the heading's free integrator aside)."""
    want_set = TWIN.linear_sets[name]
    got_set = sp.carry(fitted, EXT, want_set.U, "thesis", want_set.thrust_pct)
    got = plane_tf(got_set, EXT.linear_mass, plane)
    want = plane_tf(want_set, TWIN.linear_mass, plane)
    errs = []
    for g, w in ((got.poles(), want.poles()), (got.zeros(), want.zeros())):
        g, w = np.sort_complex(g[np.abs(g) > 1e-9]), np.sort_complex(w[np.abs(w) > 1e-9])
        errs += [abs(a - b) / abs(b) for a, b in zip(g, w, strict=True)]
    return max(errs)


@pytest.mark.slow
def test_both_planes_fit_trusted_on_the_field_twin(tmp_path):
    over = [f"vehicle={EXT.path}", "seed=1", f"apps.sim.vehicle={TWIN.path}", "gains=A1"]
    rudder, elevator = STEP_MISSIONS
    # as the command flies them: the thesis's usable elevator steps, 3, 5, 3, 5° (Fig. 9.5)
    sizes = elevator_step_sizes(elevator, over, USABLE_ELEVATOR_STEPS_DEG)
    assert [float(x.split("=")[1]) for x in sizes] == [3.0, 5.0, 3.0, 5.0]
    logs = {elevator: load(fly(elevator, over + sizes, tmp_path / "steps" / elevator,
                               lambda _: None))}
    # as the command flies them: ±2.5° about the straight-running rudder (the approach's)
    trim = approach_mean([logs[elevator]], "DESIRED_RUDDER")
    assert trim == pytest.approx(7.0, abs=0.5)  # the −6° zero and the swings' −1° mean
    steps = steps_about_trim(rudder, over, trim, AUTO_TRIM_STEP_DEG)
    assert [float(x.split("=")[1]) for x in steps] == pytest.approx([trim + 2.5, trim - 2.5],
                                                                    abs=0.01)
    logs[rudder] = load(fly(rudder, over + steps, tmp_path / "steps" / rudder, lambda _: None))
    assert "ACTUAL_RUDDER" not in logs[STEP_MISSIONS[0]]  # §12: the duct angle inferred
    args = argparse.Namespace(yaw_window_s=None, pitch_window_s=None, estimate_offset=False,
                              offset_deg=None)
    fitted, fits, _ = identify_planes(logs, EXT, EXT.linear_sets["A"], args, tmp_path,
                                      lambda line: None, stepper=(True, True))
    # raises PipelineError when a fit is not trusted
    yaw, pitch = fits["yaw"], fits["pitch"]
    assert yaw["windows"] == 2 and pitch["windows"] >= 3
    assert yaw["offset_deg"] == pytest.approx(-6.0, abs=0.3)  # fitted, the truth's −6°
    # the swing's phase: the twin's checks are at multiples of 10 s of mission time; the
    # navigation record sees them up to 0.3 s later
    phase = float(re.search(r"at ([0-9.]+) s past", " ".join(yaw["notes"])).group(1))
    assert 0.0 <= phase <= 0.4 or phase >= 9.9, yaw["notes"]
    latency = float(re.search(r"latency ([0-9.]+) s", " ".join(pitch["notes"])).group(1))
    assert 0.1 <= latency <= 0.3, pitch["notes"]  # 0.2 s posting + 10 Hz sampling
    for f in (yaw, pitch):
        assert f["rms_after"] < 2.5 * f["rate_noise"], f  # not 5.8x, as without the swing
    # T9.3 C1_3 (1.3 m/s) and C1_5: the yaw plane within 15 %, the pitch plane within 30 %
    # (22-24 % measured with the usable steps; 38-44 % with the mission's 10° and 15°)
    # (measured 8 % and 29 % at seed 1: these steps do not pin the pitch plane's fast pole and
    # zero, which trade against the latency; docs/field_twin.md, "Why the pitch fit misses")
    for name in ("C1_3", "C1_5"):
        assert _worst(fitted, "yaw", name) < 0.15, name
        assert _worst(fitted, "pitch", name) < 0.30, name
    assert math.isfinite(yaw["alpha"])
