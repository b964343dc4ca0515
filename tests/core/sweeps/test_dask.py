"""The dask executor on a LocalCluster of 2 workers (one for the module): the serial results within tolerance,
the compiled model sent to each worker once."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import bondflow.scenes as scenes
from bondflow.cli import main

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[3]
MOTOR = ROOT / "examples" / "dc_motor.toml"
VARY = {"Ra.R": "0.5 ohm .. 3 ohm, 6", "La.I": ["5 mH", "20 mH"]}
SUMMARY = {"w": "final(J.port.f)", "i_peak": "peak(La.port.f)"}


@pytest.fixture(scope="module")
def cluster():
    c = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    try:
        yield c
    finally:
        c.close()


@pytest.fixture(scope="module")
def client(cluster):
    with distributed.Client(cluster) as cl:
        yield cl


@pytest.mark.parametrize("batch", ["off", "on"])
def test_dask_equals_serial_and_sends_the_model_once_per_worker(client, batch):
    serial = scenes.load(MOTOR).sweep(VARY, executor="serial", summary=SUMMARY, batch="off")
    res = scenes.load(MOTOR).sweep(VARY, executor="dask", client=client, summary=SUMMARY, batch=batch)
    assert res.counts == {"success": 12}
    np.testing.assert_allclose(res.summary, serial.summary, rtol=2e-5)
    # each worker that ran members loaded the model once (which workers dask gives 12 small members to
    # depends on the machine's load: on a busy one, one worker may take them all)
    assert 1 <= len(set(res.pids)) <= 2 and set(res.loads) == {1}


def test_the_command_on_a_scheduler_address(cluster, tmp_path, capsys):
    out = tmp_path / "sw"
    code = main(["sweep", str(MOTOR), "--vary", "Ra.R=0.5 ohm .. 3 ohm, 4", "--summary", "w=final(J.port.f)",
                 "--scheduler", cluster.scheduler_address, "-o", str(out), "--no-plot"])
    text = capsys.readouterr().out
    assert code == 0 and f"on dask on {cluster.scheduler_address}" in text
    rows = (out / "sweep.csv").read_text().splitlines()
    assert len(rows) == 5 and all(",success," in r for r in rows[1:])


@pytest.mark.filterwarnings("ignore:Port 8787 is already in use")  # (the module's cluster has it)
def test_a_sweep_starts_its_own_local_cluster_with_bondflows_worker_settings_and_closes_it(monkeypatch):
    """Without a scheduler or client the sweep starts a LocalCluster of ``workers`` single-threaded workers
    under DASK_WORKER_CONFIG (no profiler, the event loop's checks once a second), and closes it after (on a
    thread of its own)."""
    import dask

    from bondflow.sweeps.executors import DASK_WORKER_CONFIG, DaskExecutor

    made = []

    class Recorded(distributed.LocalCluster):
        def __init__(self, *args, **kwargs):
            made.append(({k: dask.config.get(k) for k in DASK_WORKER_CONFIG}, kwargs))
            super().__init__(*args, **kwargs)
            made.append(self)

    monkeypatch.setattr(distributed, "LocalCluster", Recorded)
    serial = scenes.load(MOTOR).sweep(VARY, executor="serial", summary=SUMMARY, batch="off")
    ex = DaskExecutor(workers=2)
    res = scenes.load(MOTOR).sweep(VARY, executor=ex, summary=SUMMARY, batch="off")
    assert res.counts == {"success": 12} and res.executor == "dask on a LocalCluster (2 workers)"
    np.testing.assert_allclose(res.summary, serial.summary, rtol=2e-5)
    (config, kwargs), cluster = made
    assert config == DASK_WORKER_CONFIG and kwargs["n_workers"] == 2 and kwargs["threads_per_worker"] == 1
    ex.closing.join(timeout=30)  # (closed on a thread of its own while the sweep returned)
    assert cluster.status.name == "closed"
