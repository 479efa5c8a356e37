"""``undulate show``: what a folder undulate wrote is, over :func:`undulate.show.describe_run`."""

from __future__ import annotations

from pathlib import Path

import typer

from undulate.cli.support import echo, reports_errors


@reports_errors
def show(
    run_dir: Path = typer.Argument(
        ...,
        help="A folder written by undulate (simulate, a sweep, characterize, calibrate, "
        "optimize, sensitivity, robustness, reproduce, report).",
        show_default=False,
    ),
) -> None:
    """Print what a folder is, from its manifest: kind and status, command, versions, inputs,
    its result (config summary, status counts, best point, fit or claims) and files."""
    from undulate.show import describe_run  # lazy: CLI start-up

    echo(describe_run(run_dir))


def register(app: typer.Typer) -> None:
    app.command()(show)
