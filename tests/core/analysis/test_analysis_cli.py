"""``bondflow modes`` and ``bondflow bode`` on the core's DC motor scene (examples/dc_motor.toml)."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np
import pytest

from bondflow.cli import main

ROOT = Path(__file__).resolve().parents[3]
MOTOR = str(ROOT / "examples" / "dc_motor.toml")
K, RA, LA, J, B = 0.05, 1.0, 0.01, 0.002, 1e-4


def run(*argv: str) -> tuple[int, str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        code = main(list(argv))
    return code, out.getvalue()


def test_modes_prints_the_table_and_writes_the_csv(tmp_path):
    code, text = run("modes", MOTOR, "--count", "4", "-o", str(tmp_path))
    assert code == 0, text
    assert "linearised at the initial state (t = 0 s)" in text
    assert "2 modes (dense); 0 zero modes below 1e-06 Hz left out" in text
    rows = np.genfromtxt(tmp_path / "dc_motor_modes.csv", delimiter=",", names=True)
    exact = np.sort(-np.roots([LA * J, LA * B + RA * J, RA * B + K * K]).real) / (2 * np.pi)
    assert np.allclose(rows["f_n_Hz"], exact, rtol=1e-10)  # 0.20956, 15.7139 Hz
    assert np.allclose(rows["zeta"], 1.0)
    header = (tmp_path / "dc_motor_shapes.csv").read_text().splitlines()[0]
    assert header == "variable,unit,mode 1 real,mode 1 imag,mode 2 real,mode 2 imag"
    assert not (tmp_path / "dc_motor_shapes.png").exists()  # no planar points: no shape plot


def test_bode_writes_magnitude_with_units_and_phase(tmp_path):
    code, text = run("bode", MOTOR, "--input", "supply", "--output", "J.port.f", "--from", "0.1", "Hz",
                     "--to", "1", "kHz", "--points", "41", "-o", str(tmp_path))
    assert code == 0, text
    assert "input supply.E [V] (source supply); output J.port.f [rad/s]; |H| in rad/s/V" in text
    lines = (tmp_path / "dc_motor_bode.csv").read_text().splitlines()
    assert lines[0] == ("f [Hz],magnitude [rad/s/V],magnitude [dB],phase [deg],real [rad/s/V],"
                        "imag [rad/s/V]")
    data = np.loadtxt(tmp_path / "dc_motor_bode.csv", delimiter=",", skiprows=1)
    f = data[:, 0]
    assert len(f) == 41 and f[0] == pytest.approx(0.1) and f[-1] == pytest.approx(1000.0)
    s = 2j * np.pi * f
    H = K / ((LA * s + RA) * (J * s + B) + K * K)
    assert np.allclose(data[:, 1], np.abs(H), rtol=1e-8)
    assert np.allclose(data[:, 2], 20 * np.log10(np.abs(H)), atol=1e-7)
    assert np.allclose(data[:, 3], np.degrees(np.unwrap(np.angle(H))), atol=1e-6)
    assert data[-1, 3] == pytest.approx(-180.0, abs=1.0)  # two poles: the phase tends to -180 deg
    pytest.importorskip("matplotlib")
    assert (tmp_path / "dc_motor_bode.png").stat().st_size > 10_000


def test_bode_of_an_expression_at_the_steady_state(tmp_path):
    code, text = run("bode", MOTOR, "--input", "supply", "--output", "P_in", "--at", "steady", "--from", "1e-8",
                     "--to", "1e-7", "--points", "2", "--no-plot", "-o", str(tmp_path))
    assert code == 0, text
    assert "linearised at steady state at t = 0 s" in text and "|H| in W/V" in text
    data = np.loadtxt(tmp_path / "dc_motor_bode.csv", delimiter=",", skiprows=1)
    w = K * 12.0 / (RA * B + K * K)
    assert data[0, 1] == pytest.approx(B * w / K + 12.0 * B / (RA * B + K * K), rel=1e-6)  # d(V i)/dV at DC


@pytest.mark.parametrize("argv,code,message", [
    (["bode", MOTOR, "--input", "suply", "--output", "J.port.f"], 2, "input 'suply'"),
    (["bode", MOTOR, "--input", "Ra", "--output", "J.port.f"], 2, "'Ra.R'"),
    (["bode", MOTOR, "--input", "supply", "--output", "J.port.w"], 2, "output 'J.port.w'"),
    (["bode", MOTOR, "--input", "supply", "--output", "J.port.f", "--from", "10", "--to", "1"], 2, "must be above"),
    (["bode", MOTOR, "--input", "supply", "--output", "J.port.f", "--from", "1", "s"], 2, "expected a frequency"),
    (["modes", MOTOR, "--at", "later"], 2, "--at 'later'"),
    (["modes", MOTOR, "--count", "0"], 2, "--count must be at least 1"),
])
def test_mistakes_are_one_line_errors(tmp_path, argv, code, message):
    got, text = run(*argv, "-o", str(tmp_path))
    assert got == code, text
    assert text.startswith("error: ") and message in text, text


def test_no_steady_state_is_exit_1(tmp_path):
    scene = tmp_path / "charge.toml"
    scene.write_text('[components]\nsrc = { type = "SF", F = "1 mA", domain = "electrical" }\n'
                     'cap = { type = "C", C = "1 uF" }\n[connections]\nbonds = ["src.port -> cap.port"]\n')
    code, text = run("modes", str(scene), "--at", "steady", "-o", str(tmp_path / "out"))
    assert code == 1, text
    assert "no steady state" in text and "cap (C: der_q - port_f0 = 0)" in text


def test_modes_at_a_time_of_a_run(tmp_path):
    code, text = run("modes", MOTOR, "--at", "50 ms", "--count", "1", "-q", "-o", str(tmp_path))
    assert code == 0, text
    assert text.splitlines()[0] == f"wrote {tmp_path / 'dc_motor_modes.csv'}"  # -q: the files only
    code, text = run("modes", MOTOR, "--at", "50 ms", "--count", "1", "-o", str(tmp_path))
    assert "linearised at the state at t = 0.05 s of a run" in text
    # a linear model: the same slow pole at any time
    rows = np.genfromtxt(tmp_path / "dc_motor_modes.csv", delimiter=",", names=True)
    slow = np.sort(-np.roots([LA * J, LA * B + RA * J, RA * B + K * K]).real)[0] / (2 * np.pi)
    assert float(rows["f_n_Hz"]) == pytest.approx(slow, rel=1e-9)
