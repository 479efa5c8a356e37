"""fit_stiffness recovers a known stiffness within its reported standard error.

Recovery is measured in units of the reported standard error (and, at low noise, as a
relative error).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.unit.characterize.synthetic import K_TRUE, LENGTH_M, cantilever, write_csv
from undulate import characterize as ch
from undulate.errors import DataError


def test_stiffness_recovered_within_reported_se_and_se_is_honest():
    z = []
    for seed in range(200):
        f, v, _ = cantilever(seed, noise_N=0.01)
        fit = ch.fit_stiffness(f, v, length_m=LENGTH_M)
        z.append((fit.stiffness_N_m_per_rad - K_TRUE) / fit.stiffness_se_N_m_per_rad)
    z = np.abs(np.array(z))
    assert np.all(z[:20] < 3)
    assert 0.90 <= np.mean(z < 2) <= 0.99  # nominal 95 % (t with 17 dof)
    assert np.mean(z < 3) >= 0.98


def test_stiffness_low_noise_within_half_a_percent_and_r2():
    f, v, _ = cantilever(1, noise_N=1e-4)
    fit = ch.fit_stiffness(f, v, length_m=LENGTH_M)
    assert fit.stiffness_N_m_per_rad == pytest.approx(K_TRUE, rel=5e-3)
    assert fit.r2 > 0.9999
    assert fit.slope_N_per_m == pytest.approx(3 * K_TRUE / LENGTH_M**2, rel=5e-3)


def test_stiffness_per_specimen_values_and_spread():
    scales = [0.95, 1.0, 1.05]
    f, v, labels = cantilever(2, noise_N=1e-4, scales=scales)
    fit = ch.fit_stiffness(f, v, length_m=LENGTH_M, specimen=labels)
    assert [s.specimen for s in fit.specimens] == ["A", "B", "C"]
    for s, scale in zip(fit.specimens, scales):
        assert s.stiffness_N_m_per_rad == pytest.approx(scale * K_TRUE, rel=5e-3)
        assert s.n_points == 6
    assert fit.n_points == 18  # the main fit uses every point
    assert fit.stiffness_N_m_per_rad == pytest.approx(K_TRUE, rel=0.01)
    assert fit.specimen_spread_N_m_per_rad == pytest.approx(0.05 * K_TRUE, rel=0.05)
    assert any("spread" in n for n in fit.notes)


@pytest.mark.parametrize(
    "force, deflection, message",
    [
        ([0.1, 0.2], [0.001, 0.002], "too few points"),
        ([0.1, 0.2, 0.3], [0.001, 0.0, 0.003], "non-positive deflection_m"),
        ([0.1, 0.2, 0.3], [0.001, -0.002, 0.003], "non-positive deflection_m"),
        ([0.1, 0.2, 0.3], [0.002, 0.002, 0.002], "too few distinct deflections"),
        ([-0.1, -0.2, -0.3], [0.001, 0.002, 0.003], "does not increase"),
    ],
)
def test_stiffness_errors(force, deflection, message):
    with pytest.raises(DataError, match=message):
        ch.fit_stiffness(np.array(force), np.array(deflection), length_m=LENGTH_M)


def test_stiffness_error_names_the_lines_and_bad_length(tmp_path):
    p = write_csv(
        tmp_path / "s.csv", "force_N,deflection_m", [(0.1, 0.001), (0.2, 0.002), (0.3, -0.003)]
    )
    with pytest.raises(DataError, match=r"line\(s\) 4"):
        ch.characterize_stiffness(data_path=p, length_m=LENGTH_M, out_dir=tmp_path / "o")
    p2 = write_csv(
        tmp_path / "s2.csv", "force_N,deflection_m", [(0.1, 0.001), (0.2, 0.002), (0.3, 0.003)]
    )
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(DataError, match="--length must be a positive"):
            ch.characterize_stiffness(data_path=p2, length_m=bad, out_dir=tmp_path / "o")
