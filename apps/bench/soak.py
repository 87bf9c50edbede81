"""The soak benchmark behind ``auv bench soak``: hours of lockstep mission with every app.

It flies ``straight_run`` (heading changes every 10 minutes so that every loop works) for the
given mission time, samples each app's resident memory (``/proc/<pid>/status``) while it runs,
then compares the logged message count with what each app says it posted (its final status
line) and lists the warnings the apps raised.
"""

from __future__ import annotations

import json
import re
import sys
import tempfile
import threading
import time
from pathlib import Path


def _rss_kib(pid: int) -> int | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def run_soak(hours: float = 2.0) -> dict:
    """Run the soak; returns the figures (see the module docstring)."""
    from apps.launch.launcher import launch
    from apps.launch.mission import load_mission
    from bus.logs import load_log

    total = hours * 3600.0
    legs = []
    n = max(1, int(total // 600))
    for i in range(n):
        legs.append(f"{{leg: hold, heading_deg: {280 if i % 2 == 0 else 300}, depth_m: 4, "
                    f"thrust_pct: 58, duration_s: {total / n:g}}}")
    mission = load_mission("straight_run", [f"apps.helm.plan=[{', '.join(legs)}]",
                                            "clock.mode=lockstep",
                                            f"timeout_s={total + 600:g}"])
    with tempfile.TemporaryDirectory(prefix="auv-soak-") as d:
        run = Path(d) / "run"
        samples: dict[str, list[tuple[float, int]]] = {}
        stop = threading.Event()

        def sample() -> None:
            t0 = time.monotonic()
            while not stop.wait(2.0):
                try:
                    pids = json.loads((run / "pids.json").read_text())
                except (OSError, ValueError):
                    continue
                for name, pid in pids.items():
                    rss = _rss_kib(pid)
                    if rss is not None:
                        samples.setdefault(name, []).append((time.monotonic() - t0, rss))

        th = threading.Thread(target=sample, daemon=True)
        th.start()
        res = launch(mission, run, progress=lambda s: print(s, file=sys.stderr))
        stop.set()
        log = load_log(run / f"{mission.name}.alog")
        logged: dict[str, int] = {}
        for name in log.names():
            for src in log[name].sources.tolist():
                logged[src] = logged.get(src, 0) + 1
        posted, warnings = {}, {}
        for a in mission.apps:
            text = (run / f"{a.name}.log").read_text()
            m = re.search(rf"{a.name}: stopped at .* posted (\d+),", text)
            posted[a.name] = int(m.group(1)) if m else None
            warnings[a.name] = [ln for ln in text.splitlines() if ": warning: " in ln]
    growth = {}
    for name, xs in samples.items():
        # from the end of start-up (the first 10 % of the run: imports, model, first mail)
        # to the end: medians of the second and the last tenth of the samples
        if len(xs) >= 20:
            k = len(xs) // 10
            first = sorted(r for _t, r in xs[k:2 * k])[k // 2]
            last = sorted(r for _t, r in xs[-k:])[k // 2]
            growth[name] = round(100.0 * (last - first) / first, 1)
    apps = [a.name for a in mission.apps if a.kind != "logger"]
    return {
        "mission_hours": hours, "ended": res.ended, "sim_time_s": round(res.sim_time, 1),
        "wall_time_s": round(res.wall_time, 1),
        "logged_equals_posted": all(logged.get(a) == posted[a] for a in apps),
        "posted": posted, "logged": {a: logged.get(a, 0) for a in posted},
        "memory_growth_pct": growth,
        "rss_kib_last": {n: xs[-1][1] for n, xs in samples.items() if xs},
        "rss_kib_series": {n: [r for _t, r in xs[:: max(1, len(xs) // 12)]]
                           for n, xs in samples.items()},
        "warnings": {n: w[:5] for n, w in warnings.items() if w},
    }
