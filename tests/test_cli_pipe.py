"""``auv`` writing into a pipe whose reader has gone (``auv interface | head``)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from conftest import ROOT

from apps.cli import CLOSED_PIPE_STATUS


@pytest.mark.parametrize("args, status", [
    (("interface",), CLOSED_PIPE_STATUS), (("interface", "--markdown"), CLOSED_PIPE_STATUS),
    (("design", "--gains", "B"), CLOSED_PIPE_STATUS),
    (("--help",), 0),  # argparse itself drops a failed write of its help
])
def test_closed_pipe_ends_quietly(args, status):
    r, w = os.pipe()
    os.close(r)  # the reader is gone before the first write
    try:
        p = subprocess.run([sys.executable, "-m", "apps.cli", *args], stdout=w,
                           stderr=subprocess.PIPE, text=True, cwd=ROOT, timeout=60)
    finally:
        os.close(w)
    assert "Traceback" not in p.stderr and "BrokenPipeError" not in p.stderr, p.stderr
    assert p.stderr == ""
    assert p.returncode == status
