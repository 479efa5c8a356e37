"""Servo drive: the command ``phi_cmd(t) = A w(omega t)`` and its first two time derivatives
(docs/model.md §3), and the servo models that follow it (docs/model.md §3.1).

Each waveform shape's branch of :func:`waveform` is keyed by its code in
:mod:`undulate.physics.layout`; :mod:`undulate.waveforms` holds the rest of each shape's
definition (config model, packing, a numpy evaluation that a test compares with this one)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from undulate.physics.layout import (
    ACT_AMPLITUDE,
    ACT_BETA,
    ACT_BREAKS,
    ACT_KD,
    ACT_KP,
    ACT_MAX_RATE,
    ACT_N_SEG,
    ACT_NO_LOAD,
    ACT_OMEGA,
    ACT_S0,
    ACT_SCALE,
    ACT_STALL,
    ACT_TIME_CONSTANT,
    ACT_WAVE,
    WAVE_SINE,
    WAVE_SQUARE,
    WAVE_TRAPEZOID,
)

RATE_SATURATION = 0.95
"""A rate-limited servo counts as rate-saturated while ``|phi'| >= RATE_SATURATION r``
(``tanh`` argument above 1.83: the error is more than 1.8 time constants' worth of rate)."""


@njit(cache=True)
def waveform(s: float, p: np.ndarray, o: int) -> tuple[float, float, float]:
    """``w(s), w'(s), w''(s)`` of the waveform whose block starts at ``p[o]``."""
    code = p[o + ACT_WAVE]
    # the same formula, square at a large beta (an explicit test: numba compiles it to two compares)
    if code == WAVE_TRAPEZOID or code == WAVE_SQUARE:  # noqa: SIM109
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


@njit(cache=True)
def rate_limited(t: float, phi: float, p: np.ndarray, o: int) -> tuple[float, float, float]:
    """The rate-limited servo at angle ``phi`` [rad]: ``phi, phi', phi''`` (docs/model.md §3.1).

    ``phi' = r tanh(e / (T r))`` with ``e = phi_cmd - phi``, so ``|phi'| < r`` always and
    ``phi' ~ e / T`` for small errors; its time derivative along the motion, in closed form,
    ``phi'' = (1 - tanh^2) (phi_cmd' - phi') / T``.
    """
    phi_c, dphi_c, _ = drive(t, p, o)
    tc = p[o + ACT_TIME_CONSTANT]
    r = p[o + ACT_MAX_RATE]
    th = math.tanh((phi_c - phi) / (tc * r))
    dphi = r * th
    return phi, dphi, (1.0 - th * th) * (dphi_c - dphi) / tc


@njit(cache=True)
def motor_torque(
    t: float, phi: float, dphi: float, p: np.ndarray, o: int
) -> tuple[float, float, float]:
    """The motor servo's torque [N m] at ``(phi, phi')``, the PD loop's demand and the envelope.

    Demand ``kp (phi_cmd - phi) + kd (phi_cmd' - phi')``, clipped to the DC-motor envelope
    ``|tau| <= stall (1 - |phi'| / no_load)``, 0 beyond the no-load rate (docs/model.md §3.1).
    """
    phi_c, dphi_c, _ = drive(t, p, o)
    demand = p[o + ACT_KP] * (phi_c - phi) + p[o + ACT_KD] * (dphi_c - dphi)
    limit = p[o + ACT_STALL] * max(0.0, 1.0 - abs(dphi) / p[o + ACT_NO_LOAD])
    return min(max(demand, -limit), limit), demand, limit
