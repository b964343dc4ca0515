"""Import a shipped plugin for the hard cases: installed, or from its source tree in this checkout.

The hard cases exercise the shipped domain plugins; in a session where a plugin
is not pip-installed (e.g. nox's core-only session) its package is imported
from ``plugins/<name>/src`` so that the cases still run rather than skip.
Nothing is registered through entry points: the cases import component classes
directly.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[2]


def plugin(name: str) -> ModuleType:
    """``bondflow_<name>``, from the environment or from plugins/<name>/src."""
    mod = f"bondflow_{name}"
    try:
        return importlib.import_module(mod)
    except ImportError:
        src = ROOT / "plugins" / name / "src"
        if not (src / mod).is_dir():
            raise
        sys.path.insert(0, str(src))
        return importlib.import_module(mod)
