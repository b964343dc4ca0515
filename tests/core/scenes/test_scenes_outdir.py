"""The output directory of a run (bondflow.scenes.outdir): runs never mix, a killed run leaves its partial data
marked and readable, signals end a run like Ctrl-C, and a bad ``--out`` is a usage error.

The kill and signal tests fork runs from a server that has imported bondflow (:mod:`.forkserver`) and kill
them at random moments or just before a chosen file-system step; :func:`state` then says which of the
allowed states the directory is in, or fails.
"""

from __future__ import annotations

import csv
import hashlib
import json
import random
import shutil
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from bondflow.cli import main
from bondflow.scenes.outdir import MANIFEST, PREVIOUS, read_manifest

from .conftest import RC
from .forkserver import ForkServer

ROOT = Path(__file__).resolve().parents[3]
SCENE = ROOT / "examples" / "mass_spring_damper.toml"
STEM = "mass_spring_damper"
#: the earlier run (A): the scene as shipped; the new run (B): another damper and a longer span, ~0.6 s
RUN_A = ["run", str(SCENE), "-q"]
RUN_B = ["run", str(SCENE), "-q", "--t-end", "30", "--set", "damper.R=1.5"]
FLUSH_ROWS = 200


def sha256(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def top_files(out: Path) -> set[str]:
    return {p.name for p in out.iterdir() if p.name != PREVIOUS} if out.exists() else set()


def state(out: Path, a: dict) -> str:
    """Which state ``out`` is in, with the earlier complete run ``a`` (its manifest) before the new run started:
    "A" (the earlier run, untouched), "A moving" (part of it moved to previous/, the rest in place, nothing of
    the new run), "B partial" (the new run's data, marked partial, readable, with column names), "B complete".
    Fails on anything else, in particular a mix of the two runs."""
    files = top_files(out)
    a_files = {f["name"]: f for f in a["files"]}
    a_prev = out / PREVIOUS / a["run_id"]
    m = read_manifest(out)
    if m is not None and m["run_id"] == a["run_id"]:
        # the earlier run, whole or being moved aside: each file here and in previous/ exactly as written
        assert files <= {*a_files, MANIFEST}, f"files of another run beside the earlier one's manifest: {files}"
        for name in a_files:
            where = out / name if name in files else a_prev / name
            assert where.is_file() and sha256(where) == a_files[name]["sha256"], name
        return "A" if files == {*a_files, MANIFEST} else "A moving"
    # from here on the earlier run must be whole in previous/
    for name, f in a_files.items():
        assert (a_prev / name).is_file() and sha256(a_prev / name) == f["sha256"], f"earlier run's {name} lost"
    if m is None:  # moved aside; the new run's manifest not yet in place (at most its hidden temporary file)
        assert all(n.startswith(f".{STEM}.tmp-") for n in files), f"no manifest, but {files}"
        return "B partial"
    allowed = {MANIFEST, f"{STEM}.partial.csv", f"{STEM}.partial.npy", f"{STEM}.csv", f"{STEM}.npz", f"{STEM}.png"}
    stray = {n for n in files - allowed if not n.startswith(f".{STEM}.tmp-{m['run_id']}")}
    assert not stray, f"files that are not the new run's: {stray}"
    if (out / f"{STEM}.npz").exists():   # a script reading the .npz gets the new run, or no .npz at all
        assert str(np.load(out / f"{STEM}.npz")["run_id"]) == m["run_id"]
    for name in (f"{STEM}.csv", f"{STEM}.png"):
        if (out / name).exists() and m["complete"]:
            listed = {f["name"]: f for f in m["files"]}
            assert sha256(out / name) == listed[name]["sha256"]
    if (out / f"{STEM}.csv").exists() and not (out / f"{STEM}.npz").exists():
        raise AssertionError("a final CSV without the final .npz")  # (the .npz is renamed into place first)
    if m["complete"]:
        assert not files & {f"{STEM}.partial.csv", f"{STEM}.partial.npy"}
        for f in m["files"]:
            assert sha256(out / f["name"]) == f["sha256"], f["name"]
        return "B complete"
    assert m["status"] == "partial"
    names = [c["name"] for c in m["columns"]]
    if (out / f"{STEM}.partial.csv").exists():
        with open(out / f"{STEM}.partial.csv", newline="") as fh:
            rows = list(csv.reader(fh))
        if rows:  # (a kill between creating the file and writing its header leaves it empty)
            assert [c.split(" [")[0] for c in rows[0]] == names
            assert all(len(r) == len(names) for r in rows[1:])
            np.array(rows[1:], dtype=float)
    if (out / f"{STEM}.partial.npy").exists() and (out / f"{STEM}.partial.npy").stat().st_size:
        arr = np.load(out / f"{STEM}.partial.npy")
        assert arr.dtype.names == tuple(names)
        assert (np.diff(arr["t"]) > 0).all()
    return "B partial"


@pytest.fixture(scope="module")
def server():
    with ForkServer([SCENE]) as fs:
        yield fs


@pytest.fixture(scope="module")
def earlier(server, tmp_path_factory):
    """A complete run A in a template directory (copied for each test case) and its manifest."""
    out = tmp_path_factory.mktemp("earlier") / "out"
    assert server.run([*RUN_A, "-o", out], out.parent / "a.log") == ("exit", 0)
    return out, read_manifest(out)


def report(label: str, seen: list[str]) -> None:
    """With BONDFLOW_CAMPAIGN_REPORT=path.json, add the states the kills left (for docs/reliability.md)."""
    import os
    from collections import Counter

    path = os.environ.get("BONDFLOW_CAMPAIGN_REPORT")
    if path:
        figures = json.loads(Path(path).read_text()) if Path(path).exists() else {}
        figures[label] = {"kills": len(seen), "states": dict(Counter(seen))}
        Path(path).write_text(json.dumps(figures, indent=1))


def fresh(earlier, tmp_path: Path, k: int) -> Path:
    out = tmp_path / f"case{k}" / "out"
    shutil.copytree(earlier[0], out)
    return out


def test_a_complete_run_moves_the_earlier_one_aside(server, earlier, tmp_path):
    out = fresh(earlier, tmp_path, 0)
    assert server.run([*RUN_B, "-o", out], tmp_path / "b.log", flush_rows=FLUSH_ROWS) == ("exit", 0)
    assert state(out, earlier[1]) == "B complete"
    m = read_manifest(out)
    assert m["status"] == "success" and m["previous"] == f"{PREVIOUS}/{earlier[1]['run_id']}"
    assert m["overrides"] == {"set": {"damper.R": 1.5}, "t_end": 30.0}
    assert m["inputs_sha256"] != earlier[1]["inputs_sha256"] and m["scene"]["sha256"] == earlier[1]["scene"]["sha256"]
    assert m["rows"] == 3001 and m["t_last"] == pytest.approx(30.0, rel=1e-12)
    assert "moved the earlier run's outputs to" not in (tmp_path / "b.log").read_text()   # (-q)


def test_kill_9_at_every_file_operation(server, earlier, tmp_path):
    """Killed just before each step that creates, renames or removes a file or directory, from the first to
    the last of a whole run: every time one of the allowed states."""
    ops = tmp_path / "ops.log"
    out = fresh(earlier, tmp_path, 0)
    assert server.run([*RUN_B, "-o", out], tmp_path / "count.log", ops_log=ops, flush_rows=FLUSH_ROWS) == ("exit", 0)
    n = len(ops.read_text().splitlines())
    assert n >= 15
    seen = []
    for k in range(1, n + 1):
        out = fresh(earlier, tmp_path, k)
        how = server.run([*RUN_B, "-o", out], tmp_path / f"k{k}.log", kill_before=k, flush_rows=FLUSH_ROWS)
        assert how == ("signal", signal.SIGKILL), (k, how)
        seen.append(state(out, earlier[1]))
    report("kill_before_every_file_operation", seen)
    assert {"A", "A moving", "B partial"} <= set(seen), seen


def test_kill_9_at_20_random_moments(server, earlier, tmp_path):
    rng = random.Random(2025)
    t0 = time.perf_counter()
    assert server.run([*RUN_B, "-o", fresh(earlier, tmp_path, 99)], tmp_path / "full.log",
                      flush_rows=FLUSH_ROWS) == ("exit", 0)
    full = time.perf_counter() - t0
    seen = []
    for k in range(20):
        out = fresh(earlier, tmp_path, k)
        pid = server.start([*RUN_B, "-o", out], tmp_path / f"r{k}.log", flush_rows=FLUSH_ROWS)
        time.sleep(rng.uniform(0.0, 1.1 * full))
        try:
            import os

            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        server.wait(pid)
        seen.append(state(out, earlier[1]))
    report("kill_at_random_moments", seen)
    assert "B partial" in seen, seen


@pytest.mark.parametrize("signame, code", [("SIGTERM", 143), ("SIGHUP", 129), ("SIGINT", 130)])
def test_a_signal_mid_run_ends_it_like_ctrl_c(signame, code, server, earlier, tmp_path):
    """SIGTERM (timeout, a batch scheduler, a Dask nanny) and SIGHUP as Ctrl-C: complete, readable outputs with
    status "interrupted", exit 128 + the signal's number, and one message saying what was kept."""
    import os

    out = fresh(earlier, tmp_path, 0)
    log = tmp_path / "run.log"
    # (ten times the run's length, so that on a loaded machine the run is still going when the signal comes)
    pid = server.start([*RUN_B, "--t-end", "300", "-o", out], log, flush_rows=FLUSH_ROWS)
    partial = out / f"{STEM}.partial.csv"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (partial.exists() and partial.read_text().count("\n") > 400):
        time.sleep(0.005)
    os.kill(pid, getattr(signal, signame))
    assert server.wait(pid) == ("exit", code), log.read_text()
    err = log.read_text()
    assert err.count("error: ") == 1 and err.count("interrupted") == 1 and err.count("kept") == 1, err
    assert f"interrupted by {'Ctrl-C (SIGINT)' if signame == 'SIGINT' else signame} at t = " in err
    assert state(out, earlier[1]) == "B complete"
    z = np.load(out / f"{STEM}.npz")
    assert str(z["status"]) == "interrupted" and str(z["message"]).startswith("interrupted by ")
    with open(out / f"{STEM}.csv", newline="") as fh:
        rows = list(csv.reader(fh))[1:]
    assert 400 <= len(rows) == len(z["t"]) < 30001
    np.testing.assert_array_equal(np.array(rows, dtype=float)[:, 0], z["t"])   # the same rows, to the bit
    m = read_manifest(out)
    assert m["status"] == "interrupted" and m["rows"] == len(rows)


def test_a_sigterm_while_the_outputs_are_finished_is_raised_after(server, earlier, tmp_path):
    """A SIGTERM just before the .npz is renamed into place: the outputs are finished, complete, and then the
    command ends with 143 saying so."""
    ops = tmp_path / "ops.log"
    out = fresh(earlier, tmp_path, 0)
    server.run([*RUN_B, "-o", out], tmp_path / "count.log", ops_log=ops, flush_rows=FLUSH_ROWS)
    k = next(int(ln.split()[0]) for ln in ops.read_text().splitlines() if ln.split()[1] == "replace"
             and ".tmp-" in ln.split()[2] and ln.split()[2].endswith(".npz"))   # (the new .npz into place)
    out = fresh(earlier, tmp_path, 1)
    log = tmp_path / "t.log"
    assert server.run([*RUN_B, "-o", out], log, signal_before=(k, signal.SIGTERM), flush_rows=FLUSH_ROWS) \
        == ("exit", 143)
    assert "interrupted by SIGTERM while the outputs were written; they are complete (status success)" \
        in log.read_text()
    assert state(out, earlier[1]) == "B complete"


def test_a_sigterm_before_the_simulation_writes_nothing(server, tmp_path):
    """Before the output directory is touched (here: at the first step, making it), nothing is written."""
    out = tmp_path / "never"
    log = tmp_path / "t.log"
    # (the signal is sent just before the first step, the directory's mkdir, which the deferral then finishes)
    how = server.run([*RUN_B, "-o", out], log, signal_before=(1, signal.SIGTERM))
    assert how == ("exit", 143)
    assert "interrupted by SIGTERM before the first output time" in log.read_text()
    assert read_manifest(out)["status"] == "partial" and top_files(out) == {MANIFEST}


def test_the_issue_reproduction_no_stale_npz_beside_a_killed_run(server, tmp_path):
    """Issue 25: a complete run, then the same scene with a longer span killed with -9 mid-run left the new run's
    partial CSV beside the old run's .npz (status success) and .png: a script reading the .npz got the old run."""
    import os

    out = tmp_path / "k9"
    assert server.run(["run", SCENE, "--out", out, "-q"], tmp_path / "1.log") == ("exit", 0)
    old = read_manifest(out)
    pid = server.start(["run", SCENE, "--t-end", "30", "--out", out, "-q"], tmp_path / "2.log", flush_rows=FLUSH_ROWS)
    partial = out / f"{STEM}.partial.csv"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (partial.exists() and partial.read_text().count("\n") > 400):
        time.sleep(0.005)
    os.kill(pid, signal.SIGKILL)
    assert server.wait(pid) == ("signal", signal.SIGKILL)
    assert top_files(out) == {MANIFEST, f"{STEM}.partial.csv", f"{STEM}.partial.npy"}   # no .npz, no .png
    assert read_manifest(out)["status"] == "partial"
    arr = np.load(out / f"{STEM}.partial.npy")
    assert arr.dtype.names[0] == "t" and len(arr) >= 400                  # readable, with column names
    kept = out / PREVIOUS / old["run_id"]
    assert str(np.load(kept / f"{STEM}.npz")["status"]) == "success"       # the old run: aside, whole


@pytest.mark.parametrize("make, fragment", [
    (lambda tmp: (tmp / "afile").write_text("x") and tmp / "afile",
     "cannot write the outputs to it (the output directory): it exists and is a file; it is a file, not a "
     "directory; give --out a directory"),
    (lambda tmp: (tmp / "afile").write_text("x") and tmp / "afile" / "x",
     "cannot make the directory (the output directory): Not a directory; a part of the path is a file"),
])
def test_a_bad_out_is_a_usage_error(make, fragment, write, tmp_path, capsys):
    """Issue 25: --out naming a file, or a path through one, was reported as a bondflow bug (exit 3)."""
    out = make(tmp_path)
    assert main(["run", str(write(RC, "rc.toml")), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {out}: ") and fragment in err and "internal error" not in err, err


def test_an_unwritable_out_is_a_usage_error(write, tmp_path, capsys, monkeypatch):
    """(The tests may run as root, whom permission bits do not stop: the refusal is simulated.)"""
    import pathlib

    real = pathlib.Path.mkdir

    def refuse(self, *a, **k):
        if self.name == "locked":
            raise PermissionError(13, "Permission denied", str(self))
        return real(self, *a, **k)

    monkeypatch.setattr(pathlib.Path, "mkdir", refuse)
    out = tmp_path / "locked"
    assert main(["run", str(write(RC, "rc.toml")), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert err == (f"error: {out}: cannot make the directory (the output directory): Permission denied; no "
                   f"permission to write there; give --out a directory you can write to\n")


def test_a_csv_cell_with_a_comma_or_a_quote_reads_back_as_one(write, tmp_path):
    """Issue 25: _csv_cell('a"b,c') wrote "a"b,c", which csv.reader reads as two wrong cells."""
    import types

    from bondflow.scenes import run as scene_run
    from bondflow.scenes.outdir import RunDir

    plan = types.SimpleNamespace(names=['a"b,c', "x"], units=["m", ""], needed=np.array([0, 1]),
                                 columns_of=lambda t, rows: rows)
    rec = scene_run.Recorder(plan, RunDir(tmp_path, "s", {}))
    rec(0.0, np.array([1.0, 2.0]))
    rec.close("success", "ok")
    with open(tmp_path / "s.csv", newline="") as fh:
        header = next(csv.reader(fh))
    assert header == ["t [s]", 'a"b,c [m]', "x"]


def test_the_manifest_lists_what_a_resumed_sweep_compares(write, tmp_path):
    import bondflow.scenes as scenes
    from bondflow.scenes.outdir import matches

    path = write(RC, "rc.toml")
    res = scenes.load(path).run(tmp_path / "o")
    m = read_manifest(tmp_path / "o")
    assert m["complete"] and m["status"] == res.status == "success"
    assert [c["name"] for c in m["columns"]][:1] == ["t"] and m["bondflow"] and m["python"]
    assert matches(tmp_path / "o", m["inputs_sha256"])
    assert not matches(tmp_path / "o", "0" * 64)
    (tmp_path / "o" / "rc.csv").write_text("changed")                # a file no longer as recorded
    assert not matches(tmp_path / "o", m["inputs_sha256"])
    assert json.loads((tmp_path / "o" / MANIFEST).read_text())["files"][0]["name"] == "rc.csv"
