"""``auv poke`` and ``auv scope`` against real processes; ``auv --help``."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import ROOT, recorder_lines, wait_for

from apps.commands.poke import parse_assignment
from apps.commands.scope import format_table
from bus.wire import Message


def auv(*args: str, timeout: float = 30) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "apps.cli", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=ROOT)


def test_parse_assignment():
    assert parse_assignment("DESIRED_HEADING=90") == ("DESIRED_HEADING", 90.0)
    assert parse_assignment("NOTE=hello, world") == ("NOTE", "hello, world")
    assert parse_assignment("N:=12") == ("N", "12")
    assert parse_assignment("X=nan") == ("X", "nan")
    assert parse_assignment("E=a=b") == ("E", "a=b")


def test_format_table_ages_against_newest():
    latest = {"A": Message("A", 1.5, "D", 10.0, "sim"), "B": Message("B", "x" * 50, "S", 7.5, "h")}
    table = format_table(latest, {"A": 3, "B": 1}, width=10).splitlines()
    assert table[1].split()[:5] == ["A", "1.5", "sim", "10.00", "0.00"]
    assert table[2].split()[:5] == ["B", "xxxxxxx...", "h", "7.50", "2.50"]


def test_help_lists_subcommands():
    r = auv("--help")
    assert r.returncode == 0
    for cmd in ("poke", "scope", "bench", "model", "log", "replay"):
        assert cmd in r.stdout


def test_poke_bad_assignment_exits_2():
    r = auv("poke", "--community", "nobody", "--port", "1", "NOEQUALS")
    assert r.returncode == 2 and "expected NAME=VALUE" in r.stderr


@pytest.mark.process
def test_poke_reaches_a_registered_app_and_scope_shows_it(procs, tmp_path, community, port):
    out = tmp_path / "rec.jsonl"
    procs.busapp("recorder", "rec", json.dumps({"out": str(out), "patterns": ["DESIRED_*"]}))
    procs.busapp("pinger", "ping", json.dumps({"app_tick": 10}))
    r = auv("poke", "--community", community, "--port", str(port), "DESIRED_HEADING=90",
            "DESIRED_NOTE:=45")
    assert r.returncode == 0, r.stderr

    def got():
        return {x["name"]: x for x in recorder_lines(out) if "name" in x}

    recs = wait_for(lambda: len(got()) == 2 and got())
    assert recs["DESIRED_HEADING"]["v"] == 90.0 and recs["DESIRED_HEADING"]["k"] == "D"
    assert recs["DESIRED_NOTE"]["v"] == "45" and recs["DESIRED_NOTE"]["src"] == "poke"
    r = auv("scope", "--community", community, "--port", str(port), "--once", "--wait", "2.0")
    assert r.returncode == 0, r.stderr
    names = {line.split()[0] for line in r.stdout.splitlines()[1:]}
    assert {"PING_N", "PING_S", "PING_B", "DESIRED_HEADING"} <= names  # the recorder retains
