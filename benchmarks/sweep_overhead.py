"""Where a sweep's wall time goes when it is not integration: ``python
benchmarks/sweep_overhead.py`` (``make bench-overhead``).

Runs the stiffness sweep of one substrate (125 points, the shipped protocol unless
``--set protocol.n_periods=...``) twice into a fresh folder: once on ``--n-jobs`` workers, once
in this process, with timers around each stage of the library. It reports, in seconds:

- ``worker_start_s``: a fresh worker pool until its first result, less that run's own wall
  time (process start, imports, kernel loading);
- ``integration_s``: the summed ``integration_wall_s`` of the runs;
- ``in_worker_other_s``: the rest of each run in its worker (config validation, sampling the
  output, the raw window), from the serial pass;
- ``store_write_s``: :meth:`RunCache.write` (encode, checksum, atomic write), in the parent;
- ``store_read_s``: :meth:`RunCache.load` of the stored runs (read, verify, decode);
- ``metrics_s``: :meth:`RunCache.rows` (metric columns from the raw windows, metric cache);
- ``tables_s``: the points and summary tables (build, parquet);
- ``dispatch_s``: the parallel pass's ``execute`` wall less what its workers and the parent's
  store writes account for (task submission, pickling, idle workers).

and the bytes per stored run. ``--batch-size`` chooses the runs per worker task (0: the
library's default). Writes ``results/bench/sweep_overhead.json``.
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
        original = getattr(owner, name)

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
    from undulate.sweeps.kinds import stiffness

    timers = Timers()
    timers.wrap(cache.RunCache, "write", "store_write_s")
    timers.wrap(cache.RunCache, "load", "store_read_s")
    timers.wrap(cache.RunCache, "rows", "metrics_s")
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
    parser.add_argument("--batch-size", type=int, default=0)
    parser.add_argument(
        "--out", type=Path, default=ROOT / "results" / "bench" / "sweep_overhead.json"
    )
    args = parser.parse_args()

    from undulate.sweeps import ExecutionSettings

    extra = {"batch_size": args.batch_size} if args.batch_size else {}
    parallel = ExecutionSettings(n_jobs=args.n_jobs, **extra)
    serial = ExecutionSettings(n_jobs=1, **extra)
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
    integration = float(t["integration_wall_s"].sum())
    run_wall = float(t1["wall_time_s"].sum())
    in_worker_other = (
        ser["execute_s"] - float(t1["integration_wall_s"].sum()) - ser.get("store_write_s", 0.0)
    )
    workers = args.n_jobs * (par["execute_s"] - start_s)
    dispatch = (
        max(0.0, (workers - integration - in_worker_other) / args.n_jobs)
        - par.get("store_write_s", 0.0) / args.n_jobs
    )
    report = {
        "points": n,
        "n_jobs": args.n_jobs,
        "batch_size": args.batch_size or "default",
        "overrides": args.overrides,
        "wall_s": par_wall,
        "worker_start_s": start_s,
        "integration_s": integration,
        "integration_per_run_ms": 1e3 * integration / n,
        "in_worker_other_s": in_worker_other,
        "run_wall_minus_integration_s": run_wall - float(t1["integration_wall_s"].sum()),
        "store_write_s": par.get("store_write_s", 0.0),
        "store_read_s": reread.get("store_read_s", 0.0),
        "metrics_s": par.get("metrics_s", 0.0),
        "metrics_cached_s": reread.get("metrics_s", 0.0),
        "tables_s": par.get("tables_s", 0.0),
        "dispatch_s": dispatch,
        "parallel_execute_s": par["execute_s"],
        "serial_wall_s": ser_wall,
        "rerun_wall_s": reread_wall,
        "bytes_per_run": sum(sizes) / max(1, len(sizes)),
        "share_outside_integration": 1.0 - integration / (args.n_jobs * par_wall),
        "load_average_start": load_start,
        "load_average_end": os.getloadavg(),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2))
    for key, value in report.items():
        print(f"{key:32} {value:.4g}" if isinstance(value, float) else f"{key:32} {value}")


if __name__ == "__main__":
    main()
