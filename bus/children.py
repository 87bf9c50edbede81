"""Stopping a child process the way every launcher here does: SIGTERM, then SIGKILL.

Used by the viewer (``auv replay``, ``auv launch --view``), the benchmarks that start their own
processes, the tests and the tools. The launcher's own shutdown (every app at once, the logger
last) is in :mod:`apps.launch.launcher`.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess


def terminate(proc: subprocess.Popen | None, timeout: float = 5.0, *,
              group: bool = False) -> int | None:
    """Stop ``proc`` with SIGTERM, then SIGKILL if it has not exited within ``timeout`` (s).

    Parameters
    ----------
    proc : subprocess.Popen or None
        The child (None or one that has exited: nothing to do).
    timeout : float
        Seconds it is given to exit after SIGTERM.
    group : bool
        Signal its whole process group (a child started with ``start_new_session=True`` and
        whatever it started).

    Returns
    -------
    int or None
        Its exit status (None for ``proc=None``).
    """
    if proc is None:
        return None
    if proc.poll() is not None:
        return proc.returncode

    def send(sig: int) -> None:
        with contextlib.suppress(ProcessLookupError):
            if group:
                os.killpg(proc.pid, sig)
            else:
                proc.send_signal(sig)

    send(signal.SIGTERM)
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        send(signal.SIGKILL)
        return proc.wait()
