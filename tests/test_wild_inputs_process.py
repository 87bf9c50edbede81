"""Wild inputs (issue 8): NaN, ±inf, wrong types, oversized and undecodable payloads posted on
every variable an app subscribes to are rejected and counted, with no crash and no change of
output."""

from __future__ import annotations

import json
import math
import sys
import time

import pytest
import zenoh
from conftest import wait_for

from apps.launch.mission import app_class
from bus.community import Community

pytestmark = pytest.mark.process

GOOD = {
    "heading": {"HEADING_CONTROL": "true", "DESIRED_HEADING": 290.0, "NAV_HEADING": 280.0,
                "NAV_YAW_RATE": 0.0},
    "pitch": {"PITCH_CONTROL": "true", "DESIRED_PITCH": 5.0, "NAV_PITCH": 1.0,
              "NAV_PITCH_RATE": 0.0},
    "depth": {"DEPTH_CONTROL": "true", "DESIRED_DEPTH": 5.0, "NAV_DEPTH": 4.0},
    "sim": {"DESIRED_RUDDER": 2.0, "DESIRED_ELEVATOR": 1.0, "DESIRED_THRUST": 50.0},
    "helm": {"NAV_DEPTH": 4.0, "NAV_HEADING": 280.0, "HELM_UPDATE": "thrust=58"},
}
OUTPUT = {"heading": "DESIRED_RUDDER", "pitch": "DESIRED_ELEVATOR", "depth": "DESIRED_PITCH",
          "sim": "ACTUAL_THRUST", "helm": "DESIRED_THRUST"}
# no integral action: with it the output moves with time (and with how long a busy machine
# takes), so "the garbage left it unchanged" could not be told from "time went by"
CONFIG = {"heading": {"ki": 0.0, "app_tick": 20}, "pitch": {"desired_rate": False,
                                                            "ki": 0.0, "app_tick": 20},
          "depth": {"ki": 0.0, "app_tick": 20}, "sim": {"app_tick": 20},
          "helm": {"app_tick": 20, "plan": [{"leg": "hold", "heading_deg": 280, "depth_m": 4,
                                             "thrust_pct": 58, "duration_s": 600}]}}


def garbage(value) -> list[bytes]:
    """Bad payloads for a variable whose good value is ``value``."""
    wrong = b'{"v": 12.5, "k": "D"}' if isinstance(value, str) else b'{"v": "x", "k": "S"}'
    return [b'{"v": NaN, "k": "D"}', b'{"v": Infinity, "k": "D"}', b'{"v": -Infinity}',
            wrong, b'{"v": "' + b"a" * 70000 + b'"}', b"\xff\xfe\x00 not json",
            b'{"k": "D"}', b'{"v": true}']


@pytest.mark.parametrize("kind", ["heading", "pitch", "depth", "sim", "helm"])
def test_garbage_on_every_input_is_rejected_and_output_unchanged(procs, community, port, kind):
    cls = app_class(kind)
    subs = [v.name for v in cls.INTERFACE.subscribes]
    if kind == "helm":  # goals from outside are read in external legs only (test_helm_external)
        subs = [s for s in subs if not s.startswith("DESIRED_")]
    assert set(subs) == set(GOOD[kind])
    p = procs.start(["-m", f"apps.{kind}", "--config-json", json.dumps(CONFIG[kind])],
                    name=kind)
    outs, casts = [], []
    with Community("probe", community, port=port) as c:
        c.register(OUTPUT[kind], callback=lambda m: outs.append(m.value), history=False)
        c.register("APPCAST", callback=lambda m: casts.append(json.loads(m.value)),
                   history=False)
        wait_for(lambda: kind in c.alive())

        def post_good(n=3):
            for _ in range(n):
                for name, v in GOOD[kind].items():
                    c.notify(name, v)
                time.sleep(0.06)

        post_good(20)
        wait_for(lambda: len(outs) > 5)
        before = outs[-1]
        sent = 0
        for name, v in GOOD[kind].items():
            for bad in garbage(v):
                c.session.put(f"auv/{community}/var/{name}", bad,
                              congestion_control=zenoh.CongestionControl.BLOCK)
                sent += 1
            post_good(1)
        post_good(10)
        n = len(outs)
        wait_for(lambda: len(outs) >= n + 3)  # outputs computed after the garbage
        after = outs[n:]
        assert p.poll() is None, "the app died"

        def total():
            return sum(casts[-1]["rejected"].values()) if casts else 0

        wait_for(lambda: total() >= sent)
    assert all(isinstance(x, float) and math.isfinite(x) for x in outs)
    if kind == "sim":
        assert set(after) == {50.0}
    elif kind == "helm":
        assert set(after) == {58.0}  # still driving: garbage is neither nav nor staleness
    else:
        assert after and max(abs(x - before) for x in after) < 1e-9
    rej = casts[-1]["rejected"]
    assert rej.get("nonfinite", 0) >= 3 * len(GOOD[kind]) - sum(
        isinstance(v, str) for v in GOOD[kind].values()) * 3, rej
    assert rej.get("undecodable", 0) >= 2 * len(GOOD[kind]) and rej.get("size", 0) >= len(
        GOOD[kind]), rej
    print(kind, rej, file=sys.stderr)
