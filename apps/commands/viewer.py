"""The Rerun viewer as a child process, for ``auv replay`` and ``auv launch --view``.

- :func:`start_web`: ``rerun --serve-web`` bound to 127.0.0.1 (the ``rerun`` CLI binds 0.0.0.0
  unless told otherwise): a gRPC proxy the logger streams to, which buffers everything it gets
  (up to ``--server-memory-limit``, here a quarter of the machine's memory) for the browsers that
  connect, and the web viewer's page. :attr:`Viewer.page_url` is what a browser opens.
- :func:`start_native`: the native viewer, which listens for the logger on its own gRPC port;
  it needs a display (:func:`display`).

Each runs in its own process group, so that :meth:`Viewer.stop` (SIGTERM, then SIGKILL after
5 s) ends the viewer and whatever it started. Both print their chatter to our stderr: stdout is
left for the URL.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
import urllib.parse
from dataclasses import dataclass

from apps.errors import UsageError
from apps.logger.viewer import answers, viewer_address
from bus.children import terminate
from bus.netconf import free_port

HOST = "127.0.0.1"
#: What the web viewer's gRPC proxy may hold for late browsers before it drops the oldest data.
SERVER_MEMORY_LIMIT = "25%"


def wait_listening(port: int, proc: subprocess.Popen, timeout: float) -> bool:
    """Wait until something listens on ``127.0.0.1:port``; False if ``proc`` exits first or
    ``timeout`` (s) passes."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            return False
        if answers(HOST, port, timeout_s=0.2):
            return True
        time.sleep(0.05)
    return False


def stop_process(proc: subprocess.Popen) -> None:
    """Stop a process group started with ``start_new_session`` (SIGTERM, SIGKILL after 5 s)."""
    terminate(proc, 5.0, group=True)


def page_url(web_port: int, data_url: str) -> str:
    """URL of the web viewer's page, pointing it at ``data_url`` (a recording's HTTP URL or a
    gRPC proxy's ``rerun+http://…/proxy``)."""
    return f"http://{HOST}:{web_port}/?url={urllib.parse.quote(data_url, safe='')}"


def display() -> str | None:
    """The display a native viewer would open its window on, or None (no X11/Wayland here)."""
    if sys.platform in ("darwin", "win32"):
        return sys.platform
    return os.environ.get("WAYLAND_DISPLAY") or os.environ.get("DISPLAY") or None


def rerun_cmd(*args: str) -> list[str]:
    """The ``rerun`` binary (``$RERUN_CLI_PATH`` overrides it) with ``args``."""
    from bus.logs.rrd.layout import rerun_binary

    return [rerun_binary(), *args]


@dataclass
class Viewer:
    """A running viewer: its process, where the logger streams to, where a browser looks."""

    kind: str
    proc: subprocess.Popen
    grpc_url: str
    page_url: str | None = None

    def alive(self) -> bool:
        """True while the viewer process runs."""
        return self.proc.poll() is None

    def stop(self) -> None:
        """Stop the viewer (idempotent)."""
        stop_process(self.proc)


def _die_with_parent() -> None:
    """In the child before exec (Linux): SIGTERM when the process that started it dies, so that
    a launcher killed with SIGKILL leaves no viewer behind."""
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def _started(kind: str, cmd: list[str], port: int, timeout: float) -> subprocess.Popen:
    proc = subprocess.Popen(cmd, stdout=2, stdin=subprocess.DEVNULL, start_new_session=True,
                            preexec_fn=_die_with_parent if sys.platform == "linux" else None)
    if not wait_listening(port, proc, timeout):
        stop_process(proc)
        raise UsageError(f"--view {kind}: the Rerun viewer did not start within {timeout:g} s "
                         f"(status {proc.poll()}; {' '.join(cmd)})")
    return proc


