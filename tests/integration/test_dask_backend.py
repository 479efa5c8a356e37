"""The dask backend on a loopback LocalCluster gives the same table as the local backend."""

from __future__ import annotations

import pandas as pd
import pytest
from typer.testing import CliRunner

from undulate import sweeps
from undulate.cli import app

from .helpers import SHORT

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
