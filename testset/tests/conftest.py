"""Make the core and the test set importable when the tests run from a plain checkout."""

import pathlib
import sys

_ROOT = pathlib.Path(__file__).resolve().parents[2]
for _module, _folder in (("bondflow", "core"), ("bondflow_testset", "testset/src")):
    try:
        __import__(_module)
    except ImportError:  # pragma: no cover - depends on how the tests are started
        sys.path.insert(0, str(_ROOT / _folder))