def start_web(timeout: float = 30.0, web_port: int = 0, grpc_port: int = 0) -> Viewer:
    """Start ``rerun --serve-web`` on 127.0.0.1 and wait until both ports listen.

    Raises
    ------
    UsageError
        When the viewer does not listen within ``timeout`` (s).
    """
    grpc_port = grpc_port or free_port()
    web_port = web_port or free_port()
    cmd = rerun_cmd("--serve-web", "--bind", HOST, "--port", str(grpc_port),
                    "--web-viewer-port", str(web_port),
                    "--server-memory-limit", SERVER_MEMORY_LIMIT)
    proc = _started("web", cmd, grpc_port, timeout)
    if not wait_listening(web_port, proc, timeout):
        stop_process(proc)
        raise UsageError(f"--view web: the web viewer's page did not listen on {HOST}:{web_port}")
    grpc_url = f"rerun+http://{HOST}:{grpc_port}/proxy"
    return Viewer("web", proc, grpc_url, page_url(web_port, grpc_url))


def start_native(timeout: float = 30.0, grpc_port: int = 0) -> Viewer:
    """Start the native viewer (it needs a display) listening for the logger on 127.0.0.1.

    Raises
    ------
    UsageError
        Without a display, or when the viewer does not listen within ``timeout`` (s).
    """
    if display() is None:
        raise UsageError("--view native: no display here ($DISPLAY and $WAYLAND_DISPLAY are "
                         "unset): use --view web and open the printed URL in a browser (over "
                         "ssh: ssh -L PORT:127.0.0.1:PORT for the page and the data ports)")
    grpc_port = grpc_port or free_port()
    cmd = rerun_cmd("--bind", HOST, "--port", str(grpc_port), "--expect-data-soon")
    return Viewer("native", _started("native", cmd, grpc_port, timeout),
                  f"rerun+http://{HOST}:{grpc_port}/proxy")


def open_view(view: str | None, view_url: str | None, say,
              url_out) -> tuple[Viewer | None, str | None]:
    """``auv launch``'s ``--view KIND`` / ``--view-url URL``: the viewer started (or None) and
    the URL the logger streams to (or None: no live view).

    The page's URL (web) is printed on ``url_out`` before the mission starts.

    Raises
    ------
    UsageError
        A URL Rerun would not take; no display for ``native``; a viewer that does not start.
    """
    if view_url is not None:
        try:
            host, port = viewer_address(view_url)
        except ValueError as exc:
            raise UsageError(f"--view-url: {exc}") from None
        if not answers(host, port, timeout_s=2.0):
            say(f"--view-url: nothing answers at {host}:{port} yet: the mission flies and is "
                "logged; the logger reports the viewer in APPCAST")
        return None, view_url
    if view is None:
        return None, None
    kind = view if view != "auto" else ("native" if display() else "web")
    if view == "auto" and kind == "web":
        say("--view: no display here: serving the web viewer")
    viewer = start_native() if kind == "native" else start_web()
    if viewer.page_url:
        print(f"view: {viewer.page_url}", file=url_out, flush=True)
    else:
        say(f"view: the native viewer listens on {viewer.grpc_url}")
    return viewer, viewer.grpc_url


def keep_open(viewer: Viewer | None, rc: int, say, interrupted: bool = False) -> int:
    """After the mission: keep the viewer open until Ctrl-C/SIGTERM (web) or until its window
    closes (native), then stop it; returns the mission's exit status ``rc``. A mission that was
    itself interrupted (Ctrl-C, SIGTERM) stops the viewer at once."""
    if viewer is None:
        return rc
    if interrupted:
        viewer.stop()
        return rc
    if not viewer.alive():
        hint = (" (its window could not open: no usable graphics driver? its own message is "
                "above; --view web needs none)" if viewer.kind == "native"
                and viewer.proc.returncode else "")
        say(f"view: the viewer exited during the mission (status {viewer.proc.returncode})"
            f"{hint}; the logs are complete")
        return rc

    class _Stop(Exception):
        pass

    def _raise(signum, frame):
        raise _Stop

    old = {s: signal.signal(s, _raise) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        if viewer.kind == "web":
            say(f"view: still serving {viewer.page_url} — Ctrl-C to stop")
        else:
            say("view: close the viewer's window to finish")
        viewer.proc.wait()
    except _Stop:
        pass
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        viewer.stop()
    return rc
