"""The .alog reader and writer: the real PEARL log, pLogger's layout, round trips, bad files."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from alogs import alog_line, write_alog

from bus.logs import load_log
from bus.logs.alog.layout import format_header, is_double_text
from bus.logs.alog.read import read_alog
from bus.logs.alog.write import AlogWriter
from bus.logs.types import LogError, Message

SHARED = Path(__file__).parents[1] / ".." / "shared"
REAL = SHARED / "data" / "alog" / "pearl_square_2021-08-04.alog"
needs_real = pytest.mark.skipif(not REAL.exists(), reason=f"shared real log not found at {REAL}")


def _data_lines(path: Path) -> list[str]:
    return [ln for ln in path.read_text().split("\n")[:-1] if not ln.startswith("%%")]


@needs_real
def test_real_log_loads_every_line_with_plain_counts():
    log = read_alog(REAL)
    lines = _data_lines(REAL)
    plain = Counter(ln.split()[1] for ln in lines)  # independent count: 2nd whitespace token
    assert log.lines == len(lines) == sum(plain.values())
    assert {n: len(s) for n, s in log.series.items()} == dict(plain)
    assert len(log.series) == 135
    # the real file's oddities, counted independently: lines out of time order, one time < 0
    first = 6  # data starts on line 6, after the 5-line banner
    raw_t = np.array([float(ln.split()[0]) for ln in lines])
    late = np.flatnonzero(raw_t < np.maximum.accumulate(raw_t))
    assert [(w.kind, w.count, w.line) for w in log.warnings] == [
        ("out_of_order", len(late), first + int(late[0])),
        ("before_start", 1, first + int(np.flatnonzero(raw_t < 0)[0]))]
    assert log.dropped == {} and log.continuation_lines == 0
    assert log.logstart == pytest.approx(1628104076.48, abs=1e-6)
    assert np.any(np.diff(raw_t) < 0), "the real file has lines out of time order"
    for s in log.series.values():
        assert np.all(np.diff(s.times) >= 0), s.name
    seqs = np.sort(np.concatenate([s.seq for s in log.series.values()]))
    np.testing.assert_array_equal(seqs, np.arange(log.lines))


@needs_real
def test_real_log_values_types_and_sources():
    log = read_alog(REAL)
    for n in ("NAV_HEADING", "DESIRED_HEADING", "DESIRED_RUDDER", "DESIRED_THRUST", "IMU_GYROZ",
              "NAV_PITCH", "NAV_ROLL", "IMU_HEADING"):
        assert log[n].kind == "double" and log[n].values.dtype == np.float64, n
    for n in ("IVPHELM_STATE", "DB_EVENT", "MOOS_DEBUG", "NODE_REPORT_LOCAL", "DEPLOY"):
        assert log[n].kind == "string", n
    # strings that look like numbers were posted as strings (pLogger pads only doubles)
    assert log["GPS_UTC_DATE"].kind == "string" and log["GPS_UTC_DATE"].values[0] == "040821"
    assert {"PARK", "DRIVE"} <= set(log["IVPHELM_STATE"].values)
    dbg = list(log["MOOS_DEBUG"].values)
    assert "YAW_PID_KP             = 0.400" in dbg  # inner spaces kept
    assert any(v.startswith("NAME=pearl,TYPE=ship,") for v in log["NODE_REPORT_LOCAL"].values)
    assert "pHelmIvP:waypt_square" in log["BHV_IPF"].unique_sources()
    assert log["BHV_IPF"].apps[0] == "pHelmIvP"
    # stable sort: within one variable, equal times keep file order
    rows = [ln.split(None, 3) for ln in _data_lines(REAL)]
    want = sorted(((float(r[0]), r[3].rstrip()) for r in rows if r[1] == "MOOS_DEBUG"),
                  key=lambda x: x[0])
    got = list(zip(log["MOOS_DEBUG"].times.tolist(), [v.rstrip() for v in dbg], strict=True))
    assert got == want


@needs_real
def test_real_lines_reformat_to_themselves(tmp_path):
    """pLogger's layout: every line of the real file is what our writer writes for it."""
    log = read_alog(REAL)
    text = REAL.read_text().split("\n")
    assert format_header(log.header["file"], log.logstart, log.header["opened"]) == (
        "\n".join(text[:5]) + "\n"
    )
    write_alog(tmp_path / "again.alog", log.messages(), logstart=log.logstart)
    ours = Counter(ln + "\n" for ln in _data_lines(tmp_path / "again.alog"))
    assert ours == Counter(ln + "\n" for ln in _data_lines(REAL))


