"""Reports that read right the first time: censored ratios as bounds, formatted numbers in
summaries, the model/bus sign convention stated where both meet."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import ROOT

from apps.commands.forward_design.censored import censored_verdict, ratio_text, worst_text
from apps.commands.forward_design.report import format_table


def test_ratio_of_a_censored_figure_is_a_bound():
    assert ratio_text(120.0, 12.2) == "9.84×"
    assert ratio_text(120.0, 12.2, a_censored=True) == "> 9.8×"
    assert ratio_text(12.0, 120.0, b_censored=True) == "< 0.1×"
    assert ratio_text(120.0, 120.0, True, True) == "n/a (both unsettled)"


@pytest.mark.parametrize("a, b, ca, cb, want", [
    (120.0, 12.2, True, False, "yes"),      # new settled before A1's bound
    (120.0, 130.0, True, False, "unknown"),  # A1 at least 120: could be either
    (50.0, 120.0, False, True, "no"),       # A1 settled, new not within 120
    (150.0, 120.0, False, True, "unknown"),
    (120.0, 120.0, True, True, "unknown"),
    (10.0, 12.0, False, False, "no"),
])
def test_verdict_only_where_the_bounds_decide(a, b, ca, cb, want):
    assert censored_verdict(a, b, ca, cb) == want


def _doc(a1_settled: bool) -> dict:
    return {"worst_a1": {"mission": "heading_change", "metric": "settling_s", "A1": 120.0,
                         "new": 12.2, "ratio_value": 120.0 / 12.2, "ratio": "9.84x"},
            "details": {"A1": {"heading_change": {"settled": a1_settled}},
                        "new": {"heading_change": {"settled": True}}}}


def test_worst_figure_from_a_bound_is_not_a_win():
    text = worst_text(_doc(a1_settled=False))
    assert "A1/new > 9.8×" in text and "not counted as a win" in text and "met" not in text
    assert worst_text(_doc(a1_settled=True)).endswith("A1/new 9.84× (target 3×: met)")


def test_table_marks_censored_rows():
    t = {k: {"heading_change": {"overshoot_deg": o, "settling_s": s}}
         for k, o, s in (("A1", 9.32, 120.0), ("new", 2.98, 130.0))}
    det = {"A1": {"heading_change": {"settled": False}},
           "new": {"heading_change": {"settled": False}}}
    rows = {ln.split()[1]: ln for ln in format_table(t, det).splitlines()[1:]}
    assert rows["overshoot_deg"].split()[-2:] == ["3.13×", "yes"]
    assert ">120" in rows["settling_s"] and ">130" in rows["settling_s"]
    assert rows["settling_s"].endswith("n/a (both unsettled)  unknown (unsettled)")


def test_model_tf_states_the_bus_sign_convention():
    r = subprocess.run([sys.executable, "-m", "apps.cli", "model", "tf"], capture_output=True,
                       text=True, cwd=ROOT, timeout=60)
    out = " ".join(r.stdout.split())
    assert "steady turn rate r/δr: -1.508 rad/s per rad" in out  # set A (issue 20 quotes it)
    assert "a positive rudder turns the nose to starboard: NAV_HEADING increases" in out
    j = subprocess.run([sys.executable, "-m", "apps.cli", "model", "tf", "--plane", "pitch",
                        "--json"], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert "NAV_PITCH increases" in json.loads(j.stdout)["signs"]


@pytest.mark.parametrize("ended, failures, want", [
    ("true", [], "finished"),
    ("true", ["heading exited with status 1"], "finished, with failures"),
    ("aborted: depth 101.00 m beyond max_depth_m 100", [], "aborted (depth 101.00 m beyond "
                                                          "max_depth_m 100)"),
    ("timeout after 40 s of mission time", [], "stopped (timeout after 40 s of mission time)"),
    ("stopped after a failure: sim exited", ["sim exited"], "stopped after a failure: sim exited"),
    ("interrupted", [], "interrupted"),
])
def test_launch_result_line_says_how_the_run_ended(ended, failures, want):
    from types import SimpleNamespace

    from apps.commands.launch import outcome

    assert outcome(SimpleNamespace(ended=ended, failures=failures)) == want
