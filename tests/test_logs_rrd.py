"""The .rrd writer and reader: real log converted and verified, alog/rrd agree sample for sample."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bus.logs import load_log
from bus.logs.alog.read import read_alog
from bus.logs.alog.write import AlogWriter
from bus.logs.rrd.layout import entity_path, has_footer, to_nanos, variable_name
from bus.logs.rrd.read import read_rrd
from bus.logs.rrd.write import RrdWriter, write_rrd

SHARED = Path(__file__).parents[1] / ".." / "shared"
REAL = SHARED / "data" / "alog" / "pearl_square_2021-08-04.alog"
needs_real = pytest.mark.skipif(not REAL.exists(), reason=f"shared real log not found at {REAL}")
RERUN = str(Path(sys.executable).parent / "rerun")


def rerun_cli(*args: str) -> subprocess.CompletedProcess:
    """Run the venv's ``rerun`` console script."""
    return subprocess.run([RERUN, *args], capture_output=True, text=True, timeout=120)


def assert_same_log(a, b, *, atol_t=0.0, atol_v=0.0):
    """Same variables, kinds, samples, sources (times/values within the given tolerances)."""
    assert set(a.series) == set(b.series)
    for n, s in a.series.items():
        r = b[n]
        assert (s.kind, len(s)) == (r.kind, len(r)), n
        np.testing.assert_allclose(r.times, s.times, rtol=0, atol=atol_t, err_msg=n)
        if s.numeric:
            np.testing.assert_allclose(r.values, s.values, rtol=0, atol=atol_v, err_msg=n)
        else:
            assert list(r.values) == list(s.values), n
        assert list(r.sources) == list(s.sources), n


@needs_real
def test_real_log_to_rrd_verifies_and_reads_back_exactly(tmp_path):
    log = load_log(REAL)
    out = tmp_path / "pearl.rrd"
    write_rrd(log, out, recording_id="pearl")
    assert has_footer(out)
    res = rerun_cli("rrd", "verify", str(out))
    assert res.returncode == 0, res.stderr
    back = load_log(out)  # sniffed as rrd by its magic bytes
    assert back.format == "rrd" and back.lines == log.lines and back.warnings == []
    assert_same_log(log, back)
    for n, s in log.series.items():  # same global order too (stored seq)
        np.testing.assert_array_equal(back[n].seq, s.seq, err_msg=n)


def _messages(rng, n, grid: bool):
    names = ["NAV_X", "NAV_DEPTH", "RUDDER", "NOTE", "VERY_LONG_NAME_FOR_A_VARIABLE"]
    if grid:
        t = np.cumsum(rng.choice([0.0, 0.001, 0.01, 0.1], size=n))
    else:  # in time order, as a logger receives them, but anywhere between the ms ticks
        t = np.cumsum(rng.choice([0.0, 1.0], size=n) * rng.uniform(0, 3e-3, size=n))
    out = []
    for i in range(n):
        name = names[rng.integers(len(names))]
        if name == "NOTE":
            v: float | str = f"step {i}, a=b c"
        else:
            v = float(rng.normal() * 100)
            if grid:
                v = round(v, 5)
        src = ["sim", "helm:bhv", "an_app_name_longer_than_15"][rng.integers(3)]
        out.append((name, float(t[i]), v, src))
    return out


def _write_both(tmp_path, msgs):
    a, r = tmp_path / "x.alog", tmp_path / "x.rrd"
    with AlogWriter(a, logstart=0.0) as aw, RrdWriter(r, recording_id="x") as rw:
        for name, t, v, src in msgs:
            app, _, aux = src.partition(":")
            aw.write(name, t, v, app, aux or None)
            rw.log_message(name, t, v, src)
    return read_alog(a), read_rrd(r)


def test_rrd_and_alog_of_same_messages_agree_sample_for_sample(tmp_path):
    rng = np.random.default_rng(7)
    alog, rrd = _write_both(tmp_path, _messages(rng, 600, grid=True))
    assert alog.lines == rrd.lines == 600
    # On a 1 ms grid with 5-decimal values the alog's text is exact: equal to the last bit.
    assert_same_log(alog, rrd)


def test_off_grid_messages_agree_within_the_alog_precision(tmp_path):
    rng = np.random.default_rng(8)
    msgs = _messages(rng, 300, grid=False)
    alog, rrd = _write_both(tmp_path, msgs)
    # pLogger's layout keeps 3 decimals of time and 5 of doubles: half a unit of each.
    assert_same_log(alog, rrd, atol_t=5e-4 + 1e-12, atol_v=5e-6 + 1e-12)
    x = [(t, v) for name, t, v, _ in msgs if name == "NAV_X"]
    np.testing.assert_allclose(rrd["NAV_X"].times, [t for t, _ in x], rtol=0, atol=1e-9)
    np.testing.assert_allclose(rrd["NAV_X"].values, [v for _, v in x], rtol=1e-15, atol=0)


def test_entity_paths_round_trip_odd_names():
    for n in ("NAV_X", "A/B", "with space", "back\\slash", "ü"):
        assert variable_name(entity_path(n)) == n
    assert entity_path("NAV_DEPTH") == "/vars/NAV_DEPTH"
    assert variable_name("/world/vehicle") is None
    assert variable_name("/vars/A/child") is None


def test_to_nanos_rounds():
    np.testing.assert_array_equal(to_nanos([0.3, 1e-9, 2.0000000004, -0.1]),
                                  [300_000_000, 1, 2_000_000_000, -100_000_000])


def test_odd_variable_names_and_binary_in_rrd(tmp_path):
    p = tmp_path / "odd.rrd"
    with RrdWriter(p) as w:
        w.log_message("A/B", 0.5, 2.0, "s")
        w.log_message("BLOB", 0.6, b"\x00\x01", "cam")
    log = read_rrd(p)
    assert log["A/B"].values[0] == 2.0
    assert log["BLOB"].kind == "binary" and log["BLOB"].values[0] == b"\x00\x01"


def test_unreadable_rrd_is_a_log_error(tmp_path):
    from bus.logs.types import LogError

    p = tmp_path / "bad.rrd"
    p.write_bytes(b"RRF2" + bytes(100))
    with pytest.raises(LogError, match=r"bad\.rrd"):
        load_log(p)
    with pytest.raises(LogError, match="no such file"):
        read_rrd(tmp_path / "none.rrd")


def test_log_many_records_what_log_message_records(tmp_path):
    rng = np.random.default_rng(5)
    items = [(["NAV_X", "HELM_STATE", "BLOB", "N_INT"][i % 4], 0.1 * i,
              float(rng.normal()) if i % 4 == 0 else f"s{i}" if i % 4 == 1
              else bytes([i % 256]) if i % 4 == 2 else int(i), ["sim", "helm:aux"][i % 2])
             for i in range(400)]
    with RrdWriter(tmp_path / "one.rrd") as w:
        for it in items:
            w.log_message(*it)
    with RrdWriter(tmp_path / "many.rrd") as w:
        w.log_many(items[:123])
        w.log_many(iter(items[123:]))
    one, many = read_rrd(tmp_path / "one.rrd"), read_rrd(tmp_path / "many.rrd")
    assert len(one["NAV_X"]) == 100 and one["N_INT"].values[0] == 3.0
    assert_same_log(one, many)
