"""The solver imports only the DAE protocol and neutral modules of bondflow (dae, matching, cache),
numpy, scipy, threadpoolctl and the standard library: the compiler may import the solver, never the
reverse (DESIGN.md, "Layers point one way")."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import bondflow.solver

ALLOWED_BONDFLOW = {"bondflow.dae", "bondflow.matching", "bondflow.cache"}
ALLOWED_OTHERS = {"numpy", "scipy", "threadpoolctl"}


def _imports(path: Path) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                out.add(node.module or "")
            elif node.level > 1:
                out.add("." * node.level + (node.module or ""))
    return out


def test_the_solver_imports_nothing_of_the_compiler_or_above():
    folder = Path(bondflow.solver.__file__).parent
    found = {}
    for path in sorted(folder.glob("*.py")):
        for name in _imports(path):
            top = name.split(".")[0]
            ok = (name in ALLOWED_BONDFLOW or top in ALLOWED_OTHERS or top in sys.stdlib_module_names
                  or name == "__future__")
            if not ok:
                found.setdefault(path.name, []).append(name)
    assert found == {}
