"""A logger killed mid-run: whole .alog lines with everything acknowledged; the .rrd still reads.

The writer is ``test_logs_kill_helper.py`` run as a real process (AlogWriter + the logger's
recording, one message to both, then an acknowledgement on stdout).
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bus.logs.alog.read import read_alog
from bus.logs.rrd.layout import has_footer
from bus.logs.rrd.read import read_rrd

HELPER = Path(__file__).with_name("test_logs_kill_helper.py")
RERUN = str(Path(sys.executable).parent / "rerun")
sys.path.insert(0, str(HELPER.parent))
from test_logs_kill_helper import message  # noqa: E402

pytestmark = pytest.mark.process
LINE = re.compile(r"-?\d+\.\d{3} +\S+ +\S+ .* \n")  # a whole line of pLogger's layout


def _start(tmp_path: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, str(HELPER), str(tmp_path), *extra],
                            stdout=subprocess.PIPE, text=True)


def _wait_acks(proc: subprocess.Popen, n: int) -> int:
    last = -1
    for line in proc.stdout:
        last = int(line)
        if last >= n:
            break
    assert last >= n, "the helper stopped before writing enough"
    return last


def _check_alog_lines(path: Path, at_least: int) -> list[str]:
    text = path.read_text()
    assert text.endswith("\n")
    data = [ln + "\n" for ln in text.split("\n")[:-1] if not ln.startswith("%%")]
    assert all(LINE.fullmatch(ln) for ln in data)
    assert len(data) >= at_least
    return data


def _check_messages(log, n: int) -> None:
    """Each variable holds a prefix of what the helper wrote, and together at least n messages."""
    want: dict[str, list] = {}
    for i in range(log.lines + 8):
        name, _t, v, _src = message(i)
        want.setdefault(name, []).append(v)
    assert log.lines >= n
    for name, s in log.series.items():
        vals = want[name][: len(s)]
        if isinstance(vals[0], float):
            np.testing.assert_allclose(s.values, vals, rtol=0, atol=5e-6, err_msg=name)
        else:
            assert list(s.values) == vals


def test_sigkill_leaves_whole_lines_and_a_readable_rrd(tmp_path):
    proc = _start(tmp_path)
    _wait_acks(proc, 400)
    proc.kill()
    rest = proc.stdout.read().split()
    proc.wait(timeout=10)
    acked = int(rest[-1]) + 1 if rest else 401
    _check_alog_lines(tmp_path / "run.alog", acked)
    alog = read_alog(tmp_path / "run.alog")
    assert alog.warnings == [] and alog.lines >= acked
    _check_messages(alog, acked)  # nothing acknowledged is lost

    rrd_path = tmp_path / "run.rrd"
    assert not has_footer(rrd_path)
    rrd = read_rrd(rrd_path)
    assert 0 < rrd.lines <= alog.lines
    assert any("no footer" in w for w in rrd.warnings)
    fixed = tmp_path / "fixed.rrd"
    with open(fixed, "wb") as f:
        res = subprocess.run([RERUN, "rrd", "optimize", str(rrd_path)], stdout=f,
                             stderr=subprocess.PIPE, timeout=120)
    assert res.returncode == 0, res.stderr
    assert has_footer(fixed)
    res = subprocess.run([RERUN, "rrd", "verify", str(fixed)], capture_output=True, timeout=120)
    assert res.returncode == 0, res.stderr
    again = read_rrd(fixed)
    assert again.lines == rrd.lines and again.warnings == []
    _check_messages(again, rrd.lines)


def test_sigterm_with_handler_closes_both_files_completely(tmp_path):
    proc = _start(tmp_path)
    _wait_acks(proc, 300)
    proc.send_signal(signal.SIGTERM)
    rest = proc.stdout.read().split()
    assert proc.wait(timeout=20) == 0
    assert rest[-2] == "closed"
    n = int(rest[-1])
    assert len(_check_alog_lines(tmp_path / "run.alog", n)) == n
    alog = read_alog(tmp_path / "run.alog")
    rrd = read_rrd(tmp_path / "run.rrd")
    assert has_footer(tmp_path / "run.rrd") and rrd.warnings == []
    assert alog.lines == rrd.lines == n
    _check_messages(rrd, n)
    _check_messages(alog, n)
    res = subprocess.run([RERUN, "rrd", "verify", str(tmp_path / "run.rrd")],
                         capture_output=True, timeout=120)
    assert res.returncode == 0, res.stderr


def test_plain_sigterm_without_handler_loses_the_footer(tmp_path):
    """Why the handler matters: the default SIGTERM action kills like SIGKILL."""
    proc = _start(tmp_path, "--no-handler")
    _wait_acks(proc, 100)
    proc.send_signal(signal.SIGTERM)
    proc.stdout.read()
    assert proc.wait(timeout=10) == -signal.SIGTERM
    assert not has_footer(tmp_path / "run.rrd")
    _check_alog_lines(tmp_path / "run.alog", 101)
