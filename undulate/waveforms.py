"""One definition per waveform shape: the registry that assemble and the tests derive from.

A shape (docs/model.md §3) is, in one entry of :data:`WAVEFORMS`:

- its config model (units and bounds; a class of :mod:`undulate.config.schema.actuation`, where
  every YAML model lives, so that the config package imports no numpy),
- its code in the packed parameter vector (:mod:`undulate.physics.layout`, ``WAVE_*``) and the
  fields it fills in the ``ACTUATION`` block (:meth:`WaveShape.fields`),
- a numpy evaluation of ``w(s), w'(s), w''(s)`` from those fields (:meth:`WaveShape.evaluate`),
  which ``tests/unit/test_waveforms.py`` compares with the compiled kernel for every shape,
- the kernel branch that evaluates it (``kernel``: :func:`undulate.physics.actuation.waveform`,
  keyed by the same code),
- whether only a physical servo can follow it (``needs_physical_servo``).

Adding a shape: its model in ``config/schema/actuation.py`` (and in the ``Waveform`` union and
``WAVE_MODELS`` there), its code in ``physics/layout.py``, its branch in
``physics/actuation.waveform`` and its entry here; the registry test fails until all agree.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from undulate import config as cfg
from undulate.physics import layout as L

Triple = tuple[np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class WaveShape:
    """The definition of one waveform shape (see the module docstring).

    The contract of a shape, which every entry of :data:`WAVEFORMS` keeps and
    ``tests/unit/test_waveforms.py`` checks for every entry:

    1. ``shape`` is its tag: the key of its entry and the ``shape`` literal of ``model``, which
       is a member of the ``Waveform`` union and of ``WAVE_MODELS`` of
       ``config/schema/actuation.py``.
    2. ``code`` is its own ``WAVE_*`` constant of ``physics/layout.py`` (one code per shape).
    3. ``fields(wave)`` gives the ``ACTUATION`` block's fields for the kernel (the ``wave``
       code among them), as float64 values or arrays.
    4. ``evaluate(s, fields)`` gives ``w(s), w'(s), w''(s)`` as numpy arrays; the kernel branch
       of ``code`` (``kernel``) agrees with it (to 1e-12 of its scale) and the derivatives are
       the derivatives of ``w``.
    5. ``w`` is 2 pi-periodic with its peak ``|w|`` 1 and a rising zero at ``s = 0``, so that
       the amplitude and phase of the actuation mean the same for every shape.
    6. ``needs_physical_servo`` is True when an ideal servo cannot follow the shape (a jump in
       ``w``), and the actuation model of ``config/schema/actuation.py`` then refuses the shape
       with an ideal servo (it says so itself: the config cannot read this registry).
    7. The shape has an example in ``tests/unit/test_waveforms.py`` (``EXAMPLES``).
    """

    shape: str
    model: type[cfg.Model]
    code: float
    fields: Callable[[Any], dict[str, Any]]
    evaluate: Callable[[np.ndarray, dict[str, Any]], Triple]
    kernel: str = "undulate.physics.actuation.waveform"
    needs_physical_servo: bool = False


# ------------------------------------------------------------------ trapezoid (and square)
def _tanh_fields(code: float) -> Callable[[Any], dict[str, Any]]:
    return lambda wave: {"wave": code, "beta": wave.beta}


def _tanh_evaluate(s: np.ndarray, fields: dict[str, Any]) -> Triple:
    """``w = tanh(beta sin s) / tanh(beta)`` and its derivatives, by the chain rule."""
    beta = float(fields["beta"])
    u = beta * np.sin(s)
    th = np.tanh(u)
    sech2 = 1.0 - th * th
    du = beta * np.cos(s)
    ddu = -beta * np.sin(s)
    norm = math.tanh(beta)
    return th / norm, sech2 * du / norm, sech2 * (ddu - 2.0 * th * du * du) / norm


# ------------------------------------------------------------------ sine
def _sine_evaluate(s: np.ndarray, fields: dict[str, Any]) -> Triple:
    return np.sin(s), np.cos(s), -np.sin(s)


# ------------------------------------------------------------------ table
def table_spline(wave: Any) -> tuple[Any, float, float]:
    """Periodic cubic spline of the mean-removed samples, the phase shift ``s0`` that puts a
    rising zero crossing at ``s = 0``, and the scale ``max |w|`` (docs/model.md §3)."""
    from scipy.interpolate import CubicSpline  # lazy: scipy, slow to import

    phase = np.asarray(wave.phase_rad, dtype=float)
    angle = np.asarray(wave.angle_rad, dtype=float)
    x = np.append(phase, phase[0] + 2.0 * math.pi)
    y = np.append(angle, angle[0])
    raw = CubicSpline(x, y, bc_type="periodic")
    mean = float(raw.integrate(x[0], x[-1])) / (2.0 * math.pi)
    spline = CubicSpline(x, y - mean, bc_type="periodic")
    extrema = np.concatenate([spline.derivative().roots(extrapolate=False), x[:1]])
    scale = float(np.max(np.abs(spline(extrema))))
    roots = spline.roots(extrapolate=False)
    rising = [r for r in roots if spline(r, 1) > 0.0 and r < x[-1]]
    if not rising:
        raise ValueError("table waveform has no rising zero crossing")
    return spline, float(rising[0]), scale


def _table_fields(wave: Any) -> dict[str, Any]:
    spline, s0, scale = table_spline(wave)
    return {
        "wave": L.WAVE_TABLE,
        "s0": s0,
        "scale": scale,
        "breaks": np.asarray(spline.x, dtype=float),
        "coefficients": np.asarray(spline.c, dtype=float),
    }


def _table_evaluate(s: np.ndarray, fields: dict[str, Any]) -> Triple:
    """The packed spline through scipy's own piecewise-polynomial evaluation."""
    from scipy.interpolate import PPoly  # lazy: scipy, slow to import

    breaks = np.asarray(fields["breaks"], dtype=float)
    n_seg = breaks.size - 1
    spline = PPoly(np.asarray(fields["coefficients"], dtype=float).reshape(4, n_seg), breaks)
    x = breaks[0] + np.mod(np.asarray(s, dtype=float) + fields["s0"] - breaks[0], 2.0 * math.pi)
    scale = float(fields["scale"])
    return spline(x) / scale, spline(x, 1) / scale, spline(x, 2) / scale


