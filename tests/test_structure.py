"""The package's structure: subpackages import each other without cycles, modules stay small, recipes
only compose, and the ("agents", ...) keys are defined in one place."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "torchrl_suas"
MODULES = sorted(PACKAGE.rglob("*.py"))


def _subpackage(path: Path) -> str:
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    return parts[0] if len(parts) > 1 else parts[0]


def _imported_subpackages(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for name in names:
            parts = name.split(".")
            if parts[0] == "torchrl_suas" and len(parts) > 1 and (PACKAGE / parts[1]).exists() or \
                    parts[0] == "torchrl_suas" and len(parts) > 1 and (PACKAGE / f"{parts[1]}.py").exists():
                out.add(parts[1])
    return out


def test_no_import_cycle_between_subpackages():
    graph: dict[str, set[str]] = {}
    for path in MODULES:
        pkg = _subpackage(path)
        graph.setdefault(pkg, set()).update(_imported_subpackages(path) - {pkg})
    state: dict[str, int] = {}

    def visit(node, trail):
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            assert state.get(nxt) != 1, f"import cycle: {' -> '.join(trail + [node, nxt])}"
            if nxt not in state:
                visit(nxt, trail + [node])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [])


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_module_sizes(path):
    lines = len(path.read_text().splitlines())
    limit = 200 if path.parent.name == "recipes" else 500
    assert lines <= limit, f"{path.relative_to(PACKAGE)}: {lines} lines (at most {limit})"


@pytest.mark.parametrize("path", sorted((PACKAGE / "recipes").glob("*.py")), ids=lambda p: p.name)
def test_a_recipe_never_imports_another_recipe(path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("torchrl_suas.recipes"):
            assert path.name == "registry.py" or node.module == "torchrl_suas.recipes.registry", \
                f"{path.name} imports {node.module}"


def test_agent_key_literals_live_in_envs_keys_only():
    offenders = []
    for path in MODULES:
        if path == PACKAGE / "envs" / "keys.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Tuple) and node.elts and isinstance(node.elts[0], ast.Constant) \
                    and node.elts[0].value == "agents":
                offenders.append(f"{path.relative_to(PACKAGE)}:{node.lineno}")
    assert not offenders, f"('agents', ...) literals outside envs/keys.py: {offenders}"
