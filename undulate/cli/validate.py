"""``undulate validate``: the validation set (the accuracy budget), over
:func:`undulate.validation.run_validation`."""

from __future__ import annotations

from pathlib import Path

import typer

from undulate.cli.support import echo, execution_settings, reports_errors
from undulate.cli.sweeps import JobsOption


@reports_errors
def validate(
    out: Path = typer.Option(
        Path("results") / "validate",
        "--out",
        "-o",
        help="Output folder; its runs (points/) are reused, so a killed validation resumes.",
    ),
    quick: bool = typer.Option(
        False,
        "--quick",
        help="A small set (the grid over labels 1 and 5, two frequencies on two uniform bodies, "
        "the servo, mode and example cases) against shorter references (16 s, 2x the periods).",
    ),
    integrators: bool = typer.Option(
        False,
        "--integrators",
        help="Run the integrator study instead (DOP853, RK45, RK23 at rtol 1e-5 .. 1e-10 on a "
        "representative subset): writes integrators.parquet and integrators.txt.",
    ),
    n_jobs: int = JobsOption,
) -> None:
    """Recompute the validation set: the error of the default run settings against long,
    tight references, split into the integrator's and the protocol's share, per metric
    column; writes validation.parquet, summary.json, summary.txt and errors.png."""
    from undulate.paths import display_path
    from undulate.validation import format_study, run_integrator_study, run_validation

    if integrators:
        table = run_integrator_study(
            out_dir=out,
            settings=execution_settings(n_jobs=n_jobs),
            notify=lambda line: typer.echo(line, err=True),
        )
        echo(format_study(table))
        echo(f"wrote {display_path(out / 'integrators.parquet')}")
        return
    result = run_validation(
        out_dir=out,
        settings=execution_settings(n_jobs=n_jobs),
        quick=quick,
        notify=lambda line: typer.echo(line, err=True),
    )
    echo(result.report())
    for path in result.files:
        echo(f"wrote {display_path(path)}")


def register(app: typer.Typer) -> None:
    app.command()(validate)
