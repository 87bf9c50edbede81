"""Community clocks: real time with a warp factor, and deterministic lockstep.

Real time (MOOS ``MOOSTimeWarp``): community time = (wall − origin) × warp. Lockstep: a
:class:`bus.clock_master.LockstepMaster` advances time in fixed ticks ``t_k = k·dt`` and relays
the apps' posts, so each app sees exactly the mail posted before its tick and two runs with the
same seed give identical message sequences. The protocol (keys under ``auv/<c>/clock/``) is
written out in docs/architecture.md ("The lockstep protocol").

Real time under the launcher: community time 0 must not pass before every app is up (on a busy
machine imports and start-up take longer than any fixed allowance). Each app, once started up,
marks itself ready in the run folder (:func:`mark_ready`) and waits for the origin file
(:func:`wait_origin`); the launcher writes it (:func:`publish_origin`) once every app is ready.
An app started again later finds the file there and joins the running mission.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

from bus import wire


def clear_origin(origin_file: Path) -> Path:
    """Remove the handshake of an earlier run from ``origin_file``'s folder; returns the path."""
    if origin_file.parent.exists():
        for f in origin_file.parent.iterdir():
            f.unlink()
    return origin_file


def mark_ready(origin_file: str | Path, app: str) -> None:
    """Say that ``app`` has started up: ``<name>.ready`` beside the origin file."""
    path = Path(origin_file)
    path.parent.mkdir(parents=True, exist_ok=True)
    (path.parent / f"{app}.ready").write_text(str(time.time()))


def ready_apps(origin_file: str | Path) -> set[str]:
    """Names of the apps that have marked themselves ready (:func:`mark_ready`)."""
    return {p.name[:-6] for p in Path(origin_file).parent.glob("*.ready")}


def publish_origin(origin_file: str | Path, origin: float) -> None:
    """Write the wall-clock epoch of community time 0, atomically (a reader never sees half)."""
    path = Path(origin_file)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(repr(float(origin)))
    os.replace(tmp, path)


def wait_origin(origin_file: str | Path, stop: threading.Event,
                timeout: float = 300.0) -> float | None:
    """The origin the launcher published; None if ``stop`` was set or ``timeout`` (s) ran out."""
    path = Path(origin_file)
    deadline = time.monotonic() + timeout
    while not stop.is_set() and time.monotonic() < deadline:
        try:
            return float(path.read_text())
        except (OSError, ValueError):
            stop.wait(0.01)
    return None


def reliable_publisher(session, key: str):
    """A publisher that never drops (clock messages lost would stall the community)."""
    import zenoh

    return session.declare_publisher(key, express=True,
                                     congestion_control=zenoh.CongestionControl.BLOCK,
                                     reliability=zenoh.Reliability.RELIABLE)


class RealClock:
    """Community time from the wall clock: ``(time.time() - origin) * warp``.

    Parameters
    ----------
    warp:
        Time warp factor (1 = real time), in (0, 1000].
    origin:
        Wall-clock epoch (s) of community time 0; shared by all apps of a run.
    """

    def __init__(self, warp: float = 1.0, origin: float | None = None) -> None:
        if not 0.0 < warp <= 1000.0:
            raise ValueError(f"warp must be in (0, 1000], got {warp}")
        self.warp = float(warp)
        self.origin = time.time() if origin is None else float(origin)

    def now(self) -> float:
        """Community time (s)."""
        return (time.time() - self.origin) * self.warp

    def sleep_until(self, t: float, stop: threading.Event) -> bool:
        """Sleep until community time ``t`` or until ``stop`` is set; True if ``stop`` was set."""
        dt = (t - self.now()) / self.warp
        return stop.wait(dt) if dt > 0 else stop.is_set()


