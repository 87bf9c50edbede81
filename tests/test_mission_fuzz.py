"""Seeded fuzz of mission files through ``auv launch FILE --check``: never a traceback.

Every shipped mission is mutated at every depth (a value turned into another type, NaN, ±inf,
±1e308, a negative, a key deleted, an unknown key added, an item appended to a list) and handed
to the real command line in this process. The loader must answer each with exit 0 (the mission
can be flown) or exit 2 and one line naming the file and line; any other exit, or an exception
escaping the command, is a failure that names the mutation.
"""

from __future__ import annotations

import contextlib
import copy
import io
import re
import shutil

import numpy as np
import pytest
import yaml

from apps.cli import main
from apps.launch.mission import MISSIONS_DIR

#: Values a mutation puts in place of another.
WILD = [float("nan"), float("inf"), -float("inf"), 1e308, -1e308, -1, -7.5, 0, 10**12, 2**70,
        "text", "", True, False, None, [], [1, 2], {}, {"a": 1}, 3.7, ".inf"]

CASES = 2400
SEED = 20261222


def _paths(node, path=()):
    yield path
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*path, i))


def _mutate(data: dict, rng: np.random.Generator) -> tuple[dict, str]:
    """One random mutation of ``data`` (a copy), and its description."""
    d = copy.deepcopy(data)
    spots = [p for p in _paths(d) if p]
    path = spots[rng.integers(len(spots))]
    parent = d
    for k in path[:-1]:
        parent = parent[k]
    key = path[-1]
    op = int(rng.integers(4))
    wild = WILD[rng.integers(len(WILD))]
    if op == 0:
        parent[key] = wild
        what = f"{wild!r}"
    elif op == 1:
        del parent[key]
        what = "deleted"
    else:
        target = parent[key]
        if isinstance(target, dict):
            target["zz_unknown_key"] = wild
            what = "unknown key added"
        elif isinstance(target, list):
            target.append(wild)
            what = f"{wild!r} appended"
        else:
            parent[key] = -abs(target) if isinstance(target, (int, float)) and op == 2 else wild
            what = f"{parent[key]!r}"
    return d, f"{'.'.join(map(str, path))} = {what}"


def _check(path) -> tuple[int, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(["launch", str(path), "--check", "--quiet"])
        except SystemExit as exc:  # argparse
            rc = int(exc.code or 0)
    return rc, err.getvalue()


@pytest.mark.slow
def test_mutated_missions_are_flown_or_refused_in_one_line(tmp_path):
    shipped = sorted(p for p in MISSIONS_DIR.glob("*.yaml"))
    for p in shipped:  # ``extends: _base.yaml`` finds its base beside the mutant
        shutil.copy(p, tmp_path / p.name)
    texts = {p.name: yaml.safe_load(p.read_text(encoding="utf-8")) for p in shipped}
    rng = np.random.default_rng(SEED)
    outcomes = {0: 0, 2: 0}
    for i in range(CASES):
        name = shipped[rng.integers(len(shipped))].name
        mutant, what = _mutate(texts[name], rng)
        path = tmp_path / f"mutant_{name}"
        path.write_text(yaml.safe_dump(mutant, sort_keys=False), encoding="utf-8")
        try:
            rc, err = _check(path)
        except Exception as exc:  # noqa: BLE001 - the point of the test
            pytest.fail(f"case {i}: {name}: {what}: {type(exc).__name__}: {exc}")
        assert rc in (0, 2), f"case {i}: {name}: {what}: exit {rc}: {err}"
        if rc == 2:
            lines = err.strip().splitlines()
            assert len(lines) == 1, f"case {i}: {name}: {what}: {err}"
            # the file and line the bad value came from: the mutant or the mission it extends
            assert re.search(rf"{re.escape(str(tmp_path))}/[\w.]+\.yaml:\d+: ", lines[0]), \
                f"case {i}: {name}: {what}: no file:line named: {err}"
        outcomes[rc] += 1
    # Both answers happen: the mutations reach fields that matter and ones that do not.
    assert outcomes[2] > CASES // 4, outcomes
    assert outcomes[0] > CASES // 20, outcomes


@pytest.mark.parametrize("text, where", [
    ("apps: .inf\n", "apps"),
    ("apps: [sim, helm]\n", "apps"),
    ("apps:\n  helm: 1000000000000\n", "apps.helm"),
    ("apps:\n  helm:\n    plan:\n      - {leg: {hold: 1}}\n", "leg"),
    ("apps:\n  helm:\n    plan:\n      - {leg: [hold]}\n", "leg"),
])
def test_outside_mission_files_exit_2_with_one_line(tmp_path, text, where):
    # the kinds of file that ended in a traceback (issue 28): each now exits 2 naming file:line
    path = tmp_path / "outside.yaml"
    path.write_text("name: outside\n" + text, encoding="utf-8")
    rc, err = _check(path)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and f"{path}:" in lines[0] and where in lines[0], err


@pytest.mark.parametrize("argv, what", [
    (["poke", "--port", "0", "X=1"], "--port"),
    (["poke", "--port", "99999", "X=1"], "--port"),
    (["launch", "rudder_steps", "--warp", "nan"], "--warp"),
    (["launch", "rudder_steps", "--warp", "0"], "--warp"),
    (["launch", "rudder_steps", "--seed", "-1"], "--seed"),
    (["launch", "rudder_steps", "--timeout", "inf"], "--timeout"),
    (["launch", "rudder_steps", "--tick", "-0.1"], "--tick"),
    (["scope", "--width", "0"], "--width"),
    (["batch", "straight_run", "--runs", "0"], "--runs"),
    (["replay", "x.alog", "--web-port", "70000"], "--web-port"),
])
def test_bad_numbers_on_the_command_line_exit_2(argv, what):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()), \
            pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert f"argument {what}" in err.getvalue(), err.getvalue()


def test_a_moos_bin_without_moosdb_exits_2_with_one_line(tmp_path):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(["bench", "moos", "--moos-bin", str(tmp_path)])
    assert rc == 2
    lines = err.getvalue().strip().splitlines()
    assert len(lines) == 1 and "--moos-bin" in lines[0] and "no MOOSDB" in lines[0], lines
