"""The repository explains itself: every pointer into docs/ (from code, tests, scene files,
the README and the docs themselves) names a file that exists and a section it has."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from workbench.paths import REPO_ROOT

DOCS = REPO_ROOT / "docs"
POINTER = re.compile(r"docs/([\w.-]+\.md)(?:#([\w-]+))?")
MARKDOWN_LINK = re.compile(r"\]\(([\w./-]*\.md)(?:#([\w-]+))?\)")


def github_anchor(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\s-]", "", heading.strip().lower())
    return re.sub(r"\s", "-", text)


def anchors(path: Path) -> set[str]:
    headings = [line.lstrip("#").strip() for line in path.read_text().splitlines() if line.startswith("#")]
    return {github_anchor(h) for h in headings}


def sources() -> list[Path]:
    files = [p for folder in ("workbench", "tests", "scenes", "robots") for p in (REPO_ROOT / folder).rglob("*")
             if p.suffix in (".py", ".yaml", ".js") and "__pycache__" not in p.parts]
    return files + [REPO_ROOT / "README.md"]


def pointers() -> list[tuple[str, str, str | None]]:
    found = []
    for path in sources():
        for match in POINTER.finditer(path.read_text(errors="replace")):
            found.append((str(path.relative_to(REPO_ROOT)), match.group(1), match.group(2)))
    for path in DOCS.glob("*.md"):
        for match in MARKDOWN_LINK.finditer(path.read_text()):
            target = (path.parent / match.group(1)).resolve()
            if target.parent == DOCS.resolve():
                found.append((str(path.relative_to(REPO_ROOT)), target.name, match.group(2)))
    return found


def test_the_docs_exist():
    assert {"architecture.md", "algorithms.md", "scenes.md"} <= {p.name for p in DOCS.glob("*.md")}


@pytest.mark.parametrize("where, name, anchor", pointers())
def test_a_pointer_into_the_docs_resolves(where, name, anchor):
    target = DOCS / name
    assert target.is_file(), f"{where} points to docs/{name}, which does not exist"
    if anchor is not None:
        assert anchor in anchors(target), f"{where} points to docs/{name}#{anchor}; sections: {sorted(anchors(target))}"


def test_no_pointer_leaves_the_repository():
    outside = [str(p.relative_to(REPO_ROOT)) for p in sources() + list(DOCS.glob("*.md"))
               if re.search(r"SPEC §|SPEC\.md|\.\./shared", p.read_text(errors="replace"))
               and p.name != "test_links.py"]
    assert outside == []
