"""What the three fits share: option checks, R^2, floating-point failures as one DataError."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from undulate.errors import DataError


def positive_option(name: str, value: float) -> float:
    if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise DataError(f"{name} must be a positive finite number (got {value})")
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
            except (FloatingPointError, np.linalg.LinAlgError, ZeroDivisionError) as exc:
                raise DataError(f"{what}: numerical failure on this data ({exc})") from None

        return inner

    return wrap
