"""The one place a validated config becomes kernel arrays (float64, SI).

See :mod:`undulate.physics.layout` for the layout of the packed parameter vector.
"""

from __future__ import annotations

import math

import numpy as np

from undulate.config import (
    Actuation,
    Body,
    ConstantLaw,
    ExpPlateauLaw,
    FrictionLaw,
    LinearLaw,
    Material,
    SineWave,
    Substrate,
    TableLaw,
    TableWave,
    TrapezoidWave,
)
from undulate.physics import layout as L


def friction_block(law: FrictionLaw) -> list[float]:
    """Kernel block of one friction law."""
    if isinstance(law, ConstantLaw):
        return [L.LAW_CONSTANT, law.mu0, 0.0, 0.0, 0.0]
    if isinstance(law, LinearLaw):
        return [L.LAW_LINEAR, law.mu0, law.slope_s_per_m, 0.0, 0.0]
    if isinstance(law, ExpPlateauLaw):
        return [L.LAW_EXP_PLATEAU, law.mu0, law.mu_inf, law.v_c_m_s, 0.0]
    assert isinstance(law, TableLaw)
    from scipy.interpolate import PchipInterpolator

    x = np.asarray(law.speed_m_s, dtype=float)
    y = np.asarray(law.mu, dtype=float)
    d = PchipInterpolator(x, y).derivative()(x)
    return [L.LAW_TABLE, 0.0, 0.0, 0.0, float(len(x)), *x, *y, *d]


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


def actuation_block(actuation: Actuation) -> list[float]:
    """Kernel block of the drive."""
    head = [actuation.amplitude_rad, actuation.omega_rad_s]
    wave = actuation.waveform
    if isinstance(wave, TrapezoidWave):
        return [*head, L.WAVE_TRAPEZOID, wave.beta, 0.0, 1.0, 0.0]
    if isinstance(wave, SineWave):
        return [*head, L.WAVE_SINE, 0.0, 0.0, 1.0, 0.0]
    spline, s0, scale = table_waveform_spline(wave)
    breaks = np.asarray(spline.x, dtype=float)  # type: ignore[attr-defined]
    coeffs = np.asarray(spline.c, dtype=float)  # type: ignore[attr-defined]
    return [*head, L.WAVE_TABLE, 0.0, s0, scale, float(len(breaks) - 1), *breaks, *coeffs.ravel()]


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
    blocks = [
        body.lengths_m(),
        body.masses_kg(),
        body.inertias_kg_m2(),
        [mat.stiffness_N_m_per_rad for mat in joints],
        [mat.damping_N_m_s_per_rad for mat in joints],
        actuation_block(actuation),
        friction_block(substrate.normal),
        friction_block(substrate.tangential),
    ]
    header = [0.0] * L.HEADER
    header[L.I_N] = float(n)
    header[L.I_MODE] = L.MODE_RELATIVE if actuation.mode == "relative" else L.MODE_ABSOLUTE
    header[L.I_G] = gravity_m_s2
    header[L.I_EPS] = substrate.eps_m2_s2
    offset = L.HEADER
    body_parts: list[float] = []
    for index, block in zip(
        (L.I_LEN, L.I_MASS, L.I_INERTIA, L.I_STIFF, L.I_DAMP, L.I_ACT, L.I_FRIC_N, L.I_FRIC_T),
        blocks,
    ):
        header[index] = float(offset)
        body_parts.extend(float(v) for v in block)
        offset += len(block)
    return np.asarray(header + body_parts, dtype=np.float64)
