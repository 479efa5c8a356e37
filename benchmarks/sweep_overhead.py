"""Where a sweep's wall time goes when it is not integration: ``python
benchmarks/sweep_overhead.py`` (``make bench-overhead``).

Runs the stiffness sweep of one substrate (125 points, the shipped protocol unless
``--set protocol.n_periods=...``) twice into a fresh folder: once on ``--n-jobs`` workers, once
in this process, with timers around each stage of the library. It reports, in seconds:

- ``worker_start_s``: a fresh worker pool until its first result, less that run's own wall
  time (process start, imports, kernel loading);
- ``integration_s``: the summed ``integration_wall_s`` of the runs (serial pass);
- ``run_other_s``: the rest of :func:`run_point` (config validation, output sampling, the raw
  window), serial pass;
- ``metrics_s``: the metric columns of every run (:func:`metric_columns`, in the workers);
- ``store_write_s``: :meth:`RunCache.write` (encode, checksums, atomic write with fsync) and
  ``metrics_keep_s`` the metrics cache files, in the parent;
- ``store_read_s``: :meth:`RunCache.load` of the stored runs on a re-run (read, verify,
  decode) and ``rows_s`` the rows then (from the metrics cache);
- ``tables_s``: the points and summary tables (build, parquet), parallel pass;
- ``dispatch_idle_s``: the parallel pass's ``execute`` wall less the worker start and the
  workers' share of the serial work (task submission, pickling, idle or contended workers).

and the bytes per stored run. Writes ``results/bench/sweep_overhead.json``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "experiments" / "sweep_stiffness.yaml"


class Timers:
    """Summed wall time per stage, by wrapping functions of the library in place."""

    def __init__(self) -> None:
        self.s: dict[str, float] = defaultdict(float)
        self._undo: list[Callable[[], None]] = []

    def wrap(self, owner: Any, name: str, stage: str) -> None:
        original = getattr(owner, name, None)
        if original is None:  # not in this version of undulate (comparing with an older one)
            return

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                self.s[stage] += time.perf_counter() - t0

        setattr(owner, name, timed)
        self._undo.append(lambda: setattr(owner, name, original))

    @contextlib.contextmanager
    def installed(self) -> Iterator[Timers]:
        try:
            yield self
        finally:
            for undo in reversed(self._undo):
                undo()


def timed_sweep(out_dir: Path, overrides: list[str], execution: Any) -> tuple[Any, dict, float]:
    from undulate.sweeps import batch, cache, runner
    from undulate.sweeps import execution as ex
    from undulate.sweeps.kinds import stiffness

    timers = Timers()
    timers.wrap(ex, "run_point", "run_point_s")
    timers.wrap(cache, "metric_columns", "metrics_s")
    timers.wrap(cache.RunCache, "write", "store_write_s")
    timers.wrap(cache.RunCache, "keep_metrics", "metrics_keep_s")
    timers.wrap(cache.RunCache, "load", "store_read_s")
    timers.wrap(cache.RunCache, "rows", "rows_s")
    timers.wrap(batch, "execute", "execute_s")
    timers.wrap(runner, "build_table", "tables_s")
    timers.wrap(stiffness.StiffnessKind, "summarise", "tables_s")
    timers.wrap(runner.storage, "write_parquet", "tables_s")
    with timers.installed():
        t0 = time.perf_counter()
        result = runner.sweep_from_config(
            kind="sweep-stiffness",
            config_path=CONFIG,
            overrides=["substrates=[cardboard]", *overrides],
            out_dir=out_dir,
            execution=execution,
            figures=False,
        )
        wall = time.perf_counter() - t0
    return result, dict(timers.s), wall


def worker_start(n_jobs: int, overrides: list[str]) -> float:
    """A fresh pool of ``n_jobs`` workers until its first result, less the run's wall time."""
    from joblib.externals.loky.process_executor import ProcessPoolExecutor

    from undulate import config as cfg
    from undulate.sweeps import execution

    exp = cfg.load_config(cfg.Experiment, ROOT / "configs" / "experiments" / "simulate.yaml")
    doc = exp.model_dump(mode="json")
    t0 = time.perf_counter()
    pool = ProcessPoolExecutor(
        max_workers=n_jobs, initializer=execution._worker_init, initargs=(os.getpid(),)
    )
    try:
        _, run, _ = pool.submit(execution.run_point, "start", doc).result()
        return time.perf_counter() - t0 - run["wall_time_s"]
    finally:
        pool.shutdown(wait=True, kill_workers=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-jobs", type=int, default=2)
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    parser.add_argument(
        "--out", type=Path, default=ROOT / "results" / "bench" / "sweep_overhead.json"
    )
    args = parser.parse_args()

    from undulate.sweeps import ExecutionSettings

    parallel = ExecutionSettings(n_jobs=args.n_jobs)
    serial = ExecutionSettings(n_jobs=1)
    load_start = os.getloadavg()
    start_s = worker_start(args.n_jobs, args.overrides)
    tmp = Path(tempfile.mkdtemp(prefix="undulate-overhead-"))
    try:
        res, par, par_wall = timed_sweep(tmp / "parallel", args.overrides, parallel)
        res1, ser, ser_wall = timed_sweep(tmp / "serial", args.overrides, serial)
        _, reread, reread_wall = timed_sweep(tmp / "serial", args.overrides, serial)
        sizes = [p.stat().st_size for p in (tmp / "parallel" / "points").glob("*.run*")]
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    t, t1 = res.table, res1.table
    n = len(t)
    integration = float(t1["integration_wall_s"].sum())
    run_other = ser["run_point_s"] - integration
    worker_work = ser["run_point_s"] + ser.get("metrics_s", 0.0)
    dispatch = par["execute_s"] - start_s - worker_work / args.n_jobs
    report = {
        "points": n,
        "n_jobs": args.n_jobs,
        "overrides": args.overrides,
        "wall_s": par_wall,
        "worker_start_s": start_s,
        "integration_s": integration,
        "integration_per_run_ms": 1e3 * integration / n,
        "run_other_s": run_other,
        "metrics_s": ser.get("metrics_s", 0.0),
        "store_write_s": ser.get("store_write_s", 0.0),
        "metrics_keep_s": ser.get("metrics_keep_s", 0.0),
        "store_read_s": reread.get("store_read_s", 0.0),
        "rows_s": reread.get("rows_s", 0.0),
        "tables_s": par.get("tables_s", 0.0),
        "dispatch_idle_s": dispatch,
        "parallel_execute_s": par["execute_s"],
        "parallel_integration_s": float(t["integration_wall_s"].sum()),
        "serial_wall_s": ser_wall,
        "rerun_wall_s": reread_wall,
        "bytes_per_run": sum(sizes) / max(1, len(sizes)),
        "share_outside_integration": 1.0
        - float(t["integration_wall_s"].sum()) / (args.n_jobs * par_wall),
        "load_average_start": load_start,
        "load_average_end": os.getloadavg(),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2))
    for key, value in report.items():
        print(f"{key:32} {value:.4g}" if isinstance(value, float) else f"{key:32} {value}")


if __name__ == "__main__":
    main()
