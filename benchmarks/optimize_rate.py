"""The rate of an optimisation of the default body: ``python benchmarks/optimize_rate.py``
(``make bench-optimize``).

CMA-ES over the three passive joints' stiffnesses of the ``simulate`` experiment (the (3,5,4)
body on cardboard, default protocol and solver) with ``--budget`` evaluations (default 2000,
20 per generation) on ``--n-jobs`` workers (default 2), into a fresh folder, without the
closing re-simulations and figures: the time of the evaluations alone, with the shipped
protocol (the converged stop) and, in the same invocation, the old defaults (``--set
protocol.stop=fixed``, 20 periods, every finished run feasible as then; ``--no-old`` skips
them), and their ratios. Writes
``results/bench/optimize_rate.json``, per protocol: wall time, runs per second, the summed
integration time of the runs and the share of the workers' time spent outside integration,
``1 - sum(integration_wall_s) / (n_jobs x wall)`` (process start, kernel loading, metrics,
storing rows, the optimiser and idle workers between generations), with the load average at
start and end (the machine may be shared).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=2000)
    parser.add_argument("--popsize", type=int, default=20)
    parser.add_argument("--n-jobs", type=int, default=2)
    parser.add_argument(
        "--out", type=Path, default=ROOT / "results" / "bench" / "optimize_rate.json"
    )
    parser.add_argument("--no-old", action="store_true", help="time the shipped protocol only")
    args = parser.parse_args()
    # the old defaults: 20 periods; the budget opened (steady_rtol 1) so that the optimiser
    # ranks every finished run, as the release before the budget did (its 1 % check on the
    # last two periods passed nearly all): the timing of the same search
    old = ["protocol.stop=fixed", "protocol.steady_rtol=1"]
    protocols = {"new": []} if args.no_old else {"new": [], "old": old}
    report: dict[str, object] = {
        name: _rate(args, overrides) for name, overrides in protocols.items()
    }
    if "old" in report:
        new, old = report["new"], report["old"]
        report["new_over_old"] = {
            "wall": new["wall_s"] / old["wall_s"],
            "integration": new["integration_s_sum"] / old["integration_s_sum"],
        }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2))
    for name, part in report.items():
        print(name)
        for key, value in part.items():
            print(f"  {key:36} {value}")


def _rate(args: argparse.Namespace, overrides: list[str]) -> dict[str, object]:
    """One optimisation of ``args.budget`` evaluations with the ``--set`` ``overrides``."""

    from undulate import config as cfg
    from undulate.studies.design import expand_all, parse_design_variable
    from undulate.studies.optimize import optimize
    from undulate.sweeps.execution import ExecutionSettings

    base = cfg.load_config(
        cfg.Experiment, ROOT / "configs" / "experiments" / "simulate.yaml", overrides
    )
    variables = expand_all(
        [parse_design_variable("joints.*.stiffness_N_m_per_rad=1e-3:1:log")],
        base.model_dump(mode="json"),
    )
    load_start = os.getloadavg()
    folder = Path(tempfile.mkdtemp(prefix="undulate-optimize-rate-"))
    try:
        t0 = time.perf_counter()
        result = optimize(
            base=base,
            variables=variables,
            budget=args.budget,
            popsize=args.popsize,
            seed=0,
            out_dir=folder,
            snap_materials=False,
            tight_check=False,
            figures=False,
            execution=ExecutionSettings(n_jobs=args.n_jobs),
        )
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    trials = result.trials
    integration = float(trials["integration_wall_s"].sum())
    worker = float(trials["wall_time_s"].sum())
    report = {
        "budget": args.budget,
        "popsize": args.popsize,
        "n_jobs": args.n_jobs,
        "n_evaluations": len(trials),
        "n_distinct_runs": int(trials["config_hash"].nunique()),
        "wall_s": wall,
        "runs_per_s": len(trials) / wall,
        "integration_s_sum": integration,
        "run_wall_s_sum": worker,
        "share_outside_integration": 1.0 - integration / (args.n_jobs * wall),
        "share_of_a_run_outside_integration": 1.0 - integration / worker,
        "best_speed_mm_s": result.best["optima"][0]["speed_mm_s"],
        "load_average_start": load_start,
        "load_average_end": os.getloadavg(),
        "cpu_count": os.cpu_count(),
    }
    return report


if __name__ == "__main__":
    main()
