"""The logger's live feed to a Rerun viewer (``auv launch --view``), kept apart from its files.

The feed is a recording stream of its own (:class:`apps.logger.recording.Recording` without a
file, same recording id and layout as the ``.rrd``), so the files are written exactly as without
a viewer. A viewer that is not there at the start is never connected to (Rerun's gRPC client
would block the logger for seconds trying); one that stops answering mid-mission is noticed by a
probe thread (a TCP connect to its port every ``probe_s``, wall time: a refused connection
ends the feed at once, silence after ``dead_after_s``), and the feed then stops:
nothing more is sent to it, its stream is closed in a thread of its own (Rerun waits up to 5 s
for a last connection), and :attr:`ViewerFeed.problem` says what happened for the logger's
APPCAST. The mission and the files never wait for a viewer, except for a bounded final flush
(``flush_timeout_s``) of one that still answers.
"""

from __future__ import annotations

import socket
import threading
import time
import urllib.parse

#: Default gRPC port of a Rerun viewer (``rerun+http://127.0.0.1:9876/proxy``).
RERUN_GRPC_PORT = 9876


def viewer_address(url: str) -> tuple[str, int]:
    """Host and TCP port of a Rerun viewer URL (``rerun+http://HOST:PORT/proxy``).

    Raises
    ------
    ValueError
        For a URL Rerun would not take (scheme ``rerun``, ``rerun+http``, ``rerun+https``;
        path ``/proxy``).
    """
    parts = urllib.parse.urlsplit(url)
    if parts.scheme not in ("rerun", "rerun+http", "rerun+https") or not parts.hostname:
        raise ValueError(f"{url!r}: expected a Rerun viewer URL like "
                         f"rerun+http://127.0.0.1:{RERUN_GRPC_PORT}/proxy")
    if parts.path.rstrip("/") != "/proxy":
        raise ValueError(f"{url!r}: a Rerun viewer's URL ends in /proxy")
    default = 443 if parts.scheme == "rerun+https" else RERUN_GRPC_PORT
    return parts.hostname, parts.port or default


def answers(host: str, port: int, timeout_s: float = 1.0) -> bool:
    """True when something accepts a TCP connection on ``host:port`` within ``timeout_s``."""
    return probe(host, port, timeout_s) == "open"


def probe(host: str, port: int, timeout_s: float = 1.0) -> str:
    """``"open"`` (a connection was accepted), ``"refused"`` (nobody listens: the viewer is
    gone) or ``"silent"`` (no answer within ``timeout_s``: busy, or a network in between)."""
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            return "open"
    except ConnectionRefusedError:
        return "refused"
    except OSError:
        return "silent"


class ViewerFeed:
    """Messages to a live Rerun viewer, in the recording's layout, never holding up the caller.

    Parameters
    ----------
    url : str
        The viewer, e.g. ``"rerun+http://127.0.0.1:9876/proxy"``.
    run_id : str
        Recording id and name (the ``.rrd``'s, so the viewer shows the run's name).
    buffer_s : float
        Longest wall time (s) messages wait before they are sent.
    probe_s : float
        Wall time (s) between two probes of the viewer's port.
    dead_after_s : float
        Wall time (s) without an answer after which a silent viewer counts as gone (one that
        refuses the connection counts as gone at once).
    flush_timeout_s : float
        Longest wait (s) of the final flush to a viewer that still answers.
    """

    def __init__(self, url: str, run_id: str, *, buffer_s: float = 0.1, probe_s: float = 0.5,
                 dead_after_s: float = 2.0, flush_timeout_s: float = 10.0) -> None:
        self.url = url
        self.host, self.port = viewer_address(url)
        from apps.logger import recording  # Rerun: not for the launcher's check_config

        self.problem: str | None = None
        self.sent = 0
        self._rec: recording.Recording | None = None
        self._closer: threading.Thread | None = None
        self._stop = threading.Event()
        self._last_answer = time.monotonic()
        self._refused = False
        self.dead_after_s = float(dead_after_s)
        if not answers(self.host, self.port, timeout_s=2.0):
            self.problem = (f"viewer {url} does not answer: no live view "
                            "(the .alog and .rrd are written as usual)")
            return
        self._rec = recording.open(None, run_id, viewer_url=url, buffer_s=buffer_s,
                                   flush_timeout_s=flush_timeout_s)
        self._probe = threading.Thread(target=self._probe_loop, args=(probe_s,),
                                       name="viewer-probe", daemon=True)
        self._probe.start()

    @property
    def streaming(self) -> bool:
        """True while messages go to the viewer."""
        return self._rec is not None

    def _probe_loop(self, every_s: float) -> None:
        while not self._stop.wait(every_s):
            state = probe(self.host, self.port, timeout_s=min(1.0, every_s))
            if state == "open":
                self._last_answer = time.monotonic()
            elif state == "refused":  # nobody listens any more: no need to wait and see
                self._refused = True

    def _check(self, t: float) -> None:
        if self._rec is None or not (
                self._refused or time.monotonic() - self._last_answer > self.dead_after_s):
            return
        rec, self._rec = self._rec, None
        self.problem = (f"viewer {self.url} stopped answering at t = {t:.1f} s: the live view "
                        f"stopped after {self.sent} messages (the .alog and .rrd go on)")
        # Rerun's client waits up to 5 s for a last connection on close: not on our thread,
        # and without waiting for a flush nobody receives
        rec.writer.flush_timeout_s = 0.0
        self._closer = threading.Thread(target=rec.close, name="viewer-close", daemon=True)
        self._closer.start()

    def log_many(self, items: list, t: float) -> None:
        """Send ``(name, t, value, src)`` messages (sim time ``t`` of the latest, s)."""
        self._check(t)
        if self._rec is not None and items:
            self._rec.log_many(items)
            self.sent += len(items)

    def close(self) -> None:
        """Send the rest and close (bounded by ``flush_timeout_s`` for a live viewer, and by
        Rerun's 5 s for one that went away). Idempotent."""
        self._stop.set()
        rec, self._rec = self._rec, None
        if rec is not None:
            rec.close()
            err = rec.writer.flush_error
            if err:
                self.problem = f"viewer {self.url}: the last messages may be missing ({err})"
        if self._closer is not None:
            self._closer.join(timeout=3.0)