class LockstepFollower:
    """An app's side of the lockstep protocol (see the module docstring).

    Parameters
    ----------
    com:
        The app's open :class:`bus.community.Community`; it receives the tick messages, files
        the relayed frames into its mail and then passes the tick on to this follower.
    community, app:
        Community and app names.
    period:
        The app's iteration period in ticks (≥ 1).
    """

    def __init__(self, com, community: str, app: str, period: int) -> None:
        self.session = com.session
        self.app = app
        self.period = max(1, int(period))
        self.base = f"{wire.PREFIX}/{community}/clock"
        self.t = 0.0
        self.k = -1
        com.add_tick_listener(self._on_tick)
        self._done_pub = reliable_publisher(self.session, f"{self.base}/done/{app}")
        self._started = False
        self._inline: Callable[[], None] | None = None
        self._run_lock = threading.Lock()
        self._halted = False
        self.error: BaseException | None = None
        self._stop: threading.Event | None = None

    def _on_tick(self, k: int, t: float) -> None:
        """Run the app's tick here, on the thread that delivered the tick."""
        if self._inline is None:
            return  # cannot happen: the app announces itself (and gets ticks) in run_inline
        if k == wire.PROBE:  # the master asks whether its ticks reach us: they do
            self.announce(probe=True)
            return
        self._started = True
        if k % self.period != 0:
            return
        with self._run_lock:
            if self._halted:
                return
            self.k, self.t = k, t
            try:
                self._inline()
            except BaseException as exc:  # the main thread re-raises it
                self.error, self._halted = exc, True
                if self._stop is not None:
                    self._stop.set()

    def run_inline(self, body: Callable[[], None], stop: threading.Event,
                   announce_every: float = 0.2, halt_timeout: float = 1.0,
                   after: tuple[threading.Event, Callable[[], None]] | None = None) -> None:
        """Run ``body()`` at each of this app's ticks until ``stop`` is set.

        ``body`` runs on the Zenoh thread that delivers the tick, right after the tick's mail
        is queued, so a tick costs no wake-up of another thread (a tick's work is short; the
        app has nothing else to do meanwhile). ``self.k`` and ``self.t`` hold the tick. This
        thread announces the app until the first tick, then waits for ``stop``; on return no
        ``body`` is running or will run (unless one has been stuck for ``halt_timeout`` s,
        which is reported on stderr). An exception raised by ``body`` is re-raised here.

        A body's only network call is the put of its frame, to the master: one small express
        message per tick, which Zenoh's queue of that link always has room for, so the put
        does not wait for the Zenoh thread it runs on.

        ``after = (event, fn)``: this thread calls ``fn()`` whenever ``event`` is set (by
        ``body``, for work after its frame is sent).
        """
        self._stop = stop
        self._inline = body
        last_announce = 0.0
        while not stop.is_set():
            if not self._started and time.monotonic() - last_announce > announce_every:
                self.announce()
                last_announce = time.monotonic()
            if after is None:
                stop.wait(0.05)
            elif after[0].wait(0.05):
                after[0].clear()
                after[1]()
        if self._run_lock.acquire(timeout=halt_timeout):
            self._halted = True
            self._run_lock.release()
        else:
            self._halted = True
            print(f"{self.app}: warning: a tick still running {halt_timeout} s after the stop",
                  file=sys.stderr, flush=True)
        if self.error is not None:
            raise self.error

    @property
    def started(self) -> bool:
        """True once the first tick has arrived."""
        return self._started

    def announce(self, probe: bool = False) -> None:
        """Put ``ready/<app>`` with this app's period (repeated until the first tick), with
        ``"probe": true`` in answer to the master's probe on this app's tick key."""
        import zenoh

        ready = {"period": self.period, **({"probe": True} if probe else {})}
        self.session.put(f"{self.base}/ready/{self.app}", json.dumps(ready),
                         congestion_control=zenoh.CongestionControl.BLOCK)

    def finish(self, frame: list[bytes] = ()) -> None:
        """Put this app's end-of-tick marker: the frame of its posts of this tick."""
        self._done_pub.put(wire.encode_frame(self.k, list(frame)))

    def close(self) -> None:
        """Undeclare the publisher."""
        with contextlib.suppress(Exception):
            self._done_pub.undeclare()
