"""The processes and dask executors give the serial results (within tolerance, not bits: other processes), and
each worker receives the compiled model once."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import bondflow.scenes as scenes

ROOT = Path(__file__).resolve().parents[3]
MOTOR = ROOT / "examples" / "dc_motor.toml"
VARY = {"Ra.R": "0.5 ohm .. 3 ohm, 6", "La.I": ["5 mH", "20 mH"]}
SUMMARY = {"w": "final(J.port.f)", "i_peak": "peak(La.port.f)"}


@pytest.fixture(scope="module")
def serial():
    return scenes.load(MOTOR).sweep(VARY, executor="serial", summary=SUMMARY, batch="off")


@pytest.mark.parametrize("batch", ["off", "on"])
def test_processes_equal_serial_and_load_the_model_once_per_worker(serial, batch):
    res = scenes.load(MOTOR).sweep(VARY, executor="processes", workers=2, summary=SUMMARY, batch=batch)
    assert res.counts == {"success": 12} and res.executor == "processes (2 workers)"
    np.testing.assert_allclose(res.summary, serial.summary, rtol=2e-5)
    assert len(set(res.pids)) == 2 and set(res.loads) == {1}  # two processes, each unpickled the context once
    assert set(res.stepper) == ({"batch"} if batch == "on" else {"specialised"})
