"""fit_friction picks the law the data was made from and recovers its parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.unit.characterize.synthetic import EXP_NORMAL, LINEAR_T, SPEEDS, pulls, write_csv
from undulate import characterize as ch
from undulate.errors import DataError


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
def test_exp_plateau_data_picks_exp_plateau_and_recovers_parameters():
    z, picks = [], []
    for seed in range(40):
        v, mu = pulls(seed, "exp_plateau", EXP_NORMAL, noise=0.02)
        fit = ch.fit_friction(v, mu)
        picks.append(fit.best)
        law = fit.laws["exp_plateau"]
        assert law.dof == SPEEDS.size - 3
        z.append([(law.params[k] - EXP_NORMAL[k]) / law.se[k] for k in EXP_NORMAL])
    assert picks == ["exp_plateau"] * 40
    # SEs from 8 means with 5 dof: t_5 gives 90 % within 2 SE and 97 % within 3 SE
    z = np.abs(np.array(z))
    assert np.all(np.mean(z < 2, axis=0) >= 0.75)
    assert np.all(np.mean(z < 3, axis=0) >= 0.85)
    v, mu = pulls(0, "exp_plateau", EXP_NORMAL, noise=0.002)
    fit = ch.fit_friction(v, mu)
    for k, value in EXP_NORMAL.items():
        assert fit.best_fit.params[k] == pytest.approx(value, rel=0.03)
    assert fit.best_fit.r2 > 0.999
    assert fit.laws["exp_plateau"].aic < fit.laws["linear"].aic < fit.laws["constant"].aic


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
def test_linear_data_picks_linear_and_recovers_parameters():
    picks, z = [], []
    for seed in range(40):
        v, mu = pulls(seed, "linear", LINEAR_T, noise=0.002)
        fit = ch.fit_friction(v, mu)
        picks.append(fit.best)
        law = fit.laws["linear"]
        z.append([(law.params[k] - LINEAR_T[k]) / law.se[k] for k in LINEAR_T])
    # AIC on 8 means lets exp_plateau's extra curvature win by chance now and then (4 of
    # these 40 seeds, 6 of 50 in a longer check); never constant
    assert picks.count("linear") >= 32
    assert "constant" not in picks
    assert picks[0] == "linear"
    assert np.all(np.mean(np.abs(np.array(z)) < 3, axis=0) >= 0.9)
    v, mu = pulls(0, "linear", LINEAR_T, noise=2e-4)
    fit = ch.fit_friction(v, mu)
    assert fit.best == "linear"
    for k, value in LINEAR_T.items():
        assert fit.best_fit.params[k] == pytest.approx(value, rel=0.03)


def test_per_speed_statistics_forced_law_and_mu_column():
    v, mu = pulls(7, "exp_plateau", EXP_NORMAL, noise=0.01, reps=3)
    fit = ch.fit_friction(v, mu, law="linear")
    assert fit.best == "linear" and fit.forced
    assert fit.speeds_m_s.tolist() == SPEEDS.tolist()
    assert fit.counts.tolist() == [3] * SPEEDS.size
    np.testing.assert_allclose(fit.mu_mean, mu.reshape(-1, 3).mean(axis=1))
    np.testing.assert_allclose(fit.mu_std, mu.reshape(-1, 3).std(axis=1, ddof=1))
    assert fit.laws["linear"].aic == pytest.approx(8 * math.log(fit.laws["linear"].rss / 8) + 4)


def test_exp_plateau_needs_four_speeds_and_forcing_it_fails_cleanly():
    v, mu = pulls(8, "linear", LINEAR_T, noise=0.001, speeds=np.array([0.01, 0.05, 0.1]))
    fit = ch.fit_friction(v, mu)
    assert not fit.laws["exp_plateau"].fitted
    assert "needs at least 4 speeds" in fit.laws["exp_plateau"].message
    assert fit.best in ("constant", "linear")
    with pytest.raises(DataError, match="cannot fit the exp_plateau law"):
        ch.fit_friction(v, mu, law="exp_plateau")


@pytest.mark.parametrize(
    "rows, message",
    [
        ([(0.01, 0.1, 0.2), (0.02, 0.1, 0.2)], "too few speeds"),
        (
            [(0.01, 0.1, 0.2), (0.02, 0.1, 0.0), (0.03, 0.1, 0.2)],
            r"non-positive weight_N at line\(s\) 3",
        ),
        ([(0.01, -0.1, 0.2), (0.02, 0.1, 0.2), (0.03, 0.1, 0.2)], "negative force_N"),
        ([(-0.01, 0.1, 0.2), (0.02, 0.1, 0.2), (0.03, 0.1, 0.2)], "negative speed_m_s"),
    ],
)
def test_friction_errors(tmp_path, rows, message):
    p = write_csv(tmp_path / "f.csv", "speed_m_s,force_N,weight_N", rows)
    with pytest.raises(DataError, match=message):
        ch.characterize_friction(data_path=p, direction="normal", out_dir=tmp_path / "o")
