"""``undulate simulate``: one run, over :func:`undulate.runs.run_simulation`."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from undulate.cli.support import SetOption, config_option, echo, reports_errors, user_path
from undulate.paths import display_path

SimulateConfigOption = config_option("simulate.yaml", "Experiment YAML.")


@reports_errors
def simulate(
    config: Path = SimulateConfigOption,
    set_: list[str] | None = SetOption,
    out: Path | None = typer.Option(
        None,
        "--out",
        "-o",
        help="Run folder (default results/simulate/<time>-<hash>). Must be empty or new.",
    ),
    overwrite: bool = typer.Option(
        False,
        "--overwrite",
        help="Empty a non-empty --out first (only a folder of simulate run files).",
    ),
    animate: bool = typer.Option(
        False, "--animate", help="Also write animation.gif (see undulate animate)."
    ),
) -> None:
    """Run one simulation and write trajectory, summary, resolved config and figures."""
    from undulate.runs import run_simulation  # lazy: CLI start-up

    result = run_simulation(
        config_path=user_path(config),
        overrides=set_ or [],
        out_dir=out,
        command=sys.argv,
        overwrite=overwrite,
        notify=lambda line: typer.echo(line, err=True),
    )
    echo(result.report())
    if animate:
        from undulate.animation import animate_run  # lazy: CLI start-up

        echo(f"animation        {display_path(animate_run(run_dir=result.run_dir))}")


def register(app: typer.Typer) -> None:
    app.command()(simulate)
