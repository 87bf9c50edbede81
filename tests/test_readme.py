"""The README states what CI runs, its links lead to files, and docs/bus.md documents the apps'
real interfaces."""

from __future__ import annotations

import re

from conftest import ROOT

from apps.commands.interface import markdown_table

README = (ROOT / "README.md").read_text()
BUS_PAGE = (ROOT / "docs" / "bus.md").read_text()


def test_ci_runs_the_readme_test_command():
    blocks = re.findall(r"```sh\n(.*?)\n```", README, re.S)
    test_cmd = next(b for b in blocks if "pytest" in b)
    ci = (ROOT / ".ci" / "run").read_text()
    assert test_cmd.strip() in ci


def test_readme_variable_table_matches_the_interfaces():
    a = BUS_PAGE.index("<!-- interface:start -->") + len("<!-- interface:start -->")
    b = BUS_PAGE.index("<!-- interface:end -->")
    assert BUS_PAGE[a:b].strip() == markdown_table(), "regenerate: auv interface --markdown"


def _local_links(text: str) -> list[str]:
    """Targets of the Markdown links and images that are not web addresses, anchors cut."""
    targets = re.findall(r"\]\(([^)\s]+)\)", text)
    return [t.split("#")[0] for t in targets if not re.match(r"[a-z]+:", t) and t.split("#")[0]]


def test_readme_and_docs_links_lead_to_files():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    missing = []
    for page in pages:
        for target in _local_links(page.read_text()):
            if not (page.parent / target).exists():
                missing.append(f"{page.relative_to(ROOT)}: {target}")
    assert not missing, missing
    assert len(_local_links(README)) >= 10  # the README points into docs/


def test_readme_is_short():
    assert len(README.splitlines()) <= 400, "move the long material to a page under docs/"
