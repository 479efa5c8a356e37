"""What every ``undulate`` command shares: UndulateError -> one ``error:`` line and an exit code,
and the options of more than one command.

Exit statuses (the README's "What happens when things go wrong" lists them): 0 success, 1 a run
that failed (integration error), 2 bad input or environment (usage, config, data, output folder,
compute backend; also click's own usage errors), 3 a sweep finished with failed points, 4
``report --check`` found a changed claim, 130 interrupted.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import typer

from undulate.errors import UndulateError
from undulate.paths import printable, relative_to_cwd

# the shipped experiments: package data of undulate.configs (see undulate.config.CONFIG_ROOT)
EXPERIMENTS_DIR = Path(str(resources.files("undulate.configs"))) / "experiments"
INTERRUPTED = 130

SetOption = typer.Option(
    None,
    "--set",
    metavar="KEY.PATH=VALUE",
    help="Override a config field: key.path=value (YAML value). Repeatable.",
)


def echo(text: str = "") -> None:
    typer.echo(text)


def reports_errors(func: Callable[..., Any]) -> Callable[..., Any]:
    """Turn an UndulateError into ``error: <message>`` on stderr and its exit code, no traceback.

    Ctrl-C or SIGTERM outside the places that handle it themselves (a sweep stores its points
    and says how to resume) becomes ``error: interrupted`` and exit status 130; one that arrived
    while the program started (held by :mod:`undulate.cli.signals`) ends it here, before the
    command does anything.
    """

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from undulate.cli import signals  # lazy: CLI start-up
        from undulate.storage import claims_settled  # lazy: CLI start-up

        try:  # a folder the command claimed says how it ended
            signals.start_command()
            with claims_settled():
                return func(*args, **kwargs)
        except UndulateError as exc:
            typer.echo(f"error: {printable(str(exc))}", err=True)
            raise typer.Exit(exc.exit_code) from None
        except signals.HeldInterrupt:  # before the command did anything
            typer.echo("error: interrupted as it started; nothing was done", err=True)
            raise typer.Exit(INTERRUPTED) from None
        except KeyboardInterrupt:
            typer.echo("error: interrupted", err=True)
            raise typer.Exit(INTERRUPTED) from None

    return wrapper


ReuseStaleOption = typer.Option(
    False,
    "--reuse-stale",
    help="Use stored runs made by other physics (an earlier undulate) instead of recomputing "
    "them; tables mark them in column 'stale'.",
)


def execution_settings(**options: Any) -> Any:
    """The :class:`~undulate.sweeps.execution.ExecutionSettings` of a command's options
    (``n_jobs``, ``backend``, ``scheduler``, ``progress``, ``retry_failed``, ``reuse_stale``),
    checked the same way in every command: a bad value is one ``error:`` line, exit 2."""
    from undulate.sweeps.execution import ExecutionSettings  # lazy: CLI start-up

    return ExecutionSettings(**{"progress": True, **options})


def report_points(result: Any) -> None:
    """Print a sweep's report; failed points end the command with exit status 3."""
    from undulate.sweeps import PointsFailed  # lazy: CLI start-up

    echo(result.report())
    if result.n_failed:
        raise PointsFailed(
            f"{result.n_failed} of {len(result.table)} points failed; their rows hold the reason "
            "(re-run with --retry-failed to try them again)"
        )


def config_option(file_name: str, help_text: str) -> Any:
    """``--config/-c`` defaulting to a shipped experiment, its default shown short."""
    return typer.Option(
        EXPERIMENTS_DIR / file_name,
        "--config",
        "-c",
        help=help_text,
        show_default=f"shipped configs/experiments/{file_name}",
    )


def user_path(path: Path) -> Path:
    """A path as the user would write it: relative to the working directory when under it.

    Passed on to the library, so the messages that name it (a config error, say) name it the
    way the README shows.
    """
    return relative_to_cwd(path)
