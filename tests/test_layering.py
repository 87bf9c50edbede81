"""The house rules, checked on the source: layering, no import cycles, module length.

Every module of ``apps``, ``bus`` and ``vehicle`` is parsed with :mod:`ast` (nothing is imported)
and every ``import`` / ``from … import`` in it, at module level or inside a function, becomes an
edge to the module it names (``from bus.logs import alog`` names ``bus.logs.alog`` when that is a
module, else ``bus.logs``). The rules:

- ``vehicle`` imports neither ``bus`` nor ``apps``; ``bus`` imports neither ``apps`` nor
  ``vehicle`` (the README's "imports point one way");
- inside ``vehicle`` the subpackages import only those listed for them in :data:`VEHICLE_ORDER`
  (what each package's docstring says it may import);
- no import cycle between modules (a strongly connected component of more than one module, or a
  module importing itself);
- no module longer than :data:`MAX_LINES` lines (the guide's ~400, with a margin);
- no import chain deeper than :data:`MAX_DEPTH` inside a package: the number of modules in the
  longest chain A imports B imports C … where every module is inside the same second-level
  package (``vehicle.sysid``, ``apps.launch``, ``bus.logs``; its ``__init__`` counts);
- no module named ``bench`` (``bench.py`` or a ``bench/`` package) in ``bus`` or ``vehicle``:
  the benchmarks live in ``apps/bench/``.

The checker tests itself on a small synthetic tree with a planted reverse import, a planted cycle,
a planted long module, a planted deep chain and a planted benchmark module.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("apps", "bus", "vehicle")
MAX_LINES = 450
#: Longest import chain inside one second-level package (modules in the chain).
MAX_DEPTH = 6
#: Top-level packages that hold no benchmark module (they live in apps/bench/).
NO_BENCH = ("bus", "vehicle")

#: Top-level packages each package must not import.
FORBIDDEN = {"vehicle": {"bus", "apps"}, "bus": {"apps", "vehicle"}}

#: The vehicle subpackages (and modules) each may import (see vehicle/__init__.py).
VEHICLE_ORDER = {
    "model": set(),
    "linear": {"model"},
    "sim": {"model", "linear"},
    "hull": {"model", "linear"},
    "control": {"model"},
    "sysid": {"model", "linear", "sim", "control", "plotting"},
    "design": {"model", "linear", "sim", "control", "sysid"},
    "plotting": set(),
}


def module_files(root: Path, packages=PACKAGES) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` under the given top-level packages."""
    out = {}
    for pkg in packages:
        for f in sorted((root / pkg).rglob("*.py")):
            if ".venv" in f.parts:
                continue
            parts = list(f.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


def imports_of(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The project modules that module ``name`` (file ``path``) imports, anywhere in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    is_pkg = path.name == "__init__.py"
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                here = name.split(".") if is_pkg else name.split(".")[:-1]
                up = here[: len(here) - (node.level - 1)]
                base = ".".join(up + ([base] if base else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                       for a in node.names]
        else:
            continue
        for t in targets:
            # the longest project module that the dotted name starts with
            parts = t.split(".")
            while parts and ".".join(parts) not in modules:
                parts.pop()
            if parts:
                out.add(".".join(parts))
    return out


def import_graph(root: Path, packages=PACKAGES) -> dict[str, set[str]]:
    """Module -> the project modules it imports."""
    modules = module_files(root, packages)
    return {m: imports_of(m, f, modules) for m, f in modules.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Import cycles: strongly connected components of more than one module (Tarjan), and
    modules importing themselves."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        # iterative Tarjan: (node, iterator over its successors)
        work = [(v, iter(sorted(graph.get(v, ()))))]
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        while work:
            node, it = work[-1]
            for w in it:
                if w not in graph:
                    continue
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                    break
                if w in on:
                    low[node] = min(low[node], index[w])
            else:
                work.pop()
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[node])
                if low[node] == index[node]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == node:
                            break
                    if len(comp) > 1 or node in graph.get(node, ()):
                        found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def layering_faults(graph: dict[str, set[str]]) -> list[str]:
    """Imports against :data:`FORBIDDEN` and :data:`VEHICLE_ORDER`, one line each."""
    faults = []
    for mod, deps in sorted(graph.items()):
        top = mod.split(".")[0]
        for dep in sorted(deps):
            dtop = dep.split(".")[0]
            if dtop in FORBIDDEN.get(top, ()):
                faults.append(f"{mod} imports {dep}: {top} must not import {dtop}")
            if top == dtop == "vehicle" and mod.count(".") and dep.count("."):
                sub, dsub = mod.split(".")[1], dep.split(".")[1]
                if sub != dsub and sub in VEHICLE_ORDER and dsub not in VEHICLE_ORDER[sub]:
                    faults.append(f"{mod} imports {dep}: vehicle.{sub} may import only "
                                  f"{sorted(VEHICLE_ORDER[sub]) or 'nothing of vehicle'}")
    return faults


def long_modules(root: Path, packages=PACKAGES, limit: int = MAX_LINES) -> list[str]:
    """Modules longer than ``limit`` lines."""
    out = []
    for f in module_files(root, packages).values():
        n = len(f.read_text(encoding="utf-8").splitlines())
        if n > limit:
            out.append(f"{f.relative_to(root)}: {n} lines (limit {limit})")
    return out


def _package(mod: str, root: Path) -> str | None:
    """The second-level package ``mod`` is inside (``vehicle.sysid`` of ``vehicle.sysid.fit``),
    None for a top-level package or a module directly in one (``bus.wire``)."""
    parts = mod.split(".")
    if len(parts) < 2 or not (root.joinpath(*parts[:2]) / "__init__.py").exists():
        return None
    return ".".join(parts[:2])


def deepest_chains(graph: dict[str, set[str]], root: Path) -> dict[str, list[str]]:
    """Second-level package -> its longest import chain inside it (a list of modules, the
    importer first). Cycles are :func:`cycles`' to report: a module already on the chain ends
    it."""
    pkg = {m: _package(m, root) for m in graph}
    memo: dict[str, list[str]] = {}

    def chain(m: str, on: frozenset) -> list[str]:
        if m in memo:
            return memo[m]
        best: list[str] = []
        for d in sorted(graph.get(m, ())):
            if d in graph and d not in on and pkg[d] == pkg[m]:
                c = chain(d, on | {d})
                if len(c) > len(best):
                    best = c
        memo[m] = [m, *best]
        return memo[m]

    out: dict[str, list[str]] = {}
    for m in sorted(graph):
        if pkg[m] is not None:
            c = chain(m, frozenset({m}))
            if len(c) > len(out.get(pkg[m], [])):
                out[pkg[m]] = c
    return out


def deep_packages(graph: dict[str, set[str]], root: Path, limit: int = MAX_DEPTH) -> list[str]:
    """Packages whose longest inner import chain has more than ``limit`` modules, one line each."""
    return [f"{p}: {len(c)} modules deep (limit {limit}): {' -> '.join(c)}"
            for p, c in sorted(deepest_chains(graph, root).items())
            if len(c) > limit]


def bench_modules(root: Path, packages=NO_BENCH) -> list[str]:
    """Modules or packages named ``bench`` under the given top-level packages."""
    return sorted(str(f.relative_to(root)) for pkg in packages for f in (root / pkg).rglob("bench*")
                  if ".venv" not in f.parts and (f.name == "bench.py" or
                                                 (f.name == "bench" and f.is_dir())))


# --- the tree ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def graph():
    return import_graph(ROOT)


def test_the_tree_keeps_the_layers(graph):
    assert len(graph) > 100  # the checker sees the whole tree
    assert layering_faults(graph) == []


def test_the_tree_has_no_import_cycles(graph):
    assert cycles(graph) == []


def test_no_module_is_too_long():
    assert long_modules(ROOT) == []


def test_no_package_imports_too_deep(graph):
    assert deep_packages(graph, ROOT) == []


def test_bus_and_vehicle_hold_no_benchmark():
    assert bench_modules(ROOT) == []


def test_every_package_says_what_lives_there():
    missing = []
    for pkg in PACKAGES:
        for init in sorted((ROOT / pkg).rglob("__init__.py")):
            doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8")))
            if not doc or len(doc) < 40:
                missing.append(str(init.relative_to(ROOT)))
    assert missing == []


def test_every_vehicle_subpackage_is_in_the_order():
    subs = {p.name for p in (ROOT / "vehicle").iterdir()
            if (p / "__init__.py").exists()} | {"control", "plotting"}
    assert subs == set(VEHICLE_ORDER)


# --- the checker on planted faults ------------------------------------------------------------

def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        f = tmp_path / rel
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(text, encoding="utf-8")
    return tmp_path


CLEAN = {
    "apps/__init__.py": '"""apps"""\n',
    "apps/run.py": "from bus.core import post\nfrom vehicle.model.law import gain\n",
    "bus/__init__.py": '"""bus"""\n',
    "bus/core.py": "import json\n\ndef post():\n    from bus import util\n",
    "bus/util.py": "X = 1\n",
    "vehicle/__init__.py": '"""vehicle"""\n',
    "vehicle/model/__init__.py": '"""model"""\n',
    "vehicle/model/law.py": "import math\n\ndef gain():\n    return math.pi\n",
    "vehicle/design/__init__.py": '"""design"""\n',
    "vehicle/design/tune.py": "from vehicle.model import law\nfrom . import score\n",
    "vehicle/design/score.py": "from ..model.law import gain\n",
}


def test_checker_passes_a_clean_tree(tmp_path):
    root = _tree(tmp_path, CLEAN)
    g = import_graph(root)
    assert g["vehicle.design.tune"] == {"vehicle.model.law", "vehicle.design.score"}
    assert g["vehicle.design.score"] == {"vehicle.model.law"}  # relative import resolved
    assert g["bus.core"] == {"bus.util"}  # an import inside a function counts
    assert layering_faults(g) == [] and cycles(g) == []


def test_checker_catches_a_planted_reverse_import(tmp_path):
    root = _tree(tmp_path, {**CLEAN, "vehicle/model/law.py": "def gain():\n    import bus.core\n",
                            "bus/util.py": "from apps import run\n"})
    faults = layering_faults(import_graph(root))
    assert faults == ["bus.util imports apps.run: bus must not import apps",
                      "vehicle.model.law imports bus.core: vehicle must not import bus"]


def test_checker_catches_a_vehicle_package_importing_upwards(tmp_path):
    root = _tree(tmp_path, {**CLEAN, "vehicle/model/law.py": "from vehicle.design import tune\n"})
    faults = layering_faults(import_graph(root))
    assert len(faults) == 1 and faults[0].startswith(
        "vehicle.model.law imports vehicle.design.tune: vehicle.model may import only")


def test_checker_catches_a_planted_cycle(tmp_path):
    root = _tree(tmp_path, {**CLEAN, "bus/util.py": "def f():\n    from bus.core import post\n",
                            "vehicle/design/score.py": "from vehicle.design.tune import x\n"})
    assert cycles(import_graph(root)) == [["bus.core", "bus.util"],
                                          ["vehicle.design.score", "vehicle.design.tune"]]


def test_checker_catches_a_three_module_cycle_and_a_self_import(tmp_path):
    root = _tree(tmp_path, {**CLEAN, "bus/a.py": "import bus.b\n", "bus/b.py": "import bus.c\n",
                            "bus/c.py": "from bus import a\n", "bus/d.py": "import bus.d\n"})
    assert cycles(import_graph(root)) == [["bus.a", "bus.b", "bus.c"], ["bus.d"]]


def test_checker_catches_a_long_module(tmp_path):
    root = _tree(tmp_path, {**CLEAN, "apps/big.py": "x = 1\n" * (MAX_LINES + 1)})
    assert long_modules(root) == [f"apps/big.py: {MAX_LINES + 1} lines (limit {MAX_LINES})"]


def _chain_tree(n: int) -> dict[str, str]:
    """bus.logs.m1 imports m2 … imports mn (n modules deep), beside the clean tree."""
    files = {"bus/logs/__init__.py": '"""logs"""\n'}
    for i in range(1, n + 1):
        files[f"bus/logs/m{i}.py"] = f"from bus.logs import m{i + 1}\n" if i < n else "X = 1\n"
    return {**CLEAN, **files}


def test_checker_measures_the_depth_inside_a_package(tmp_path):
    root = _tree(tmp_path, {**_chain_tree(MAX_DEPTH),
                            # a chain through another package does not count
                            "vehicle/design/score.py": "from vehicle.model.law import gain\n",
                            "vehicle/model/law.py": "import bus.logs.m1\n"})
    g = import_graph(root)
    chains = deepest_chains(g, root)
    assert chains["bus.logs"] == [f"bus.logs.m{i}" for i in range(1, MAX_DEPTH + 1)]
    assert chains["vehicle.design"] == ["vehicle.design.tune", "vehicle.design.score"]
    assert "bus.core" not in chains and "bus" not in chains  # modules right in bus/: no package
    assert deep_packages(g, root) == []


def test_checker_catches_a_planted_deep_chain(tmp_path):
    root = _tree(tmp_path, _chain_tree(MAX_DEPTH + 1))
    g = import_graph(root)
    chain = " -> ".join(f"bus.logs.m{i}" for i in range(1, MAX_DEPTH + 2))
    assert deep_packages(g, root) == [
        f"bus.logs: {MAX_DEPTH + 1} modules deep (limit {MAX_DEPTH}): {chain}"]


def test_checker_catches_a_planted_bench_module(tmp_path):
    root = _tree(tmp_path, {**CLEAN, "bus/bench.py": "X = 1\n",
                            "vehicle/model/bench/__init__.py": '"""timing"""\n',
                            "vehicle/model/benchmarks.py": "X = 1\n",
                            "apps/bench/__init__.py": '"""the benchmarks"""\n'})
    assert bench_modules(root) == ["bus/bench.py", "vehicle/model/bench"]
