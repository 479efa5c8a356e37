"""``undulate show``: what a run folder is, over :func:`undulate.show.describe_run`."""

from __future__ import annotations

from pathlib import Path

import typer

from undulate.cli.support import UnconvergedOption, echo, reports_errors


@reports_errors
def show(
    run_dir: Path = typer.Argument(
        ..., help="A folder written by simulate, a sweep or characterize.", show_default=False
    ),
    include_unconverged: bool = UnconvergedOption,
) -> None:
    """Print what a run was: config summary, status counts, best point or fit, files."""
    from undulate.show import describe_run

    echo(describe_run(run_dir, include_unconverged=include_unconverged))


def register(app: typer.Typer) -> None:
    app.command()(show)
