"""``benchmarks/protocol_cost.py``: a run shared by two studies counts once, in the study the
manifest ran first, and the shares and percentiles are those of the distinct runs."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pandas as pd
import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "protocol_cost.py"


@pytest.fixture(scope="module")
def cost():
    spec = importlib.util.spec_from_file_location("undulate_benchmarks_protocol_cost", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    yield module
    del sys.modules[spec.name]


def _rows(hashes, status, periods, evals, omega=15.7, speed=10.0):
    n = len(hashes)
    return pd.DataFrame(
        {
            "config_hash": hashes,
            "status": status,
            "periods_integrated": periods,
            "n_rhs_evals": evals,
            "wall_time_s": [1.0] * n,
            "omega_rad_s": [omega] * n,
            "speed_mm_s": [speed] * n,
        }
    )


def test_shared_runs_count_once_in_the_study_that_ran_them(cost, tmp_path):
    # "b" runs first in the manifest and shares run "x" with "a"
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    _rows(["x", "y"], ["ok", "not_converged"], [20, 400], [100, 900]).to_parquet(
        tmp_path / "a" / "points.parquet"
    )
    _rows(["x"], ["ok"], [20], [100], omega=1.0, speed=0.5).to_parquet(
        tmp_path / "b" / "points.parquet"
    )
    (tmp_path / "reproduce.json").write_text(
        json.dumps({"studies": [{"folder": "b"}, {"folder": "a"}]})
    )
    got = cost.report(tmp_path)
    assert got["studies"]["b"]["runs"] == 1 and got["studies"]["a"]["runs"] == 1
    whole = got["all"]
    assert whole["runs"] == 2 and whole["rhs_evals_total"] == 1000.0
    assert whole["not_converged_share"] == 0.5
    assert whole["rhs_evals_not_converged_share"] == pytest.approx(0.9)
    assert whole["periods_max"] == 400 and whole["periods_per_fixed_20"] == pytest.approx(10.5)
    # the shared run is the slow body at 1 rad/s of "b", the other a moving one at 15.7
    assert set(got["classes"]) == {"omega 0-5 rad/s, slow", "omega 5-20 rad/s, other"}
    assert got["classes"]["omega 5-20 rad/s, other"]["rhs_evals_share"] == pytest.approx(0.9)
    assert "| all | 2 | 50% | 50% |" in cost.markdown(got)
