"""Helper process for ``test_logs_kill.py`` (no tests here): a logger that writes until killed.

``python tests/test_logs_kill_helper.py OUT_DIR [--no-handler]`` writes messages to
``OUT_DIR/run.alog`` (:class:`bus.logs.alog.write.AlogWriter`) and ``OUT_DIR/run.rrd``
(:mod:`apps.logger.recording`), as a logger does: each message to both files, then its number on
stdout (an acknowledgement: everything acknowledged must be in the ``.alog``). With the default
SIGTERM handler it closes both files cleanly and prints ``closed N``.
"""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path


def message(i: int) -> tuple[str, float, float | str, str]:
    """The i-th message: (name, t, value, source); a mix of doubles and strings."""
    t = 0.01 * i
    k = i % 4
    if k == 0:
        return "NAV_X", t, 0.5 * i, "sim"
    if k == 1:
        return "NAV_Y", t, -0.25 * i, "sim"
    if k == 2:
        return "NAV_DEPTH", t, 1.0 + 0.001 * i, "sim"
    return "HELM_NOTE", t, f"step {i}, mode=DRIVE a b", "helm:bhv"


def main(argv: list[str]) -> int:
    out = Path(argv[0])
    handler = "--no-handler" not in argv
    from apps.logger import recording
    from bus.logs.alog.write import AlogWriter

    alog = AlogWriter(out / "run.alog", logstart=1.0e9)
    rec = recording.open(out / "run.rrd", "kill-test")

    stop = []

    def on_term(signum: int, frame: object) -> None:
        # Only a flag: the signal may be taken by any thread (rerun runs its own), so a
        # handler that raised could interrupt a message between the two files.
        stop.append(signum)

    if handler:
        signal.signal(signal.SIGTERM, on_term)
    n = 0
    try:
        while not stop:
            # One message goes to both files before the flag is looked at again.
            name, t, value, src = message(n)
            app, _, aux = src.partition(":")
            alog.write(name, t, value, app, aux or None)
            rec.log_message(name, t, value, src)
            sys.stdout.write(f"{n}\n")
            sys.stdout.flush()
            n += 1
            time.sleep(0.0005)
    finally:
        rec.close()
        alog.close()
    sys.stdout.write(f"closed {n}\n")
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
