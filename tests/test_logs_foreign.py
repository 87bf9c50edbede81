"""Logs of other MOOS-IvP communities (generated after public ones, :mod:`tests.alogs`): every
entry found, no continuation line counted, kinds kept through garbage, times odd or wild."""

from __future__ import annotations

import json

import alogs
import numpy as np
import pytest

from apps.cli import main
from bus.logs import load_log
from bus.logs.compare import differences
from bus.logs.rrd.read import read_rrd


def write(tmp_path, made: alogs.Made, name: str = "LOG_X.alog"):
    p = tmp_path / name
    p.write_bytes(made.text.encode("utf-8", "surrogateescape"))
    if made.blog is not None:
        (tmp_path / "LOG_X.blog").write_bytes(made.blog)
    return p


def assert_holds_truth(log, made: alogs.Made) -> None:
    """Counts, kinds, sources and values per variable equal what the generator wrote."""
    truth = made.truth()
    assert {n: (s.kind, len(s)) for n, s in log.series.items()} == {
        n: (d["kind"], d["count"]) for n, d in truth.items()}
    for n, d in truth.items():
        s = log[n]
        assert s.unique_sources() == d["sources"], n
        if s.numeric:
            np.testing.assert_array_equal(s.values, d["values"], err_msg=n)
        else:
            assert list(s.values) == d["values"], n
    assert log.lines == len(made.entries)


OPTIONS = [
    {}, {"multiline": True}, {"multiline": True, "crlf": True}, {"tabs": True},
    {"external": True, "binary": True}, {"multiline": True, "cut": True},
    {"wild": ("negative", "back")}, {"wild": ("centuries",)}, {"wild": ("outlier",)},
]


@pytest.mark.parametrize("gen", alogs.GENERATIONS)
@pytest.mark.parametrize("opts", OPTIONS, ids=lambda o: "-".join(o) or "plain")
def test_generated_logs_read_completely(tmp_path, gen, opts):
    made = alogs.make(sum(map(ord, gen + str(opts))), gen, **opts)
    log = load_log(write(tmp_path, made))
    assert_holds_truth(log, made)
    kinds = {w.kind for w in log.warnings}
    if opts.get("multiline"):
        assert "continuation" in kinds
        assert log.continuation_lines == made.continuation_lines > 0
    if opts.get("cut"):
        assert "no_newline" in kinds
    wild = set(opts.get("wild", ()))
    assert ("before_start" in kinds) == bool(wild & {"negative", "centuries", "outlier"})
    assert ("time_outlier" in kinds) == ("outlier" in wild)
    assert ("out_of_order" in kinds) == bool(wild & {"back", "negative", "outlier"})


def test_db_varsummary_table_is_one_value_as_posted(tmp_path):
    made = alogs.make(3, "moos2021", n=400, multiline=True)
    log = load_log(write(tmp_path, made))
    posted = [e.value for e in made.entries if e.name == "DB_VARSUMMARY"]
    assert len(posted) > 5 and list(log["DB_VARSUMMARY"].values) == posted
    assert all(v.endswith("Hz D  " + v.rsplit("D  ", 1)[1]) for v in posted)
    rows = sum(v.count("\n") for v in posted)  # one row a variable, each ending in "\n"
    assert log.continuation_lines >= rows + len(posted)  # rows + pLogger's final-space line
    ais = [e.value for e in made.entries if e.name == "AIS_REPORT"]
    assert list(log["AIS_REPORT"].values) == ais and ais[0].endswith("\r\n")


# ("marked", "35") is left out: D:35 is a double, marked files need no padding
@pytest.mark.parametrize("gen, garbage", [
    (g, b) for g in ("moos2007", "moos2021", "ivp2025", "marked")
    for b in ("garbage!", "35", "", "1.5.3        ", "12.3e") if (g, b) != ("marked", "35")])
