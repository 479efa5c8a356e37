"""The pieces of ``undulate robustness`` that are arithmetic: the Wilson interval, the rank
correlation, the design and how a coordinate becomes a value or an option."""

from __future__ import annotations

import math

import numpy as np
import pytest

from undulate.config.schema.priors import Choice, Parameter, Priors
from undulate.errors import ConfigError
from undulate.report.robustness import rank_correlation, samples_of, unit_design, wilson


def test_wilson_matches_its_closed_form_and_stays_inside_0_1():
    low, high = wilson(0, 10)
    assert low == 0.0 and high == pytest.approx(0.27753, abs=1e-5)  # z^2 / (n + z^2)
    low, high = wilson(10, 10)
    assert high == 1.0 and low == pytest.approx(1 - 0.27753, abs=1e-5)
    low, high = wilson(5, 10)
    assert (low, high) == pytest.approx((0.23659, 0.76341), abs=1e-5)
    assert all(math.isnan(x) for x in wilson(0, 0))


def test_rank_correlation_is_one_for_a_monotone_map_and_nan_for_a_constant():
    x = np.linspace(0.0, 1.0, 9)
    assert rank_correlation(x, np.exp(5 * x)) == pytest.approx(1.0)
    assert rank_correlation(x, -(x**3)) == pytest.approx(-1.0)
    assert math.isnan(rank_correlation(x, np.ones_like(x)))
    assert math.isnan(rank_correlation(x[:2], x[:2]))


def test_a_sobol_design_is_nested_and_refuses_a_size_that_is_not_a_power_of_2():
    a = unit_design(3, 4, design="sobol", seed=7)
    b = unit_design(3, 8, design="sobol", seed=7)
    np.testing.assert_array_equal(a, b[:4])
    assert ((b >= 0) & (b < 1)).all()
    with pytest.raises(ConfigError, match="power of 2"):
        unit_design(3, 6, design="sobol", seed=7)
    assert unit_design(3, 6, design="lhs", seed=7).shape == (6, 3)


def test_values_follow_their_distribution_and_options_their_weights():
    log = Parameter(
        name="b", paths=["x"], low=1.0, high=100.0, distribution="log-uniform", reason="r"
    )
    assert log.value(0.0) == 1.0 and log.value(0.5) == pytest.approx(10.0)
    assert log.value(1.0) == 100.0
    fixed = Parameter(name="c", paths=["x"], low=3.0, high=3.0, reason="r")
    assert fixed.value(0.7) == 3.0
    choice = Choice.model_validate(
        {
            "name": "m",
            "reason": "r",
            "options": [{"name": "a", "weight": 3}, {"name": "b", "weight": 1}],
        }
    )
    picks = [choice.option(u).name for u in np.linspace(0, 1, 400, endpoint=False)]
    assert picks.count("a") == 300 and picks.count("b") == 100
    priors = Priors(parameters=[log], choices=[choice])
    s = samples_of(priors, np.array([[0.5, 0.9]]))[0]
    assert s.values == {"b": pytest.approx(10.0)} and s.options == {"m": "b"}


def test_the_rules_set_every_damping_from_one_ratio_and_the_head_share_of_the_mass():
    from undulate import config as cfg
    from undulate.report.robustness import experiment_of
    from undulate.sweeps.batch import point_of

    base = cfg.load_config(cfg.Experiment, cfg.CONFIG_ROOT / "experiments" / "simulate.yaml")
    priors = Priors.model_validate(
        {
            "set": {"body": "wheels"},
            "parameters": [
                {"name": "z", "rule": "damping_ratio", "low": 0.2, "high": 0.2, "reason": "r"},
                {"name": "i", "rule": "damping_inertia", "low": 1e-6, "high": 1e-6, "reason": "r"},
                {"name": "h", "rule": "head_mass_share", "low": 0.4, "high": 0.4, "reason": "r"},
                {
                    "name": "w",
                    "paths": ["body.contacts.0.across_m", "body.contacts.1.across_m"],
                    "factors": [0.5, -0.5],
                    "low": 0.03,
                    "high": 0.03,
                    "reason": "r",
                },
            ],
        }
    )
    sample = samples_of(priors, np.zeros((1, 4)))[0]
    exp = experiment_of(priors, sample, point_of(0, base))
    for joint in exp.joints:
        assert joint.damping_N_m_s_per_rad == pytest.approx(
            2 * 0.2 * math.sqrt(joint.stiffness_N_m_per_rad * 1e-6), rel=1e-12
        )
    masses = exp.body.masses_kg()
    assert sum(masses) == pytest.approx(base.body.total_mass_kg, rel=1e-12)
    assert masses[-1] == pytest.approx(0.4 * sum(masses), rel=1e-12)  # the head: the last link
    assert len(set(masses[:-1])) == 1
    assert [c.across_m for c in exp.body.contacts] == [0.015, -0.015]