@needs_real
def test_overflowing_fields_push_the_line_right_like_pLogger():
    line = next(ln for ln in _data_lines(REAL) if " NODE_REPORT_LOCAL_FIRST " in ln)
    value = line.split("pNodeReporter   ", 1)[1][:-1]
    assert alog_line(0.868, "NODE_REPORT_LOCAL_FIRST", value, "pNodeReporter") == line + "\n"
    assert alog_line(1.0, "X", 2.5, "a_source_longer_than_15", "aux") == (
        "1.000           X                    a_source_longer_than_15:aux 2.50000      \n"
    )
    assert alog_line(12.3456, "NAV_HEADING", 181.2, "uSimMarine") == (
        f"{'12.346':<15} {'NAV_HEADING':<20} {'uSimMarine':<15} {'181.20000':<12} \n"
    )


def _random_messages(rng: np.random.Generator, n: int) -> list[Message]:
    names = ["NAV_X", "NAV_DEPTH", "A_VERY_LONG_VARIABLE_NAME_OVER_20", "MSG", "APPCAST", "S"]
    kinds = {"NAV_X": "d", "NAV_DEPTH": "d", "A_VERY_LONG_VARIABLE_NAME_OVER_20": "d",
             "MSG": "s", "APPCAST": "s", "S": "s"}
    sources = ["sim", "pHelmIvP:bhv_waypoint", "an_app_name_longer_than_15", "x:1:aux"]
    words = ["a", "b=1", "c,d", "  lead", "trail  ", "ü∞", "040821", "1.5", "x y,z=3", ""]
    t = np.cumsum(rng.choice([0.0, 0.0004, 0.013, 1.7], size=n))
    out = []
    for i in range(n):
        name = names[rng.integers(len(names))]
        if kinds[name] == "d":
            mag = 10.0 ** rng.integers(-6, 9)
            value: float | str = float(rng.normal() * mag)
        else:
            value = ",".join(rng.choice(words, size=rng.integers(1, 4)))
        out.append(Message(float(t[i]), name, value, sources[rng.integers(len(sources))]))
    return out


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_write_read_write_is_identical(tmp_path, seed):
    rng = np.random.default_rng(seed)
    msgs = _random_messages(rng, 400)
    a, b = tmp_path / "a.alog", tmp_path / "b.alog"
    write_alog(a, msgs, logstart=1.7e9 + seed, opened="Mon Jan  1 00:00:00 2024")
    log = read_alog(a)
    write_alog(b, log)
    assert b.read_text() == a.read_text()
    assert log.lines == len(msgs)
    back = list(log.messages())
    assert [m.name for m in back] == [m.name for m in msgs]
    assert [m.source for m in back] == [m.source for m in msgs]
    np.testing.assert_allclose([m.t for m in back], [m.t for m in msgs], rtol=0, atol=5e-4)
    for m, r in zip(msgs, back, strict=True):
        if isinstance(m.value, float):
            assert r.value == float(f"{m.value:.5f}")  # pLogger's 5 decimals
        else:
            assert r.value == m.value


def test_gzipped_alog_reads_like_the_plain_one(tmp_path):
    import gzip

    plain = tmp_path / "a.alog"
    write_alog(plain, _random_messages(np.random.default_rng(5), 50), logstart=0.0)
    packed = tmp_path / "a.alog.gz"
    packed.write_bytes(gzip.compress(plain.read_bytes()))
    a, b = read_alog(plain), load_log(packed)
    assert [(m.t, m.name, m.value, m.source) for m in a.messages()] == [
        (m.t, m.name, m.value, m.source) for m in b.messages()]
    packed.write_bytes(gzip.compress(plain.read_bytes())[:40])
    with pytest.raises(LogError, match="gzip"):
        load_log(packed)


