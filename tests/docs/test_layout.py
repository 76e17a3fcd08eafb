"""The README's layout section matches the tree: every package and module of ``workbench/``
is named in its package's entry, and every file an entry names exists there."""

from __future__ import annotations

import re

from workbench.paths import REPO_ROOT

PACKAGE = REPO_ROOT / "workbench"
ENTRY = re.compile(r"^  (\S+)")  # a package or module at the start of an entry
FILE_NAME = re.compile(r"\b(\w+)\.py\b")


def layout_entries() -> dict[str, str]:
    """The README's layout block: each top-level entry (``model/``, ``cli.py``) with its text."""
    readme = (REPO_ROOT / "README.md").read_text(encoding="utf-8")
    section = readme.split("\n## Layout\n", 1)[1]
    block = section.split("```", 2)[1]
    entries: dict[str, str] = {}
    current = None
    for line in block.splitlines():
        match = ENTRY.match(line)
        if match:
            current = match.group(1)
            entries[current] = line[len(match.group(0)):]
        elif current is not None and line.startswith("   "):
            entries[current] += " " + line.strip()
        else:
            current = None
    return entries


def modules() -> list:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts and p.name != "__init__.py")


def test_every_package_and_top_level_module_has_an_entry():
    entries = layout_entries()
    packages = {f"{p.name}/" for p in PACKAGE.iterdir() if (p / "__init__.py").exists()}
    top_modules = {p.name for p in PACKAGE.glob("*.py")}
    assert sorted((packages | top_modules) - set(entries)) == []
    assert sorted(set(entries) - packages - top_modules) == []


def test_every_module_is_named_in_its_package_entry():
    entries = layout_entries()
    missing = []
    for path in modules():
        parts = path.relative_to(PACKAGE).parts
        if len(parts) == 1:
            continue
        text = entries[f"{parts[0]}/"]
        if len(parts) == 2:
            named = re.search(rf"\b{path.stem}\.py\b", text)
        else:  # a module of a subpackage: named, or covered by "one module per ..."
            named = re.search(rf"\b{path.stem}\b", text) or f"{parts[-2]}/ (one module per" in text
        if not named:
            missing.append(str(path.relative_to(REPO_ROOT)))
    assert missing == []


def test_every_file_an_entry_names_exists():
    entries = layout_entries()
    stems = {}
    for path in modules():
        stems.setdefault(path.relative_to(PACKAGE).parts[0], set()).add(path.stem)
    wrong = [f"{entry}{name}.py" for entry, text in entries.items() if entry.endswith("/")
             for name in FILE_NAME.findall(text) if name not in stems.get(entry[:-1], set())]
    assert wrong == []
