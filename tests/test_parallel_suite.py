"""The suite on parallel workers (pytest-xdist): each worker's own free ports, the order the
suite runs in, the MOOS build started once, and the load check running the README's command."""

from __future__ import annotations

import importlib.util
import os
import shlex
import socket
from pathlib import Path
from types import SimpleNamespace

import pytest
from conftest import (
    LOWEST_TEST_PORT,
    MOOS,
    MOOSIVP,
    OTHER,
    ROOT,
    SLOW_FILE,
    ephemeral_ports,
    suite_order,
    worker_ports,
)
from moosdb import BackgroundBuild

from bus.netconf import PORT_RANGE_ENV, free_port, port_range

_spec = importlib.util.spec_from_file_location("loadcheck", ROOT / "tools" / "loadcheck.py")
loadcheck = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(loadcheck)


@pytest.mark.parametrize("ephemeral", [(32768, 60999), (49152, 65535), (15000, 61000),
                                       (1024, 64000)])
@pytest.mark.parametrize("count", [1, 2, 3, 8, 16])
def test_worker_port_ranges_are_disjoint_and_outside_the_ephemeral_ones(ephemeral, count):
    spans = [worker_ports(i, count, ephemeral) for i in range(count)]
    taken: set[int] = set()
    for lo, hi in spans:
        assert 1024 <= lo <= hi <= 65535
        assert hi - lo + 1 >= min(100, (65535 - ephemeral[1]) // count)
        assert hi < ephemeral[0] or lo > ephemeral[1]
        assert lo >= LOWEST_TEST_PORT
        ports = set(range(lo, hi + 1))
        assert not ports & taken
        taken |= ports
    # a replacement worker (xdist names it gw<count>) takes the first one's ports
    assert worker_ports(count, count, ephemeral) == spans[0]


def test_worker_ports_refuse_a_machine_without_room():
    with pytest.raises(ValueError, match="no room for 600 port ranges"):
        worker_ports(0, 600, (1024, 65000))


def test_ephemeral_ports_read_or_linux_default(tmp_path):
    f = tmp_path / "range"
    f.write_text("40000\t50000\n")
    assert ephemeral_ports(str(f)) == (40000, 50000)
    assert ephemeral_ports(str(tmp_path / "none")) == (32768, 60999)


def test_a_worker_draws_from_its_own_range():
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    if worker is None:
        pytest.skip("not on an xdist worker (the README's command runs on them)")
    count = int(os.environ["PYTEST_XDIST_WORKER_COUNT"])
    lo, hi = worker_ports(int(worker.removeprefix("gw")), count, ephemeral_ports())
    assert port_range() == (lo, hi)
    assert all(lo <= free_port() <= hi for _ in range(20))


def _a_range(n: int) -> tuple[int, int]:
    """``n`` ports of this worker's range (or of the test ports where the suite runs alone)."""
    lo = (port_range() or (LOWEST_TEST_PORT, 0))[0]
    return lo, lo + n - 1


def test_free_port_takes_the_ports_of_its_range_in_turn(monkeypatch):
    lo, hi = _a_range(50)
    monkeypatch.setenv(PORT_RANGE_ENV, f"{lo}-{hi}")
    got = [free_port() for _ in range(40)]
    assert all(lo <= p <= hi for p in got)
    assert len(set(got)) == 40  # none handed out twice before the range wraps


def test_free_port_skips_a_bound_port_and_says_when_none_is_left(monkeypatch):
    lo, _ = _a_range(2)
    with socket.socket() as held:
        held.bind(("127.0.0.1", lo))
        held.listen()
        monkeypatch.setenv(PORT_RANGE_ENV, f"{lo}-{lo + 1}")
        assert [free_port() for _ in range(5)] == [lo + 1] * 5
        monkeypatch.setenv(PORT_RANGE_ENV, f"{lo}-{lo}")
        with pytest.raises(OSError, match=f"no free port in {PORT_RANGE_ENV}={lo}-{lo}"):
            free_port()


@pytest.mark.parametrize("value", ["abc", "5000", "6000-5000", "80-90", "2000-70000", "1-2-3"])
def test_a_bad_port_range_is_refused_with_its_value(value):
    with pytest.raises(ValueError, match=f"{PORT_RANGE_ENV}='{value}': expected LO-HI"):
        port_range({PORT_RANGE_ENV: value})
    assert port_range({}) is None
    assert port_range({PORT_RANGE_ENV: " 20000-20099 "}) == (20000, 20099)


class _Item:
    def __init__(self, path: str, name: str, *marks: str) -> None:
        self.path, self.nodeid, self.marks = Path(path), f"{path}::{name}", set(marks)

    def get_closest_marker(self, name):
        return SimpleNamespace(name=name) if name in self.marks else None


def test_suite_order_slow_files_first_moos_last_files_kept_whole():
    items = [_Item("a.py", "quick"), _Item("b.py", "one"), _Item("b.py", "long", "slow"),
             _Item("c.py", "ivp", "moosivp", "moos"), _Item("c.py", "db", "moos"),
             _Item("d.py", "plain"), _Item("e.py", "fast"), _Item("e.py", "slow", "slow")]
    ranks = suite_order(items)
    assert [i.nodeid for i in items] == [
        "b.py::one", "b.py::long", "e.py::fast", "e.py::slow",  # files with a slow test
        "a.py::quick", "d.py::plain",                           # the rest, as collected
        "c.py::db", "c.py::ivp"]                                # MOOS, then MOOS-IvP
    assert ranks["b.py::one"] == SLOW_FILE and ranks["a.py::quick"] == OTHER
    assert ranks["c.py::db"] == MOOS and ranks["c.py::ivp"] == MOOSIVP


def test_the_build_a_worker_wants_is_started_once(tmp_path):
    script = tmp_path / "build"
    script.write_text(f"#!/bin/sh\necho run >> {tmp_path / 'runs'}\n")
    script.chmod(0o755)
    BackgroundBuild.want(tmp_path, "gw0", [script, tmp_path / "missing"])
    BackgroundBuild.want(tmp_path, "gw1", [script, tmp_path / "missing"])
    assert (tmp_path / "gw0.builds").read_text() == f"{script}\n{tmp_path / 'missing'}\n"
    bg = BackgroundBuild()
    bg.start_wanted(tmp_path, "gw0")
    bg.start_wanted(tmp_path, "gw1")  # the second worker's collection: already started
    bg.start_wanted(tmp_path, "gw2")  # noted nothing: nothing
    proc = bg.proc
    assert proc is not None
    assert proc.wait(30) == 0
    bg.stop()
    assert (tmp_path / "runs").read_text() == "run\n"


def test_loadcheck_runs_pytest_as_ci_does(tmp_path):
    ci = (ROOT / ".ci" / "run").read_text()
    args = loadcheck.ci_pytest_args()
    assert "-n" in args and "no:cacheprovider" in args
    assert f"-m pytest {shlex.join(args)}" in ci
    other = tmp_path / "run"
    other.write_text("set -e\nx && .venv/bin/python -m pytest -q -n 2 && echo done  # ok\n")
    assert loadcheck.ci_pytest_args(other) == ["-q", "-n", "2"]
    other.write_text("echo no tests\n")
    with pytest.raises(ValueError, match="no 'python -m pytest' command"):
        loadcheck.ci_pytest_args(other)
