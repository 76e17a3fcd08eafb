"""The layers of docs/architecture.md hold: every import of every module (at module level and
inside functions, read from the source) goes to the same package or a layer below, and there
are no import cycles, neither between packages nor between modules."""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "workbench"

# Each unit imports only units of a lower rank (docs/architecture.md, "Layers"); units of one
# rank are siblings and do not import each other. ``workbench`` is the package's own
# ``__init__``: the library call ``workbench.plan`` and ``workbench.load_scene``.
RANKS = {
    "paths": 0, "compiled": 0, "flags": 0, "terminal": 0,
    "model": 1,
    "collision": 2,
    "planning": 3,
    "scenes": 4,
    "tasks": 5, "exploration": 5, "analysis": 5, "trajectory": 5,
    "workbench": 6,
    "bench": 7, "studies": 7,
    "server": 8,
    "server.api": 9, "gui": 9,
    "cli": 10,
}

# The crossings docs/architecture.md names, as (importing module, imported module).
EXCEPTIONS = {
    # The HTTP load test is a client of a running server and reads its event stream with the
    # API's own parser.
    ("workbench.bench.load", "workbench.server.api.sse"),
    # `workbench serve` starts the GUI next to the API in one process (users' own: the hub).
    ("workbench.server.api.app", "workbench.gui.app"),
    ("workbench.server.api.app", "workbench.gui.hub"),
}

# Modules that import each other when they run (imports under ``if TYPE_CHECKING:`` never
# run and are left out), each named with the reason it is still there.
MODULE_CYCLES: set[frozenset[str]] = set()  # none today; a needed one is named here with its reason


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def imports_of(name: str, runtime_only: bool = False) -> list[tuple[str, int]]:
    """The workbench modules ``name`` imports anywhere in its source, with line numbers
    (``from pkg import module`` names the module); ``runtime_only`` leaves out the imports
    under ``if TYPE_CHECKING:``, which never run."""
    path = MODULES[name]
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    skipped: set[int] = set()
    if runtime_only:
        for node in ast.walk(tree):
            if isinstance(node, ast.If) and _is_type_checking(node):
                skipped.update(id(inner) for inner in ast.walk(node))
    found = []
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
                base = base[:len(base) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:
                submodule = f"{source}.{alias.name}"
                found.append((submodule if submodule in MODULES else source, node.lineno))
    return [(target, line) for target, line in found
            if (target == "workbench" or target.startswith("workbench.")) and target != name]


def unit(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "workbench"
    if parts[1:3] == ["server", "api"]:
        return "server.api"
    return parts[1]


def _strongly_connected(graph: dict[str, set[str]]) -> list[set[str]]:
    """Tarjan's strongly connected components of more than one node."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in graph.get(node, ()):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == node:
                    break
            if len(component) > 1:
                components.append(component)

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return components


def test_every_module_belongs_to_a_layer():
    assert sorted({unit(m) for m in MODULES} - set(RANKS)) == []


def test_each_package_imports_only_layers_below_it():
    wrong = []
    for name, path in MODULES.items():
        for target, line in imports_of(name):
            source_unit, target_unit = unit(name), unit(target)
            if source_unit == target_unit or (name, target) in EXCEPTIONS:
                continue
            if RANKS[target_unit] >= RANKS[source_unit]:
                wrong.append(f"{path.relative_to(PACKAGE.parent)}:{line} {source_unit} -> {target}")
    assert wrong == []


def test_the_listed_exceptions_still_exist():
    # An exception that is gone must leave the list, so the list stays the truth.
    present = {(name, target) for name in MODULES for target, _ in imports_of(name)}
    assert sorted(EXCEPTIONS - present) == [], "gone: remove it from EXCEPTIONS (and docs/architecture.md)"


def test_no_cycles_between_packages():
    graph: dict[str, set[str]] = defaultdict(set)
    for name in MODULES:
        for target, _ in imports_of(name):
            if unit(name) != unit(target) and (name, target) not in EXCEPTIONS:
                graph[unit(name)].add(unit(target))
    assert _strongly_connected(graph) == []


def test_no_cycles_between_modules():
    graph = {name: {target for target, _ in imports_of(name, runtime_only=True)} for name in MODULES}
    cycles = [frozenset(c) for c in _strongly_connected(graph)]
    assert sorted(map(sorted, set(cycles) - MODULE_CYCLES)) == []
    assert sorted(map(sorted, MODULE_CYCLES - set(cycles))) == [], "gone: remove it from MODULE_CYCLES"


@pytest.mark.parametrize("source, expected", [
    ("import workbench", ["workbench"]),
    ("from workbench.scenes import schema", ["workbench.scenes.schema"]),
    ("from ..planning.problem import Problem", ["workbench.planning.problem"]),
    ("def f():\n    from workbench.cli import main", ["workbench.cli"]),
])
def test_imports_are_read_at_any_depth(tmp_path, monkeypatch, source, expected):
    monkeypatch.setitem(MODULES, "workbench.scenes.request", tmp_path / "request.py")
    (tmp_path / "request.py").write_text(source, encoding="utf-8")
    assert [target for target, _ in imports_of("workbench.scenes.request")] == expected
