"""The flights on ``dask.distributed``: a local cluster of worker processes, or a scheduler.

:func:`run` submits one task per flight (:func:`apps.batch.flight.fly`, which returns its row
whatever happens) and hands each row to ``on_row`` as it completes, with a progress bar on
stderr. A task that Dask itself gives up on (its worker died, say) becomes an error row. On
Ctrl-C the tasks are cancelled and the rows so far are kept.

Local cluster (``--workers W``, default the CPU count): W single-threaded worker processes on
127.0.0.1 with no dashboard; they import the project once and fly many missions each. A running
scheduler (``--scheduler tcp://HOST:8786``) for many machines: start it with
``dask scheduler`` and on each machine ``dask worker tcp://HOST:8786 --nthreads 1 --nworkers
N`` in an environment where this package is installed (the workers write the flights'
folders: give ``--out`` a path they all reach, e.g. a shared file system).
"""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Callable

__all__ = ["run", "Progress"]


class Progress:
    """A one-line progress bar on stderr (redrawn in place on a terminal, else a line per 10 %)."""

    def __init__(self, total: int, label: str = "flights", stream=None) -> None:
        self.total, self.label = total, label
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.done = self.failed = 0
        self.t0 = time.monotonic()
        self._step = -1

    def update(self, failed: bool) -> None:
        self.done += 1
        self.failed += bool(failed)
        frac = self.done / max(self.total, 1)
        if not self.tty and int(10 * frac) == self._step and self.done < self.total:
            return
        self._step = int(10 * frac)
        dt = time.monotonic() - self.t0
        rate = self.done / dt if dt > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("nan")
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        text = (f"[{bar}] {self.done}/{self.total} {self.label}, {self.failed} not ok, "
                f"{60 * rate:.1f}/min, eta {eta:.0f} s")
        self.stream.write(("\r" + text) if self.tty else text + "\n")
        if self.tty and self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def run(jobs: list, on_row: Callable[[dict], None], *, workers: int | None = None,
        scheduler: str | None = None, say: Callable[[str], None] = print,
        progress: bool = True) -> bool:
    """Fly ``jobs`` (:class:`apps.batch.flight.Job`); True if all ran, False if interrupted."""
    from dask.distributed import Client, LocalCluster, as_completed

    from apps.batch.flight import fly, warm_up

    if not jobs:
        return True
    cluster = None
    t0 = time.monotonic()
    if scheduler:
        client = Client(scheduler, timeout="30s")
        say(f"batch: scheduler {scheduler}, {len(client.scheduler_info()['workers'])} workers")
    else:
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None,
                               silence_logs=logging.ERROR)
        client = Client(cluster)
        say(f"batch: local cluster of {n} worker processes ({time.monotonic() - t0:.1f} s "
            "to start)")
    client.run(warm_up)  # each worker loads the apps and the compiled plant once
    bar = Progress(len(jobs)) if progress else None
    futures = client.map(fly, jobs, pure=False, key=[f"flight-{j.flight.name}" for j in jobs])
    by_key = {f.key: j for f, j in zip(futures, jobs, strict=True)}
    complete = True
    try:
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except Exception as exc:  # Dask gave up on the task (e.g. its worker died)
                job = by_key[fut.key]
                row = {**job.flight.head(), "status": "error",
                       "error": f"{type(exc).__name__}: {exc}"}
            on_row(row)
            if bar is not None:
                bar.update(row.get("status") != "ok")
    except KeyboardInterrupt:
        complete = False
        say("\nbatch: interrupted; the flights so far are in the table (run the same "
            "command again to go on)")
        client.cancel(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return complete
