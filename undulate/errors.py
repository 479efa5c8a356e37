"""The domain exceptions of undulate.

Library code raises these; the CLI maps them to exit codes (2 for bad input, 1 for a failed run)
and prints their message without a traceback.
"""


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
