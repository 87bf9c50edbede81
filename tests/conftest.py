"""Shared fixtures: free loopback ports, a fresh community per test, real app processes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
from moosdb import BACKGROUND, moos_bin, moosdb  # noqa: F401  (fixtures of the tests marked moos)
from moosdb import BUILD as MOOSDB_BUILD
from moosivp import BUILD as MOOSIVP_BUILD
from moosivp import moosivp_bin  # noqa: F401  (fixture of the tests marked moosivp)

from bus.children import terminate
from bus.netconf import free_port

ROOT = Path(__file__).resolve().parents[1]
BUSAPPS = str(ROOT / "tests" / "busapps.py")


def pytest_collection_modifyitems(session, config, items) -> None:
    """The tests that need a MOOS build run last, and the builds start now in the background
    (``moosdb.BackgroundBuild``): on a fresh machine the 6-10 minutes of building overlap the
    rest of the suite instead of adding to it."""
    needs = {"moos": MOOSDB_BUILD, "moosivp": MOOSIVP_BUILD}
    later = [i for i in items if any(i.get_closest_marker(m) for m in needs)]
    if not later:
        return
    ids = {id(i) for i in later}
    items[:] = [i for i in items if id(i) not in ids] + later
    wanted = {m for i in later for m in needs if i.get_closest_marker(m)}
    BACKGROUND.start([needs[m] for m in ("moos", "moosivp") if m in wanted])


def pytest_sessionfinish(session, exitstatus) -> None:
    BACKGROUND.stop()


class Procs:
    """Starts app processes for one test and stops (only) them at the end."""

    def __init__(self, community: str, port: int, tmp: Path) -> None:
        self.community, self.port, self.tmp = community, port, tmp
        self.procs: list[subprocess.Popen] = []

    def start(self, argv: list[str], name: str | None = None, **kw) -> subprocess.Popen:
        """Start ``python argv...`` with the community arguments appended."""
        args = [sys.executable, *argv, "--community", self.community, "--port", str(self.port)]
        if name:
            args += ["--name", name]
        err = open(self.tmp / f"{name or 'app'}-{len(self.procs)}.err", "w")  # noqa: SIM115
        p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=err, cwd=ROOT,
                             env={**os.environ, "PYTHONPATH": str(ROOT)}, **kw)
        p.stderr_path = err.name  # type: ignore[attr-defined]
        self.procs.append(p)
        return p

    def busapp(self, kind: str, name: str, config: str = "{}", *extra: str) -> subprocess.Popen:
        """Start one of tests/busapps.py's apps."""
        return self.start([BUSAPPS, kind, "--config-json", config, *extra], name=name)

    def stop(self, p: subprocess.Popen, timeout: float = 5.0) -> float:
        """SIGTERM ``p`` and wait; returns the seconds it took to exit."""
        t0 = time.monotonic()
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
            p.wait(timeout)
        return time.monotonic() - t0

    def close(self) -> None:
        for p in self.procs:
            if p.poll() is None:
                p.send_signal(signal.SIGCONT)  # a test may have stopped it
                terminate(p)


@pytest.fixture
def community() -> str:
    """A community name unique to this test run."""
    return "t" + uuid.uuid4().hex[:12]


@pytest.fixture
def port() -> int:
    """A free rendezvous port."""
    return free_port()


@pytest.fixture
def procs(community, port, tmp_path):
    """App processes started by this test (stopped with SIGTERM at the end)."""
    pr = Procs(community, port, tmp_path)
    yield pr
    pr.close()


def recorder_lines(path: Path) -> list[dict]:
    """The whole lines a ``busapps.py`` recorder wrote so far, as JSON (its messages and its
    stats lines): a line it is still writing (no newline yet) is left for the next look."""
    if not path.exists():
        return []
    return [json.loads(ln) for ln in path.read_text().split("\n")[:-1] if ln]


def wait_for(pred, timeout: float = 60.0, every: float = 0.02):
    """Poll ``pred()`` until it is truthy; returns its value or raises AssertionError.

    The timeout is generous on purpose: it bounds a test that would hang, and a busy machine
    (apps that take seconds to import) must not fail a test that waits for an event."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        v = pred()
        if v:
            return v
        time.sleep(every)
    raise AssertionError(f"condition not met within {timeout} s")
