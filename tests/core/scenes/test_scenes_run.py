"""Running scenes: outputs streamed to disk as computed (CSV with units, .npy while running, .npz at the end),
kept on failure and on Ctrl-C, and the exit codes of ``bondflow run``."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import bondflow.scenes as scenes
import bondflow.scenes.run as scene_run
from bondflow.cli import main
from bondflow.scenes.outdir import RunDir

from .conftest import RC

OUTPUTS = '[outputs]\nrecord = ["c.port.e", "r.port.f"]\nexpressions = { P_r = "r.port.e * r.port.f" }\nplot = false\n'


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def test_csv_with_units_and_npz_hold_the_same_numbers(write, tmp_path, capsys):
    path = write(RC + OUTPUTS, "rc.toml")
    out = tmp_path / "out"
    assert main(["run", str(path), "-o", str(out)]) == 0
    stdout = capsys.readouterr().out
    header, data = read_csv(out / "rc.csv")
    assert header == ["t [s]", "c.port.e [V]", "r.port.f [A]", "P_r [W]"]
    assert data.shape == (51, 4)
    t, v, i, p = data.T
    assert np.max(np.abs(v - 5 * (1 - np.exp(-t / 1e-3)))) < 5e-5
    assert np.allclose(p, (5 - v) * i, rtol=1e-12, atol=1e-15)  # P_r = e_R * i with e_R = E - v_c
    z = np.load(out / "rc.npz")
    assert list(z["names"]) == ["c.port.e", "r.port.f", "P_r"]
    assert list(z["units"]) == ["V", "A", "W"]
    assert str(z["status"]) == "success"
    assert np.array_equal(z["t"], t) and np.array_equal(z["c.port.e"], v)
    assert not (out / "rc.partial.npy").exists()
    # the summary: statistics and times
    assert "solver: " in stdout and " steps, " in stdout and " Jacobians, " in stdout
    assert "build " in stdout and "compile " in stdout and "; solve " in stdout
    assert "success: reached t_end" in stdout


def test_outputs_are_on_disk_while_the_run_goes_on(write, tmp_path, monkeypatch):
    monkeypatch.setattr(scene_run, "FLUSH_ROWS", 5)
    scene = scenes.load(write(RC.replace("points = 51", "") + OUTPUTS, "rc.toml"))
    out = tmp_path / "live"
    seen = []

    def progress(t, fraction):
        if 0.4 < fraction < 0.6 and not seen:
            header, rows = read_csv(out / "rc.partial.csv")
            arr = np.load(out / "rc.partial.npy")
            manifest = json.loads((out / "manifest.json").read_text())
            seen.append((t, header, len(rows), arr, manifest, sorted(p.name for p in out.iterdir())))

    res = scene.run(out, progress=progress)
    assert res.status == "success"
    t_mid, header, n_csv, arr, manifest, names = seen[0]
    # while it runs: the partial files only, with names, and a manifest saying so
    assert names == ["manifest.json", "rc.partial.csv", "rc.partial.npy"]
    assert manifest["status"] == "partial" and manifest["complete"] is False
    assert header == ["t [s]", "c.port.e [V]", "r.port.f [A]", "P_r [W]"]
    assert arr.dtype.names == ("t", "c.port.e", "r.port.f", "P_r") and arr.shape == (n_csv,)
    assert n_csv >= 5                                   # the two streams agree, and hold rows before the end
    assert arr["t"][-1] <= t_mid < 5e-3
    assert len(res.t) > n_csv
    # at the end: the final names only
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "rc.csv", "rc.npz"]


def test_a_failed_run_keeps_its_results_and_says_so(write, tmp_path, capsys):
    # 20 steps cannot reach t_end: the solver stops with "too many steps"
    text = RC.replace("points = 51", "max_steps = 20") + OUTPUTS
    out = tmp_path / "fail"
    assert main(["run", str(write(text, "rc.toml")), "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "error: simulation failed: too many steps" in err
    assert "results up to t = " in err and str(out) in err
    _, data = read_csv(out / "rc.csv")
    z = np.load(out / "rc.npz")
    assert str(z["status"]) == "failed"
    assert len(data) == len(z["t"]) == 21 and 0 < data[-1, 0] < 5e-3
    assert "Traceback" not in err


def test_ctrl_c_keeps_the_results_and_exits_130(write, tmp_path, capsys, monkeypatch):
    calls = {"n": 0}

    def interrupt(self, t, fraction):
        calls["n"] += 1
        if calls["n"] == 30:
            raise KeyboardInterrupt

    monkeypatch.setattr(scene_run.ProgressBar, "__call__", interrupt)
    out = tmp_path / "int"
    text = RC.replace("points = 51", "") + OUTPUTS
    assert main(["run", str(write(text, "rc.toml")), "-o", str(out)]) == 130
    err = capsys.readouterr().err
    assert err.startswith("error: interrupted by Ctrl-C at t = ") and err.count("interrupted") == 1, err
    assert f"; the results up to then are kept in {out} (rc.csv, rc.npz)" in err
    _, data = read_csv(out / "rc.csv")
    z = np.load(out / "rc.npz")
    assert str(z["status"]) == "interrupted"
    assert len(data) == len(z["t"]) >= 30 and data[-1, 0] < 5e-3


def test_npy_header_keeps_its_length_as_rows_grow(tmp_path):
    """The partial .npy's header is numpy.lib.format's, rewritten in place at every flush: its length must not
    change with the row count, and every version of it must load."""
    names = ["t", "a,b", 'q"x', "c.port.e"]
    lengths = {len(scene_run._npy_header(names, rows)) for rows in (0, 7, 10**6, 10**18)}
    assert len(lengths) == 1
    p = tmp_path / "x.npy"
    a = np.arange(12.0).reshape(3, 4)
    p.write_bytes(scene_run._npy_header(names, 3) + a.tobytes())
    z = np.load(p)
    assert z.dtype.names == tuple(names)
    np.testing.assert_array_equal(z["c.port.e"], a[:, 3])


def test_output_times_and_t_end_override(write, tmp_path, capsys):
    text = RC.replace("points = 51", 'interval = "0.3 ms"') + OUTPUTS
    res = scenes.loads(text).run()
    assert np.allclose(res.t[:3], [0, 3e-4, 6e-4]) and res.t[-1] == pytest.approx(5e-3)
    res = scenes.loads(RC.replace("points = 51", 'times = ["1 ms", "2 ms"]') + OUTPUTS).run()
    assert np.allclose(res.t, [1e-3, 2e-3])
    out = tmp_path / "o"
    assert main(["run", str(write(RC + OUTPUTS, "rc.toml")), "-o", str(out), "--t-end", "1 ms", "-q"]) == 0
    _, data = read_csv(out / "rc.csv")
    assert data[-1, 0] == pytest.approx(1e-3)


def test_set_overrides_a_parameter_from_the_command_line(write, tmp_path):
    out = tmp_path / "s"
    assert main(["run", str(write(RC + OUTPUTS, "rc.toml")), "-o", str(out), "-q", "--set", "r.R=2 kohm"]) == 0
    _, data = read_csv(out / "rc.csv")
    t, v = data[:, 0], data[:, 1]
    assert np.max(np.abs(v - 5 * (1 - np.exp(-t / 2e-3)))) < 5e-5   # tau = 2 ms now


def test_png_plot_with_the_plot_extra(write, tmp_path):
    pytest.importorskip("matplotlib", reason="the optional `plot` extra is not installed")
    out = tmp_path / "p"
    res = scenes.load(write(RC + OUTPUTS.replace("plot = false", 'plot = [["c.port.e"], ["r.port.f", "P_r"]]'),
                            "rc.toml")).run(out)
    png = out / "rc.png"
    assert png in res.files
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000


@pytest.mark.parametrize("signame, code, said", [("SIGINT", 130, "Ctrl-C (SIGINT)"), ("SIGTERM", 143, "SIGTERM")])
def test_a_signal_to_the_command_keeps_the_results(signame, code, said, tmp_path):
    """Through the real entry point in its own process: Ctrl-C, and SIGTERM as ``timeout`` sends it (issue 25:
    SIGTERM ended the run with -15 and no .npz)."""
    # a run far too long to finish (max_step 1 us over 1 s); the signal once the CSV holds rows
    import os
    import signal
    import subprocess
    import time

    from .conftest import PY, subprocess_env

    scene = tmp_path / "long.toml"
    scene.write_text(RC.replace('t_end = "5 ms"', 't_end = "1 s"').replace("points = 51", 'max_step = "1 us"')
                     + OUTPUTS, encoding="utf-8")
    out = tmp_path / "out"
    # (Python's SIGINT handler set explicitly: a child inherits an ignored SIGINT from a test run started in
    # the background of a non-interactive shell, and Python then installs none)
    code_py = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
               "from bondflow.cli import main; sys.exit(main(sys.argv[1:]))")
    proc = subprocess.Popen([PY, "-c", code_py, "run", str(scene), "-o", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=subprocess_env())
    csv_path = out / "long.partial.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if csv_path.exists() and csv_path.read_text().count("\n") > 20:
            break
        time.sleep(0.1)
    os.kill(proc.pid, getattr(signal, signame))
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == code, stderr
    assert f"interrupted by {said} at t = " in stderr and stderr.count("interrupted") == 1, stderr
    assert "Traceback" not in stderr
    _, data = read_csv(out / "long.csv")
    z = np.load(out / "long.npz")
    assert str(z["status"]) == "interrupted"
    assert len(data) == len(z["t"]) > 20 and np.all(np.diff(data[:, 0]) > 0)
    assert np.array_equal(z["c.port.e"], data[:, 1])  # (one run's values in two files; the CSV writes repr)
    assert json.loads((out / "manifest.json").read_text())["status"] == "interrupted"


def test_a_full_disk_mid_run_is_reported_not_a_crash(write, tmp_path, capsys, monkeypatch):
    """The disk refuses a block: the run goes on in memory, the command says what could not be written (exit 1),
    and the manifest still says partial."""
    monkeypatch.setattr(scene_run, "FLUSH_ROWS", 5)
    calls = {"n": 0}
    real = scene_run.Recorder._flush

    def flush(self):
        calls["n"] += 1
        if calls["n"] == 3:
            self._npy.write = lambda b: (_ for _ in ()).throw(OSError(28, "No space left on device"))
        return real(self)

    monkeypatch.setattr(scene_run.Recorder, "_flush", flush)
    out = tmp_path / "full"
    assert main(["run", str(write(RC + OUTPUTS, "rc.toml")), "-o", str(out), "-q"]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"error: the outputs could not all be written to {out}: OSError: No space left on device")
    assert "internal error" not in err
    assert json.loads((out / "manifest.json").read_text())["status"] == "partial"


def test_progress_bar_only_on_a_terminal_after_its_delay():
    import io

    class Tty(io.StringIO):
        def isatty(self):
            return True

    quiet = io.StringIO()
    bar = scene_run.ProgressBar(quiet, delay=0.0)
    bar(0.5, 0.5)
    assert quiet.getvalue() == ""               # not a terminal: nothing
    tty = Tty()
    late = scene_run.ProgressBar(tty, delay=60.0)
    late(0.5, 0.5)
    assert tty.getvalue() == ""                 # a short run: nothing
    bar = scene_run.ProgressBar(tty, delay=0.0)
    bar(0.25, 0.25)
    bar.finish()
    text = tty.getvalue()
    assert text.startswith("\r[") and " 25.0%" in text and "t = 0.25 s" in text and text.endswith("\n")


def test_an_internal_error_is_reported_without_a_traceback(write, capsys, monkeypatch):
    def boom(self):
        raise RuntimeError("kaboom")

    monkeypatch.setattr(scenes.Scene, "compile", boom)
    assert main(["check", str(write(RC, "rc.toml"))]) == 3
    err = capsys.readouterr().err
    assert "internal error in bondflow" in err and "RuntimeError: kaboom" in err and "Traceback" not in err


@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_a_signal_during_a_flush_is_raised_after_it(signame, tmp_path):
    """The CSV and the .npy get every flushed block, however a Ctrl-C or a SIGTERM falls (here: in the middle
    of writing a block to the CSV)."""
    import os
    import signal
    import types

    from bondflow.scenes import interrupts

    plan = types.SimpleNamespace(names=["x"], units=["m"], needed=np.array([0]),
                                 columns_of=lambda t, rows: rows)
    rec = scene_run.Recorder(plan, RunDir(tmp_path, "s", {}))
    for i in range(5):
        rec(0.1 * i, np.array([float(i)]))
    writer = rec._writer

    class Interrupting:
        def writerows(self, rows):
            os.kill(os.getpid(), getattr(signal, signame))  # (delivered at once, in the middle of the flush)
            return writer.writerows(rows)

    rec._writer = Interrupting()
    # (Python's own Ctrl-C handler, as in an interactive run: a test run started in the background of
    # a non-interactive shell inherits an ignored SIGINT, and the signal would do nothing)
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with interrupts.interrupt_on_signals(), pytest.raises(KeyboardInterrupt) as info:
            rec.flush()
    finally:
        signal.signal(signal.SIGINT, before)
    assert info.value.signum == getattr(signal, signame)
    partial = np.load(tmp_path / "s.partial.npy")
    _, rows = read_csv(tmp_path / "s.partial.csv")
    assert len(partial) == len(rows) == 5                     # the whole block in both
    rec._writer = writer
    rec(0.5, np.array([5.0]))
    rec.close("interrupted", "test")
    _, data = read_csv(tmp_path / "s.csv")
    z = np.load(tmp_path / "s.npz")
    assert len(data) == len(z["t"]) == 6
    np.testing.assert_array_equal(data[:, 1], z["x"])  # (the same values in two files; the CSV writes repr)
