"""``auv bench moos``: what the MOOS bridge costs, beside the MOOS baseline in the same run.

One MOOS client (:class:`bus.moos.client.MoosClient`, in this process) posts doubles, each its
``CLOCK_MONOTONIC`` in ns, to a real MOOSDB; two receiver processes take every one: a MOOS
client registered at the MOOSDB (the **baseline**) and a Zenoh app in the community of a MOOS
bridge (the **bridge** path). Phases, after an unmeasured warm-up: ``rate_hz`` messages a second
for ``count`` messages, twice (the baseline client served before the bridge, ``*_db_first``, and
after it, ``*_db_second``; ``bridge_adds_p50_us`` is their mean), then a burst of ``burst``
messages back to back; loss = posted − received. Why it is measured so: docs/moos.md ("``auv
bench moos``").

The MOOSDB comes from ``--moos-bin DIR``, else ``MOOSDB`` on the PATH, else the
``build-moosdb`` script of ``../shared/tools`` beside this clone (built once, then cached).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from pathlib import Path

from apps.bench.bus import percentile
from apps.bench.moos_baseline import ROOT, find_moosdb
from apps.errors import UsageError
from bus.argtypes import PORT
from bus.children import terminate
from bus.netconf import free_port


# -- the receivers (each its own process) ---------------------------------------------------
def _receive(kind: str, args: argparse.Namespace) -> int:
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    sys.setswitchinterval(0.0005)
    lat: dict[str, list[float]] = {n: [] for n in ("BENCH_WARM", "BENCH_RATE_A",
                                                   "BENCH_RATE_B", "BENCH_BURST")}

    def record(name: str, value: float, now: int) -> None:
        lat[name].append((now - value) / 1000.0)

    if kind == "moos":
        from bus.moos.client import MoosClient

        def on_mail(msgs) -> None:
            now = time.monotonic_ns()
            for m in msgs:
                if m.key in lat:
                    record(m.key, m.double, now)

        host, port = args.server.rsplit(":", 1)
        with MoosClient(host, int(port), args.name, on_mail=on_mail) as c:
            for name in lat:
                c.register(name)
            if not c.wait_connected(10):
                return 1
            print("READY", flush=True)
            stop.wait()
    else:
        from bus.community import Community

        with Community(f"benchzenoh{os.getpid()}", args.community, port=args.port,
                       retain_received=False) as com:
            com.register("BENCH_*", callback=lambda m: record(m.name, m.value,
                                                              time.monotonic_ns()),
                         history=False)
            print("READY", flush=True)
            stop.wait()
    Path(args.out).write_text(json.dumps(lat))
    return 0


# -- the bench ------------------------------------------------------------------------------
def _summary(xs: list[float], sent: int) -> dict:
    return {"p50_us": round(percentile(xs, 50), 1), "p99_us": round(percentile(xs, 99), 1),
            "received": len(xs), "lost": sent - len(xs)}


def run_bench(rate_hz: float = 1000.0, count: int = 5000, burst: int = 10_000,
              moos_bin: str | None = None, progress: bool = True) -> dict:
    """Run both paths side by side; returns the figures (see the module docstring)."""
    def say(text: str) -> None:
        if progress:
            print(f"bench moos: {text}", file=sys.stderr, flush=True)

    from bus.moos.client import MoosClient

    try:
        moosdb = find_moosdb(moos_bin, say)
    except RuntimeError as exc:  # no MOOSDB to measure against: the user's to fix
        raise UsageError(str(exc)) from None
    db_port, z_port = free_port(), free_port()
    community = "benchmoos" + uuid.uuid4().hex[:8]
    tmp = Path(tempfile.mkdtemp(prefix="auv-bench-moos-"))
    procs: list[subprocess.Popen] = []
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    sys.setswitchinterval(0.0005)

    def start(argv: list[str], log: str, **kw) -> subprocess.Popen:
        with open(tmp / log, "w") as f:
            p = subprocess.Popen(argv, stderr=f, env=env, cwd=tmp, **kw)
        procs.append(p)
        return p

    try:
        start([str(moosdb), f"--moos_port={db_port}", f"--moos_community={community}",
               "--moos_suicide_disable", f"--audit_port={free_port()}", "--moos_no_colour"],
              "moosdb.log", stdout=subprocess.DEVNULL)
        cfg = {"server": f"127.0.0.1:{db_port}", "from_moos": ["BENCH_*"], "to_moos": [],
               "appcast_interval": 0.0}
        start([sys.executable, "-m", "apps.moosbridge", "--community", community, "--port",
               str(z_port), "--config-json", json.dumps(cfg)], "bridge.log",
              stdout=subprocess.DEVNULL)
        time.sleep(0.5)  # the bridge takes the community's rendezvous port first
        me = [sys.executable, "-m", "apps.bench.moos"]

        def receiver(kind: str, name: str) -> subprocess.Popen:
            p = start([*me, "--recv", kind, "--name", name, "--server", f"127.0.0.1:{db_port}",
                       "--community", community, "--port", str(z_port), "--out",
                       str(tmp / f"{name}.json")], f"{name}.log", stdout=subprocess.PIPE,
                      text=True)
            if p.stdout.readline().strip() != "READY":
                raise RuntimeError(f"the {name} receiver did not start (see {tmp / name}.log)")
            return p

        def collect(p: subprocess.Popen, name: str) -> dict:
            p.send_signal(signal.SIGTERM)
            p.wait(10)
            return json.loads((tmp / f"{name}.json").read_text())

        zen = receiver("zenoh", "zenoh")
        # the MOOSDB serves clients in name order: "a…" before "moosbridge", "z…" after it
        base = receiver("moos", "a-moos-baseline")
        with MoosClient("127.0.0.1", db_port, "bench-sender") as tx:
            if not tx.wait_connected(10):
                raise RuntimeError("cannot connect to the MOOSDB")
            say("warm-up")
            for _ in range(500):
                tx.notify("BENCH_WARM", float(time.monotonic_ns()))
                time.sleep(0.002)
            time.sleep(1.0)
            rate_s = []
            for phase in ("A", "B"):
                say(f"{count} messages at {rate_hz:g} Hz, the baseline served "
                    f"{'first' if phase == 'A' else 'second'}")
                rate_s.append(_paced(tx, f"BENCH_RATE_{phase}", count, rate_hz))
                time.sleep(1.0)
                if phase == "A":
                    got_a = collect(base, "a-moos-baseline")
                    base = receiver("moos", "z-moos-baseline")
                    time.sleep(0.5)
            say(f"burst of {burst} messages")
            tb = time.monotonic_ns()
            for _ in range(burst):
                tx.notify("BENCH_BURST", float(time.monotonic_ns()))
            burst_s = (time.monotonic_ns() - tb) / 1e9
            sent = dict(tx.stats)
            time.sleep(3.0)
        got_b = collect(base, "z-moos-baseline")
        got_z = collect(zen, "zenoh")
    finally:
        for p in reversed(procs):
            terminate(p)
    res: dict = {"rate_hz_asked": rate_hz,
                 "rate_hz_sent": round(2 * count / sum(rate_s), 1)}
    adds = {}
    for phase, base, order in (("A", got_a, "db_first"), ("B", got_b, "db_second")):
        m = _summary(base[f"BENCH_RATE_{phase}"], count)
        b = _summary(got_z[f"BENCH_RATE_{phase}"], count)
        res[f"moos_rate_{order}"], res[f"bridge_rate_{order}"] = m, b
        adds[order] = (b["p50_us"] - m["p50_us"], b["p99_us"] - m["p99_us"])
        res[f"bridge_adds_p50_us_{order}"] = round(adds[order][0], 1)
    res["bridge_adds_p50_us"] = round(sum(a[0] for a in adds.values()) / 2, 1)
    res["bridge_adds_p99_us"] = round(sum(a[1] for a in adds.values()) / 2, 1)
    res["lost_at_rate"] = {"moos": res["moos_rate_db_first"]["lost"]
                           + res["moos_rate_db_second"]["lost"],
                           "bridge": res["bridge_rate_db_first"]["lost"]
                           + res["bridge_rate_db_second"]["lost"]}
    res["burst_posted_in_s"] = round(burst_s, 3)
    res["moos_burst"] = _summary(got_b["BENCH_BURST"], burst)
    res["bridge_burst"] = _summary(got_z["BENCH_BURST"], burst)
    res["sender_dropped"] = sent.get("dropped_offline", 0)
    shutil.rmtree(tmp, ignore_errors=True)
    return res


def _paced(tx, name: str, count: int, rate_hz: float) -> float:
    """Post ``count`` doubles (the send time in ns) at ``rate_hz``; returns the seconds taken."""
    period = 1e9 / rate_hz
    t0 = time.monotonic_ns()
    for i in range(count):
        # sleep to each message's slot (no spinning: the two cores are the bench's)
        left = t0 + i * period - time.monotonic_ns()
        if left > 0:
            time.sleep(left / 1e9)
        tx.notify(name, float(time.monotonic_ns()))
    return (time.monotonic_ns() - t0) / 1e9


def main(argv: list[str] | None = None) -> int:
    """``python -m apps.bench.moos --recv moos|zenoh``: one receiver of the bench."""
    p = argparse.ArgumentParser(prog="python -m apps.bench.moos")
    p.add_argument("--recv", choices=("moos", "zenoh"), required=True)
    p.add_argument("--server", required=True)
    p.add_argument("--community", required=True)
    p.add_argument("--port", type=PORT, required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--name", default="moos-baseline", help="the MOOS client's name")
    return _receive(p.parse_args(argv).recv, p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
