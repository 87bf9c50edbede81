"""``auv forward-design`` stops at a fit the identification does not trust (issue 16).

That a trusted fit goes on to the tuning is tests/test_forward_design_pipeline.py, end to end.
"""

import argparse
import json

import numpy as np
import pytest

from apps.commands.forward_design.missions import STEP_MISSIONS, PipelineError
from apps.commands.forward_design.pipeline import identify_planes
from bus.logs import load_log
from bus.logs.alog.write import AlogWriter
from vehicle.model.files import load_vehicle
from vehicle.sysid.synth import ELEVATOR_STEPS, RUDDER_STEPS, messages, simulate_mission

VEH = load_vehicle("caribou_extended")


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("fd_stop")
    out = {}
    for mission, steps in zip(STEP_MISSIONS, (RUDDER_STEPS[:2], ELEVATOR_STEPS[:2]),
                              strict=True):
        sig = simulate_mission(VEH, VEH.linear_sets["C1_3"], steps, depth_m=8.0,
                               rng=np.random.default_rng(7))
        path = d / f"{mission}.alog"
        with AlogWriter(path, logstart=1.7e9) as w:
            for t, name, value, src in messages(sig):
                w.write(name, t, value, src)
        out[mission] = load_log(path)
    return out


def _args(**kw):
    base = {"yaw_window_s": 5.0, "pitch_window_s": 10.0, "estimate_offset": False,
            "offset_deg": -6.0}
    return argparse.Namespace(**{**base, **kw})


def test_an_untrusted_fit_stops_before_the_tuning(logs, tmp_path):
    # 2 s of each step and no recovery: the poles are not pinned to ±25 %
    # ... and says what to fly instead (issue 25 item 5): 2 s windows are too short
    with pytest.raises(PipelineError, match=r"yaw fit: yaw fit NOT TRUSTED \(exit 3\): .*these "
                                            r"data pin the poles only to .*stopped before.*"
                                            r"to pin the yaw plane, fly rudder steps.*held "
                                            r"\d+ s or more: .*windows are shorter than"):
        identify_planes(logs, VEH, VEH.linear_sets["A"], _args(yaw_window_s=2.0), tmp_path,
                        lambda line: None)
    doc = json.loads((tmp_path / "fit_yaw.json").read_text())
    assert not doc["verdict"]["ok"] and not (tmp_path / "fit_pitch.json").exists()
