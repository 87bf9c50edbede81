"""Log speed figures (a benchmark, not a test): ``python tests/test_logs_bench.py``.

Prints: loading the real PEARL ``.alog``; writing ``.alog`` lines; converting the log to ``.rrd``
(bulk ``send_columns``) and reading it back; the live cost of one logger message
(:class:`bus.logs.alog.write.AlogWriter` line plus :class:`apps.logger.recording.Recording`
message).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

SHARED = Path(__file__).parents[1] / ".." / "shared"
REAL = SHARED / "data" / "alog" / "pearl_square_2021-08-04.alog"


def _median_s(fn, repeat: int = 5) -> float:
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def bench() -> dict[str, float]:
    """Measure and print the figures; returns them."""
    from alogs import write_alog

    from bus.logs.alog.read import read_alog
    from bus.logs.alog.write import AlogWriter

    res: dict[str, float] = {}
    log = read_alog(REAL)
    res["alog_load_real_s"] = _median_s(lambda: read_alog(REAL))
    res["alog_lines"] = log.lines
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        res["alog_write_real_s"] = _median_s(lambda: write_alog(out / "w.alog", log), 3)
        t0 = time.perf_counter()
        import rerun  # noqa: F401

        res["import_rerun_s"] = time.perf_counter() - t0
        from apps.logger import recording
        from bus.logs.rrd.read import read_rrd

        res["rrd_convert_real_s"] = _median_s(lambda: recording.convert(log, out / "c.rrd"), 3)
        res["rrd_read_real_s"] = _median_s(lambda: read_rrd(out / "c.rrd"), 3)
        msgs = list(log.messages())[:5000]
        with AlogWriter(out / "live.alog", logstart=0.0) as w, \
                recording.open(out / "live.rrd", "bench") as rec:
            t0 = time.perf_counter()
            for m in msgs:
                w.write(m.name, m.t, m.value, m.source)
                rec.log_message(m.name, m.t, m.value, m.source)
            rec.flush()
            res["live_message_us"] = (time.perf_counter() - t0) / len(msgs) * 1e6
    for k, v in res.items():
        print(f"{k:>24s}  {v:.4g}")
    return res


if __name__ == "__main__":
    bench()
