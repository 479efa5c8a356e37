"""``undulate optimize``, ``undulate sensitivity`` and ``undulate robustness``: thin commands
over :mod:`undulate.studies` (``undulate sweep`` is a sweep kind's, :mod:`undulate.cli.sweeps`)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import typer

from undulate import config as cfg
from undulate.cli.support import (
    ReuseStaleOption,
    SetOption,
    config_option,
    echo,
    execution_settings,
    reports_errors,
    user_path,
)
from undulate.cli.sweeps import BackendOption, JobsOption, SchedulerOption
from undulate.config.errors import not_one_of
from undulate.config.space import parse_variable
from undulate.errors import ConfigError

ExperimentOption = config_option("simulate.yaml", "Experiment YAML (as for simulate).")
VaryOption = typer.Option(
    ...,
    "--vary",
    "-v",
    metavar="PATH=SPEC",
    help="A design variable (repeatable): PATH=LOW:HIGH[:log|:int], or PATH=A,B,... (a "
    "choice, e.g. joints.0=1,2,3,4,5); joints.*.x varies every passive joint.",
)


def _out_option(command: str) -> typer.models.OptionInfo:
    return typer.Option(
        None,
        "--out",
        "-o",
        help=f"Study folder (default results/{command}/<config hash>; re-running resumes).",
    )


def _design_study(
    command: str, config: Path, set_: list[str] | None, vary: list[str], out: Path | None, **parts
) -> tuple[Any, Any, Path]:
    """:func:`undulate.studies.optimize.checked_design` with the command's parser, and the
    study folder (``--out``, or by default one named by the study's hash)."""
    from undulate.studies.design import parse_design_variable  # lazy: CLI start-up
    from undulate.studies.optimize import (  # lazy: CLI start-up
        checked_design,
        default_study_dir,
    )

    parse = parse_design_variable if command == "optimize" else parse_variable
    base, variables = checked_design(
        config_path=user_path(config), overrides=set_ or [], vary=vary, parse=parse
    )
    return base, variables, out or default_study_dir(command, base, vary=list(vary), **parts)


OptimizeOutOption = _out_option("optimize")
SensitivityOutOption = _out_option("sensitivity")


ObjectiveOption = typer.Option(
    "speed",
    "--objective",
    metavar="speed|cost_of_transport|pareto",
    help="Maximise speed, minimise cost of transport (CMA-ES), or both (NSGA-II).",
)


@reports_errors
def optimize(
    vary: list[str] = VaryOption,
    config: Path = ExperimentOption,
    set_: list[str] | None = SetOption,
    objective: str = ObjectiveOption,
    budget: int = typer.Option(200, "--budget", min=1, help="Evaluations at most."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed of the optimiser's random numbers."),
    popsize: int | None = typer.Option(
        None,
        "--popsize",
        min=2,
        help="Designs per generation (default: CMA-ES 4 + 3 ln d, at least 6; NSGA-II 20).",
    ),
    allow_unconverged: bool = typer.Option(
        False, "--allow-unconverged", help="Accept designs whose run had not converged."
    ),
    max_torque: float | None = typer.Option(
        None, "--max-torque", metavar="N_m", help="Bound on the peak servo torque [N m]."
    ),
    max_power: float | None = typer.Option(
        None, "--max-power", metavar="W", help="Bound on the mean positive servo power [W]."
    ),
    max_drift: float | None = typer.Option(
        None, "--max-drift", metavar="RAD", help="Bound on |drift| [rad]."
    ),
    compare_materials: bool = typer.Option(
        False,
        "--compare-materials",
        help="Also run every combination of the shipped materials (the paper's grid: 125 points "
        "for 5 links) and report its optimum beside the continuous one.",
    ),
    no_snap: bool = typer.Option(
        False, "--no-snap", help="Do not snap the best design to materials."
    ),
    n_jobs: int = JobsOption,
    out: Path | None = OptimizeOutOption,
    backend: str = BackendOption,
    scheduler: str | None = SchedulerOption,
    reuse_stale: bool = ReuseStaleOption,
) -> None:
    """Search config fields for the fastest design, the cheapest (cost of transport), or the
    speed-cost Pareto front; checkpointed after every generation (re-running resumes)."""
    from undulate.studies.optimize import Constraints, optimize  # lazy: CLI start-up
    from undulate.studies.trials import check_bounds  # lazy: CLI start-up

    execution = execution_settings(
        n_jobs=n_jobs, backend=backend, scheduler=scheduler, reuse_stale=reuse_stale
    )
    check_bounds({"--max-torque": max_torque, "--max-power": max_power, "--max-drift": max_drift})
    parts = {"objective": objective, "seed": seed, "popsize": popsize, "budget": budget}
    base, variables, out = _design_study("optimize", config, set_, vary, out, **parts)
    result = optimize(
        base=base,
        variables=variables,
        objective=objective,  # type: ignore[arg-type]
        budget=budget,
        seed=seed,
        popsize=popsize,
        constraints=Constraints(
            converged_only=not allow_unconverged,
            max_torque_N_m=max_torque,
            max_power_W=max_power,
            max_drift_rad=max_drift,
        ),
        out_dir=out,
        snap_materials=not no_snap,
        compare_materials=compare_materials,
        execution=execution,
    )
    echo(result.report())


SensitivityVaryOption = typer.Option(
    ...,
    "--vary",
    "-v",
    metavar="PATH=LOW:HIGH[:log]",
    help="An uncertain input and its range (repeatable); joints.*.x is one input per joint.",
)
OutputOption = typer.Option(
    None,
    "--output",
    metavar="COLUMN",
    help="A run output to analyse (repeatable): a points-table column such as speed_mm_s or "
    "cost_of_transport. Default: both of these.",
)


@reports_errors
def sensitivity(
    vary: list[str] = SensitivityVaryOption,
    config: Path = ExperimentOption,
    set_: list[str] | None = SetOption,
    method: str = typer.Option("morris", "--method", metavar="morris|sobol"),
    samples: int = typer.Option(
        20,
        "--samples",
        "-n",
        min=2,
        help="Morris: trajectories (d + 1 runs each); Sobol: base samples, a power of 2 "
        "(N (d + 2) runs).",
    ),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed of the sample and the bootstrap."),
    output: list[str] | None = OutputOption,
    n_jobs: int = JobsOption,
    out: Path | None = SensitivityOutOption,
    backend: str = BackendOption,
    scheduler: str | None = SchedulerOption,
    reuse_stale: bool = ReuseStaleOption,
) -> None:
    """Global sensitivity of run outputs to uncertain inputs: Morris screening or Sobol
    indices with bootstrap confidence intervals (SALib); samples run through the point store."""
    from undulate.studies.sensitivity import (  # lazy: CLI start-up
        check_outputs,
        check_size,
        experiment_model,
    )
    from undulate.studies.sensitivity import sensitivity as run_sensitivity  # lazy: CLI start-up

    execution = execution_settings(
        n_jobs=n_jobs, backend=backend, scheduler=scheduler, reuse_stale=reuse_stale
    )
    if method not in ("morris", "sobol"):
        raise ConfigError(not_one_of("--method", method, ["morris", "sobol"]))
    parts = {"method": method, "samples": samples, "seed": seed}
    base, variables, out = _design_study("sensitivity", config, set_, vary, out, **parts)
    check_size(method, samples, len(variables), seed)
    outputs = output or ["speed_mm_s", "cost_of_transport"]
    check_outputs(base, outputs)
    result = run_sensitivity(
        variables=variables,
        outputs=outputs,
        model=experiment_model(
            base,
            store_dir=Path(out) / "points",
            execution=execution,
        ),
        method=method,  # type: ignore[arg-type]
        samples=samples,
        seed=seed,
        out_dir=out,
        meta={"experiment_hash": cfg.config_hash(base)},
        log=lambda line: typer.echo(line, err=True),
    )
    echo(result.report())


@reports_errors
def robustness(
    priors: Path | None = typer.Option(
        None,
        "--priors",
        help="Priors YAML (default: the shipped configs/priors/paper.yaml).",
    ),
    studies: Path | None = typer.Option(
        None,
        "--studies",
        help="Study manifest YAML whose claims are judged (default: the shipped "
        "configs/experiments/paper/studies.yaml).",
    ),
    set_: list[str] | None = SetOption,
    samples: int = typer.Option(
        128, "--samples", "-n", help="Parameter vectors drawn (Sobol: a power of 2)."
    ),
    frequency_samples: int | None = typer.Option(
        None,
        "--frequency-samples",
        help="Of them, the first this many also run the studies with a frequency grid "
        "(figures 12 and 13: about 1,200 runs each; default 16, or all if fewer); 0 leaves "
        "those claims out.",
    ),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed of the scrambled design."),
    design: str = typer.Option("sobol", "--design", metavar="sobol|lhs"),
    n_jobs: int = JobsOption,
    out: Path = typer.Option(
        Path("results") / "robustness", "--out", "-o", help="Study folder (re-running resumes)."
    ),
    progress: bool = typer.Option(True, "--progress/--quiet", help="Progress on stderr."),
    backend: str = BackendOption,
    scheduler: str | None = SchedulerOption,
    reuse_stale: bool = ReuseStaleOption,
) -> None:
    """Which of the report's claims hold over the priors of the estimated values: the share
    of the samples in which each holds (Wilson 95 % interval) and the parameters deciding it."""
    from undulate.report.robustness import DEFAULT_PRIORS  # lazy: CLI start-up
    from undulate.report.robustness import robustness as run_robustness  # lazy: CLI start-up

    execution = execution_settings(
        n_jobs=n_jobs,
        backend=backend,
        scheduler=scheduler,
        progress=progress,
        reuse_stale=reuse_stale,
    )

    def line(text: str) -> None:
        sys.stderr.write(text + "\n")
        sys.stderr.flush()

    result = run_robustness(
        priors_path=user_path(priors) if priors else DEFAULT_PRIORS,
        manifest_path=user_path(studies) if studies else None,
        out_dir=out,
        n_samples=samples,
        n_frequency_samples=frequency_samples,
        seed=seed,
        design=design,
        overrides=set_ or [],
        execution=execution,
        command=sys.argv,
        on_sample=line if progress else None,
    )
    echo(result.report())


def register(app: typer.Typer) -> None:
    app.command("optimize")(optimize)
    app.command("sensitivity")(sensitivity)
    app.command("robustness")(robustness)
