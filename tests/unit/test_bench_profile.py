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

    exp = load_experiment("protocol.stop=fixed", "protocol.n_periods=4", "protocol.n_avg=2")
    p, y0, t_eval = prepare(exp)
    info: dict[str, int] = {}
    s = exp.solver

    def run():
        return integrate_compiled(
            p, y0, t_eval, method=s.method, rtol=s.rtol, atol=s.atol, max_wall_s=600.0, info=info
        )

    ys, nfev = run()
    return run, p, t_eval, ys, nfev, info["accepted_steps"] + info["rejected_steps"]


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
def test_profile_of_a_real_run_counts_its_kernel_calls_and_splits_only_when_consistent(
    bench, short_run
):
    # Whether the loop undercuts the run on a loaded machine is a measurement, not a property of
    # the code (the kernel is ~80 % of a ~15 ms run), so only the coherence of the two branches is
    # asserted here; the arithmetic of the split is pinned with a scripted clock below.
    run, p, t_eval, ys, nfev, steps = short_run
    prof = bench.profile_compiled(run, p, t_eval, ys, nfev, steps)
    assert prof["kernel_calls"] == nfev and prof["steps"] == steps
    assert prof["run_cpu_s"] > 0.0 and prof["kernel_cpu_s"] > 0.0
    assert prof["consistent"] is (prof["kernel_cpu_s"] < prof["run_cpu_s"])
    if prof["consistent"]:
        assert 0.0 < prof["kernel_share"] < 1.0
        assert prof["integrator_us_per_step"] > 0.0
        assert prof["kernel_share"] == pytest.approx(prof["kernel_cpu_s"] / prof["run_cpu_s"])
    else:
        assert prof["kernel_share"] is None and prof["integrator_us_per_step"] is None


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
def test_profile_splits_the_minimum_run_time_into_kernel_and_integrator(
    bench, short_run, monkeypatch
):
    # A scripted CPU clock: each round reads (run start, run end, loop start, loop end); the run
    # takes 12 ms in its best round and the kernel loop 9 ms in its best, in different rounds.
    _, p, t_eval, ys, nfev, steps = short_run
    run_s = [0.015, 0.012, 0.020] + [0.030] * (bench.PROFILE_ROUNDS - 3)
    loop_s = [0.011, 0.013, 0.009] + [0.025] * (bench.PROFILE_ROUNDS - 3)
    reads = []
    now = 0.0
    for r, k in zip(run_s, loop_s, strict=True):
        reads += [now, now + r, now + r, now + r + k]
        now += r + k
    clock = iter(reads)
    monkeypatch.setattr(bench.time, "process_time", lambda: next(clock))
    prof = bench.profile_compiled(lambda: None, p, t_eval, ys, nfev, steps)
    assert prof["run_cpu_s"] == pytest.approx(0.012)
    assert prof["kernel_cpu_s"] == pytest.approx(0.009)
    assert prof["consistent"] is True
    assert prof["kernel_share"] == pytest.approx(0.75)
    assert prof["integrator_us_per_step"] == pytest.approx(1e6 * 0.003 / steps)
    assert prof["kernel_us_per_eval"] == pytest.approx(1e6 * 0.009 / nfev)


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
def test_profile_reports_no_split_when_the_kernel_loop_outlasts_the_run(bench, short_run):
    _, p, t_eval, ys, nfev, steps = short_run
    prof = bench.profile_compiled(lambda: None, p, t_eval, ys, nfev, steps)  # a "run" doing nothing
    assert prof["consistent"] is False
    assert prof["kernel_share"] is None
    assert prof["integrator_us_per_step"] is None
