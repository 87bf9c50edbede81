"""``auv bench logs [--mb 100] [--json]``: how fast logs are read and converted.

An ``.alog`` of ``--mb`` MB is made from the shared real log (``shared/data/alog``; its lines
repeated with their times moved on by the log's span each time, so the big log is in time order
as a long run's would be) or, without it, from a seeded random mission. Each stage runs in a
fresh process, so its peak memory is its own:

- ``baseline``: read the bytes, decode them, split the lines -- the floor any reader pays, on
  this machine now (a loaded machine shows it here first);
- ``alog_read``: :func:`bus.logs.load_log` of the ``.alog`` (MB of ``.alog`` per s);
- ``alog_to_rrd``: that, then the vehicle-layout conversion ``auv replay --save`` does
  (:func:`apps.logger.recording.convert`; MB of ``.alog`` per s);
- ``rrd_stream``: Rerun's own reader streaming the ``.rrd``'s chunks into Arrow batches -- the
  floor of reading an ``.rrd``;
- ``rrd_read``: :func:`bus.logs.rrd.read.read_rrd` of the ``.rrd`` (MB of ``.rrd`` per s).

Each gives wall and CPU seconds, MB/s and the process's peak resident memory.
"""

from __future__ import annotations

import json
import multiprocessing
import resource
import sys
import tempfile
import time
from pathlib import Path

REAL = Path(__file__).parents[2] / ".." / "shared" / "data" / "alog" / \
    "pearl_square_2021-08-04.alog"


def make_alog(path: Path, mb: float) -> str:
    """Write an ``.alog`` of about ``mb`` MB; returns where its lines came from."""
    target = int(mb * 1e6)
    if REAL.exists():
        lines = REAL.read_text(encoding="utf-8", errors="surrogateescape").split("\n")[:-1]
        head = [ln for ln in lines[:10] if ln.startswith("%%")]
        body = [ln.split(" ", 1) for ln in lines[len(head):]]
        times = [float(t) for t, _ in body]
        span = max(times) - min(times) + 1.0
        with open(path, "w", encoding="utf-8", errors="surrogateescape") as f:
            f.write("\n".join(head) + "\n")
            k = 0
            while f.tell() < target:
                f.write("".join(f"{t + k * span:<15.3f} {rest}\n"
                                for t, (_, rest) in zip(times, body, strict=True)))
                k += 1
        return f"{REAL.name} repeated {k} times"
    import numpy as np

    from bus.logs.alog.write import AlogWriter

    rng = np.random.default_rng(0)
    names = ["NAV_X", "NAV_Y", "NAV_HEADING", "NAV_DEPTH", "DESIRED_RUDDER", "IVPHELM_STATE"]
    with AlogWriter(path, logstart=1.7e9) as w:
        t = 0.0
        while path.stat().st_size < target:
            items = []
            for _ in range(10_000):
                t += 0.01
                n = names[int(rng.integers(len(names)))]
                v = "DRIVE" if n == "IVPHELM_STATE" else float(rng.normal() * 100)
                items.append((n, t, v, "uSimMarine", None))
            w.write_many(items)
    return "a seeded random mission"


def _stage(name: str, alog: str, rrd: str, out) -> None:
    """Run one stage in this (fresh) process and put its figures on ``out``."""
    t0, c0 = time.perf_counter(), time.process_time()
    rows = 0
    if name == "baseline":
        with open(alog, "rb") as f:
            rows = len(f.read().decode("utf-8", "surrogateescape").split("\n"))
    elif name == "alog_read":
        from bus.logs import load_log

        rows = load_log(alog).lines
    elif name == "alog_to_rrd":
        from apps.logger import recording
        from bus.logs import load_log

        log = load_log(alog)
        recording.convert(log, rrd)
        rows = log.lines
    elif name == "rrd_stream":
        import rerun as rr

        rows = sum(ch.to_record_batch().num_rows for ch in rr.chunk.RrdReader(rrd).stream())
    else:
        from bus.logs.rrd.read import read_rrd

        rows = read_rrd(rrd).lines
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    out.put({"wall_s": round(wall, 2), "cpu_s": round(cpu, 2), "rows": rows,
             "peak_mb": round(peak_mb)})


def run_bench(mb: float = 100.0, progress: bool = True) -> dict:
    """Make the log, run every stage in its own process; returns the figures."""
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else (lambda s: None)
    ctx = multiprocessing.get_context("spawn")
    res: dict = {}
    with tempfile.TemporaryDirectory(prefix="auv-bench-logs-") as tmp:
        alog, rrd = Path(tmp) / "big.alog", Path(tmp) / "big.rrd"
        say(f"making a {mb:g} MB .alog ...")
        res["source"] = make_alog(alog, mb)
        res["alog_mb"] = round(alog.stat().st_size / 1e6, 1)
        for name in ("baseline", "alog_read", "alog_to_rrd", "rrd_stream", "rrd_read"):
            say(f"{name} ...")
            q = ctx.Queue()
            proc = ctx.Process(target=_stage, args=(name, str(alog), str(rrd), q))
            proc.start()
            fig = q.get()
            proc.join()
            size = res["alog_mb"] if name in ("baseline", "alog_read", "alog_to_rrd") \
                else rrd.stat().st_size / 1e6
            fig["mb_per_s"] = round(size / max(fig["wall_s"], 1e-9), 1)
            res[name] = fig
        res["rrd_mb"] = round(rrd.stat().st_size / 1e6, 1)
    return res


def print_result(res: dict, as_json: bool) -> None:
    """Print the figures: one JSON object, or a table."""
    if as_json:
        print(json.dumps(res))
        return
    print(f"log: {res['alog_mb']} MB .alog ({res['source']}), {res['rrd_mb']} MB .rrd")
    print(f"{'stage':<12} {'MB/s':>7} {'wall s':>7} {'CPU s':>7} {'peak MB':>8} {'rows':>9}")
    for k in ("baseline", "alog_read", "alog_to_rrd", "rrd_stream", "rrd_read"):
        f = res[k]
        print(f"{k:<12} {f['mb_per_s']:>7} {f['wall_s']:>7} {f['cpu_s']:>7} {f['peak_mb']:>8} "
              f"{f['rows']:>9}")
