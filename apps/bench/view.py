"""``auv bench view [NAME]``: does a live viewer slow a mission? Wall times side by side.

One lockstep mission (same seed) flown, in this order, ``--reps`` times each:

- ``none``: no viewer (the baseline);
- ``live``: streaming to a web viewer on 127.0.0.1 (``rerun --serve-web``, started here);
- ``never_there``: ``--view-url`` to a port nobody listens on;
- ``killed``: a viewer killed (SIGKILL) ``--kill-after`` wall seconds into the mission.

For each: the median wall time of the whole launch and of its running part, and the ratio to
the baseline of the same sitting (a loaded machine moves all of them).
"""

from __future__ import annotations

import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

from apps.commands.viewer import start_web
from bus.netconf import free_port

VARIANTS = ("none", "live", "never_there", "killed")


def _fly(name: str, out: Path, seed: int, url: str | None) -> dict:
    cmd = [sys.executable, "-m", "apps.cli", "launch", name, "--lockstep", "--seed", str(seed),
           "--quiet", "--json", "--out", str(out)]
    if url is not None:
        cmd += ["--view-url", url]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: status {p.returncode}\n{p.stderr[-2000:]}")
    return json.loads(p.stdout)


def run_bench(name: str = "rudder_steps", reps: int = 3, kill_after_s: float = 3.0,
              seed: int = 7, progress: bool = True) -> dict:
    """Fly every variant ``reps`` times; returns the figures (wall times in s)."""
    times: dict[str, list[tuple[float, float]]] = {v: [] for v in VARIANTS}
    with tempfile.TemporaryDirectory(prefix="auv-bench-view-") as tmp:
        for rep in range(reps):
            for variant in VARIANTS:
                viewer = start_web() if variant in ("live", "killed") else None
                url = viewer.grpc_url if viewer else (
                    f"rerun+http://127.0.0.1:{free_port()}/proxy"
                    if variant == "never_there" else None)
                timer = None
                if variant == "killed":
                    timer = threading.Timer(kill_after_s, os.killpg,
                                            (viewer.proc.pid, signal.SIGKILL))
                    timer.start()
                try:
                    res = _fly(name, Path(tmp) / f"{variant}-{rep}", seed, url)
                finally:
                    if timer is not None:
                        timer.cancel()
                    if viewer is not None:
                        viewer.stop()
                times[variant].append((res["wall_time_s"], res["run_wall_time_s"]))
                if progress:
                    print(f"bench view: {variant:12s} run {rep + 1}/{reps}: "
                          f"{res['wall_time_s']:.2f} s wall ({res['run_wall_time_s']:.2f} s "
                          "running)", file=sys.stderr, flush=True)
    base = statistics.median(w for w, _ in times["none"])
    base_run = statistics.median(r for _, r in times["none"])
    out: dict = {"mission": name, "reps": reps, "kill_after_s": kill_after_s}
    for v in VARIANTS:
        wall = statistics.median(w for w, _ in times[v])
        run = statistics.median(r for _, r in times[v])
        out[f"{v}_wall_s"] = round(wall, 2)
        out[f"{v}_running_s"] = round(run, 2)
        out[f"{v}_vs_none"] = f"{wall / base:.2f}x whole, {run / base_run:.2f}x running"
    return out
