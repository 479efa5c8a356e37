"""The dask backend on a loopback LocalCluster, and on a real ``dask scheduler`` with ``dask
worker`` processes (one killed mid-sweep), gives the same table as the local backend."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from undulate import sweeps
from undulate.cli import app

from .helpers import ROOT, SHORT, wait_for_points

distributed = pytest.importorskip(
    "distributed", reason="dask.distributed is a test dependency (pyproject [test])"
)

ARGS = [
    "sweep-stiffness",
    *SHORT,
    "--set",
    "materials=[1, 5]",
    "--substrate",
    "pomc",
]


@pytest.mark.filterwarnings(
    "ignore::DeprecationWarning", "ignore::ResourceWarning", "ignore::UserWarning"
)
def test_dask_local_cluster_matches_local_backend(tmp_path):
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        result = CliRunner().invoke(
            app,
            [
                *ARGS,
                "--backend",
                "dask",
                "--scheduler",
                cluster.scheduler_address,
                "--out",
                str(tmp_path / "dask"),
            ],
        )
    assert result.exit_code == 0, result.output
    local = CliRunner().invoke(app, [*ARGS, "--n-jobs", "2", "--out", str(tmp_path / "local")])
    assert local.exit_code == 0, local.output
    a = pd.read_parquet(tmp_path / "dask" / "points.parquet")
    b = pd.read_parquet(tmp_path / "local" / "points.parquet")
    assert len(a) == 8
    pd.testing.assert_frame_equal(sweeps.comparable(a), sweeps.comparable(b))


DASK = Path(sys.executable).with_name("dask")
ARGS_27 = [
    "sweep-stiffness",
    *SHORT,
    "--set",
    "materials=[1, 3, 5]",
    "--substrate",
    "cardboard",
]


def _start(*args: str, cwd: Path) -> subprocess.Popen:
    """A dask command in a process group of its own (a worker's nanny and process die together)."""
    return subprocess.Popen(
        [str(DASK), *args],
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )


def _stop(proc: subprocess.Popen) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)


@pytest.fixture
def real_cluster(tmp_path):
    """A ``dask scheduler`` and two ``dask worker`` processes on loopback, started as separate
    processes as on a cluster: (scheduler address, the two worker processes)."""
    info = tmp_path / "scheduler.json"
    procs = [
        _start(
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(info),
            cwd=tmp_path,
        )
    ]
    try:
        deadline = time.time() + 60
        while time.time() < deadline and not info.exists():
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        for _ in range(2):
            procs.append(
                _start(
                    "worker",
                    address,
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                    "--local-directory",
                    str(tmp_path / "dask-worker"),
                    cwd=tmp_path,
                )
            )
        with distributed.Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        yield address, procs[1:]
    finally:
        for proc in procs:
            _stop(proc)


@pytest.mark.filterwarnings(
    "ignore::DeprecationWarning", "ignore::ResourceWarning", "ignore::UserWarning"
)
def test_real_scheduler_and_workers_lose_no_point_when_a_worker_is_killed(tmp_path, real_cluster):
    address, workers = real_cluster
    out = tmp_path / "dask"
    command = [*ARGS_27, "--backend", "dask", "--scheduler", address, "--out", str(out)]
    sweep = subprocess.Popen(
        [sys.executable, "-m", "undulate.cli", *command],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        wait_for_points(out, 3)
        stored_before_kill = len(list((out / "points").glob("*.run")))
        _stop(workers[0])  # mid-sweep: its points go to the other worker
        output, _ = sweep.communicate(timeout=300)
    finally:
        _stop(sweep)
    assert sweep.returncode == 0, output
    assert stored_before_kill < 27
    local = CliRunner().invoke(app, [*ARGS_27, "--n-jobs", "2", "--out", str(tmp_path / "local")])
    assert local.exit_code == 0, local.output
    a = pd.read_parquet(out / "points.parquet")
    b = pd.read_parquet(tmp_path / "local" / "points.parquet")
    assert len(a) == 27
    pd.testing.assert_frame_equal(sweeps.comparable(a), sweeps.comparable(b))
