"""Where bondflow keeps what it derives, and how generated code becomes an ordinary module.

The cache's root is ``$BONDFLOW_CACHE_DIR``, else ``$XDG_CACHE_HOME/bondflow``, else
``~/.cache/bondflow``; ``BONDFLOW_CACHE_DIR=off`` keeps nothing between processes. Under the root,
each kind of entry has its folder (``kernels/`` for the compiler's derived component equations,
``generated/`` for generated Python modules).

Generated code (the compiler's kernels, the solver's steppers specialised to a system size) is
never run from a string: :func:`generated_module` writes it to a real ``.py`` file named by a hash
of its text, imports that file as a module and registers its lines with :mod:`linecache`, so a
traceback through it shows the file and the source line, coverage can measure it, and a reader can
open it. With the disk cache off the files go to a temporary folder of this process.

This module imports nothing of bondflow: both the compiler and the solver use it.
"""

from __future__ import annotations

import atexit
import hashlib
import importlib.util
import linecache
import os
import re
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

_OFF = ("", "off", "0", "no", "false")

#: modules made in this process, by file path
_MODULES: dict[str, ModuleType] = {}
#: this process's folder for generated files when the disk cache is off (made on first use)
_TEMP: list[Path] = []


def cache_root() -> Path | None:
    """The cache's root folder, or None when the disk cache is off (``BONDFLOW_CACHE_DIR=off``)."""
    env = os.environ.get("BONDFLOW_CACHE_DIR")
    if env is not None:
        return None if env.strip().lower() in _OFF else Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "bondflow"


def cache_folder(kind: str) -> Path | None:
    """The folder of one kind of entry (``"kernels"``, ``"generated"``), or None when the cache is off."""
    root = cache_root()
    return None if root is None else root / kind


def _temporary_folder() -> Path:
    if not _TEMP:
        folder = Path(tempfile.mkdtemp(prefix="bondflow-generated-"))
        atexit.register(shutil.rmtree, folder, True)
        _TEMP.append(folder)
    return _TEMP[0]


def write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder, so that a reader (another
    process) never sees half a file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def generated_module(stem: str, source: str, header: str = "") -> ModuleType:
    """The module whose text is ``header`` + ``source``, from a file ``<stem>_<hash>.py`` in the cache's
    ``generated/`` folder (written if absent), imported once per process.

    ``stem``: a readable name for the file, e.g. ``"kernel_Resistor"`` (any character other than an
    ASCII letter, digit or ``_`` becomes ``_``); ``header``: a comment or docstring that says what
    made the file, and the imports its code needs (part of the hashed text).
    """
    text = header + source
    digest = hashlib.sha256(text.encode()).hexdigest()[:20]
    return keyed_module(stem, digest, lambda: text)


def keyed_module(stem: str, key: str, make_text: Callable[[], str]) -> ModuleType:
    """The module in the file ``<stem>_<key>.py`` of the cache's ``generated/`` folder, imported once per
    process; ``make_text()`` writes the file where it is absent. ``key`` must change whenever the text
    would (a hash of what the text is made from), so that a file found is current without making it."""
    stem = re.sub(r"[^0-9A-Za-z_]", "_", stem)
    folder = cache_folder("generated")
    path = (folder if folder is not None else _temporary_folder()) / f"{stem}_{key}.py"
    module = _MODULES.get(str(path))
    if module is not None:
        return module
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        text = make_text()
        try:
            write_atomically(path, text)
        except OSError:
            # a read-only or full cache: this process's temporary folder instead
            path = _temporary_folder() / path.name
            write_atomically(path, text)
    return _import(path, text)


def _import(path: Path, text: str) -> ModuleType:
    key = str(path)
    name = f"bondflow.cache.generated.{path.stem}"  # (not bondflow_<x>: the name of a plugin's package)
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    # the lines stay readable in tracebacks even if the file is removed later (a cleared cache)
    linecache.cache[key] = (len(text), None, text.splitlines(keepends=True), key)
    sys.modules.setdefault(name, module)
    _MODULES[key] = module
    return module
