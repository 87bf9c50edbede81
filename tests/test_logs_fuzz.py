"""Fuzzing the log readers: thousands of mutated ``.alog`` files, never a traceback or a hang.

Seeded and bounded: :data:`CASES` logs, cut from the shared real log and from generated pLogger
files (:mod:`alogs`), then truncated, byte-flipped, salted with binary, NULs, huge lines,
multi-line values and wild times. Each goes through ``load_log``, ``auv log info``'s summary and
``auv log csv``'s writer in-process; every :data:`RRD_EVERY`-th also to an ``.rrd`` and back,
which must hold the same log. A failure must be a one-line :class:`LogError` naming file:line.
"""

from __future__ import annotations

import contextlib
import gzip
import io
import os
import signal
from pathlib import Path

import alogs
import numpy as np
import pytest

from apps.commands.log import info, write_csv
from apps.errors import UsageError
from bus.logs import load_log
from bus.logs.compare import differences
from bus.logs.types import LogError

#: How many mutated logs (``FUZZ_CASES`` overrides, e.g. for a longer local run).
CASES = int(os.environ.get("FUZZ_CASES", "2400"))
RRD_EVERY = 40
#: Longest a case may take (s), a hang otherwise; generous for a loaded machine.
CASE_TIMEOUT_S = 20.0
SHARED = Path(__file__).parents[1] / ".." / "shared"
REAL = SHARED / "data" / "alog" / "pearl_square_2021-08-04.alog"
WILD_TIMES = [b"1e308", b"-1e308", b"1e999", b"nan", b"inf", b"-0", b"9" * 400, b".", b"-",
              b"+3", b"1.2.3", b"0x10", b"-14000000000.000", b"1e-320", b"00000000001.5"]


def _bases() -> list[bytes]:
    out = []
    if REAL.exists():
        lines = REAL.read_bytes().split(b"\n")
        rng = np.random.default_rng(0)
        for _ in range(12):
            a = int(rng.integers(5, len(lines) - 400))
            out.append(b"\n".join(lines[:5] + lines[a:a + int(rng.integers(20, 400))]) + b"\n")
    for i, gen in enumerate(alogs.GENERATIONS):
        for opts in ({}, {"multiline": True}, {"binary": True, "external": True},
                     {"wild": ("centuries", "outlier")}, {"crlf": True, "multiline": True}):
            out.append(alogs.make(100 + i, gen, n=120, **opts).text.encode("utf-8"))
    return out


def _line_starts(data: bytes) -> list[int]:
    return [0] + [i + 1 for i, c in enumerate(data) if c == 10][:-1]


def mutate(data: bytes, rng: np.random.Generator) -> bytes:
    """One to four random mutations of a log's bytes."""
    for _ in range(int(rng.integers(1, 5))):
        op = int(rng.integers(0, 12))
        n = len(data)
        at = int(rng.integers(0, n + 1))
        if op == 0:  # truncate
            data = data[:at]
        elif op == 1 and n:  # byte flips
            b = bytearray(data)
            for i in rng.integers(0, n, size=int(rng.integers(1, 20))):
                b[int(i)] = int(rng.integers(0, 256))
            data = bytes(b)
        elif op == 2:  # binary junk
            data = data[:at] + rng.bytes(int(rng.integers(1, 300))) + data[at:]
        elif op == 3:  # NULs
            data = data[:at] + b"\x00" * int(rng.integers(1, 30)) + data[at:]
        elif op == 4:  # a huge line
            data = data[:at] + b"7.5 HUGE src " + b"x" * int(rng.integers(1, 300_000)) + data[at:]
        elif op == 5:  # multi-line values, continuation lines of every kind
            junk = rng.choice([b"  indented", b"", b" ", b"DB_TIME 17:48 MOOSDB 0.5Hz D 1",
                               b"%CPU 5", b"-----", b"12 apples", b"\t\ttabs", b"%% comment"])
            data = data[:at] + b"\n" + bytes(junk) + b"\n" + data[at:]
        elif op == 6 and n:  # a wild time at a line start
            starts = _line_starts(data)
            s = starts[int(rng.integers(0, len(starts)))]
            end = data.find(b" ", s)
            end = len(data) if end < 0 else end
            data = data[:s] + WILD_TIMES[int(rng.integers(len(WILD_TIMES)))] + data[end:]
        elif op == 7:  # CR / tab sprinkle
            data = data[:at] + rng.choice([b"\r", b"\t", b"\r\n", b"\n\n"]) + data[at:]
        elif op == 8 and n:  # merge two lines
            i = data.find(b"\n", at)
            if i >= 0:
                data = data[:i] + data[i + 1:]
        elif op == 9:  # a second header, maybe another LOGSTART
            data = data[:at] + b"\n%% LOGSTART  " + str(rng.normal() * 1e9).encode() + b"\n" \
                + data[at:]
        elif op == 10:  # a planted value in a numeric-looking line
            data = data[:at] + b"\n1.000           NAV_X                s               " \
                + rng.choice([b"garbage", b"1.5", b"", b"D:", b"S:x", b"<MOOS_BINARY>File="]) \
                + b" \n" + data[at:]
        else:  # invalid UTF-8
            data = data[:at] + rng.choice([b"\xff", b"\xc3", b"\xed\xa0\x80", b"\xe9t\xe9"]) \
                + data[at:]
    if rng.random() < 0.03:
        data = gzip.compress(data)
        if rng.random() < 0.5:
            data = data[: int(rng.integers(0, len(data) + 1))]
    return data


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang


