"""The one place a validated config becomes kernel arrays (float64, SI).

See :mod:`undulate.physics.layout` for the layout of the packed parameter vector.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from undulate.config import (
    Actuation,
    Body,
    FrictionLaw,
    Material,
    SineWave,
    Substrate,
    TableWave,
    TrapezoidWave,
)
from undulate.physics import layout as L


def friction_fields(law: FrictionLaw) -> dict[str, Any]:
    """Fields of the kernel block of one friction law (:data:`undulate.physics.layout.FRICTION`)."""
    return {"code": L.LAW_CODES[law.law], **law.kernel_fields()}


def friction_block(law: FrictionLaw) -> np.ndarray:
    """Kernel block of one friction law."""
    return L.pack_block(L.FRICTION, friction_fields(law))


def table_waveform_spline(wave: TableWave) -> tuple[object, float, float]:
    """Periodic cubic spline of the mean-removed samples, the phase shift ``s0`` that puts a
    rising zero crossing at ``s = 0``, and the scale ``max |w|`` (docs/model.md §3)."""
    from scipy.interpolate import CubicSpline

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


def actuation_fields(actuation: Actuation) -> dict[str, Any]:
    """Fields of the kernel block of the drive (:data:`undulate.physics.layout.ACTUATION`)."""
    fields: dict[str, Any] = {
        "amplitude": actuation.amplitude_rad,
        "omega": actuation.omega_rad_s,
        "scale": 1.0,
    }
    wave = actuation.waveform
    if isinstance(wave, TrapezoidWave):
        return {**fields, "wave": L.WAVE_TRAPEZOID, "beta": wave.beta}
    if isinstance(wave, SineWave):
        return {**fields, "wave": L.WAVE_SINE}
    spline, s0, scale = table_waveform_spline(wave)
    return {
        **fields,
        "wave": L.WAVE_TABLE,
        "s0": s0,
        "scale": scale,
        "breaks": np.asarray(spline.x, dtype=float),  # type: ignore[attr-defined]
        "coefficients": np.asarray(spline.c, dtype=float),  # type: ignore[attr-defined]
    }


def actuation_block(actuation: Actuation) -> np.ndarray:
    """Kernel block of the drive."""
    return L.pack_block(L.ACTUATION, actuation_fields(actuation))


def pack_parameters(
    *,
    body: Body,
    joints: list[Material],
    actuation: Actuation,
    substrate: Substrate,
    gravity_m_s2: float,
) -> np.ndarray:
    """The packed float64 parameter vector of one run."""
    n = body.n_links
    if len(joints) != n - 2:
        raise ValueError(f"{len(joints)} joint materials for {n} links (need {n - 2})")
    return L.pack(
        n_links=n,
        mode=L.MODE_RELATIVE if actuation.mode == "relative" else L.MODE_ABSOLUTE,
        g=gravity_m_s2,
        eps=substrate.eps_m2_s2,
        lengths=body.lengths_m(),
        masses=body.masses_kg(),
        inertias=body.inertias_kg_m2(),
        stiffness=[mat.stiffness_N_m_per_rad for mat in joints],
        damping=[mat.damping_N_m_s_per_rad for mat in joints],
        actuation=actuation_fields(actuation),
        friction_normal=friction_fields(substrate.normal),
        friction_tangential=friction_fields(substrate.tangential),
    )
