"""Servo drive ``phi(t) = A w(omega t)`` and its first two time derivatives (docs/model.md §3)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from undulate.physics.layout import (
    ACT_AMPLITUDE,
    ACT_BETA,
    ACT_BREAKS,
    ACT_N_SEG,
    ACT_OMEGA,
    ACT_S0,
    ACT_SCALE,
    ACT_WAVE,
    WAVE_SINE,
    WAVE_TRAPEZOID,
)


@njit(cache=True)
def waveform(s: float, p: np.ndarray, o: int) -> tuple[float, float, float]:
    """``w(s), w'(s), w''(s)`` of the waveform whose block starts at ``p[o]``."""
    code = p[o + ACT_WAVE]
    if code == WAVE_TRAPEZOID:
        beta = p[o + ACT_BETA]
        u = beta * math.sin(s)
        th = math.tanh(u)
        sech2 = 1.0 - th * th
        norm = 1.0 / math.tanh(beta)
        c = math.cos(s)
        w = th * norm
        dw = beta * c * sech2 * norm
        ddw = beta * sech2 * (-math.sin(s) - 2.0 * beta * c * c * th) * norm
        return w, dw, ddw
    if code == WAVE_SINE:
        return math.sin(s), math.cos(s), -math.sin(s)
    # table: periodic cubic spline of the mean-removed samples, shifted by s0, scaled
    s0 = p[o + ACT_S0]
    scale = p[o + ACT_SCALE]
    n_seg = int(p[o + ACT_N_SEG])
    b0 = o + ACT_BREAKS
    c0 = b0 + n_seg + 1
    x_first = p[b0]
    period = p[b0 + n_seg] - x_first
    x = x_first + ((s + s0 - x_first) % period)
    i = np.searchsorted(p[b0 : b0 + n_seg + 1], x, side="right") - 1
    if i < 0:
        i = 0
    elif i > n_seg - 1:
        i = n_seg - 1
    h = x - p[b0 + i]
    c3 = p[c0 + i]
    c2 = p[c0 + n_seg + i]
    c1 = p[c0 + 2 * n_seg + i]
    c00 = p[c0 + 3 * n_seg + i]
    w = ((c3 * h + c2) * h + c1) * h + c00
    dw = (3.0 * c3 * h + 2.0 * c2) * h + c1
    ddw = 6.0 * c3 * h + 2.0 * c2
    return w / scale, dw / scale, ddw / scale


@njit(cache=True)
def drive(t: float, p: np.ndarray, o: int) -> tuple[float, float, float]:
    """``phi, dphi/dt, d2phi/dt2`` at time ``t`` [rad, rad/s, rad/s^2]."""
    amplitude = p[o + ACT_AMPLITUDE]
    omega = p[o + ACT_OMEGA]
    w, dw, ddw = waveform(omega * t, p, o)
    return amplitude * w, amplitude * omega * dw, amplitude * omega * omega * ddw
