"""The ``undulate`` command line: thin typer commands over keyword-only library functions.

One module per command group: :mod:`~undulate.cli.simulate`, :mod:`~undulate.cli.sweeps` (one
command per kind of study), :mod:`~undulate.cli.show`, :mod:`~undulate.cli.report` (reproduce,
report, animate) and :mod:`~undulate.cli.characterize`; :mod:`~undulate.cli.support` holds what
they share.

Heavy imports (numba, matplotlib, pandas) happen inside the commands so ``undulate --help`` is
instant. Every :class:`~undulate.errors.UndulateError` becomes a one-line message on stderr and
its exit code (see ``undulate.errors``); nothing else is caught here. Help texts are plain
click text (``rich_markup_mode=None``), so units in square brackets such as ``[m]`` survive.
"""

from __future__ import annotations

# first of all: Ctrl-C and SIGTERM are held while the commands import (see cli.signals)
from undulate.cli import signals

if signals.is_the_program():
    signals.hold()

import typer

from undulate import __version__
from undulate.cli import calibrate, report, show, simulate, studies, sweeps, track, validate
from undulate.cli.characterize import app as characterize_app

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    help="Mechanics of passive undulatory locomotion on land: simulate, sweep, characterise.",
)


def _print_version(value: bool) -> None:
    """Eager: runs while the options are parsed, before click asks for a command."""
    if value:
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


simulate.register(app)
sweeps.register(app)
studies.register(app)
show.register(app)
report.register(app)
calibrate.register(app)
track.register(app)
validate.register(app)
app.add_typer(characterize_app, name="characterize")


def main() -> None:
    """Console-script entry point."""
    signals.hold()  # until the command starts (held already when started as `undulate`)
    app()
