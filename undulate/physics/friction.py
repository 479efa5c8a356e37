"""Speed-dependent friction coefficients ``mu(v)`` (docs/model.md §5)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from undulate.physics.layout import (
    FRIC_A,
    FRIC_B,
    FRIC_C,
    FRIC_CODE,
    FRIC_N_TAB,
    FRIC_X,
    LAW_CONSTANT,
    LAW_EXP_PLATEAU,
    LAW_LINEAR,
    LAW_TABLE,
)


@njit(cache=True)
def friction_coefficient(v: float, p: np.ndarray, o: int) -> float:
    """``mu(v)`` for a speed ``v >= 0`` [m/s] and the law block starting at ``p[o]`` (NaN for a
    code with no branch here, so that a law added to the config without its kernel fails)."""
    code = p[o + FRIC_CODE]
    a = p[o + FRIC_A]
    if code == LAW_CONSTANT:
        return a
    if code == LAW_LINEAR:
        mu = a + p[o + FRIC_B] * v
        return mu if mu > 0.0 else 0.0
    if code == LAW_EXP_PLATEAU:
        mu_inf = p[o + FRIC_B]
        return mu_inf - (mu_inf - a) * math.exp(-v / p[o + FRIC_C])
    if code != LAW_TABLE:
        return math.nan
    # table: cubic Hermite on PCHIP derivatives, constant outside the data
    n = int(p[o + FRIC_N_TAB])
    x0 = o + FRIC_X
    y0 = x0 + n
    d0 = y0 + n
    if v <= p[x0]:
        return p[y0]
    if v >= p[x0 + n - 1]:
        return p[y0 + n - 1]
    i = np.searchsorted(p[x0 : x0 + n], v, side="right") - 1
    h = p[x0 + i + 1] - p[x0 + i]
    s = (v - p[x0 + i]) / h
    h00 = (1.0 + 2.0 * s) * (1.0 - s) ** 2
    h10 = s * (1.0 - s) ** 2
    h01 = s * s * (3.0 - 2.0 * s)
    h11 = s * s * (s - 1.0)
    return h00 * p[y0 + i] + h10 * h * p[d0 + i] + h01 * p[y0 + i + 1] + h11 * h * p[d0 + i + 1]