def test_unsorted_lines_are_sorted_stably(tmp_path):
    p = tmp_path / "u.alog"
    with AlogWriter(p, logstart=0.0) as w:
        for t, v in [(2.0, "c"), (1.0, "a"), (2.0, "d"), (1.0, "b"), (0.5, "z")]:
            w.write("V", t, v, "app")
        w.write("N", 1.0, 3.0, "app")
    log = read_alog(p)
    assert list(log["V"].values) == ["z", "a", "b", "c", "d"]
    np.testing.assert_array_equal(log["V"].times, [0.5, 1.0, 1.0, 2.0, 2.0])
    assert [m.value for m in log.messages()] == ["z", "a", "b", 3.0, "c", "d"]


def test_double_text_rule():
    assert is_double_text("1634.00000   "[:-1]) and is_double_text("190758.00000")
    assert is_double_text("nan         ") and is_double_text("-12345678901.00000")
    for s in ("040821", "9001", "1.5", "1.50000", " 1.50000    ", "abc         "):
        assert not is_double_text(s), s


def test_binary_values_go_to_a_blog(tmp_path):
    p = tmp_path / "b.alog"
    payloads = [b"\x00\x01\xffbinary\n", b"", bytes(range(256))]
    with AlogWriter(p, logstart=0.0) as w:
        for i, data in enumerate(payloads):
            w.write("BLOB", float(i), data, "cam")
        w.write("X", 3.0, 1.0, "sim")
    line = p.read_text().split("\n")[5]
    assert line.endswith("<MOOS_BINARY>File=b.blog,Offset=53,Bytes=10</MOOS_BINARY>")
    log = read_alog(p)
    assert log["BLOB"].kind == "binary" and list(log["BLOB"].values) == payloads
    (tmp_path / "b.blog").unlink()
    lost = read_alog(p)
    assert list(lost["BLOB"].values) == [None] * 3
    assert any("b.blog" in w for w in lost.warnings)


def test_datatype_marking_round_trip(tmp_path):
    p, q = tmp_path / "m.alog", tmp_path / "n.alog"
    msgs = [Message(0.1, "A", 1.5, "x"), Message(0.2, "B", "1.50000     ", "x")]
    write_alog(p, msgs, logstart=5.0, opened="now", mark_datatype=True)
    assert "%% DATATYPE MARKING ON" in p.read_text()
    log = read_alog(p)
    assert log["A"].kind == "double" and log["B"].kind == "string"
    assert log["B"].values[0] == "1.50000     "
    write_alog(q, log, mark_datatype=True)
    assert q.read_text() == p.read_text()


def test_writer_rejects_what_would_break_a_line(tmp_path):
    with AlogWriter(tmp_path / "w.alog", logstart=0.0) as w:
        for bad in ("", "A B", "A\tB"):
            with pytest.raises(ValueError, match="variable name"):
                w.write(bad, 0.0, 1.0, "src")
        with pytest.raises(ValueError, match="source"):
            w.write("A", 0.0, 1.0, "my app")
        with pytest.raises(ValueError, match="finite"):
            w.write("A", float("nan"), 1.0, "src")
        with pytest.raises(TypeError, match="number, str or bytes"):
            w.write("A", 0.0, [1], "src")
        w.write("A", 0.0, "two\nlines\r\nhere", "src")
    assert read_alog(tmp_path / "w.alog")["A"].values[0] == "two lines here"


def test_bad_files_name_file_and_line(tmp_path):
    with pytest.raises(LogError, match="no such file"):
        load_log(tmp_path / "missing.alog")
    with pytest.raises(LogError, match="directory"):
        load_log(tmp_path)
    junk = tmp_path / "junk.alog"
    junk.write_bytes(b"%% LOGSTART 0\n" + bytes(range(256)) * 4)
    with pytest.raises(LogError, match=r"junk\.alog:2: binary data") as err:
        load_log(junk)
    assert err.value.line == 2


