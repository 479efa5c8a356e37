"""What every ``undulate`` command shares: UndulateError -> one ``error:`` line and an exit code."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import typer

from undulate.errors import UndulateError


def reports_errors(func: Callable[..., Any]) -> Callable[..., Any]:
    """Turn an UndulateError into ``error: <message>`` on stderr and its exit code, no traceback."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except UndulateError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(exc.exit_code) from None

    return wrapper
