"""A refused fit says what to fly instead (issue 25 item 5): :mod:`vehicle.sysid.advice` and
:mod:`apps.commands.step_advice`.

The rules are checked on hand-made records (the windows and models a fit reports), the whole
chain on the nonlinear simulator's ``rudder_steps``: its ±10/±15° steps of 10 s lose 10 % of the
speed within 4–7 s and the −15° step saturates with the −6° zero offset, so ``auv sysid``
refuses the yaw fit and must name ``rudder_steps_long`` (+5°/+7° for 30 s, §9.3's steps under
10°) — found by reading the packaged missions' steps, not by name.
"""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from apps.commands.step_advice import matching_missions
from vehicle.sysid.advice import LENGTH_TAUS, StepAdvice, advise
from vehicle.sysid.windows import Window


def _ident(windows, poles_init, poles_fit, offset_deg=-6.0, plane="yaw"):
    tf = lambda p: SimpleNamespace(tf=SimpleNamespace(poles=lambda: np.asarray(p)))  # noqa: E731
    return SimpleNamespace(options=SimpleNamespace(plane=plane), windows=windows,
                           result=SimpleNamespace(offset=math.radians(offset_deg)),
                           summary_initial=tf(poles_init), summary_fitted=tf(poles_fit))


def _w(i, defl, t0, length, left=None):
    return Window("yaw", i, t0, t0 + 10.0, defl, 10.0, t_end=t0 + length, left_linear_s=left)


def test_short_windows_ask_for_three_time_constants_of_the_slowest_pole():
    # slowest stable pole of the two models: −0.1 rad/s (the fit's), τ = 10 s → 30 s
    ident = _ident([_w(1, 5.0, 10.0, 12.0), _w(2, 7.0, 60.0, 12.0)], [-1.0, -0.2, 0.0],
                   [-1.2, -0.1, 0.0])
    a = advise(ident)
    assert a.min_duration_s == pytest.approx(LENGTH_TAUS * 10.0)
    assert a.max_step_deg is None
    assert "2 of 2 windows are shorter than 30 s" in a.reasons[0]
    assert a.admits(5.0, 30.0) and not a.admits(5.0, 20.0)


def test_long_enough_windows_give_no_length_reason():
    ident = _ident([_w(1, 5.0, 10.0, 40.0), _w(2, 7.0, 60.0, 35.0)], [-1.0, -0.2], [-0.1])
    assert advise(ident).reasons == ()


def test_a_step_that_left_the_linear_range_sizes_the_advice():
    # −10° command, −6° offset: 16° effective, past the 15° limit (saturated → ≤ 15°); it left
    # the linear range 4 s into a step that must last 15 s: 16·√(4/15) = 8.3° → 8°
    ident = _ident([_w(1, -10.0, 10.0, 10.0, left=4.0), _w(2, 10.0, 60.0, 10.0)],
                   [-1.0, -0.209], [-0.6])
    a = advise(ident, fin_limit_deg=15.0)
    assert a.min_duration_s == 15.0
    assert a.max_step_deg == math.floor(16.0 * math.sqrt(4.0 / 15.0))
    assert any("saturated" in r for r in a.reasons)
    assert any("left the linear range 4.0 s in" in r for r in a.reasons)
    # the effective deflection counts the offset: +7° commanded is +1°, −4° is −10°
    assert a.admits(7.0, 30.0) and not a.admits(-4.0, 30.0)


def test_the_packaged_missions_that_meet_an_advice_are_named():
    yaw = StepAdvice("yaw", 15.0, 7.0, -4.3, ("x",))
    names = matching_missions(yaw)
    assert "rudder_steps_long" in names and "rudder_steps" not in names
    # the same sizes held only 5 s: rudder_steps_long's 30 s steps still qualify, a 40 s need not
    assert "rudder_steps_long" not in matching_missions(StepAdvice("yaw", 40.0, 7.0, -4.3, ()))
    pitch = StepAdvice("pitch", 10.0, 16.0, 0.0, ())
    assert matching_missions(pitch) == ["elevator_steps"]


@pytest.mark.slow
def test_sysid_refusal_on_rudder_steps_names_what_to_fly(tmp_path, capsys):
    from apps import cli
    from apps.launch.inproc import launch_inproc
    from apps.launch.mission import load_mission

    # in this process: the .alog the launcher's processes write (tests/test_launch_inproc.py)
    mission = load_mission("rudder_steps", ["seed=1"])
    res = launch_inproc(mission, tmp_path / "run", progress=lambda line: None)
    assert res.ok, (res.ended, res.failures)
    log = str(tmp_path / "run" / "rudder_steps.alog")
    rc = cli.main(["sysid", log, "--plane", "yaw", "--no-plot", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 3 and not doc["verdict"]["ok"]
    adv = doc["advice"]
    assert "rudder_steps_long" in adv["text"]
    assert adv["max_step_deg"] is not None and adv["max_step_deg"] < 10.0  # §9.3: under 10°
    assert adv["min_duration_s"] > 10.0  # the 10 s steps were too short


def test_when_no_step_size_does_both_the_advice_says_so():
    a = StepAdvice("yaw", 15.0, 5.0, -6.0, ("r",), min_step_deg=15.0)
    assert a.line().startswith("no single rudder step pins the yaw plane")
    assert "fly many more steps of at most 5°" in a.line()
    assert not a.admits(14.0, 30.0) and not a.admits(1.0, 30.0)
