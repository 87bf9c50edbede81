"""``auv replay``: --save for real, the viewer path with a stand-in viewer, --web headless."""

from __future__ import annotations

import contextlib
import select
import signal
import subprocess
import sys
import urllib.parse
import urllib.request
from pathlib import Path

import pytest
from alogs import write_alog

from apps.cli import main
from bus.logs import load_log
from bus.logs.rrd.layout import has_footer
from bus.logs.rrd.read import read_rrd
from bus.logs.types import Message

SHARED = Path(__file__).parents[1] / ".." / "shared"
REAL = SHARED / "data" / "alog" / "pearl_square_2021-08-04.alog"
needs_real = pytest.mark.skipif(not REAL.exists(), reason=f"shared real log not found at {REAL}")
RERUN = str(Path(sys.executable).parent / "rerun")


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def _small(tmp_path: Path, n: int = 200) -> Path:
    p = tmp_path / "run.alog"
    msgs = []
    for i in range(n):
        t = 0.1 * i
        msgs += [Message(t, "NAV_X", 0.5 * i, "sim"), Message(t, "NAV_Y", 0.1 * i, "sim"),
                 Message(t, "NAV_HEADING", (3.0 * i) % 360, "sim")]
    msgs.append(Message(5.0, "SYSID_STEP", "plane=yaw,delta=-10", "helm"))
    write_alog(p, msgs, logstart=0.0)
    return p


@pytest.fixture
def fake_viewer(tmp_path, monkeypatch):
    """A stand-in ``rerun`` (via $RERUN_CLI_PATH) that records its arguments and the file."""
    script = tmp_path / "fake_rerun.sh"
    mark = tmp_path / "viewer_args.txt"
    script.write_text(f'#!/bin/sh\necho "$@" > {mark}\ncp "$1" {tmp_path}/seen.rrd\n'
                      'exit "${FAKE_RC:-0}"\n')
    script.chmod(0o755)
    monkeypatch.setenv("RERUN_CLI_PATH", str(script))
    return mark


@needs_real
def test_save_converts_the_real_log_without_opening_anything(tmp_path, capsys, fake_viewer):
    out = tmp_path / "pearl.rrd"
    rc, _, err = _run(capsys, "replay", str(REAL), "--save", str(out))
    assert rc == 0 and f"wrote {out}" in err
    assert not fake_viewer.exists(), "--save must not start a viewer"
    assert has_footer(out)
    res = subprocess.run([RERUN, "rrd", "verify", str(out)], capture_output=True, timeout=120)
    assert res.returncode == 0, res.stderr
    back, log = read_rrd(out), load_log(REAL)
    assert {n: len(s) for n, s in back.series.items()} == {n: len(s) for n, s in log.series.items()}
    # a .rrd given to --save is copied as it is
    rc, _, _ = _run(capsys, "replay", str(out), "--save", str(tmp_path / "copy.rrd"))
    assert rc == 0 and (tmp_path / "copy.rrd").read_bytes() == out.read_bytes()


def test_viewer_gets_a_converted_file_that_is_removed_afterwards(tmp_path, capsys, fake_viewer):
    p = _small(tmp_path)
    rc, _, _ = _run(capsys, "replay", str(p))
    assert rc == 0
    args = fake_viewer.read_text().split()
    assert len(args) == 1 and args[0].endswith("run.rrd")
    assert not Path(args[0]).exists(), "the temporary conversion is removed"
    seen = read_rrd(tmp_path / "seen.rrd")
    assert len(seen["NAV_X"]) == 200 and seen["SYSID_STEP"].values[0] == "plane=yaw,delta=-10"


def test_viewer_failure_is_reported(tmp_path, capsys, fake_viewer, monkeypatch):
    monkeypatch.setenv("FAKE_RC", "3")
    rc, _, err = _run(capsys, "replay", str(_small(tmp_path)))
    assert rc == 1 and "status 3" in err and "--web" in err


def test_bad_arguments_exit_2(tmp_path, capsys):
    rc, _, err = _run(capsys, "replay", str(tmp_path / "none.alog"))
    assert rc == 2 and "none.alog: no such file" in err
    p = _small(tmp_path)
    rc, _, err = _run(capsys, "replay", str(p), "--web", "--save", str(tmp_path / "o.rrd"))
    assert rc == 2 and "--save" in err
    rc, _, err = _run(capsys, "replay", str(p), "--save", str(p))
    assert rc == 2 and "input file" in err
    bad = tmp_path / "bad.alog"
    bad.write_text("not a log\n")
    rc, _, err = _run(capsys, "replay", str(bad), "--save", str(tmp_path / "o.rrd"))
    assert rc == 2 and "bad.alog:1" in err


def _listeners(port: int) -> set[str]:
    """Local addresses (hex, as in /proc/net/tcp*) listening on a port."""
    found = set()
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        with contextlib.suppress(FileNotFoundError), open(name) as f:
            for row in f.read().splitlines()[1:]:
                local, state = row.split()[1], row.split()[3]
                addr, p = local.split(":")
                if state == "0A" and int(p, 16) == port:
                    found.add(addr)
    return found


@pytest.mark.process
def test_web_serves_on_loopback_only_prints_url_and_stops(tmp_path):
    log = _small(tmp_path)
    proc = subprocess.Popen([sys.executable, "-m", "apps.cli", "replay", str(log), "--web"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 60)
        assert ready, "no URL printed"
        url = proc.stdout.readline().strip()
        parts = urllib.parse.urlparse(url)
        assert parts.scheme == "http" and parts.hostname == "127.0.0.1"
        data_url = urllib.parse.parse_qs(parts.query)["url"][0]
        data = urllib.parse.urlparse(data_url)
        # the finished recording is served as a file (a recording, not a live stream)
        assert data.scheme == "http" and data.hostname == "127.0.0.1"
        assert data.path == "/run.rrd"
        for port in (parts.port, data.port):
            assert _listeners(port) == {"0100007F"}, f"port {port} must bind 127.0.0.1 only"
        with urllib.request.urlopen(url, timeout=10) as r:
            assert r.status == 200
        got = tmp_path / "got.rrd"
        with urllib.request.urlopen(data_url, timeout=30) as r:
            assert r.headers["Access-Control-Allow-Origin"] == "*"  # the viewer's page fetches it
            got.write_bytes(r.read())
        assert read_rrd(got).lines == 601  # 3 × 200 NAV values + 1 SYSID_STEP
        with pytest.raises(urllib.error.HTTPError, match="404"):
            urllib.request.urlopen(data_url.replace("run.rrd", "other.rrd"), timeout=10)
    finally:
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(timeout=20)
    assert rc == 0
    for port in (parts.port, data.port):
        assert _listeners(port) == set(), "the viewer server stopped with auv replay"
