"""The domain exceptions of undulate, and the two helpers every error message shares.

Library code raises these; the CLI maps them to exit codes (2 for bad input, 1 for a failed run)
and prints their message without a traceback.
"""

from __future__ import annotations

import difflib


class UndulateError(Exception):
    """Base class of every error undulate reports to a user."""

    exit_code = 1


class ConfigError(UndulateError):
    """A configuration document or override is invalid. The message names the field."""

    exit_code = 2


class DataError(UndulateError):
    """A bench-data file cannot be used (missing columns, too few points, ...)."""

    exit_code = 2


class IntegrationError(UndulateError):
    """The ODE integration failed, produced NaN, or ran over its time limit."""


class StorageError(UndulateError):
    """An output location is unusable (unwritable, locked by another sweep, ...)."""

    exit_code = 2


class BackendError(UndulateError):
    """A compute backend cannot be used (dask not installed, scheduler unreachable)."""

    exit_code = 2


def one_line(exc: BaseException) -> str:
    """An exception in one short line: its type and the first line of its message."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")


def did_you_mean(name: str, known: list[str]) -> list[str]:
    """The known names that ``name`` most likely meant: those it begins (a field without its
    unit: ``omega`` -> ``omega_rad_s``), then the closest spellings."""
    starts = [k for k in known if name and k.startswith(f"{name}_")]
    close = difflib.get_close_matches(name, known, n=3, cutoff=0.6)
    return list(dict.fromkeys([*starts, *close]))[:3]
