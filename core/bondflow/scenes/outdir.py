"""The output directory of a run: nothing of two runs mixed, nothing stale taken for new.

A run owns its output directory (``--out``). Before it writes anything, the outputs of an earlier run there
(the files its manifest lists, or, without one, the files this scene's name would have) are moved into
``previous/<that run's id>/``; the :data:`KEEP_PREVIOUS` latest earlier runs are kept there. Then:

1. the new run writes ``manifest.json`` with status ``"partial"``, then streams its rows to
   ``<name>.partial.csv`` (a header row with names and units) and ``<name>.partial.npy`` (a numpy array
   file with one named field per column, ``t`` first, whose header numpy's own writer rewrites at every
   flush, so it always loads: ``np.load(...)["t"]``);
2. when the run ends, however it ends (success, failure, an interrupt), ``<name>.npz`` is written under a
   temporary name and renamed into place, ``<name>.partial.csv`` is renamed to ``<name>.csv``, the
   ``.partial.npy`` is removed, the plot is written and renamed into place, and last the manifest is
   rewritten as complete, with the final status, each file's size and SHA-256.

Every file appears under its final name only complete (a rename is atomic), and the new run's files only
after the earlier run's are gone. So after ``kill -9`` at any moment the directory holds the earlier run
(complete, or part of it while it was being moved aside, the rest already in ``previous/``), or the new
run's data marked partial (by the ``.partial`` names and the manifest's status), never files of two runs.

The manifest (:data:`MANIFEST`, JSON) names the run (``run_id``, ``started``, ``finished``), its scene
(name, file, the SHA-256 of its text) and ``inputs_sha256``, a hash of everything that decides the
results (the scene's text, ``--set`` values, ``--t-end``): a resumed sweep reuses a member whose manifest
is complete and whose ``inputs_sha256`` matches (:func:`matches`). It also names the bondflow, plugin,
Python and numpy versions, the status and message, the columns with their units, the number of rows, the
last time, and the files.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import secrets
import shutil
import time
from pathlib import Path
from typing import Any

from . import interrupts
from .schema import SceneError

MANIFEST = "manifest.json"
PREVIOUS = "previous"
FORMAT = "bondflow-run/1"
#: earlier runs kept in previous/ (the oldest beyond these are deleted when a new one is moved there)
KEEP_PREVIOUS = 3
#: the files a run of scene ``<name>`` writes (what is moved aside of a run that left no manifest)
SUFFIXES = (".csv", ".npz", ".png", ".partial.csv", ".partial.npy")


def new_run_id() -> str:
    """``20250101T120000Z-1a2b3c``: the start time (UTC, so ids sort by time) and six random hex digits."""
    return time.strftime("%Y%m%dT%H%M%SZ", time.gmtime()) + "-" + secrets.token_hex(3)


def sha256_text(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def read_manifest(directory: str | Path) -> dict[str, Any] | None:
    """The manifest in ``directory``, or None if there is none or it is not a bondflow run's."""
    try:
        data = json.loads((Path(directory) / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("format") == FORMAT else None


def matches(directory: str | Path, inputs_sha256: str) -> bool:
    """Whether ``directory`` holds a complete run of the same inputs (a sweep member it can reuse): its
    manifest is complete, its ``inputs_sha256`` is the one given, and every file it lists is there with the
    size it records."""
    m = read_manifest(directory)
    if m is None or not m.get("complete") or m.get("inputs_sha256") != inputs_sha256:
        return False
    return all((Path(directory) / f["name"]).is_file()
               and (Path(directory) / f["name"]).stat().st_size == f.get("bytes")
               for f in m.get("files", []))


def _fs_error(path: Path, exc: OSError, what: str) -> SceneError:
    """An OS error about the output directory, as a bad-usage error naming the path and what to do."""
    reason = exc.strerror or type(exc).__name__
    if isinstance(exc, NotADirectoryError):
        hint = "a part of the path is a file, not a directory; give --out a path of directories"
    elif isinstance(exc, PermissionError):
        hint = "no permission to write there; give --out a directory you can write to"
    elif isinstance(exc, FileExistsError):
        hint = "it is a file, not a directory; give --out a directory (new or existing)"
    else:
        hint = "give --out another directory"
    return SceneError(str(path), None, f"cannot {what} (the output directory): {reason}; {hint}")


class RunDir:
    """One run's output directory: the file names, moving an earlier run aside, the manifest.

    ``path``: the directory; ``stem``: the base name of the files; ``info``: what the manifest records of the
    run besides its files and status (scene, inputs_sha256, versions, columns; see the module docstring).
    ``durable``: the manifest is flushed to the disk (fsync) before it is renamed into place, so that it
    survives a power cut as well as a kill; a sweep's member, which is run again when its manifest is
    missing or unreadable, goes without (an fsync costs milliseconds, more than a small member's run).
    """

    def __init__(self, path: str | Path, stem: str, info: dict[str, Any], durable: bool = True):
        self.path = Path(path)
        self.stem = stem
        self.durable = durable
        self.run_id = new_run_id()
        self.info = dict(info)
        self.moved_to: Path | None = None
        self.manifest: dict[str, Any] = {}

    # ----- names --------------------------------------------------------------------------------
    def file(self, suffix: str) -> Path:
        return self.path / f"{self.stem}{suffix}"

    def tmp(self, suffix: str) -> Path:
        """A temporary name beside the final one (hidden; a leftover is moved aside with the run)."""
        return self.path / f".{self.stem}.tmp-{self.run_id}{suffix}"  # (the suffix last: matplotlib reads it)

    # ----- the start ----------------------------------------------------------------------------
    def prepare(self) -> None:
        """Make the directory and move an earlier run aside (what :meth:`open` does before its manifest); a run
        whose files are all written before :meth:`finish` (a sweep's member) needs no partial manifest. Raises
        :class:`SceneError` for a path that cannot be a writable directory."""
        with interrupts.deferred():
            self._make()
            self._move_aside()
            self.manifest = {"format": FORMAT, "run_id": self.run_id, "started": _now(), **self.info,
                             "previous": str(self.moved_to.relative_to(self.path)) if self.moved_to else None}

    def open(self, files: list[tuple[str, str]]) -> None:
        """Make the directory, move an earlier run aside, write the partial manifest listing ``files``
        ((name, role) of the partial files about to be written). Raises :class:`SceneError` for a path
        that cannot be a writable directory."""
        with interrupts.deferred():
            self._make()
            self._move_aside()
            self.manifest = {"format": FORMAT, "run_id": self.run_id, "status": "partial", "complete": False,
                             "message": "the run is writing these files (if no bondflow process is running, it "
                                        "was killed: the rows written so far are kept)",
                             "started": _now(), "finished": None, **self.info, "rows": None, "t_last": None,
                             "previous": str(self.moved_to.relative_to(self.path)) if self.moved_to else None,
                             "files": [{"name": n, "role": r, "complete": False} for n, r in files]}
            try:
                self._write_manifest()
            except OSError as exc:
                raise _fs_error(self.path, exc, "write to it") from None

    def _make(self) -> None:
        p = self.path
        if p.exists() and not p.is_dir():
            raise _fs_error(p, FileExistsError(17, "it exists and is a file"), "write the outputs to it")
        try:
            p.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise _fs_error(p, exc, "make the directory") from None
        # (no probe file for write permission: it would be a file of the new run beside the earlier run's;
        # moving that run aside, then the manifest, are the first writes and say so themselves)

    def _earlier(self) -> tuple[str | None, list[str]]:
        """(the earlier run's id, or None; the names of its files here, its manifest last)."""
        m = read_manifest(self.path)
        names: list[str] = []
        if m is not None:
            names += [f["name"] for f in m.get("files", []) if isinstance(f, dict) and isinstance(f.get("name"), str)]
        names += [f"{self.stem}{s}" for s in SUFFIXES]
        names += [q.name for q in self.path.glob(f".{self.stem}.tmp-*")]
        present = [n for n in dict.fromkeys(names) if "/" not in n and (self.path / n).is_file()]
        if (self.path / MANIFEST).is_file():
            present.append(MANIFEST)
        return (m.get("run_id") if m else None), present

    def _move_aside(self) -> None:
        run_id, names = self._earlier()
        if not names:
            return
        if not (isinstance(run_id, str) and run_id and all(c.isalnum() or c in "-_." for c in run_id)):
            newest = max((self.path / n).stat().st_mtime for n in names)
            run_id = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime(newest)) + "-earlier"
        target = self.path / PREVIOUS / run_id
        try:
            target.mkdir(parents=True, exist_ok=True)
            for n in names:  # the data files first, the manifest last (a kill meanwhile: see the module doc)
                os.replace(self.path / n, target / n)
        except OSError as exc:
            raise _fs_error(self.path, exc, "move the earlier run's outputs aside") from None
        self.moved_to = target
        kept = sorted((q for q in (self.path / PREVIOUS).iterdir() if q.is_dir()), key=lambda q: q.name)
        for old in kept[:-KEEP_PREVIOUS]:
            shutil.rmtree(old, ignore_errors=True)

    # ----- the end ------------------------------------------------------------------------------
    def _write_manifest(self) -> None:
        tmp = self.tmp(".manifest")
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(self.manifest, f, indent=1, allow_nan=False, default=str)
            f.write("\n")
            f.flush()
            if self.durable:
                os.fsync(f.fileno())
        os.replace(tmp, self.path / MANIFEST)

    def finish(self, status: str, message: str, files: list[tuple[Path, str]], rows: int,
               t_last: float | None) -> None:
        """Rewrite the manifest as complete: the final status and message, and each of ``files`` ((path, role))
        with its size and SHA-256."""
        with interrupts.deferred():
            self.manifest.update(status=status, complete=True, message=message, finished=_now(), rows=rows,
                                 t_last=t_last, files=[{"name": p.name, "role": role, "complete": True,
                                                        "bytes": p.stat().st_size, "sha256": sha256_file(p)}
                                                       for p, role in files])
            self._write_manifest()


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def versions(providers: dict[str, str]) -> dict[str, Any]:
    """The versions a manifest records: bondflow, the plugins providing the scene's components (from their
    labels ``"bondflow-electrical 0.1.0"``), Python and numpy."""
    import numpy

    from .. import __version__

    plugins = {}
    for label in sorted(set(providers.values())):
        name, _, version = label.rpartition(" ")
        if name and name != "bondflow":
            plugins[name] = version
    return {"bondflow": __version__, "plugins": plugins, "python": platform.python_version(),
            "numpy": numpy.__version__}


__all__ = ["RunDir", "MANIFEST", "PREVIOUS", "KEEP_PREVIOUS", "read_manifest", "matches", "new_run_id",
           "sha256_text", "sha256_file", "versions"]
