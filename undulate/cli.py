"""The ``undulate`` command line: thin typer commands over keyword-only library functions.

Heavy imports (numba, matplotlib, pandas) happen inside the commands so ``undulate --help`` is
instant. Every :class:`~undulate.errors.UndulateError` becomes a one-line message on stderr and
its exit code (2 for bad input); nothing else is caught here.
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path
from typing import Any, Callable, Optional

import typer

from undulate.errors import UndulateError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Mechanics of passive undulatory locomotion on land: simulate, sweep, characterise.",
)

CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs" / "experiments"
SetOption = typer.Option(None, "--set", help="Override a config field: key.path=value (YAML value). Repeatable.")


def reports_errors(func: Callable[..., Any]) -> Callable[..., Any]:
    """Turn UndulateError into a clean message and exit code."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except UndulateError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(exc.exit_code) from None

    return wrapper


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", help="Print the version and exit.", is_eager=True),
) -> None:
    """Mechanics of passive undulatory locomotion on land: simulate, sweep, characterise."""
    if version:
        from undulate import __version__

        typer.echo(f"undulate {__version__}")
        raise typer.Exit(0)


def echo(text: str = "") -> None:
    typer.echo(text)


@app.command()
@reports_errors
def simulate(
    config: Path = typer.Option(CONFIG_DIR / "simulate.yaml", "--config", "-c", help="Experiment YAML."),
    set_: Optional[list[str]] = SetOption,
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Run folder (default results/simulate/<time>-<hash>)."),
) -> None:
    """Run one simulation and write trajectory, summary, resolved config and figures."""
    from undulate.runs import run_simulation

    result = run_simulation(config_path=config, overrides=set_ or [], out_dir=out, command=sys.argv)
    echo(result.report())


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
