"""Settings for the whole test session (tests/ and plugins/*/tests)."""

import os
import shutil
import tempfile

_OWN_CACHE: list[str] = []


def pytest_configure(config):
    # bondflow's disk cache (bondflow.cache: derived kernels, generated modules) in a folder of this
    # session, not the user's; child processes (the CLI tests) inherit it
    if "BONDFLOW_CACHE_DIR" not in os.environ:
        _OWN_CACHE.append(tempfile.mkdtemp(prefix="bondflow-cache-"))
        os.environ["BONDFLOW_CACHE_DIR"] = _OWN_CACHE[0]


def pytest_unconfigure(config):
    for folder in _OWN_CACHE:
        shutil.rmtree(folder, ignore_errors=True)
        os.environ.pop("BONDFLOW_CACHE_DIR", None)
