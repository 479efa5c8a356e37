"""The ``undulate`` command line: thin typer commands over keyword-only library functions.

Heavy imports (numba, matplotlib, pandas) happen inside the commands so ``undulate --help`` is
instant. Every :class:`~undulate.errors.UndulateError` becomes a one-line message on stderr and
its exit code (see ``undulate.errors``); nothing else is caught here. Help texts are plain
click text (``rich_markup_mode=None``), so units in square brackets such as ``[m]`` survive.
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path

import typer

from undulate.cli_characterize import app as characterize_app
from undulate.cli_support import config_option, reports_errors, user_path

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    help="Mechanics of passive undulatory locomotion on land: simulate, sweep, characterise.",
)

# the shipped configs: package data of undulate.configs (see undulate.config.CONFIG_ROOT)
CONFIGS = Path(str(resources.files("undulate.configs")))
SHIPPED_SUBSTRATES = sorted(p.stem for p in (CONFIGS / "substrates").glob("*.yaml"))
SetOption = typer.Option(
    None,
    "--set",
    metavar="KEY.PATH=VALUE",
    help="Override a config field: key.path=value (YAML value). Repeatable.",
)


def _print_version(value: bool) -> None:
    """Eager: runs while the options are parsed, before click asks for a command."""
    if value:
        from undulate import __version__

        typer.echo(f"undulate {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: bool = typer.Option(
        False,
        "--version",
        help="Print the version and exit.",
        is_eager=True,
        callback=_print_version,
    ),
) -> None:
    """Mechanics of passive undulatory locomotion on land: simulate, sweep, characterise."""


def echo(text: str = "") -> None:
    typer.echo(text)


SimulateConfigOption = config_option("simulate.yaml", "Experiment YAML.")


@app.command()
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
) -> None:
    """Run one simulation and write trajectory, summary, resolved config and figures."""
    from undulate.runs import run_simulation

    result = run_simulation(
        config_path=user_path(config),
        overrides=set_ or [],
        out_dir=out,
        command=sys.argv,
        overwrite=overwrite,
    )
    echo(result.report())


def _sweep(
    kind: str,
    config: Path,
    set_: list[str] | None,
    substrate: list[str] | None,
    n_jobs: int,
    out: Path | None,
    backend: str,
    scheduler: str | None,
    retry_failed: bool,
    include_unconverged: bool = False,
) -> None:
    from undulate.errors import ConfigError
    from undulate.sweeps import PointsFailed, sweep_from_config

    if scheduler is not None and backend != "dask":
        raise ConfigError(f"--scheduler {scheduler}: only used with --backend dask")
    result = sweep_from_config(
        kind=kind,
        config_path=user_path(config),
        overrides=set_ or [],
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


SubstrateOption = typer.Option(
    None,
    "--substrate",
    "-s",
    metavar="NAME",
    help="Only this substrate (repeatable): a name among the config's substrates (shipped: "
    f"{', '.join(SHIPPED_SUBSTRATES)}). Default: all in the config.",
)
JobsOption = typer.Option(2, "--n-jobs", "-j", min=1, help="Worker processes (local backend).")
BackendOption = typer.Option(
    "local",
    "--backend",
    metavar="local|dask",
    help="local (joblib processes) or dask (dask.distributed).",
)
SchedulerOption = typer.Option(
    None, "--scheduler", metavar="ADDRESS", help="dask scheduler address, e.g. tcp://10.0.0.5:8786."
)
RetryOption = typer.Option(False, "--retry-failed", help="Recompute points stored as failed.")
UnconvergedOption = typer.Option(
    False,
    "--include-unconverged",
    help="Also rank points whose per-period displacement had not converged (left out by default).",
)
OutOption = typer.Option(
    None,
    "--out",
    "-o",
    help="Sweep folder (default results/<command>/<config hash>; re-running resumes).",
)


def _register_sweep(kind: str, default_config: str, help_text: str) -> None:
    """The two sweep commands share every option; only their config and help differ."""
    config_default = config_option(default_config, "Sweep YAML.")

    @reports_errors
    def command(
        config: Path = config_default,
        set_: list[str] | None = SetOption,
        substrate: list[str] | None = SubstrateOption,
        n_jobs: int = JobsOption,
        out: Path | None = OutOption,
        backend: str = BackendOption,
        scheduler: str | None = SchedulerOption,
        retry_failed: bool = RetryOption,
        include_unconverged: bool = UnconvergedOption,
    ) -> None:
        _sweep(
            kind,
            config,
            set_,
            substrate,
            n_jobs,
            out,
            backend,
            scheduler,
            retry_failed,
            include_unconverged,
        )

    command.__doc__ = help_text
    app.command(kind)(command)


_register_sweep(
    "sweep-stiffness",
    "sweep_stiffness.yaml",
    "Every combination of joint materials over the passive joints, per substrate.",
)
_register_sweep(
    "sweep-frequency",
    "sweep_frequency.yaml",
    "Drive-frequency grid x stiffness distributions x substrates; speed peaks per curve.",
)


@app.command()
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


app.add_typer(characterize_app, name="characterize")


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
