"""The core package holds only the runtime: the published test problems live in the separate distribution
bondflow-testset (import package ``bondflow_testset``), which the tests and benchmarks use and neither the
core nor a shipped library imports."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import bondflow

CORE = Path(bondflow.__file__).resolve().parent
ROOT = CORE.parents[1]
#: what the runtime may not import: the test set, under its name and the one it had in the core
FORBIDDEN = ("bondflow_testset", "bondflow.reference")


def _forbidden_names(path: Path, package: str) -> list[str]:
    """The modules of :data:`FORBIDDEN` that ``path`` (a module of ``package``) imports, or names in a
    string (``importlib.import_module("...")``, an entry point)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # (relative: resolved against the module's package)
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                names = [f"{base}.{node.module}" if node.module else base]
                names += [f"{names[0]}.{a.name}" for a in node.names]
            else:
                names = [node.module or ""]
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            names = [node.value]
        found += [n for n in names if any(n == f or n.startswith((f + ".", f + ":")) for f in FORBIDDEN)]
    return found


def _modules(src: Path, top: str):
    for path in sorted((src / top).rglob("*.py")):
        parts = path.relative_to(src).with_suffix("").parts
        package = ".".join(parts if path.name == "__init__.py" else parts[:-1])
        yield path, package.removesuffix(".__init__")


def test_the_core_has_no_reference_subpackage():
    assert not (CORE / "reference").exists() and not (CORE / "reference.py").exists()
    assert "reference" not in dir(bondflow)


def test_no_module_of_the_core_imports_the_test_set():
    found = {str(p.relative_to(CORE)): names for p, pkg in _modules(CORE.parent, "bondflow")
             if (names := _forbidden_names(p, pkg))}
    assert found == {}


def test_no_shipped_library_imports_the_test_set():
    """(their tests and examples may: the runtime under src/ may not)"""
    found = {}
    for src in sorted(ROOT.glob("plugins/*/src")):
        for top in (d.name for d in src.iterdir() if d.is_dir() and (d / "__init__.py").exists()):
            found |= {str(p.relative_to(ROOT)): names for p, pkg in _modules(src, top)
                      if (names := _forbidden_names(p, pkg))}
    assert found == {}


def test_the_runtime_loads_no_test_set():
    """A fresh interpreter importing the runtime's modules (the compiler, the solver, scenes, sweeps, the CLI,
    the contract kit) has imported nothing of the test set."""
    code = ("import sys, bondflow, bondflow.compile, bondflow.solver, bondflow.scenes, bondflow.sweeps, "
            "bondflow.cli, bondflow.testing, bondflow.analysis; "
            f"bad = sorted(m for m in sys.modules if m.startswith({FORBIDDEN!r})); print(bad); sys.exit(bool(bad))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
