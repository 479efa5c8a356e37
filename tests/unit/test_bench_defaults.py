"""The benchmark's old-against-new section: the old defaults it selects and the validation
set's worst error it reads from the last ``make validate``."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

from undulate import config as cfg

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("undulate_benchmarks_bench_defaults", BENCH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_old_overrides_give_the_fixed_protocol_and_the_old_solver(bench):
    path = cfg.CONFIG_ROOT / "experiments" / "simulate.yaml"
    old = cfg.load_config(cfg.Experiment, path, list(bench.old_overrides()))
    assert old.protocol.stop == "fixed" and old.protocol.n_periods == 20
    assert (old.solver.method, old.solver.rtol, old.solver.atol) == ("DOP853", 1e-8, 1e-10)


def test_validation_worst_reads_the_summary_or_says_it_is_missing(bench, tmp_path):
    missing = bench.validation_worst(tmp_path / "none.json")
    assert "make validate" in missing["skipped"]
    summary = {
        "n_cases": 2,
        "settings": "s",
        "speed_worst": [{"case": "a", "error_rel": 0.01, "over_tolerance": 5.0}],
        "metrics": {"speed_mm_s": {"n_outside": 1}, "froude": {"n_outside": 0}},
        "rank_orders": [],
    }
    path = tmp_path / "summary.json"
    path.write_text(json.dumps(summary))
    got = bench.validation_worst(path)
    assert got["speed_worst"]["case"] == "a"
    assert got["columns_with_cases_outside"] == {"speed_mm_s": 1}
    lines = "\n".join(bench.format_defaults({"validation": got}))
    assert "worst speed error 1.00e-02 relative (5.00 x the budget) in a" in lines
