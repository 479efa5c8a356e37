"""A batch of experiments through the run cache (undulate.sweeps.batch.evaluate)."""

from __future__ import annotations

import json

import pytest

from undulate import config as cfg
from undulate.sweeps.batch import evaluate
from undulate.sweeps.execution import ExecutionSettings

ONE = ExecutionSettings(n_jobs=1)
TWO = ExecutionSettings(n_jobs=2)


def _short(omega: float) -> cfg.Experiment:
    doc = cfg.load_config(cfg.Experiment, cfg.CONFIG_ROOT / "experiments" / "simulate.yaml")
    data = doc.model_dump(mode="json")
    data["actuation"]["omega_rad_s"] = omega
    data["protocol"].update(stop="fixed", n_periods=4, n_avg=2)
    return cfg.Experiment.model_validate(data)


def test_rows_in_order_each_point_once_and_reused(tmp_path):
    exps = [_short(15.7), _short(10.0), _short(15.7)]
    rows = evaluate(exps, ONE, store_dir=tmp_path / "store")
    assert [r["status"] for r in rows] != ["failed"] * 3
    assert rows[0] == rows[2]
    assert rows[0]["speed_mm_s"] != rows[1]["speed_mm_s"]
    stored = sorted((tmp_path / "store").glob("*.run.json"))
    assert len(stored) == 2  # the repeated experiment is computed and stored once
    stamp = {p: p.stat().st_mtime_ns for p in stored}
    again = evaluate(exps[::-1], ONE, store_dir=tmp_path / "store")
    assert again == rows[::-1]
    assert {p: p.stat().st_mtime_ns for p in stored} == stamp  # nothing recomputed
    assert json.loads(stored[0].read_text())["run_key"] + ".run.json" == stored[0].name


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
def test_batches_in_a_shared_workers_block_use_one_pool(tmp_path):
    from undulate.sweeps import execution

    with execution.shared_workers(2):
        first = evaluate([_short(15.7), _short(12.0)], TWO, store_dir=tmp_path / "a")
        pool = execution._SHARED_POOL.get("executor")
        assert pool is not None
        second = evaluate([_short(10.0), _short(11.0)], TWO, store_dir=tmp_path / "a")
        assert execution._SHARED_POOL.get("executor") is pool
    assert not execution._SHARED_POOL  # the block killed its pool
    alone = evaluate(
        [_short(15.7), _short(12.0), _short(10.0), _short(11.0)], ONE, store_dir=tmp_path / "b"
    )
    strip = [{k: v for k, v in r.items() if "wall" not in k} for r in [*first, *second]]
    assert strip == [{k: v for k, v in r.items() if "wall" not in k} for r in alone]