def test_one_planted_bad_value_leaves_its_variable_numeric(tmp_path, gen, garbage):
    made = alogs.make(11, gen, n=300, plant=garbage)
    (bad,) = made.dropped
    p = write(tmp_path, made)
    log = load_log(p)
    assert log["NAV_HEADING"].kind == "double"
    assert_holds_truth(log, made)
    assert log.dropped == {"NAV_HEADING": 1}
    (w,) = [w for w in log.warnings if w.kind == "bad_value"]
    assert (w.variable, w.count, w.line) == ("NAV_HEADING", 1, bad.line)
    shown = ("D:" if gen == "marked" else "") + garbage
    assert str(w).startswith(f"{p}:{bad.line}: ") and repr(shown) in str(w)


def test_a_crlf_copy_reads_like_the_original(tmp_path):
    made = alogs.make(5, "ivp2025", n=300, multiline=True)
    a = load_log(write(tmp_path, made, "a.alog"))
    made.text = made.text.replace("\n", "\r\n")
    b = load_log(write(tmp_path, made, "b.alog"))
    assert differences(a, b) == []


def _info(capsys, path) -> dict:
    assert main(["log", "info", str(path), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _per_variable(d: dict) -> dict:
    return {n: (v["type"], v["count"], v["sources"]) for n, v in d["variables"].items()}


@pytest.mark.parametrize("opts", [
    {"multiline": True, "binary": True, "external": True},
    {"wild": ("centuries",)}, {"wild": ("outlier", "negative")},
], ids=["multiline-binary", "centuries", "outlier"])
def test_replay_save_keeps_every_variable(tmp_path, capsys, opts):
    made = alogs.make(21, "moos2021", n=400, **opts)
    src = write(tmp_path, made)
    out = tmp_path / "out.rrd"
    assert main(["replay", str(src), "--save", str(out)]) == 0
    assert "checked" in capsys.readouterr().err
    a, b = _info(capsys, src), _info(capsys, out)
    assert _per_variable(b) == _per_variable(a)
    assert (b["start"], b["end"]) == (a["start"], a["end"])  # exact, wild times included
    assert b["logstart"] == a["logstart"]
    assert differences(load_log(src), read_rrd(out)) == []


def test_text_that_is_not_utf8_survives_the_rrd(tmp_path, capsys):
    made = alogs.make(8, "moos2021", n=200)
    raw = made.text.encode()
    raw = raw.replace(b"DRIVE", b"DR\xffVE").replace(b"uSimMarine", b"uSim\xe9arine", 3)
    src = tmp_path / "bytes.alog"
    src.write_bytes(raw + b"1.000           ODD\xfe_NAME         s\\rc            a\\b \n")
    log = load_log(src)
    assert "DR\udcffVE" in log["IVPHELM_STATE"].values
    out = tmp_path / "bytes.rrd"
    assert main(["replay", str(src), "--save", str(out)]) == 0, capsys.readouterr().err
    back = read_rrd(out)
    assert differences(log, back) == []
    assert back["ODD\udcfe_NAME"].values[0] == "a\\b"
    assert back["ODD\udcfe_NAME"].unique_sources() == ["s\\rc"]


def test_replay_save_names_what_the_rrd_lacks_and_exits_1(tmp_path, capsys, monkeypatch):
    """If Rerun (or a bug) leaves a variable out, --save says which and fails."""
    from bus.logs.rrd import write as rrd_write

    made = alogs.make(4, "moos2021", n=200)
    src = write(tmp_path, made)
    real = rrd_write.RrdWriter.log_series

    def lossy(self, series, seq=None):
        if series.name != "NAV_HEADING":
            real(self, series, seq)

    monkeypatch.setattr(rrd_write.RrdWriter, "log_series", lossy)
    rc = main(["replay", str(src), "--save", str(tmp_path / "o.rrd")])
    err = capsys.readouterr().err
    n = made.truth()["NAV_HEADING"]["count"]
    assert rc == 1 and "does not hold everything" in err
    assert f"NAV_HEADING: missing ({n} double samples)" in err and "wrote" not in err
