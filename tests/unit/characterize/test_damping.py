"""fit_damping recovers a known damping ratio within its reported standard error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.unit.characterize.synthetic import INERTIA, K_TRUE, LENGTH_M, MASS_KG, free_decay
from undulate import characterize as ch
from undulate.errors import DataError


def _delta(zeta):
    return 2 * math.pi * zeta / math.sqrt(1 - zeta**2)


def test_damping_recovered_within_reported_se():
    zeta = 0.06
    z, rel = [], []
    for seed in range(30):
        t, x, _ = free_decay(seed, noise=2e-5, zeta=zeta)  # 0.5 % of the initial amplitude
        fit = ch.fit_damping(t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M)
        z.append((fit.damping_ratio - zeta) / fit.damping_ratio_se)
        rel.append(fit.damping_ratio / zeta - 1)
    z = np.abs(np.array(z))
    assert np.mean(z < 2) >= 0.9
    assert np.all(z < 3)
    assert np.max(np.abs(rel)) < 0.06


@pytest.mark.parametrize("zeta", [0.02, 0.06, 0.1])
def test_damping_low_noise_within_one_percent(zeta):
    t, x, wd = free_decay(3, noise=1e-6, zeta=zeta, fs=2000.0)
    fit = ch.fit_damping(t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M)
    b_true = 2 * zeta * math.sqrt(K_TRUE * INERTIA)
    assert fit.log_decrement == pytest.approx(_delta(zeta), rel=0.01)
    assert fit.log_decrement_fit == pytest.approx(_delta(zeta), rel=0.01)
    assert fit.damping_ratio == pytest.approx(zeta, rel=0.01)
    assert fit.damping_N_m_s_per_rad == pytest.approx(b_true, rel=0.01)
    assert fit.damped_omega_rad_s == pytest.approx(wd, rel=1e-3)
    assert fit.natural_omega_rad_s == pytest.approx(fit.model_omega_rad_s, rel=2e-3)
    assert fit.inertia_kg_m2 == pytest.approx(INERTIA)
    assert fit.offset == pytest.approx(3e-4, abs=2e-5)
    assert fit.cycles == fit.amplitudes.size - 1 >= 3
    assert not fit.notes


def test_damping_hold_before_release_and_cycles_option():
    t, x, _ = free_decay(4, noise=1e-5, hold=0.05)
    fit_all = ch.fit_damping(t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M)
    fit_3 = ch.fit_damping(
        t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M, cycles=3
    )
    assert fit_3.cycles == 3 and fit_3.amplitudes.size == 4
    assert fit_3.peak_times_s[0] > 0.05
    for fit in (fit_all, fit_3):
        assert fit.damping_ratio == pytest.approx(0.06, rel=0.03)
    with pytest.raises(DataError, match="has only"):
        ch.fit_damping(
            t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M, cycles=99
        )
    with pytest.raises(DataError, match="at least 2"):
        ch.fit_damping(
            t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M, cycles=1
        )


def _decay_error(t, x):
    with pytest.raises(DataError) as err:
        ch.fit_damping(t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M)
    return str(err.value)


def test_damping_errors():
    t = np.arange(0.0, 0.5, 1e-3)
    rng = np.random.default_rng(5)
    sine = 0.004 * np.cos(180.0 * t)
    assert "does not decay" in _decay_error(t, sine)
    assert "does not decay" in _decay_error(t, sine + rng.normal(0, 2e-5, t.size))
    growing = 0.004 * np.exp(3.0 * t) * np.cos(180.0 * t)
    assert "does not decay" in _decay_error(t, growing)
    assert "too few oscillation peaks" in _decay_error(t, 0.004 * np.exp(-20 * t))  # overdamped
    t_short, x_short, _ = free_decay(6, noise=1e-5, duration=0.07)
    assert "too few oscillation peaks" in _decay_error(t_short, x_short)
    assert "constant" in _decay_error(t, np.full(t.size, 0.001))
    assert "strictly increasing" in _decay_error(t[::-1], sine)
    assert "too few samples" in _decay_error(t[:10], sine[:10])
    coarse = np.arange(0.0, 1.0, 1 / 120.0)  # 4 samples per oscillation of 30 Hz
    assert "samples per oscillation" in _decay_error(
        coarse, np.exp(-3 * coarse) * np.cos(2 * np.pi * 30 * coarse + 0.3)
    )
    with pytest.raises(DataError, match="--mass must be a positive"):
        ch.fit_damping(t, sine, stiffness_N_m_per_rad=K_TRUE, mass_kg=0.0, length_m=LENGTH_M)
