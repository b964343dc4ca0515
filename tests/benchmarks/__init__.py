"""Tests of the benchmark plumbing (benchmarks/ is not a shipped package: make it importable)."""

import pathlib
import sys

try:
    import benchmarks  # noqa: F401
except ImportError:  # pragma: no cover - depends on how the tests are started
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2]))
