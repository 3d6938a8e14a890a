"""The package's shape: no import cycle between modules, no cross-module private imports,
the layers of the data flow in their order, and no module far over the size limit.

Read from the source with :mod:`ast` (nothing is imported), so a violation names the file and
line. Imports inside functions count too: a lazy import is still a dependency.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "rotorlab"

# Layers of the data flow, lowest first. A module may import its own layer and any lower one.
# Base-level modules (rotorlab/*.py: units, errors, features, ordertrack, parallel, ...) are
# shared currency and sit below everything. cli is the top.
LAYERS = ["io", "signal", "model", "solve", "rig", "correlate", "viz", "report", "cli"]

# Upward imports that are deliberate, each with its reason. Keep this short.
ALLOWED_UPWARD = {
    # `python -m rotorlab` runs the CLI
    ("rotorlab.__main__", "rotorlab.cli"),
    # CorrelationResult.write_report(): a lazy convenience call into the report writer
    ("rotorlab.correlate.result", "rotorlab.report"),
}

# Modules over this many lines fail: the agreed limit is ~600, with a little slack for
# docstrings.
MAX_LINES = 650


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


MODULES = _modules()


@functools.cache
def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _resolve(mod: str, path: Path, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    pkg = mod.split(".") if path.name == "__init__.py" else mod.split(".")[:-1]
    if node.level > 1:
        pkg = pkg[: -(node.level - 1)]
    return ".".join(pkg + ([node.module] if node.module else []))


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    """ids of the import nodes under ``if TYPE_CHECKING:`` (annotations only, no dependency)."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for stmt in node.body:
                out.update(id(n) for n in ast.walk(stmt))
    return out


def _imports(mod: str, path: Path):
    """Yield ``(target_module, imported_name_or_None, lineno)`` for rotorlab imports."""
    tree = _tree(path)
    skip = _type_checking_nodes(tree)
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("rotorlab"):
                    yield a.name, None, node.lineno
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(mod, path, node)
            if not target.startswith("rotorlab"):
                continue
            for a in node.names:
                sub = f"{target}.{a.name}"
                if sub in MODULES:
                    yield sub, None, node.lineno
                else:
                    yield target, a.name, node.lineno


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for mod, path in MODULES.items():
        for target, _, _ in _imports(mod, path):
            # importing a.b.c also runs a and a.b: depend on the module itself only, the
            # package __init__ files are checked as modules of their own
            if target in MODULES and target != mod:
                graph[mod].add(target)
    return graph


def _is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def test_the_tree_is_found():
    # guards the other tests against a wrong ROOT (they would pass on an empty tree)
    assert "rotorlab.io" in MODULES and "rotorlab.solve" in MODULES
    assert len(MODULES) > 100


def test_no_module_imports_another_modules_private_names():
    bad = []
    for mod, path in MODULES.items():
        for target, name, line in _imports(mod, path):
            if name is not None and _is_private(name) and target != mod:
                bad.append(f"{path.relative_to(ROOT.parent)}:{line}: {name} from {target}")
    assert not bad, "private names imported across modules:\n" + "\n".join(bad)


def test_no_private_attribute_of_another_module():
    """``module._helper(...)`` on an imported rotorlab module is a private import too."""
    bad = []
    for mod, path in MODULES.items():
        tree = _tree(path)
        aliases: dict[str, str] = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("rotorlab") and a.asname:
                        aliases[a.asname] = a.name
            elif isinstance(node, ast.ImportFrom):
                target = _resolve(mod, path, node)
                for a in node.names:
                    sub = f"{target}.{a.name}"
                    if sub in MODULES:
                        aliases[a.asname or a.name] = sub
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in aliases
                and _is_private(node.attr)
                and aliases[node.value.id] != mod
            ):
                bad.append(
                    f"{path.relative_to(ROOT.parent)}:{node.lineno}: "
                    f"{node.value.id}.{node.attr} ({aliases[node.value.id]})"
                )
    assert not bad, "private attributes of other modules used:\n" + "\n".join(bad)


def test_no_import_cycle():
    graph = _graph()
    # a package __init__ that re-exports its submodules legitimately imports them, and a
    # submodule importing its own package's __init__ would then be a cycle: that counts.
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                cycles.append(stack[stack.index(n) :] + [n])
            elif n not in state:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles[:20])


def _layer(mod: str) -> int | None:
    parts = mod.split(".")
    if len(parts) < 2 or parts[1] not in LAYERS:
        return None
    return LAYERS.index(parts[1])


def test_layers_import_downward_only():
    bad = []
    for mod, path in MODULES.items():
        here = _layer(mod)
        for target, _, line in _imports(mod, path):
            if (mod, target) in ALLOWED_UPWARD:
                continue
            there = _layer(target)
            if here is None:
                # base-level modules may use only other base-level modules
                if there is not None and len(mod.split(".")) == 2 and mod != "rotorlab":
                    bad.append(f"{path.relative_to(ROOT.parent)}:{line}: base -> {target}")
                continue
            if there is not None and there > here:
                bad.append(f"{path.relative_to(ROOT.parent)}:{line}: {mod} -> {target}")
    assert not bad, "upward imports:\n" + "\n".join(bad)


@pytest.mark.parametrize("mod", sorted(MODULES))
def test_module_size(mod):
    n = len(MODULES[mod].read_text(encoding="utf-8").splitlines())
    assert n <= MAX_LINES, f"{MODULES[mod]} has {n} lines (limit ~600)"
