"""The MOOS baseline of ``auv bench bus``: two C++ libMOOS clients ping-pong through a MOOSDB."""

from __future__ import annotations

import pytest

from apps.bench.moos_baseline import build_pingpong, measure_moos

pytestmark = [pytest.mark.moos, pytest.mark.process]


def test_every_exchange_gives_two_positive_one_way_times(moos_bin):
    exe = build_pingpong(moos_bin / "MOOSDB")
    assert build_pingpong(moos_bin / "MOOSDB") == exe  # compiled once, then reused
    times = measure_moos(moos_bin / "MOOSDB", exchanges=300, warm_up=20)
    assert len(times) == 600  # 300 pings and 300 pongs, none lost
    # one-way times on one machine's monotonic clock: positive, and far below a second
    assert min(times) > 0.0 and max(times) < 1e6
