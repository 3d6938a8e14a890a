"""Layout of rotorlab.solve: public names stay functions/classes whatever was imported first,
the models do not depend on the solvers, no solve module imports another's private names."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_public_names_are_not_shadowed_by_submodules():
    # importing a submodule sets it as an attribute of the package: a module named like an
    # exported function (e.g. rotorlab/solve/campbell.py) would replace rotorlab.solve.campbell
    code = (
        "import importlib, pkgutil, types, rotorlab.solve as s\n"
        "for m in pkgutil.iter_modules(s.__path__):\n"
        "    importlib.import_module('rotorlab.solve.' + m.name)\n"
        "bad = [n for n in s.__all__ if isinstance(getattr(s, n), types.ModuleType)]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def _imports(path: Path) -> list[tuple[str, str]]:
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            out += [(node.module, a.name) for a in node.names]
        elif isinstance(node, ast.Import):
            out += [(a.name, "") for a in node.names]
    return out


def test_model_does_not_import_solve():
    users = [
        p.name
        for p in (ROOT / "rotorlab" / "model").glob("*.py")
        if any(m.startswith("rotorlab.solve") for m, _ in _imports(p))
    ]
    assert users == []


def test_solve_modules_import_no_private_names():
    bad = [
        (p.name, m, n)
        for p in (ROOT / "rotorlab" / "solve").glob("*.py")
        for m, n in _imports(p)
        if m.startswith("rotorlab.solve") and n.startswith("_")
    ]
    assert bad == []
