"""A batch of experiments through the run cache (undulate.sweeps.batch.evaluate)."""

from __future__ import annotations

import pytest

from undulate import config as cfg
from undulate.sweeps import cache, execution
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
    stored = sorted((tmp_path / "store").glob("*.run"))
    assert len(stored) == 2  # the repeated experiment is computed and stored once
    stamp = {p: p.stat().st_mtime_ns for p in stored}
    again = evaluate(exps[::-1], ONE, store_dir=tmp_path / "store")
    assert again == rows[::-1]
    assert {p: p.stat().st_mtime_ns for p in stored} == stamp  # nothing recomputed
    assert cache.record_header(stored[0])["run_key"] + ".run" == stored[0].name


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


def test_metric_columns_made_where_the_run_ran_equal_those_read_from_the_store(
    tmp_path, monkeypatch
):
    """The columns a worker computes from its raw window are the ones the cache computes from
    the stored (decoded) record, to the last bit, and they are kept so a read recomputes none."""
    exps = [_short(15.7), _short(10.0)]
    computed = []
    real = cache.metric_columns

    def counted(*args):
        computed.append(1)
        return real(*args)

    # the worker's (sweeps.execution) and the store's (sweeps.cache) use of it
    monkeypatch.setattr(cache, "metric_columns", counted)
    monkeypatch.setattr(execution, "metric_columns", counted)
    rows = evaluate(exps, ONE, store_dir=tmp_path / "store")
    assert len(computed) == 2  # once per run, where it ran; not again for the rows
    cache._MEMO.clear()
    for path in (tmp_path / "store" / cache.METRICS_FOLDER).rglob("*.json"):
        path.unlink()
    again = evaluate(exps, ONE, store_dir=tmp_path / "store")  # from the stored raw windows
    assert len(computed) == 4
    assert again == rows


def test_columns_of_another_metrics_version_are_not_kept(tmp_path):
    store = cache.RunCache(tmp_path / "store")
    rows = evaluate([_short(15.7)], ONE, store_dir=tmp_path / "store")
    (key,) = store.stored_keys()
    stored = store.read(key, 5)
    cache._MEMO.clear()
    store.keep_metrics(stored, "another version", {"speed_mm_s": -1.0})
    assert not list((tmp_path / "store" / cache.METRICS_FOLDER / "another version").glob("*"))
    assert store.rows({key: stored}, {key: _short(15.7)})[key] == rows[0]


def test_a_study_sharing_workers_opens_one_pool_block_for_its_batches():
    from undulate.sweeps.execution import _SHARED_POOL, sharing_workers

    @sharing_workers
    def study(*, execution: ExecutionSettings | None = None) -> dict:
        return dict(_SHARED_POOL)  # what its batches see

    assert study(execution=ExecutionSettings(n_jobs=3)) == {"n_jobs": 3}
    assert study() == {"n_jobs": 2}  # the default settings
    assert not _SHARED_POOL  # closed with the study
    assert study.__wrapped__.__name__ == "study"
