"""Make the core importable when the tests run from a plain checkout."""

import pathlib
import sys

try:
    import bondflow  # noqa: F401
except ImportError:  # pragma: no cover - depends on how the tests are started
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "core"))
