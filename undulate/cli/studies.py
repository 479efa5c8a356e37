"""``undulate sweep``, ``undulate optimize`` and ``undulate sensitivity``: thin commands over
:mod:`undulate.studies`."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from undulate.cli.support import (
    SetOption,
    UnconvergedOption,
    config_option,
    echo,
    reports_errors,
    user_path,
)
from undulate.cli.sweeps import (
    SHIPPED_SUBSTRATES,
    BackendOption,
    JobsOption,
    RetryOption,
    SchedulerOption,
)

ExperimentOption = config_option("simulate.yaml", "Experiment YAML (as for simulate).")
GridOption = typer.Option(
    ...,
    "--grid",
    "-g",
    metavar="PATH=SPEC",
    help="An axis (repeatable): PATH=START:STOP:STEP, PATH=log:LOW:HIGH:N or PATH=A,B,C "
    "(numbers, or names and stiffness labels for a reference such as joints.1=1,3,5).",
)
FieldSubstrateOption = typer.Option(
    None,
    "--substrate",
    "-s",
    metavar="NAME",
    help="Run on this substrate (repeatable): a shipped name "
    f"({', '.join(SHIPPED_SUBSTRATES)}) or a .yaml path. Default: the experiment's.",
)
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


SweepOutOption = _out_option("sweep")
OptimizeOutOption = _out_option("optimize")
SensitivityOutOption = _out_option("sensitivity")


@reports_errors
def sweep(
    grid: list[str] = GridOption,
    config: Path = ExperimentOption,
    set_: list[str] | None = SetOption,
    substrate: list[str] | None = FieldSubstrateOption,
    n_jobs: int = JobsOption,
    out: Path | None = SweepOutOption,
    backend: str = BackendOption,
    scheduler: str | None = SchedulerOption,
    retry_failed: bool = RetryOption,
    include_unconverged: bool = UnconvergedOption,
) -> None:
    """A grid over any config fields of an experiment, per substrate (a line plot for one
    field, heat maps for two)."""
    from undulate.errors import ConfigError
    from undulate.studies.fields import field_sweep
    from undulate.sweeps import PointsFailed

    if scheduler is not None and backend != "dask":
        raise ConfigError(f"--scheduler {scheduler}: only used with --backend dask")
    result = field_sweep(
        config_path=user_path(config),
        overrides=set_ or [],
        grid=grid,
        substrates=substrate,
        out_dir=out,
        n_jobs=n_jobs,
        backend=backend,
        scheduler=scheduler,
        retry_failed=retry_failed,
        include_unconverged=include_unconverged,
        command=sys.argv,
    )
    echo(result.report())
    if result.n_failed:
        raise PointsFailed(
            f"{result.n_failed} of {len(result.table)} points failed; their rows hold the reason "
            "(re-run with --retry-failed to try them again)"
        )


def register(app: typer.Typer) -> None:
    app.command("sweep")(sweep)
