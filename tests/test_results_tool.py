"""tools/results.py: sections keep their stamps across runs, failures are written as such,
and the figures of a command's JSON reach the page (no command is run here)."""

from __future__ import annotations

import importlib.util
import sys

from conftest import ROOT

_spec = importlib.util.spec_from_file_location("results_tool", ROOT / "tools" / "results.py")
results = importlib.util.module_from_spec(_spec)
sys.modules["results_tool"] = results
_spec.loader.exec_module(results)


def test_flatten_and_format():
    flat = results.flatten({"a": {"b": 1.23456, "c": {"d": True}}, "e": [1, 2], "f": {}})
    assert flat == {"a.b": 1.23456, "a.c.d": True, "e": [1, 2], "f": {}}
    assert [results.fmt(v) for v in (1.23456, 12345.6, True, None, 3, [1, 2])] == \
        ["1.235", "1.235e+04", "true", "null", "3", "`[1,2]`"]


def test_a_run_keeps_the_sections_it_did_not_measure(tmp_path, monkeypatch):
    out = tmp_path / "results.md"
    monkeypatch.setattr(results, "auv_json", lambda *a: {"realtime_factor": 250.0})
    assert results.main(["--only", "sim", "--out", str(out)]) == 0
    first = results.existing(out)
    assert list(first) == ["sim"] and "| `realtime_factor` | 250 |" in first["sim"]
    assert "cores" in first["sim"] and "load average" in first["sim"]

    def broken(*args):
        raise results.Failed("`auv bench bus` exited 2: no")
    monkeypatch.setattr(results, "auv_json", broken)
    assert results.main(["--only", "bus", "--out", str(out)]) == 1
    again = results.existing(out)
    assert again["sim"] == first["sim"]  # kept, stamp and all
    assert "**Failed**: `auv bench bus` exited 2: no" in again["bus"]
    page = out.read_text()
    assert page.index("section:sim") < page.index("section:bus")
    assert "Not measured yet: `python tools/results.py --only forward_design` (a slow" in page


def test_forward_design_table(monkeypatch):
    doc = {"A1": {"heading_change": {"overshoot_deg": 9.42, "settling_s": 120.0}},
           "new": {"heading_change": {"overshoot_deg": 2.3, "settling_s": 69.7}},
           "gains_new": {"heading": {"kp": 0.7}}, "unsettled": {"A1": ["heading_change"]},
           "wall_time_s": 92.0}
    monkeypatch.setattr(results, "auv_json", lambda *a: doc)
    text = results.forward_design()
    assert "| heading_change | overshoot_deg | 9.42 | 2.3 |" in text
    assert "| heading_change | settling_s | >120 | 69.7 |" in text  # A1 never settled
    assert "| `heading.kp` | 0.7 |" in text and "92 s of wall time" in text
