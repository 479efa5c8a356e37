"""The benchmark's profile of the compiled integrator: a kernel share in (0, 1) and a positive
integrator time, or no split at all, never a share above 1 or a negative time."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from tests.conftest import load_experiment

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("undulate_benchmarks_bench", BENCH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    yield module
    del sys.modules[spec.name]


@pytest.fixture(scope="module")
def short_run():
    from undulate.physics.integrator import integrate_compiled
    from undulate.simulation import prepare

    exp = load_experiment("protocol.n_periods=4", "protocol.n_avg=2")
    p, y0, t_eval = prepare(exp)
    info: dict[str, int] = {}
    s = exp.solver

    def run():
        return integrate_compiled(
            p, y0, t_eval, method=s.method, rtol=s.rtol, atol=s.atol, max_wall_s=600.0, info=info
        )

    ys, nfev = run()
    return run, p, t_eval, ys, nfev, info["accepted_steps"] + info["rejected_steps"]


def test_profile_splits_the_run_into_a_kernel_share_below_one_and_a_positive_integrator_time(
    bench, short_run
):
    run, p, t_eval, ys, nfev, steps = short_run
    prof = bench.profile_compiled(run, p, t_eval, ys, nfev, steps)
    assert prof["kernel_calls"] == nfev
    assert prof["consistent"] is True
    assert 0.0 < prof["kernel_share"] < 1.0
    assert prof["integrator_us_per_step"] > 0.0
    assert prof["kernel_share"] == pytest.approx(prof["kernel_cpu_s"] / prof["run_cpu_s"])


def test_profile_reports_no_split_when_the_kernel_loop_outlasts_the_run(bench, short_run):
    _, p, t_eval, ys, nfev, steps = short_run
    prof = bench.profile_compiled(lambda: None, p, t_eval, ys, nfev, steps)  # a "run" doing nothing
    assert prof["consistent"] is False
    assert prof["kernel_share"] is None
    assert prof["integrator_us_per_step"] is None