def _check_log(log, path: Path) -> None:
    total = sum(len(s) for s in log.series.values())
    assert log.lines == total
    seq = np.sort(np.concatenate([s.seq for s in log.series.values()] or [np.zeros(0, int)]))
    np.testing.assert_array_equal(seq, np.arange(total))
    for s in log.series.values():
        assert np.all(np.isfinite(s.times)) and np.all(np.diff(s.times) >= 0), s.name
    for w in log.warnings:
        assert "\n" not in w and w.startswith(str(path)), w
    d = info(log)
    assert sum(v["count"] for v in d["variables"].values()) == total
    names = log.names()[:3]
    if names:
        out = io.StringIO()
        rows = sum(len(log[n]) for n in names)
        assert write_csv(log, names, out) == rows
        widest = max((len(v) for n in names if not log[n].numeric for v in log[n].values
                      if isinstance(v, str)), default=0)
        if rows * widest < 50_000_000:  # --wide repeats the latest value on every row
            write_csv(log, names, io.StringIO(), wide=True)


@pytest.mark.slow
def test_thousands_of_mutated_logs_fail_only_with_one_line_errors(tmp_path):
    bases = _bases()
    rng = np.random.default_rng(20260815)
    old = signal.signal(signal.SIGALRM, _alarm)
    failures, converted = [], 0
    try:
        for case in range(CASES):
            data = mutate(bases[case % len(bases)], rng)
            path = tmp_path / f"case{case}.alog"
            path.write_bytes(data)
            signal.setitimer(signal.ITIMER_REAL, CASE_TIMEOUT_S)
            try:
                try:
                    log = load_log(path)
                except LogError as exc:
                    msg = str(exc)
                    assert "\n" not in msg and msg.startswith(f"{path}:"), msg
                    assert exc.line is not None and msg.startswith(f"{path}:{exc.line}: "), msg
                    continue
                _check_log(log, path)
                if case % RRD_EVERY == 0:
                    converted += 1
                    _round_trip(log, tmp_path / f"case{case}.rrd")
            except _Hang:
                failures.append(f"case {case}: no answer within {CASE_TIMEOUT_S} s")
            except (AssertionError, UsageError) as exc:
                failures.append(f"case {case}: {exc}")
            except Exception as exc:  # a traceback a user would see
                failures.append(f"case {case}: {type(exc).__name__}: {exc}")
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
                with contextlib.suppress(OSError):
                    path.unlink()
    finally:
        signal.signal(signal.SIGALRM, old)
    assert not failures, "\n".join(failures[:20])
    assert converted >= CASES // RRD_EVERY // 2


def _round_trip(log, out: Path) -> None:
    from apps.logger import recording
    from bus.logs.rrd.read import read_rrd

    recording.convert(log, out)
    assert differences(log, read_rrd(out)) == []
    out.unlink()


PATHOLOGICAL = [
    b"", b"%% LOGSTART 5\n", b"\n\n\n", b"1", b"\x1f\x8b", b"%%%%\n%% LOG FILE: x\n0 A B C\n",
    b"%% LOG FILE:" + b" " * 300_000 + b"x\n0 A B C\n",  # no quadratic header regex
    b"0 A B " + b"1.5" + b" " * 300_000 + b"\n",
    b"0 A B <MOOS_BINARY>File=" + b",Offset=1" * 50_000 + b"\n",
    b"-" * 300_000 + b"\n" + b"1" + b"e" * 300_000 + b" A B C\n",
    b"0 A B C\n" + b" \n" * 200_000 + b"1 A B C\n",
    b"".join(b"%-15.3f NAV_X %-20s src             1.50000      \n" % (i, b"") for i in range(3000))
    + b"5.000           NOTE                 app             list: \n" + b"1 a b\n" * 100_000,
]


@pytest.mark.parametrize("data", PATHOLOGICAL, ids=range(len(PATHOLOGICAL)))
def test_small_and_pathological_files(tmp_path, data):
    p = tmp_path / "t.alog"
    p.write_bytes(data)
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, CASE_TIMEOUT_S)
    try:
        log = load_log(p)
    except LogError as exc:
        assert exc.line is not None and str(exc).startswith(f"{p}:{exc.line}: ")
    else:
        _check_log(log, p)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
