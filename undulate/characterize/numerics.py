"""What the three fits share: option checks, R^2, floating-point failures as one DataError."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from undulate.errors import DataError

# a bench option (a length in m, a mass in kg, a stiffness in N m/rad) outside this range is a
# unit mistake, and its squares and products would overflow the fits
OPTION_MIN, OPTION_MAX = 1e-12, 1e6


def positive_option(name: str, value: float) -> float:
    if (
        not isinstance(value, (int, float))
        or not math.isfinite(value)
        or not OPTION_MIN <= value <= OPTION_MAX
    ):
        raise DataError(
            f"{name} must be a positive number from {OPTION_MIN:g} to {OPTION_MAX:g} (got {value})"
        )
    return float(value)


def r_squared(y: np.ndarray, residual: np.ndarray) -> float:
    """Coefficient of determination ``1 - RSS/TSS`` about the mean (NaN if ``y`` is constant)."""
    tss = float(np.sum((y - y.mean()) ** 2))
    return 1.0 - float(np.sum(residual**2)) / tss if tss > 0 else math.nan


def numerical_failures(what: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Run a fit with floating-point errors raised, and report them as one DataError."""

    def wrap(func: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(func)
        def inner(*args: Any, **kwargs: Any) -> Any:
            try:
                with np.errstate(all="raise", under="ignore"):
                    return func(*args, **kwargs)
            except (
                FloatingPointError,
                OverflowError,
                np.linalg.LinAlgError,
                ZeroDivisionError,
            ) as exc:
                raise DataError(f"{what}: numerical failure on this data ({exc})") from None

        return inner

    return wrap
