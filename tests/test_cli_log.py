"""``auv log info`` and ``auv log csv`` on real and made-up logs, and their error messages."""

from __future__ import annotations

import csv
import io
import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from alogs import write_alog

from apps.cli import main
from bus.logs.types import Message

SHARED = Path(__file__).parents[1] / ".." / "shared"
REAL = SHARED / "data" / "alog" / "pearl_square_2021-08-04.alog"
needs_real = pytest.mark.skipif(not REAL.exists(), reason=f"shared real log not found at {REAL}")


def run(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


@needs_real
def test_info_json_on_the_real_log(capsys):
    rc, out, _ = run(capsys, "log", "info", str(REAL), "--json")
    assert rc == 0
    d = json.loads(out)
    rows = [ln.split() for ln in REAL.read_text().splitlines() if not ln.startswith("%%")]
    plain = Counter(r[1] for r in rows)
    assert {n: v["count"] for n, v in d["variables"].items()} == dict(plain)
    assert d["lines"] == len(rows) and d["format"] == "alog"
    assert d["logstart"] == pytest.approx(1628104076.48, abs=1e-6)
    times = [float(r[0]) for r in rows]
    assert (d["start"], d["end"]) == (min(times), max(times))
    nav = d["variables"]["NAV_HEADING"]
    heading_t = [float(r[0]) for r in rows if r[1] == "NAV_HEADING"]
    assert (nav["first"], nav["last"]) == (min(heading_t), max(heading_t))
    assert nav["type"] == "double"
    assert d["variables"]["BHV_IPF"]["sources"] == ["pHelmIvP:waypt_square"]


@needs_real
def test_info_text_lists_variables(capsys):
    rc, out, _ = run(capsys, "log", "info", str(REAL))
    assert rc == 0
    line = next(ln for ln in out.splitlines() if ln.startswith("NAV_HEADING "))
    assert line.split()[:3] == ["NAV_HEADING", "double", "88"]
    assert "variables  135" in out


def _small(tmp_path: Path) -> Path:
    p = tmp_path / "s.alog"
    write_alog(p, [Message(0.0, "A", 1.25, "x"), Message(0.5, "B", "hi, there", "y:aux"),
                   Message(1.0, "A", -2.5, "x"), Message(1.0, "C", 9.0, "z")], logstart=0.0)
    return p


def test_csv_long_and_wide(tmp_path, capsys):
    p = _small(tmp_path)
    rc, out, _ = run(capsys, "log", "csv", str(p), "A", "B")
    assert rc == 0
    rows = list(csv.reader(io.StringIO(out)))
    assert rows == [["time", "variable", "value", "source"], ["0.0", "A", "1.25", "x"],
                    ["0.5", "B", "hi, there", "y:aux"], ["1.0", "A", "-2.5", "x"]]
    rc, out, _ = run(capsys, "log", "csv", str(p), "B", "A", "--wide")
    rows = list(csv.reader(io.StringIO(out)))
    assert rows == [["time", "B", "A"], ["0.0", "", "1.25"], ["0.5", "hi, there", "1.25"],
                    ["1.0", "hi, there", "-2.5"]]


@needs_real
def test_csv_of_the_real_log_has_every_sample(capsys):
    rc, out, _ = run(capsys, "log", "csv", str(REAL), "NAV_HEADING", "DESIRED_RUDDER")
    assert rc == 0
    rows = list(csv.DictReader(io.StringIO(out)))
    lines = [ln.split() for ln in REAL.read_text().splitlines() if not ln.startswith("%%")]
    for name in ("NAV_HEADING", "DESIRED_RUDDER"):
        want = sorted(float(r[3]) for r in lines if r[1] == name)
        got = sorted(float(r["value"]) for r in rows if r["variable"] == name)
        np.testing.assert_allclose(got, want, rtol=0, atol=0)
    t = [float(r["time"]) for r in rows]
    assert t == sorted(t)


def test_info_reads_an_rrd_too(tmp_path, capsys):
    from bus.logs import load_log
    from bus.logs.rrd.write import write_rrd

    p = _small(tmp_path)
    write_rrd(load_log(p), tmp_path / "s.rrd")
    rc, out, _ = run(capsys, "log", "info", str(tmp_path / "s.rrd"), "--json")
    d = json.loads(out)
    assert rc == 0 and d["format"] == "rrd"
    assert {n: v["count"] for n, v in d["variables"].items()} == {"A": 2, "B": 1, "C": 1}
    assert d["variables"]["B"]["sources"] == ["y:aux"]


def test_errors_exit_2_with_one_clear_message(tmp_path, capsys):
    rc, _, err = run(capsys, "log", "info", str(tmp_path / "nope.alog"))
    assert rc == 2 and "nope.alog: no such file" in err
    junk = tmp_path / "junk.alog"
    junk.write_bytes(b"\x00\xff" * 100)
    rc, _, err = run(capsys, "log", "csv", str(junk), "A")
    assert rc == 2 and "junk.alog:1: binary data" in err and err.count("\n") == 1
    rc, out, err = run(capsys, "log", "csv", str(_small(tmp_path)), "A", "NAV_Q")
    assert rc == 2 and out == ""
    assert "no variable 'NAV_Q'" in err and err.count("\n") == 1


def test_bytes_that_are_not_utf8_go_out_as_they_came_in(tmp_path):
    """A strict UTF-8 terminal setting must not turn odd bytes into a traceback."""
    import os
    import subprocess
    import sys

    p = tmp_path / "bytes.alog"
    p.write_bytes(b"%% LOGSTART 0\n0.500           NAV_\xffX               s\xe9rc            "
                  b"1.50000      \n1.000           NOTE                 app             "
                  b"caf\xe9 \xff \n")
    env = {**os.environ, "PYTHONIOENCODING": "utf-8:strict"}
    for args, want in ((["info", str(p)], b"NAV_\xffX "), (["csv", str(p), "NOTE"],
                                                          b"1.0,NOTE,caf\xe9 \xff,app\n")):
        res = subprocess.run([sys.executable, "-m", "apps.cli", "log", *args], env=env,
                             capture_output=True, timeout=120)
        assert res.returncode == 0 and res.stderr == b"", res.stderr
        assert want in res.stdout
