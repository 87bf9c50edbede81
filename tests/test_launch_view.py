"""``auv launch --view``: watch a mission live in Rerun (apps.commands.viewer, apps.logger.viewer).

The process tests run headless (no $DISPLAY): ``--view web`` serves the web viewer on
127.0.0.1; a plain Rerun client (``rerun --connect URL --save FILE``, no window) stands in for
a browser and saves what the viewer's gRPC proxy holds. That copy must be the run's ``.rrd``
row for row (nothing lost although a lockstep run outpaces any viewer), and the ``.rrd`` must be
the one flown without ``--view`` (same seed). A viewer killed mid-mission must leave the mission,
its ``.alog`` and ``.rrd`` complete, and the logger's APPCAST saying so.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
import urllib.parse
import urllib.request
import warnings
from pathlib import Path

import pyarrow as pa
import pytest
import rerun as rr
from conftest import ROOT

from apps.commands.viewer import rerun_cmd
from apps.logger.viewer import ViewerFeed, answers, viewer_address
from bus.logs import load_log
from bus.logs.rrd.layout import has_footer
from bus.netconf import free_port

SEED = "7"
#: The recording's name holds the community's name, which differs from run to run.
IGNORE = ("/__properties",)


def headless_env() -> dict:
    return {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}


def auv(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "apps.cli", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=ROOT, env=headless_env())


class Launch:
    """``auv launch`` in the background, its stdout and stderr read line by line."""

    def __init__(self, *args: str) -> None:
        self.proc = subprocess.Popen([sys.executable, "-m", "apps.cli", "launch", *args],
                                     cwd=ROOT, env=headless_env(), text=True,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        self.out: list[str] = []
        self.err: list[str] = []
        for stream, lines in ((self.proc.stdout, self.out), (self.proc.stderr, self.err)):
            threading.Thread(target=lambda s=stream, ls=lines: ls.extend(iter(s.readline, "")),
                             daemon=True).start()

    def wait_line(self, lines: list[str], start: str, timeout: float = 300) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for ln in list(lines):
                if ln.startswith(start):
                    return ln.strip()
            assert self.proc.poll() is None or lines is self.out and any(
                ln.startswith(start) for ln in lines), (self.out, self.err[-20:])
            time.sleep(0.1)
        raise AssertionError(f"no line {start!r} within {timeout} s: {self.out} {self.err[-20:]}")

    def stop(self) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        return self.proc.wait(timeout=60)

    def viewer_pid(self) -> int:
        """The ``rerun --serve-web`` child of this launch (found in /proc)."""
        for d in Path("/proc").iterdir():
            if not d.name.isdigit():
                continue
            try:
                stat = (d / "stat").read_text()
                cmd = (d / "cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            if ppid == self.proc.pid and b"--serve-web" in cmd:
                return int(d.name)
        raise AssertionError("no viewer process under the launcher")


def viewed_run(run: Path) -> Launch:
    """rudder_steps in lockstep with ``--view web`` (the seed of :func:`plain_run`)."""
    return Launch("rudder_steps", "--lockstep", "--seed", SEED, "--view", "web",
                  "--out", str(run))


def grpc_of(page: str) -> str:
    """The gRPC proxy URL a web-viewer page URL points at."""
    return urllib.parse.parse_qs(urllib.parse.urlsplit(page).query)["url"][0]


def test_viewer_urls_are_checked():
    assert viewer_address("rerun+http://127.0.0.1:9876/proxy") == ("127.0.0.1", 9876)
    assert viewer_address("rerun+http://10.0.0.5/proxy") == ("10.0.0.5", 9876)
    assert viewer_address("rerun+https://viewer.example.org/proxy") == ("viewer.example.org", 443)
    with pytest.raises(ValueError, match="expected a Rerun viewer URL"):
        viewer_address("http://127.0.0.1:9090/")
    with pytest.raises(ValueError, match="ends in /proxy"):
        viewer_address("rerun+http://127.0.0.1:9876/")


def test_a_feed_to_nobody_costs_nothing_and_says_so():
    port = free_port()
    t0 = time.monotonic()
    feed = ViewerFeed(f"rerun+http://127.0.0.1:{port}/proxy", "run")
    feed.log_many([("NAV_X", 0.0, 1.0, "sim")], 0.0)
    feed.close()
    assert time.monotonic() - t0 < 5.0  # no gRPC connection attempted
    assert not feed.streaming and feed.sent == 0
    assert f"127.0.0.1:{port}/proxy does not answer" in feed.problem


def test_view_native_without_a_display_is_refused():
    r = auv("launch", "straight_run", "--view", "native")
    assert r.returncode == 2, r.stderr
    assert "--view native: no display here" in r.stderr and "--view web" in r.stderr


def test_view_url_must_be_a_rerun_url():
    r = auv("launch", "straight_run", "--view-url", "http://127.0.0.1:9090/")
    assert r.returncode == 2
    assert "--view-url" in r.stderr and "rerun+http://127.0.0.1:9876/proxy" in r.stderr
    r = auv("launch", "straight_run", "--view", "web", "--view-url",
            "rerun+http://127.0.0.1:9876/proxy")
    assert r.returncode == 2 and "not allowed with" in r.stderr


@pytest.fixture(scope="module")
def plain_run(tmp_path_factory) -> Path:
    """rudder_steps in lockstep without a viewer (the reference)."""
    out = tmp_path_factory.mktemp("plain")
    r = auv("launch", "rudder_steps", "--lockstep", "--seed", SEED, "--quiet", "--out", str(out),
            timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return out


def rrd_content(path: str | Path, *, ignore: tuple[str, ...] = ()) -> dict[str, list[str]]:
    """Every row of every entity of an ``.rrd``, order-free: entity path -> sorted rows.

    A row is the ``repr`` of its ``(column, value)`` pairs without Rerun's row id, so two
    recordings of the same data compare equal however their writers cut them into chunks (and
    whatever the wall time of each send). For tests and checks: it reads the whole file into
    memory. ``ignore`` leaves out entity paths (e.g. ``"/__properties"``, the recording's name).
    """
    out: dict[str, list[str]] = {}
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*no footer.*")  # a stream saved as it came
        chunks = list(rr.chunk.RrdReader(str(path)).stream())
    for ch in chunks:
        entity = str(ch.entity_path)
        if entity in ignore:
            continue
        b = ch.to_record_batch()
        cols = sorted(n for n in b.schema.names if "RowId" not in n)
        # times as integer ns: Python's timedelta would refuse a time that is not whole µs
        data = [(c.cast(pa.int64()) if pa.types.is_duration(c.type)
                 or pa.types.is_timestamp(c.type) else c).to_pylist()
                for c in (b.column(n) for n in cols)]
        out.setdefault(entity, []).extend(
            repr(tuple(zip(cols, row, strict=True))) for row in zip(*data, strict=True))
    return {k: sorted(v) for k, v in out.items()}


def normalised(run: Path) -> dict[str, list[str]]:
    return {k: [row.replace(str(run), "RUN") for row in rows]
            for k, rows in rrd_content(run / "rudder_steps.rrd", ignore=IGNORE).items()}


def saved_by_a_client(grpc_url: str, out: Path, settle_s: float = 4.0) -> Path:
    """What the viewer holds, saved by a headless Rerun client until the file stops growing."""
    client = subprocess.Popen(rerun_cmd("--connect", grpc_url, "--save", str(out)),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              env=headless_env(), start_new_session=True)
    try:
        size, still, deadline = -1, 0.0, time.monotonic() + 180
        while time.monotonic() < deadline and still < settle_s:
            time.sleep(0.5)
            now = out.stat().st_size if out.exists() else 0
            still = still + 0.5 if now == size and now > 0 else 0.0
            size = now
    finally:
        os.killpg(client.pid, signal.SIGTERM)
        client.wait(timeout=30)
    return out


@pytest.mark.process
@pytest.mark.slow
def test_view_web_streams_everything_and_changes_no_file(plain_run, tmp_path):
    run = tmp_path / "viewed"
    launch = viewed_run(run)
    try:
        page = launch.wait_line(launch.out, "view: http://127.0.0.1:", timeout=120)[6:]
        grpc = grpc_of(page)
        host, port = viewer_address(grpc)
        assert host == "127.0.0.1" and answers(host, port)
        with urllib.request.urlopen(page, timeout=30) as r:  # the viewer's page
            assert r.status == 200
        result = launch.wait_line(launch.out, "mission rudder_steps", timeout=600)
        assert "finished" in result, (launch.out, launch.err[-20:])
        launch.wait_line(launch.err, "view: still serving", timeout=60)
        got = saved_by_a_client(grpc, tmp_path / "viewer.rrd")
    finally:
        rc = launch.stop()
    assert rc == 0, (launch.out, launch.err[-20:])
    assert not answers(host, port, timeout_s=0.5)  # Ctrl-C stopped the viewer too
    viewed = normalised(run)
    assert viewed == normalised(plain_run)  # the same .rrd with and without --view
    assert rrd_content(got, ignore=IGNORE) == rrd_content(run / "rudder_steps.rrd",
                                                          ignore=IGNORE)
    assert len(viewed["/vars/NAV_HEADING"]) > 1600  # 166 s at 10 Hz: all of it, in the viewer


@pytest.mark.process
@pytest.mark.slow
def test_a_viewer_killed_mid_mission_stops_nothing(tmp_path):
    run = tmp_path / "killed"
    # in real time × 10 (17 s of wall time, however fast the machine): the kill lands mid-way
    launch = Launch("rudder_steps", "--warp", "10", "--seed", SEED, "--view", "web",
                    "--out", str(run))
    try:
        launch.wait_line(launch.err, "launch: t =", timeout=300)
        os.kill(launch.viewer_pid(), signal.SIGKILL)
        result = launch.wait_line(launch.out, "mission rudder_steps", timeout=600)
        rc = launch.proc.wait(timeout=60)  # nothing left to keep open: it ends by itself
    finally:
        launch.stop()
    assert rc == 0 and "finished" in result, (launch.out, launch.err[-20:])
    assert any("the viewer exited during the mission" in ln for ln in launch.err)
    log = load_log(run / "rudder_steps.alog")
    assert log.series["MISSION_DONE"].values[-1] == "true"
    appcasts = [v for v, s in zip(log.series["APPCAST"].values, log.series["APPCAST"].sources,
                                  strict=True) if s == "logger"]
    assert "stopped answering" in appcasts[-1] and "the .alog and .rrd go on" in appcasts[-1]
    # the .rrd is whole: every variable, as many samples as the .alog holds, and its footer
    content = normalised(run)
    assert {e[len("/vars/"):] for e in content if e.startswith("/vars/")} == set(log.series)
    for name in ("NAV_HEADING", "DESIRED_RUDDER", "MISSION_DONE"):
        assert len(content[f"/vars/{name}"]) == len(log.series[name].times), name
    assert has_footer(run / "rudder_steps.rrd")


def gone(pid: int, timeout: float = 15.0) -> bool:
    """True once ``pid`` has exited (or is a zombie waiting for init)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0] == "Z":
                return True
        except FileNotFoundError:
            return True
        time.sleep(0.1)
    return False


