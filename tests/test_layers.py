"""The package's layers run one way and its modules form no import cycle.

The order, lowest first (docs/architecture.md)::

    errors, io, params <- physics <- analysis <- controllers <- sim
        <- experiments, identify <- design <- viz <- gym, hardware, robustness
        <- lab <- report <- cli

A module may import from its own layer or a lower one, never a higher one; nothing
outside ``cli`` imports ``cli``. Imports inside functions count too: a deferred import is
still a dependency; imports under ``if TYPE_CHECKING:`` (for annotations) do not.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "pendolo"

LAYERS = (("errors", "io", "params"), ("physics",), ("analysis",), ("controllers",),
          ("sim",), ("experiments", "identify"), ("design",), ("viz",),
          ("gym", "hardware", "robustness"), ("lab",), ("report",), ("cli",))
RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}


def _modules() -> dict[str, Path]:
    mods = {}
    for path in SRC.rglob("*.py"):
        parts = ["pendolo", *path.relative_to(SRC).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = path
    return mods


MODULES = _modules()


def _runtime_nodes(tree: ast.AST):
    """Every node of ``tree`` but those under ``if TYPE_CHECKING:`` (annotations only)."""
    todo = [tree]
    while todo:
        node = todo.pop()
        yield node
        if (isinstance(node, ast.If) and isinstance(node.test, ast.Name)
                and node.test.id == "TYPE_CHECKING"):
            todo.extend(node.orelse)
            continue
        todo.extend(ast.iter_child_nodes(node))


def _imports(module: str) -> set[str]:
    """The pendolo modules ``module`` imports at run time (at any depth of its code)."""
    path = MODULES[module]
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    found = set()
    for node in _runtime_nodes(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            for a in node.names:
                full = f"{name}.{a.name}"
                found.add(full if full in MODULES else name)
    return {m for m in found if m in MODULES and m != module}


GRAPH = {m: _imports(m) for m in MODULES}


def _layer(module: str) -> int | None:
    parts = module.split(".")
    return RANK.get(parts[1]) if len(parts) > 1 else None


def test_every_subpackage_has_a_layer():
    tops = {m.split(".")[1] for m in MODULES if m.count(".") >= 1} - {"__main__"}
    assert tops - set(RANK) == set()


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_module_imports_a_higher_layer(module):
    here = _layer(module)
    if here is None:
        return
    upward = sorted(d for d in GRAPH[module] if (_layer(d) or 0) > here)
    assert upward == [], f"{module} imports {upward}"


def test_nothing_outside_cli_imports_cli():
    offenders = sorted(m for m, deps in GRAPH.items()
                       if not m.startswith("pendolo.cli") and m != "pendolo.__main__"
                       and any(d.startswith("pendolo.cli") for d in deps))
    assert offenders == []


def test_no_import_cycles():
    # Tarjan's strongly connected components; a component of two or more is a cycle
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert cycles == []


def test_the_checker_sees_a_known_import():
    assert "pendolo.physics.cartpole" in GRAPH["pendolo.physics.rig"]
