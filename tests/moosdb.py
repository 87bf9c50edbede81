"""A real MOOSDB and the foreign ``moos-client`` for the tests marked ``moos``.

The session fixture :func:`moos_bin` builds MOOSDB, ``umm`` and ``moos-client`` from the vendored
core-moos source with ``../shared/tools/build-moosdb`` (cached after the first build), so the
README's test command needs nothing else. Where ``../shared`` is missing (a clone on its own)
the MOOS tests skip with that reason; where it exists, a failed build fails them.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import time
import uuid
from pathlib import Path

import pytest

from bus.children import terminate
from bus.netconf import free_port

SHARED = Path(__file__).parents[1] / ".." / "shared"
BUILD = SHARED / "tools" / "build-moosdb"
MAIL = re.compile(r"^MAIL (\S+) (\S+) (\S+) ([DSB]) (.*)$")


def built(script: Path, what: str, timeout: float) -> Path:
    """The folder of binaries that ``script`` (a ``../shared/tools`` build script) prints last;
    skips where ``../shared`` is missing and fails on a failed build."""
    if not script.exists():
        pytest.skip(f"no {script} (the shared folder beside this clone): the tests need it to "
                    f"build {what}")
    r = subprocess.run([str(script)], capture_output=True, text=True, timeout=timeout)
    if r.returncode != 0 or not r.stdout.strip():
        pytest.fail(f"{script.name} failed ({r.returncode}): {r.stderr[-3000:]}")
    return Path(r.stdout.strip().splitlines()[-1])


class BackgroundBuild:
    """The ``../shared/tools`` build scripts run one after another in a niced background
    process while the tests that need none of them run.

    On a fresh machine building MOOSDB and the MOOS-IvP apps takes 6-10 minutes on 2 cores;
    run before the MOOS tests, it would add that to the suite's time. Niced, it takes only the
    CPU the other tests leave idle. The scripts take a lock and reuse a finished build, so the
    fixtures simply call them again: they wait for the background build or return at once.

    Under pytest-xdist every worker collects, but only the controller, which outlives them
    all, starts and stops the build: a worker writes the scripts it wants to a file
    (:meth:`want`) and the controller starts them when that worker's collection is in
    (:meth:`start_wanted`, ``tests/conftest.py``).
    """

    def __init__(self) -> None:
        self.proc: subprocess.Popen | None = None

    def start(self, scripts: list[Path]) -> None:
        """Start the scripts that exist, in order (nothing when none does)."""
        scripts = [s for s in scripts if s.exists()]
        if not scripts or self.proc is not None:
            return
        chain = " && ".join(f"'{s}' >/dev/null" for s in scripts)
        self.proc = subprocess.Popen(["nice", "-n", "15", "bash", "-c", chain],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                     start_new_session=True)

    @staticmethod
    def want(folder: Path, worker: str, scripts: list[Path]) -> None:
        """Note, for the controller, the scripts that ``worker``'s tests need (one per line)."""
        tmp = folder / f".{worker}.builds"
        tmp.write_text("".join(f"{s}\n" for s in scripts))
        tmp.replace(folder / f"{worker}.builds")  # whole, or not there

    def start_wanted(self, folder: Path, worker: str) -> None:
        """Start the scripts ``worker`` noted (once a run: later calls find it started)."""
        noted = folder / f"{worker}.builds"
        if noted.exists():
            self.start([Path(s) for s in noted.read_text().splitlines() if s])

    def stop(self) -> None:
        """End the background build (only that process group) if it is still running; the
        next run resumes it where make stopped."""
        if self.proc is not None and self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGTERM)
                self.proc.wait(10)
            except (ProcessLookupError, subprocess.TimeoutExpired):
                os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc = None


BACKGROUND = BackgroundBuild()


@pytest.fixture(scope="session")
def moos_bin() -> Path:
    """The folder of MOOSDB and moos-client (built on first use)."""
    return built(BUILD, "a real MOOSDB", timeout=1200)


class MoosDB:
    """One MOOSDB process on a free port, started and stopped (by PID) by the test."""

    def __init__(self, bin_dir: Path, tmp: Path, warp: float = 1.0) -> None:
        self.bin, self.tmp, self.warp = bin_dir, tmp, warp
        self.port = free_port()
        self.community = "m" + uuid.uuid4().hex[:8]
        self.proc: subprocess.Popen | None = None
        self.clients: list[subprocess.Popen] = []
        self.starts = 0

    def start(self, timeout: float = 10.0) -> MoosDB:
        """Start (or restart) the MOOSDB and wait until it accepts connections."""
        self.starts += 1
        log = open(self.tmp / f"moosdb-{self.starts}.log", "w")  # noqa: SIM115
        argv = [str(self.bin / "MOOSDB"), f"--moos_port={self.port}",
                f"--moos_community={self.community}", "--moos_suicide_disable",
                f"--audit_port={free_port()}", "--moos_no_colour"]
        if self.warp != 1.0:
            argv.append(f"--moos_time_warp={self.warp}")
        self.proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, cwd=self.tmp)
        log.close()
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"MOOSDB exited with {self.proc.returncode}")
            try:
                with socket.create_connection(("127.0.0.1", self.port), timeout=0.2):
                    return self
            except OSError:
                time.sleep(0.02)
        raise RuntimeError("MOOSDB did not listen")

    def kill(self) -> None:
        """SIGKILL the MOOSDB (a crash) and wait for it."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5)

    def client(self, *args: str, name: str = "moos-client", seconds: float = 5.0,
               rate: float = 5.0) -> subprocess.Popen:
        """Start the foreign ``moos-client`` (posts at ``rate`` Hz, prints its mail)."""
        out = open(self.tmp / f"{name}-{len(self.clients)}.out", "w")  # noqa: SIM115
        p = subprocess.Popen([str(self.bin / "moos-client"), "--host", "127.0.0.1", "--port",
                              str(self.port), "--name", name, "--seconds", str(seconds),
                              "--rate", str(rate), *args], stdout=out,
                             stderr=subprocess.STDOUT)
        p.out_path = out.name  # type: ignore[attr-defined]
        out.close()
        self.clients.append(p)
        return p

    def stop(self) -> None:
        """Stop the clients and the MOOSDB started here."""
        for p in [*self.clients, self.proc]:
            terminate(p)


def mail_of(client: subprocess.Popen) -> list[tuple[str, str, float, str, str]]:
    """The ``MAIL`` lines a moos-client printed so far: (name, source, time, kind, value)."""
    rows = []
    for line in Path(client.out_path).read_text(errors="replace").splitlines():
        m = MAIL.match(line)
        if m:
            rows.append((m[1], m[2], float(m[3]), m[4], m[5]))
    return rows


def connected(client: subprocess.Popen) -> bool:
    """True once the moos-client has printed CONNECTED."""
    return "CONNECTED" in Path(client.out_path).read_text(errors="replace")


@pytest.fixture
def moosdb(moos_bin, tmp_path):
    """A running MOOSDB on a free port (stopped at the end, with its moos-clients)."""
    db = MoosDB(moos_bin, tmp_path).start()
    yield db
    db.stop()