def test_a_line_that_is_not_an_entry_continues_the_value_before_it(tmp_path):
    """MOOS-IvP's rule (getNextRawALogEntry): a line whose first field is not a time is no entry;
    pLogger writes a multi-line string verbatim, so such lines belong to the value above."""
    p = tmp_path / "multi.alog"
    p.write_text(format_header("x", 0.0, "now") + alog_line(1.0, "A", 1.0, "s")
                 + "hello world this is not a log\n" + alog_line(1.5, "NOTE", "first", "s")[:-2]
                 + "\n  second line\n\nthird \n" + alog_line(2.0, "A", 2.0, "s"))
    log = load_log(p)
    assert log.lines == 3 and list(log["A"].values) == [1.0, 2.0]
    assert list(log["NOTE"].values) == ["first\n  second line\n\nthird"]
    assert log.continuation_lines == 3
    kinds = {w.kind: (w.count, w.line) for w in log.warnings}
    assert kinds == {"stray_line": (1, 7), "continuation": (3, 8)}
    assert "multi.alog:7:" in log.warnings[0] and "hello world" in log.warnings[0]


def test_cut_last_line_is_a_warning_not_an_error(tmp_path):
    p = tmp_path / "cut.alog"
    whole = format_header("x", 0.0, "now") + alog_line(1.0, "A", 1.0, "s")
    p.write_text(whole + "2.5")
    log = read_alog(p)
    assert len(log["A"]) == 1 and "cut last line" in log.warnings[0]
    p.write_text(whole + alog_line(2.0, "A", 2.0, "s")[:-1])
    log = read_alog(p)
    np.testing.assert_array_equal(log["A"].values, [1.0, 2.0])
    assert "no newline" in log.warnings[0]


def test_write_many_writes_the_same_lines_as_write(tmp_path):
    rng = np.random.default_rng(11)
    items = []
    for i in range(300):
        name = ["NAV_X", "A_LONG_VARIABLE_NAME_OVER_20", "HELM_STATE"][i % 3]
        texts = (f"text {i}", "50 % of %s", "two\nlines", "crlf\r\nend", "", "r\r")
        value = (float(rng.normal() * 10.0 ** int(rng.integers(-6, 12))) if i % 4
                 else texts[i // 4 % len(texts)] if i % 8 else int(rng.integers(-5, 5)))
        t = float(i * 0.1 + rng.uniform(0, 1e4 if i % 50 == 0 else 1))
        items.append((name, t, value, ["sim", "a_source_longer_than_15"][i % 2],
                      ["aux", None, "", "a%b", None][i % 5]))
    one, many = AlogWriter(tmp_path / "one.alog", logstart=0.0, opened="x", log_file="f"), \
        AlogWriter(tmp_path / "many.alog", logstart=0.0, opened="x", log_file="f")
    for it in items:
        one.write(*it)
    many.write_many(items[:150])
    many.write_many(iter(items[150:]))
    one.close()
    many.close()
    assert (tmp_path / "one.alog").read_text() == (tmp_path / "many.alog").read_text()
    with pytest.raises(ValueError, match="without spaces"):
        AlogWriter(tmp_path / "bad.alog").write_many([("BAD NAME", 0.0, 1.0, "s", None)])


def test_pLogger_columns_tell_a_value_line_that_looks_like_an_entry(tmp_path):
    """``1 alpha OK`` inside a multi-line string: a number and two words, as an entry line has,
    but not in the 15 columns pLogger gives every time."""
    p = tmp_path / "list.alog"
    p.write_text(format_header("x", 0.0, "now")
                 + "".join(alog_line(0.1 * i, "A", 1.0, "s") for i in range(10))
                 + alog_line(1.5, "REPORT", "vehicles:", "app")[:-2] + "\n1 alpha OK\n"
                 + "2 bravo lost \n" + alog_line(2.0, "A", 2.0, "s") + "3 charlie late\n")
    log = load_log(p)
    assert list(log["REPORT"].values) == ["vehicles:\n1 alpha OK\n2 bravo lost"]
    assert log.lines == 13 and "alpha" not in log and log.continuation_lines == 2
    (like,) = [w for w in log.warnings if w.kind == "entry_like"]
    assert (like.count, like.line) == (2, 17)
    # after a number there is no value to continue: the last line stays an entry
    assert list(log["charlie"].values) == [""] and log["charlie"].times[0] == 3.0
