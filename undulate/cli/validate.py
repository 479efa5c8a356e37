"""``undulate validate``: the validation set (the accuracy budget), over
:func:`undulate.validation.run_validation`."""

from __future__ import annotations

from pathlib import Path

import typer

from undulate.cli.support import SetOption, echo, execution_settings, reports_errors
from undulate.cli.sweeps import JobsOption
from undulate.paths import display_path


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
    reference_s: float | None = typer.Option(
        None,
        "--reference-s",
        min=0.0,
        max=1e5,
        help="Simulated seconds of a reference at least [s] (default 32; --quick 16).",
    ),
    reference_factor: int | None = typer.Option(
        None,
        "--reference-factor",
        min=1,
        max=1000,
        help="A reference runs at least this many times the case's periods (default 4; --quick 2).",
    ),
    set_: list[str] | None = SetOption,
    points: Path | None = typer.Option(
        None,
        "--points",
        help="Run cache folder (default OUT/points): validations of other --set settings "
        "sharing one compute the references once.",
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
    from undulate.validation import (  # lazy: CLI start-up
        QUICK_SIZE,
        ReferenceSize,
        format_study,
        run_integrator_study,
        run_validation,
    )

    if integrators:
        table = run_integrator_study(
            out_dir=out,
            settings=execution_settings(n_jobs=n_jobs),
            notify=lambda line: typer.echo(line, err=True),
        )
        echo(format_study(table))
        echo(f"wrote {display_path(out / 'integrators.parquet')}")
        return
    size = QUICK_SIZE if quick else ReferenceSize()
    size = ReferenceSize(
        size.min_s if reference_s is None else reference_s,
        size.min_factor if reference_factor is None else reference_factor,
    )
    result = run_validation(
        out_dir=out,
        settings=execution_settings(n_jobs=n_jobs),
        quick=quick,
        size=size,
        overrides=set_ or [],
        store_dir=points,
        notify=lambda line: typer.echo(line, err=True),
    )
    echo(result.report())
    for path in result.files:
        echo(f"wrote {display_path(path)}")


def register(app: typer.Typer) -> None:
    app.command()(validate)
