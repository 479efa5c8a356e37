"""The sweep commands, one per kind of study in :mod:`undulate.sweeps.kinds`, over
:func:`undulate.sweeps.sweep_from_config`. Every sweep command takes the same options; a kind
brings its command name, default config and help texts, and the options of its own (the field
grid's ``--grid``) as data, which come first in its command."""

from __future__ import annotations

import inspect
import sys
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import typer

from undulate.cli.support import (
    ReuseStaleOption,
    SetOption,
    config_option,
    execution_settings,
    report_points,
    reports_errors,
    user_path,
)
from undulate.sweeps.kinds import KINDS, SweepKind
from undulate.sweeps.kinds.base import KindOption

# the shipped configs: package data of undulate.configs (see undulate.config.CONFIG_ROOT)
CONFIGS = Path(str(resources.files("undulate.configs")))
SHIPPED_SUBSTRATES = sorted(p.stem for p in (CONFIGS / "substrates").glob("*.yaml"))


def run_sweep_command(
    run: Callable[..., Any],
    config: Path,
    set_: list[str] | None,
    substrate: list[str] | None,
    out: Path | None,
    execution: Any,
    **what: Any,
) -> None:
    """The body of a sweep command: ``run`` (a sweep of the library, named by ``what``: its
    kind, or its grid) on the options every sweep command takes; its report, and exit status 3
    when points failed."""
    result = run(
        **what,
        config_path=user_path(config),
        overrides=set_ or [],
        substrates=substrate,
        out_dir=out,
        execution=execution,
        command=sys.argv,
    )
    report_points(result)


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


def _kind_parameter(option: KindOption) -> inspect.Parameter:
    """A kind's own option (plain data) as a parameter of its typer command."""
    info = typer.Option(
        ... if option.required else None, *option.flags, metavar=option.metavar, help=option.help
    )
    annotation = list[str] if option.required else list[str] | None
    return inspect.Parameter(
        option.name, inspect.Parameter.KEYWORD_ONLY, default=info, annotation=annotation
    )


def _register_sweep(app: typer.Typer, kind: SweepKind) -> None:
    """The sweep commands share every option; their config, help texts and the kind's own
    options (first, as the kind declares them) differ."""
    config_default = config_option(kind.default_config, kind.config_help)
    substrate_default = typer.Option(
        None,
        "--substrate",
        "-s",
        metavar="NAME",
        help=kind.substrate_help.format(shipped=", ".join(SHIPPED_SUBSTRATES)),
    )
    out_default = typer.Option(None, "--out", "-o", help=kind.out_help)

    @reports_errors
    def command(
        config: Path = config_default,
        set_: list[str] | None = SetOption,
        substrate: list[str] | None = substrate_default,
        n_jobs: int = JobsOption,
        out: Path | None = out_default,
        backend: str = BackendOption,
        scheduler: str | None = SchedulerOption,
        retry_failed: bool = RetryOption,
        reuse_stale: bool = ReuseStaleOption,
        **kind_options: list[str] | None,
    ) -> None:
        from undulate.sweeps import sweep_from_config  # lazy: CLI start-up

        execution = execution_settings(
            n_jobs=n_jobs,
            backend=backend,
            scheduler=scheduler,
            retry_failed=retry_failed,
            reuse_stale=reuse_stale,
        )
        run_sweep_command(
            sweep_from_config,
            config,
            set_,
            substrate,
            out,
            execution,
            kind=kind.command,
            kind_options=kind_options,
        )

    # typer reads the options from the signature: the kind's own first, then the shared ones
    # (every one keyword-only, as typer passes them)
    shared = inspect.signature(command, eval_str=True).parameters.values()
    parameters = [_kind_parameter(option) for option in kind.options] + [
        p.replace(kind=inspect.Parameter.KEYWORD_ONLY)
        for p in shared
        if p.kind is not inspect.Parameter.VAR_KEYWORD
    ]
    command.__signature__ = inspect.Signature(parameters, return_annotation=None)  # type: ignore[attr-defined]
    command.__annotations__ = {p.name: p.annotation for p in parameters} | {"return": None}
    command.__doc__ = kind.help
    app.command(kind.command)(command)


def register(app: typer.Typer) -> None:
    """One command per kind of study, in the registry's order."""
    for kind in KINDS.values():
        _register_sweep(app, kind)