# ------------------------------------------------------------------ the registry
WAVEFORMS: dict[str, WaveShape] = {
    "trapezoid": WaveShape(
        "trapezoid",
        cfg.TrapezoidWave,
        L.WAVE_TRAPEZOID,
        _tanh_fields(L.WAVE_TRAPEZOID),
        _tanh_evaluate,
    ),
    "sine": WaveShape(
        "sine", cfg.SineWave, L.WAVE_SINE, lambda wave: {"wave": L.WAVE_SINE}, _sine_evaluate
    ),
    "table": WaveShape("table", cfg.TableWave, L.WAVE_TABLE, _table_fields, _table_evaluate),
    "square": WaveShape(
        "square",
        cfg.SquareWave,
        L.WAVE_SQUARE,
        _tanh_fields(L.WAVE_SQUARE),
        _tanh_evaluate,
        needs_physical_servo=True,
    ),
}
"""Every waveform shape by its ``shape`` tag."""


def definition(wave: Any) -> WaveShape:
    """The definition of a waveform config object."""
    return WAVEFORMS[wave.shape]


def wave_fields(wave: Any) -> dict[str, Any]:
    """The ``ACTUATION`` block fields of a waveform (``scale`` 1 unless the shape sets it)."""
    return {"scale": 1.0, **definition(wave).fields(wave)}


def evaluate(wave: Any, s: np.ndarray) -> Triple:
    """``w(s), w'(s), w''(s)`` of a waveform config object, in numpy."""
    return definition(wave).evaluate(np.asarray(s, dtype=float), wave_fields(wave))


def command(actuation: Any, t_s: np.ndarray) -> Triple:
    """The servo command ``phi_cmd = A w(omega t)`` [rad] and its first two time derivatives."""
    a, omega = actuation.amplitude_rad, actuation.omega_rad_s
    w, dw, ddw = evaluate(actuation.waveform, omega * np.asarray(t_s, dtype=float))
    return a * w, a * omega * dw, a * omega * omega * ddw
