"""Shared fixtures: free loopback ports, a fresh community per test, real app processes."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

import pytest
from moosdb import BACKGROUND, moos_bin, moosdb  # noqa: F401  (fixtures of the tests marked moos)
from moosdb import BUILD as MOOSDB_BUILD
from moosivp import BUILD as MOOSIVP_BUILD
from moosivp import moosivp_bin  # noqa: F401  (fixture of the tests marked moosivp)

from bus.children import terminate
from bus.netconf import PORT_RANGE_ENV, free_port

ROOT = Path(__file__).resolve().parents[1]
BUSAPPS = str(ROOT / "tests" / "busapps.py")

#: Below this, ports are left to the machine's services (and the community's default 9300).
LOWEST_TEST_PORT = 10000


def ephemeral_ports(path: str = "/proc/sys/net/ipv4/ip_local_port_range") -> tuple[int, int]:
    """The OS's ephemeral port range (Linux's default where it cannot be read)."""
    try:
        lo, hi = (int(v) for v in Path(path).read_text().split())
    except (OSError, ValueError):
        return 32768, 60999
    return lo, hi


def worker_ports(index: int, count: int, ephemeral: tuple[int, int]) -> tuple[int, int]:
    """The ports (lo, hi inclusive) that xdist worker ``index`` of ``count`` draws from.

    Disjoint per worker, and outside the ephemeral range: the ports below it (from
    :data:`LOWEST_TEST_PORT`, at most 2,000 a worker) or, where that leaves fewer than 100 a
    worker, those above it. A replacement for a crashed worker takes the dead one's ports.
    """
    index %= count
    below = (ephemeral[0] - LOWEST_TEST_PORT) // count
    if below >= 100:
        width = min(2000, below)
        top = ephemeral[0] - index * width
        return top - width, top - 1
    width = (65535 - ephemeral[1]) // count
    if width < 1:
        raise ValueError(f"no room for {count} port ranges beside the ephemeral {ephemeral}")
    return ephemeral[1] + 1 + index * width, ephemeral[1] + index * width + width


def pytest_configure(config) -> None:
    """An xdist worker draws its free ports from its own range (:func:`worker_ports`); its
    apps inherit it. Two workers picking a port at the same time cannot pick the same one."""
    worker = getattr(config, "workerinput", {}).get("workerid")
    if worker:
        index = int("".join(c for c in worker if c.isdigit()) or 0)
        lo, hi = worker_ports(index, config.workerinput["workercount"], ephemeral_ports())
        os.environ[PORT_RANGE_ENV] = f"{lo}-{hi}"


def pytest_collection_modifyitems(session, config, items) -> None:
    """Schedule the suite (:func:`suite_order`); the MOOS builds its tests need start now in
    the background (``moosdb.BackgroundBuild``): on a fresh machine the 6-10 minutes of
    building overlap the rest of the suite instead of adding to it."""
    ranks = suite_order(items)
    scripts = [b for m, b in (("moos", MOOSDB_BUILD), ("moosivp", MOOSIVP_BUILD))
               if any(i.get_closest_marker(m) for i in items)]
    inputs = getattr(config, "workerinput", None)
    if inputs is None:
        BACKGROUND.start(scripts)
        return
    BACKGROUND.want(Path(inputs["caribou_run_folder"]), inputs["workerid"], scripts)
    if getattr(config.option, "loadgroup", False):
        for item in items:
            if _shares_a_fixture(item):  # the fixtures it shares run once, on one worker
                file = item.nodeid.split("::")[0]
                item.add_marker(pytest.mark.xdist_group(f"{file}-{ranks[item.nodeid]}"))


#: The ranks of :func:`suite_order`, in the order they run.
SLOW_FILE, OTHER, MOOS, MOOSIVP = range(4)


def suite_order(items: list) -> dict[str, int]:
    """Order ``items`` in place; returns each one's rank (by node id).

    Files stay whole (a module's fixtures run once), but for the tests that need a MOOS
    build: those go last (``moos``, then ``moosivp``, whose build is the longer), so that the
    build has the rest of the suite's time to finish. The files holding a test marked
    ``slow`` go first, so that with parallel workers no long test starts late and ends the
    run alone.
    """
    slow_files = {i.path for i in items if i.get_closest_marker("slow")}

    def rank(item) -> int:
        if item.get_closest_marker("moosivp"):
            return MOOSIVP
        if item.get_closest_marker("moos"):
            return MOOS
        return SLOW_FILE if item.path in slow_files else OTHER

    ranks = {i.nodeid: rank(i) for i in items}
    items.sort(key=lambda i: ranks[i.nodeid])  # stable: collection order within a rank
    return ranks


def _shares_a_fixture(item) -> bool:
    """Whether ``item`` uses a fixture shared beyond one test (class, module or package)."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return True
    return any(defs and defs[-1].scope in ("class", "module", "package")
               for defs in info.name2fixturedefs.values())


#: xdist controller: the folder it shares with the workers for this run.
_RUN_FOLDER = pytest.StashKey[Path]()


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node) -> None:
    """xdist controller: a folder shared with the workers for this run."""
    stash = node.config.stash
    if _RUN_FOLDER not in stash:
        stash[_RUN_FOLDER] = Path(tempfile.mkdtemp(prefix="caribou-run-"))
    node.workerinput["caribou_run_folder"] = str(stash[_RUN_FOLDER])


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_node_collection_finished(node, ids) -> None:
    """xdist controller: start the MOOS builds the worker's tests need (once a run)."""
    BACKGROUND.start_wanted(node.config.stash[_RUN_FOLDER], node.workerinput["workerid"])


def pytest_sessionfinish(session, exitstatus) -> None:
    BACKGROUND.stop()  # in a worker, nothing started here: the controller stops the build


def pytest_unconfigure(config) -> None:
    folder = config.stash.get(_RUN_FOLDER, None)
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)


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
