"""``auv bench bus``: latency, throughput and burst loss between two processes on loopback.

The bench starts an echo process (``python -m apps.bench.bus --echo``) in a fresh community on
a free port and measures, with the system-wide monotonic clock (``CLOCK_MONOTONIC`` is shared by all
processes, so one-way times are measured directly, not halved round trips):

- **latency**: ``round_trips`` ping–pong exchanges of one double (PING → PONG); every leg's
  one-way time from ``notify`` in one process to the mail callback in the other;
- **throughput**: 50,000 doubles posted as fast as possible, received-count / elapsed;
- **burst**: ``burst`` doubles posted back to back; lost = posted − received;
- **the MOOS baseline**: the same ping-pong between two C++ libMOOS clients through a real
  MOOSDB, after each latency draw (:mod:`apps.bench.moos_baseline`).

Publishers use reliable transport with blocking congestion control, so a burst is throttled by
the receiver rather than dropped.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import threading
import time
import uuid

from bus.argtypes import PORT
from bus.children import terminate
from bus.community import Community
from bus.netconf import free_port


def percentile(xs: list[float], q: float) -> float:
    """The nearest-rank ``q``-th percentile (0–100) of ``xs``, a sample of it; NaN when empty."""
    s = sorted(xs)
    if not s:
        return float("nan")
    i = min(len(s) - 1, max(0, round(q / 100.0 * (len(s) - 1))))
    return s[i]


def echo_main(community: str, port: int) -> int:
    """The echo side: answer PING with PONG, count THRU/BURST messages, report on request."""
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    sys.setswitchinterval(0.0005)
    lat: list[float] = []
    counts = {"THRU": 0, "BURST": 0}
    first_last = {"THRU": [0, 0], "BURST": [0, 0]}
    with Community("echo", community, port=port) as c:

        def on_ping(m) -> None:
            now = time.monotonic_ns()
            lat.append((now - int(m.value)) / 1000.0)
            c.notify("PONG", float(time.monotonic_ns()))

        def on_count(m) -> None:
            now = time.monotonic_ns()
            fl = first_last[m.name]
            if counts[m.name] == 0:
                fl[0] = now
            fl[1] = now
            counts[m.name] += 1

        def on_report(m) -> None:
            c.notify("BENCH_RESULT", json.dumps({
                "lat_us": lat, "counts": counts, "first_last_ns": first_last}))

        c.register("PING", callback=on_ping, history=False)
        c.register("THRU", callback=on_count, history=False)
        c.register("BURST", callback=on_count, history=False)
        c.register("REPORT", callback=on_report, history=False)
        c.notify("ECHO_READY", 1.0)
        stop.wait()
    return 0


def run_bench(round_trips: int = 5000, burst: int = 100_000, throughput_msgs: int = 50_000,
              progress: bool = True, placements: int = 3, moos: bool = True,
              moos_bin: str | None = None) -> dict[str, float]:
    """Measure with the OS placing the two processes (the headline figures), and with both
    pinned to one core (``*_one_core``: the same work without cross-core wake-ups, which on
    this 2-vCPU VM cost 30–100 µs per message); beside them the MOOS baseline.

    Where the OS puts the two processes' threads is a draw that moves the median by tens of
    µs, so the latency is measured with ``placements`` fresh echo processes and the one-way
    samples of all of them are pooled for ``p50_us``/``p90_us``/``p99_us``/``max_us``; each
    draw's median is in ``p50_us_runs``. Throughput and burst come from the first.

    With ``moos``, each draw is followed by the same ping-pong between two C++ libMOOS clients
    through a real MOOSDB (:mod:`apps.bench.moos_baseline`; the MOOSDB as ``auv bench moos``
    finds it), pooled the same way: ``moos_p50_us``…, ``moos_p50_us_runs`` and
    ``p50_over_moos`` (our p50 / MOOS's). Where there is no MOOSDB, ``moos`` says why.

    Returns the keys of :func:`measure` plus ``p50_us_runs``, ``p50_us_one_core``,
    ``p99_us_one_core`` and the MOOS keys.
    """
    from apps.bench import moos_baseline

    def say(text: str) -> None:
        if progress:
            print(f"bench bus: {text}", file=sys.stderr, flush=True)

    moosdb, why = None, ""
    if moos:
        try:
            moosdb = moos_baseline.find_moosdb(moos_bin, say)
            moos_baseline.build_pingpong(moosdb)
        except RuntimeError as exc:
            moosdb, why = None, str(exc)
    moos_samples: list[float] = []
    moos_runs: list[float] = []

    def moos_draw() -> None:
        if moosdb is not None:
            say("the MOOS baseline (C++ libMOOS client -> MOOSDB -> client)")
            more = moos_baseline.measure_moos(moosdb, round_trips)
            moos_samples.extend(more)
            moos_runs.append(round(percentile(more, 50), 1))

    res = measure(round_trips, burst, throughput_msgs, progress)
    pooled, runs = list(res.pop("_samples")), [res["p50_us"]]
    moos_draw()
    for _ in range(max(0, placements - 1)):
        more = measure(round_trips, 1000, 1000, progress)["_samples"]
        pooled += more
        runs.append(round(percentile(more, 50), 1))
        moos_draw()
    res.update({"p50_us": round(percentile(pooled, 50), 1),
                "p90_us": round(percentile(pooled, 90), 1),
                "p99_us": round(percentile(pooled, 99), 1),
                "max_us": round(max(pooled), 1), "latency_samples": len(pooled),
                "p50_us_runs": runs})
    if hasattr(os, "sched_setaffinity"):
        saved = os.sched_getaffinity(0)
        try:
            os.sched_setaffinity(0, {min(saved)})
            one = measure(round_trips, 1000, 1000, progress)
            one.pop("_samples")
        finally:
            os.sched_setaffinity(0, saved)
        res["p50_us_one_core"] = one["p50_us"]
        res["p99_us_one_core"] = one["p99_us"]
    if moos_samples:
        res.update({"moos_p50_us": round(percentile(moos_samples, 50), 1),
                    "moos_p90_us": round(percentile(moos_samples, 90), 1),
                    "moos_p99_us": round(percentile(moos_samples, 99), 1),
                    "moos_p50_us_runs": moos_runs,
                    "p50_over_moos": round(res["p50_us"] / percentile(moos_samples, 50), 2)})
    else:
        res["moos"] = f"not measured: {why}" if moos else "not measured (--no-moos)"
    return res


def measure(round_trips: int = 5000, burst: int = 100_000, throughput_msgs: int = 50_000,
            progress: bool = True) -> dict[str, float]:
    """Run the three measurements; returns ``p50_us``, ``p99_us``, ``msgs_per_s``, ``burst_sent``,
    ``burst_lost`` and more.

    Parameters
    ----------
    round_trips:
        Ping–pong exchanges (two one-way samples each).
    burst:
        Messages in the unthrottled burst.
    throughput_msgs:
        Messages in the throughput run.
    progress:
        Print progress to stderr.
    """
    community, port = "bench" + uuid.uuid4().hex[:8], free_port()

    def say(text: str) -> None:
        if progress:
            print(f"bench bus: {text}", file=sys.stderr, flush=True)

    sys.setswitchinterval(0.0005)
    env = {**os.environ}
    echo = subprocess.Popen([sys.executable, "-m", "apps.bench.bus", "--echo", "--community",
                             community, "--port", str(port)], env=env)
    try:
        with Community("bench", community, port=port + 0) as c:
            ready = threading.Event()
            back: list[float] = []
            result: list[dict] = []

            chain = {"left": 0}
            done = threading.Event()

            def on_pong(m) -> None:
                back.append((time.monotonic_ns() - int(m.value)) / 1000.0)
                # the next ping leaves from this callback: the exchange runs on the network
                # threads alone, as a controller answering navigation would
                chain["left"] -= 1
                if chain["left"] > 0:
                    c.notify("PING", float(time.monotonic_ns()))
                else:
                    done.set()

            c.register("ECHO_READY", callback=lambda m: ready.set())
            c.register("PONG", callback=on_pong, history=False)
            c.register("BENCH_RESULT", callback=lambda m: result.append(json.loads(m.value)),
                       history=False)
            if not ready.wait(15):
                raise RuntimeError("echo process did not start")
            time.sleep(0.3)
            say(f"latency: {round_trips} round trips")
            lost_rt = 0
            for n in (200, round_trips):  # warm-up, then the measured chain
                back.clear()
                chain["left"] = n
                done.clear()
                c.notify("PING", float(time.monotonic_ns()))
                if not done.wait(60):
                    lost_rt = chain["left"]
            say(f"throughput: {throughput_msgs} messages")
            for i in range(throughput_msgs):
                c.notify("THRU", float(i))
            say(f"burst: {burst} messages")
            for i in range(burst):
                c.notify("BURST", float(i))
            # wait until the counts stop growing
            last = None
            for _ in range(100):
                result.clear()
                c.notify("REPORT", 1.0)
                t0 = time.monotonic()
                while not result and time.monotonic() - t0 < 2:
                    time.sleep(0.01)
                if result and result[-1]["counts"] == last:
                    break
                last = result[-1]["counts"] if result else None
                time.sleep(0.2)
            r = result[-1]
    finally:
        terminate(echo)
    one_way = r["lat_us"][-round_trips:] + back
    fl = r["first_last_ns"]["THRU"]
    thru_s = max((fl[1] - fl[0]) / 1e9, 1e-9)
    return {
        "p50_us": round(percentile(one_way, 50), 1),
        "p90_us": round(percentile(one_way, 90), 1),
        "p99_us": round(percentile(one_way, 99), 1),
        "max_us": round(max(one_way), 1),
        "latency_samples": len(one_way),
        "round_trips_lost": lost_rt,
        "msgs_per_s": round(r["counts"]["THRU"] / thru_s),
        "throughput_received": r["counts"]["THRU"],
        "burst_sent": burst,
        "burst_lost": burst - r["counts"]["BURST"],
        "_samples": one_way,  # for pooling (removed by run_bench)
    }


def main(argv: list[str] | None = None) -> int:
    """``python -m apps.bench.bus --echo``: the echo side of the benchmark."""
    p = argparse.ArgumentParser(prog="python -m apps.bench.bus")
    p.add_argument("--echo", action="store_true")
    p.add_argument("--community", required=True)
    p.add_argument("--port", type=PORT, required=True)
    a = p.parse_args(argv)
    return echo_main(a.community, a.port)


if __name__ == "__main__":
    raise SystemExit(main())
