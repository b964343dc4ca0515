"""The solver imports only the DAE protocol and neutral modules of bondflow (dae, matching, cache,
structural_index),
numpy, scipy, threadpoolctl and the standard library: the compiler may import the solver, never the
reverse (docs/solver.md, "How the code is laid out")."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import bondflow.solver

ALLOWED_BONDFLOW = {"bondflow.dae", "bondflow.matching", "bondflow.cache", "bondflow.structural_index"}


def test_the_neutral_modules_import_nothing_of_bondflow_but_each_other():
    """(structural_index: numpy and scipy only; the compiler's analysis and the solver's diagnosis share it)"""
    path = Path(bondflow.solver.__file__).parents[1] / "structural_index.py"
    assert {n.split(".")[0] for n in _imports(path)} <= {"numpy", "scipy", "__future__", "dataclasses"}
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
