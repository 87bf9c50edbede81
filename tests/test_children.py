"""bus.children.terminate: SIGTERM, then SIGKILL after the timeout; a whole group if asked."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

from bus.children import terminate

IGNORES_TERM = "import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); " \
               "print('ready', flush=True); time.sleep(60)"


def test_a_child_that_stops_on_sigterm_gives_its_status():
    p = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    assert terminate(p) == -signal.SIGTERM
    assert terminate(p) == -signal.SIGTERM  # already gone: nothing sent, same status
    assert terminate(None) is None


def test_a_child_ignoring_sigterm_is_killed_after_the_timeout():
    p = subprocess.Popen([sys.executable, "-c", IGNORES_TERM], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    t0 = time.monotonic()
    assert terminate(p, timeout=0.5) == -signal.SIGKILL
    assert time.monotonic() - t0 >= 0.5


def test_group_reaches_the_grandchildren():
    code = ("import subprocess, sys, time; "
            f"c = subprocess.Popen([sys.executable, '-c', {IGNORES_TERM!r}]); "
            "print(c.pid, flush=True); time.sleep(60)")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                         start_new_session=True)
    grandchild = int(p.stdout.readline())
    terminate(p, timeout=0.5, group=True)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            with open(f"/proc/{grandchild}/stat") as f:
                if f.read().rsplit(")", 1)[1].split()[0] == "Z":
                    break  # a zombie of init: it is dead
        except FileNotFoundError:
            break
        time.sleep(0.05)
    else:
        raise AssertionError("the grandchild survived the group's SIGKILL")
