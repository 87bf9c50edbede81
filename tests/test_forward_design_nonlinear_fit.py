"""The default forward design's identification on the default nonlinear truth is trusted.

Since ``auv sysid`` refuses fits whose poles are pinned worse than ±25 % (issue 16), the forward
design stops at such a fit. This flies its two step missions on the nonlinear Caribou with the
field faults (the missions' defaults, in this process: a few seconds each) and fits them as
``auv forward-design`` does with no options: both planes must be trusted, or the main design
loop would stop on its own default truth. Seeds 2 and 3 here; seed 1, the command's default, is
the very fit of tests/test_forward_design_trim.py's default ``auv forward-design``, which checks
the same figures in its report.
"""

from __future__ import annotations

import argparse

import pytest

from apps.commands.forward_design.missions import STEP_MISSIONS, fly, load
from apps.commands.forward_design.pipeline import identify_planes
from vehicle.model.files import load_vehicle


@pytest.mark.slow
@pytest.mark.parametrize("seed", [2, 3])
def test_both_planes_fit_trusted_on_the_default_truth(seed, tmp_path):
    veh = load_vehicle("caribou_extended")
    logs = {m: load(fly(m, [f"seed={seed}", "gains=A1"], tmp_path / "steps" / m,
                        lambda line: None)) for m in STEP_MISSIONS}
    args = argparse.Namespace(yaw_window_s=None, pitch_window_s=None, estimate_offset=False,
                              offset_deg=-6.0)
    _, fits, _ = identify_planes(logs, veh, veh.linear_sets["A"], args, tmp_path,
                                 lambda line: None)  # raises PipelineError when not trusted
    for plane in ("yaw", "pitch"):
        assert fits[plane]["windows"] >= 2, plane
        # the fit explains the steps: well under the start model's RMS rate error
        assert fits[plane]["rms_after"] < 0.5 * fits[plane]["rms_before"], fits[plane]