@pytest.mark.process
@pytest.mark.slow
def test_ctrl_c_mid_mission_ends_the_launch_and_its_viewer(tmp_path):
    launch = Launch("rudder_steps", "--warp", "10", "--view", "web", "--out", str(tmp_path))
    try:
        launch.wait_line(launch.err, "launch: t =", timeout=300)
        viewer = launch.viewer_pid()
        launch.proc.send_signal(signal.SIGINT)
        rc = launch.proc.wait(timeout=60)  # no second Ctrl-C needed
    finally:
        launch.stop()
    assert rc == 1, (launch.out, launch.err[-20:])  # an unfinished mission
    assert any("interrupted" in ln for ln in launch.out), launch.out
    assert gone(viewer)


@pytest.mark.process
@pytest.mark.slow
def test_a_launcher_killed_leaves_no_viewer(tmp_path):
    launch = Launch("rudder_steps", "--warp", "10", "--view", "web", "--out", str(tmp_path))
    try:
        launch.wait_line(launch.err, "launch: t =", timeout=300)
        viewer = launch.viewer_pid()
        launch.proc.kill()
        launch.proc.wait(timeout=30)
        assert gone(viewer)  # it had asked for SIGTERM when its parent dies
    finally:
        for pid in [int(p.name) for p in Path("/proc").iterdir() if p.name.isdigit()]:
            with contextlib.suppress(OSError):  # the apps the killed launcher left behind
                if f"--config {tmp_path}".encode() in b" ".join(
                        (Path("/proc") / str(pid) / "cmdline").read_bytes().split(b"\0")):
                    os.kill(pid, signal.SIGTERM)


@pytest.mark.process
def test_a_viewer_never_there_is_reported_and_the_run_is_whole(tmp_path):
    url = f"rerun+http://127.0.0.1:{free_port()}/proxy"
    r = auv("launch", "rudder_steps", "--inproc", "--seed", SEED, "--view-url", url,
            "--out", str(tmp_path), timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "--view-url: nothing answers at 127.0.0.1:" in r.stderr
    log = load_log(tmp_path / "rudder_steps.alog")
    assert log.series["MISSION_DONE"].values[-1] == "true"
    first = next(v for v, s in zip(log.series["APPCAST"].values, log.series["APPCAST"].sources,
                                   strict=True) if s == "logger")
    assert f"viewer {url} does not answer" in first  # from the logger's first report on
    assert has_footer(tmp_path / "rudder_steps.rrd")
