"""Calibration on cheap stand-in models (the same residual and fit code as the simulations):
residual kinds, synthetic round trips, identifiability, targets-file validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from undulate.calibration import FAILED_RESIDUAL, FitSettings, Targets, build_problem, fit
from undulate.calibration.fit import IDENTIFIABLE, PRACTICAL, STRUCTURAL, label_profile
from undulate.calibration.outputs import shown_terms
from undulate.calibration.problem import Term, term_prediction, term_residual
from undulate.errors import ConfigError

TRUE = {"a": 12.0, "b": 2.5, "c": 0.8}
XS = [1, 2, 3, 4, 5, 6, 7, 8]


def stand_in(requests):
    """speed = a exp(-x / b) + c x (+ 0 * d), x = the body's first label; 'e' and 'f' enter
    only as their product e f."""
    rows = []
    for req in requests:
        v = {p.name.split("[")[0]: x for p, x in req.assignments}
        x = float(req.spec.joints[0])
        speed = v.get("a", 1.0) * math.exp(-x / v.get("b", 1.0)) + v.get("c", 0.0) * x
        speed += v.get("e", 0.0) * v.get("f", 0.0) * math.sqrt(x)
        rows.append({"status": "ok", "speed_mm_s": speed})
    return rows


def truth(x: float) -> float:
    return TRUE["a"] * math.exp(-x / TRUE["b"]) + TRUE["c"] * x


def targets(observed, sigma, parameters):
    obs = [
        {
            "kind": "speed",
            "substrate": "cardboard",
            "joints": [x],
            "value_mm_s": v,
            "sigma_mm_s": sigma,
        }
        for x, v in zip(XS, observed)
    ]
    return Targets.model_validate({"observations": obs, "parameters": parameters})


def param(name, true, off=1.3, low=0.25, high=4.0, scale="log"):
    return {
        "name": name,
        "paths": [f"x.{name}"],
        "low": true * low,
        "high": true * high,
        "scale": scale,
        "initial": true * off,
    }


def run(t, **kw):
    problem = build_problem(t, parameters=t.parameters)
    settings = FitSettings(n_starts=1, max_nfev=200, ftol=1e-12, xtol=1e-12, gtol=1e-12, **kw)
    return fit(problem, stand_in, settings)


# ---------------------------------------------------------------- residual kinds
def order_term(margin=0.5, sigma=0.25):
    return Term("o", "order", (0, 1), "speed_mm_s", margin, sigma, margin=margin)


@pytest.mark.parametrize("difference", [0.5, 0.6, 3.0, 100.0])
def test_order_residual_is_zero_when_satisfied(difference):
    assert term_residual(order_term(), difference) == 0.0


def test_order_residual_grows_linearly_with_the_violation():
    term = order_term(margin=0.5, sigma=0.25)
    violations = np.array([0.1, 0.2, 1.0, 5.0])
    res = np.array([term_residual(term, 0.5 - v) for v in violations])
    np.testing.assert_allclose(res, violations / 0.25, rtol=1e-12)


def relative_term(margin=0.1, sigma=0.05):
    return Term("o", "order", (0, 1), "speed_mm_s", margin, sigma, margin=margin, relative=True)


def test_a_relative_order_is_the_difference_over_the_mean_speed_and_ignores_a_common_scale():
    rel, ab = relative_term(margin=0.0, sigma=0.05), order_term(margin=0.0, sigma=0.25)
    rows = [{"status": "ok", "speed_mm_s": 9.5}, {"status": "ok", "speed_mm_s": 10.0}]  # violated
    assert term_prediction(rel, rows) == pytest.approx(-0.5 / 9.75)
    assert term_residual(rel, term_prediction(rel, rows)) == pytest.approx(0.5 / 9.75 / 0.05)
    # slowing every body by 10x leaves the relative residual alone; the absolute hinge shrinks
    # with the speeds, which is how a fit can "repair" orderings by slowing a whole substrate
    slow = [{**r, "speed_mm_s": r["speed_mm_s"] / 10} for r in rows]
    assert term_residual(rel, term_prediction(rel, slow)) == pytest.approx(
        term_residual(rel, term_prediction(rel, rows))
    )
    before, after = (term_residual(ab, term_prediction(ab, r)) for r in (rows, slow))
    assert after == pytest.approx(before / 10)
    assert term_prediction(rel, [{"status": "ok", "speed_mm_s": 0.0}] * 2) == 0.0


@pytest.mark.parametrize("difference", [0.1, 0.2, 1.5])
def test_a_relative_order_residual_is_zero_when_satisfied_and_linear_in_the_violation(difference):
    term = relative_term(margin=0.1, sigma=0.05)
    assert term_residual(term, difference) == 0.0
    for v in (0.01, 0.1, 0.5):
        assert term_residual(term, 0.1 - v) == pytest.approx(v / 0.05, rel=1e-12)


def test_a_relative_ordering_in_a_targets_file_builds_relative_terms():
    t = Targets.model_validate(
        {"observations": [{"kind": "order", "substrate": "s", "faster": [3], "than": [[1], [2]],
                           "margin_fraction": 0.02, "sigma_fraction": 0.01}]}
    )  # fmt: skip
    problem = build_problem(t, parameters=[])
    assert [(x.relative, x.margin, x.sigma, x.unit) for x in problem.terms] == [
        (True, 0.02, 0.01, "fraction")
    ] * 2
    from types import SimpleNamespace

    from undulate.calibration.outputs import order_lines

    result = SimpleNamespace(problem=problem, predictions=np.array([0.05, -0.125]))
    # an unlabelled observation is named by its substrate and body, not by its number
    assert order_lines(result) == ["order s (3) faster: 1 of 2 hold; closest (2): -12.5 %"]


def test_the_observed_predicted_figure_puts_each_unit_on_its_own_axis():
    from types import SimpleNamespace

    from undulate.plots.calibration import figure_observed_predicted

    t = Targets.model_validate(
        {"observations": [
            {"kind": "speed", "substrate": "s", "joints": [3], "value_mm_s": 20.0,
             "sigma_mm_s": 1.0},
            {"kind": "order", "substrate": "s", "faster": [3], "than": [[1]],
             "margin_fraction": 0.0, "sigma_fraction": 0.02},
            {"kind": "order", "substrate": "s", "faster": [3], "than": [[2]], "sigma_mm_s": 0.5},
        ]}
    )  # fmt: skip
    problem = build_problem(t, parameters=[])
    result = SimpleNamespace(problem=problem, predictions=np.array([19.0, -0.1, 0.3]))
    fig = figure_observed_predicted(result, shown_terms(result))
    labels = [ax.get_xlabel() for ax in fig.axes]
    assert labels[0] == "speed [mm/s]" and len(labels) == 3
    assert "[mm/s]" in labels[1] and "%" in labels[2]
    # the relative difference is drawn in per cent: -0.1 -> -10
    (line,) = [ln for ln in fig.axes[2].get_lines() if ln.get_marker() == "x"]
    assert line.get_xdata()[0] == pytest.approx(-10.0)


def test_ratio_residual_is_zero_at_the_value_and_linear_around_it():
    term = Term("r", "ratio", (0, 1), "speed_mm_s", 1.69, 0.05)
    assert term_residual(term, 1.69) == 0.0
    for dv in (-0.3, -0.01, 0.02, 0.5):
        assert term_residual(term, 1.69 + dv) == pytest.approx(dv / 0.05, rel=1e-9)


def test_ratio_and_order_through_the_problem_rows():
    t = Targets.model_validate(
        {
            "observations": [
                {
                    "kind": "order",
                    "substrate": "s",
                    "faster": [3],
                    "than": [[1], [2]],
                    "margin_mm_s": 1.0,
                    "sigma_mm_s": 0.5,
                },
                {
                    "kind": "ratio",
                    "substrate": "s",
                    "numerator": [3],
                    "denominator": [1],
                    "value": 2.0,
                    "sigma": 0.1,
                },
            ],
        }
    )
    problem = build_problem(t, parameters=[])
    assert [s.joints for s in problem.specs] == [(3,), (1,), (2,)]
    rows = [{"status": "ok", "speed_mm_s": v} for v in (10.0, 5.0, 9.5)]
    # 10 - 5 >= 1: satisfied; 10 - 9.5 = 0.5 < 1: violated by 0.5 = 1 sigma; ratio 2 = value
    np.testing.assert_allclose(problem.residuals(rows), [0.0, 1.0, 0.0])


def test_a_failed_run_is_a_documented_penalty():
    t = targets([1.0] * len(XS), 0.1, [])
    problem = build_problem(t, parameters=[])
    rows = [{"status": "ok", "speed_mm_s": 1.0}] * len(XS)
    rows[2] = {"status": "failed", "speed_mm_s": None}
    res = problem.residuals(rows)
    assert res[2] == FAILED_RESIDUAL
    assert np.all(np.delete(res, 2) == 0.0)


# ---------------------------------------------------------------- round trips
def test_round_trip_without_noise_recovers_to_1e_3():
    t = targets([truth(x) for x in XS], 0.1, [param(k, v) for k, v in TRUE.items()])
    result = run(t, profiles=False)
    np.testing.assert_allclose(result.values, list(TRUE.values()), rtol=1e-3)
    assert result.chi2 < 1e-8


def test_round_trip_with_noise_recovers_within_two_standard_errors():
    sigma = 0.2
    rng = np.random.default_rng(20230330)
    observed = [truth(x) + sigma * rng.standard_normal() for x in XS]
    t = targets(observed, sigma, [param(k, v) for k, v in TRUE.items()])
    result = run(t, profiles=False)
    se = np.array(result.uncertainty.standard_errors)
    assert np.all(np.isfinite(se)) and np.all(se > 0)
    assert np.all(np.abs(result.values - list(TRUE.values())) <= 2 * se), (result.values, se)
    # the standard errors are those of the linearised problem: not zero, not the bounds
    assert np.all(se < 0.5 * np.array(list(TRUE.values())))


def test_starts_are_a_seeded_latin_hypercube_and_the_best_wins():
    t = targets([truth(x) for x in XS], 0.1, [param(k, v) for k, v in TRUE.items()])
    problem = build_problem(t, parameters=t.parameters)
    a = fit(problem, stand_in, FitSettings(n_starts=3, seed=7, profiles=False))
    b = fit(problem, stand_in, FitSettings(n_starts=3, seed=7, profiles=False))
    assert [s.initial_unit for s in a.starts] == [s.initial_unit for s in b.starts]
    assert a.chi2 == min(s.chi2 for s in a.starts)
    np.testing.assert_array_equal(a.values, b.values)


# ---------------------------------------------------------------- identifiability
def test_an_ignored_parameter_is_structurally_non_identifiable():
    pars = [param(k, v) for k, v in TRUE.items()] + [param("d", 1.0, off=1.0)]
    t = targets([truth(x) for x in XS], 0.1, pars)
    result = run(t, profile_points=5)
    labels = dict(zip(result.problem.names, result.labels))
    assert labels["d"] == STRUCTURAL
    assert math.isinf(result.uncertainty.standard_errors[3])
    assert all(labels[k] == IDENTIFIABLE for k in TRUE)
    assert result.profiles[3].lower is None and result.profiles[3].upper is None


def test_parameters_entering_only_as_a_product_are_perfectly_correlated():
    # speed = a exp(-x/b) + c x + e f sqrt(x), data made with e f = 1
    observed = [truth(x) + math.sqrt(x) for x in XS]
    pars = [param(k, v) for k, v in TRUE.items()]
    pars += [
        param("e", 1.0, off=1.2, low=0.5, high=2.0),
        param("f", 1.0, off=1.0, low=0.25, high=4.0),
    ]
    t = targets(observed, 0.1, pars)
    result = run(t, profile_points=5)
    corr = np.array(result.uncertainty.correlations)
    assert abs(corr[3, 4]) > 0.999
    assert abs(result.values[3] * result.values[4] - 1.0) < 1e-6
    labels = dict(zip(result.problem.names, result.labels))
    # each one alone is undetermined: e moves along its whole range with f compensating
    assert labels["e"] == STRUCTURAL


def test_profile_labels():
    xs = [0.0, 0.25, 0.5, 0.75, 1.0]
    assert label_profile(xs, [20.0, 5.0, 0.0, 6.0, 30.0], 0.5, 0.0)[2] == IDENTIFIABLE
    assert label_profile(xs, [0.5, 0.2, 0.0, 6.0, 30.0], 0.5, 0.0)[2] == PRACTICAL
    assert label_profile(xs, [0.0, 0.0, 0.0, 0.0, 0.0], 0.5, 0.0)[2] == STRUCTURAL
    lo, hi, _ = label_profile(xs, [20.0, 5.0, 0.0, 6.0, 30.0], 0.5, 0.0)
    # linear interpolation of the 3.84 crossing between the grid points
    assert lo == pytest.approx(0.5 - 0.25 * 3.841458820694124 / 5.0)
    assert hi == pytest.approx(0.5 + 0.25 * 3.841458820694124 / 6.0)


def test_information_criteria_penalise_parameters():
    t = targets([truth(x) for x in XS], 0.1, [param(k, v) for k, v in TRUE.items()])
    result = run(t, profiles=False)
    info = result.information()
    n, k = len(XS), 3
    assert info["aicc"] == pytest.approx(info["chi2"] + 2 * k + 2 * k * (k + 1) / (n - k - 1))
    assert info["bic"] == pytest.approx(info["chi2"] + k * math.log(n))
    assert info["dof"] == n - k


# ---------------------------------------------------------------- targets validation
@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ({"observations": []}, "observations"),
        (
            {
                "observations": [
                    {
                        "kind": "speed",
                        "substrate": "cardboard",
                        "joints": [1, 2, 3],
                        "value_mm_s": 1.0,
                        "sigma_mm_s": 0.0,
                    }
                ]
            },
            "sigma_mm_s",
        ),
        ({"observations": [{"kind": "sped", "substrate": "c", "joints": [1]}]}, "kind"),
        (
            {
                "observations": [
                    {
                        "kind": "speed",
                        "substrate": "c",
                        "joints": [1],
                        "value_mm_s": 1.0,
                        "sigma_mm_s": 1.0,
                    }
                ],
                "parameters": [{"name": "p", "paths": ["x"], "low": 2.0, "high": 1.0}],
            },
            "must be below",
        ),
        (
            {
                "observations": [
                    {
                        "kind": "speed",
                        "substrate": "c",
                        "joints": [1],
                        "value_mm_s": 1.0,
                        "sigma_mm_s": 1.0,
                    }
                ],
                "parameters": [
                    {"name": "p", "paths": ["x"], "low": 1.0, "high": 2.0, "initial": 3.0}
                ],
            },
            "outside the bounds",
        ),
    ],
)
def test_bad_targets_are_one_readable_error(doc, message):
    from undulate.config import validate

    with pytest.raises(ConfigError) as err:
        validate(Targets, doc, source="(t.yaml)")
    assert message in str(err.value)
    assert "\n" not in str(err.value).strip() or str(err.value).count("\n") <= 2


def test_global_stage_is_seeded_and_adds_one_start():
    t = targets([truth(x) for x in XS], 0.1, [param(k, v) for k, v in TRUE.items()])
    problem = build_problem(t, parameters=t.parameters)
    settings = FitSettings(
        n_starts=1, global_stage=True, global_maxiter=3, global_popsize=4, profiles=False
    )
    a, b = fit(problem, stand_in, settings), fit(problem, stand_in, settings)
    assert len(a.starts) == 2
    assert a.starts[1].initial_unit == b.starts[1].initial_unit
    assert any(e.purpose == "global" for e in a.evaluations)
    np.testing.assert_allclose(a.values, list(TRUE.values()), rtol=1e-3)


def test_tied_paths_and_per_substrate_parameters():
    t = Targets.model_validate(
        {
            "observations": [
                {
                    "kind": "speed",
                    "substrate": s,
                    "joints": [1],
                    "value_mm_s": 1.0,
                    "sigma_mm_s": 1.0,
                }
                for s in ("cardboard", "cloth")
            ],
            "parameters": [
                {
                    "name": "mu",
                    "paths": ["substrate.normal.mu0", "substrate.normal.mu_inf"],
                    "low": 0.1,
                    "high": 2.0,
                    "initial": 1.0,
                    "per_substrate": True,
                },
                {
                    "name": "beta",
                    "paths": ["actuation.waveform.beta"],
                    "low": 1.0,
                    "high": 5.0,
                    "initial": 3.0,
                },
            ],
        }
    )
    problem = build_problem(t, parameters=t.parameters)
    assert problem.names == ["mu[cardboard]", "mu[cloth]", "beta"]
    (card, cloth) = problem.requests([0.5, 1.5, 2.0])
    assert [(p.name, v) for p, v in card.assignments] == [("mu[cardboard]", 0.5), ("beta", 2.0)]
    assert [(p.name, v) for p, v in cloth.assignments] == [("mu[cloth]", 1.5), ("beta", 2.0)]
    mu = problem.parameters[0]
    assert mu.overrides(0.5, {}) == {"substrate.normal.mu0": 0.5, "substrate.normal.mu_inf": 0.5}


def test_a_profile_point_below_the_fit_starts_one_more_fit():
    from undulate.calibration.fit import add_profiles, lower_profile_point, refit_from

    t = targets([truth(x) for x in XS], 0.1, [param(k, v, off=2.0) for k, v in TRUE.items()])
    problem = build_problem(t, parameters=t.parameters)
    # stopped after two evaluations: far from the optimum, so the profiles find lower points
    result = fit(problem, stand_in, FitSettings(n_starts=1, max_nfev=2, profile_points=5))
    first = result.chi2
    lower = lower_profile_point(result)
    assert lower is not None
    from pathlib import Path

    from undulate.calibration.outputs import format_summary, profiles_below_fit

    below = profiles_below_fit(result)
    assert below and all(c < result.chi2 for _, _, c in below)
    text = format_summary([({}, result)], 0, 1.0, 1, 1, Path("x"), [])
    assert "NOT CONVERGED" in text and below[0][0] in text
    assert refit_from(result, lower) and result.chi2 < first
    assert "refit" in result.starts[-1].message and result.profiles == []
    add_profiles(result)
    assert len(result.profiles) == 3


# ---------------------------------------------------------------- orderings against the grid
def grid_stand_in(counter):
    """speed = s (30 - (l0 - a)^2 - (l1 - 5)^2 - (l2 - 4)^2) of a body (l0, l1, l2): with
    a = 3, (3,5,4) is the optimum of the 125-body grid."""

    def model(requests):
        counter.append(len(requests))
        rows = []
        for req in requests:
            v = {p.name: x for p, x in req.assignments}
            l0, l1, l2 = (float(x) for x in req.spec.joints)
            core = 30.0 - (l0 - v["a"]) ** 2 - (l1 - 5.0) ** 2 - (l2 - 4.0) ** 2
            rows.append({"status": "ok", "speed_mm_s": v["s"] * core})
        return rows

    return model


def grid_targets(than):
    return Targets.model_validate(
        {
            "observations": [
                {"kind": "speed", "substrate": "cardboard", "joints": [3, 5, 4],
                 "value_mm_s": 30.0, "sigma_mm_s": 1.0},
                {"kind": "order", "substrate": "cardboard", "faster": [3, 5, 4],
                 "than": than, "margin_mm_s": 0.5, "sigma_mm_s": 0.25},
            ],
            "parameters": [
                {"name": "a", "paths": ["x.a"], "low": 1.0, "high": 5.0, "initial": 1.5},
                {"name": "s", "paths": ["x.s"], "low": 0.5, "high": 2.0, "initial": 1.0},
            ],
        }
    )  # fmt: skip


def test_than_grid_is_every_other_body_and_starts_inactive():
    t = grid_targets("grid")
    problem = build_problem(t, parameters=t.parameters)
    others = {s.joints for s in problem.specs} - {(3, 5, 4)}
    assert len(others) == 124 and len(problem.specs) == 125
    assert problem.inactive == set(range(1, 125))  # (3,5,4) is needed by the speed too
    assert len([x for x in problem.terms if x.kind == "order"]) == 124


def test_a_grid_ordering_is_fitted_on_an_active_set_and_reported_on_the_whole_grid():
    import itertools

    bodies = [list(c) for c in itertools.product(range(1, 6), repeat=3) if c != (3, 5, 4)]
    settings = FitSettings(n_starts=1, max_nfev=60, profiles=False)
    lazy_calls, eager_calls = [], []
    t = grid_targets("grid")
    lazy = fit(build_problem(t, parameters=t.parameters), grid_stand_in(lazy_calls), settings)
    t = grid_targets(bodies)
    eager = fit(build_problem(t, parameters=t.parameters), grid_stand_in(eager_calls), settings)
    # the start (a = 1.5) makes (2,5,4) and (1,5,4) faster: activated, then satisfied
    assert 2 <= 125 - len(lazy.problem.inactive) < 125
    assert lazy.chi2 < 1e-6 and eager.chi2 < 1e-6
    assert lazy.values[0] >= 2.75 - 1e-6  # the margin 0.5 over (2,5,4) needs a >= 2.75
    # every ordering was evaluated at the optimum and holds; the reported chi^2 is that of
    # every term there, recomputed from the whole grid's rows
    assert all(r is not None for r in lazy.rows) and len(lazy.rows) == 125
    assert np.all(lazy.predictions[1:] >= 0.5 - 1e-6)
    full = lazy.problem.residuals(lazy.rows)
    assert float(np.sum(full**2)) == pytest.approx(lazy.chi2, abs=1e-9)
    assert sum(lazy_calls) < sum(eager_calls) / 3  # the active set is what saves the runs
    from undulate.calibration.outputs import order_lines, shown_terms

    (line,) = order_lines(lazy)
    assert "124 of 124 hold" in line and "closest" in line
    shown = shown_terms(lazy)  # the speed, then the ordering by its closest challenger
    assert len(shown) == 2 and "closest of 124" in shown[1][1]


def test_a_violation_found_at_the_last_check_counts_in_the_reported_chi2():
    t = grid_targets("grid")
    problem = build_problem(t, parameters=t.parameters)
    result = fit(problem, grid_stand_in([]), FitSettings(n_starts=1, max_nfev=1, grid_rounds=0))
    # no refit allowed: the violated orderings are activated and counted, not fitted away
    assert result.chi2 > 1.0
    assert float(np.sum(problem.residuals(result.rows) ** 2)) == pytest.approx(result.chi2)
    assert len(problem.inactive) < 124


@pytest.mark.parametrize(
    "order, message",
    [
        ({"than": []}, "at least one body"),
        ({"faster": ["pdms", 5, 4], "than": "grid"}, "labels"),
        ({"than": [[1, 1, 1]], "sigma_fraction": 0.1}, "not both"),
        ({"than": "grid", "sigma_mm_s": None, "margin_fraction": 0.1}, "sigma_fraction: required"),
        ({"than": "grid", "sigma_mm_s": None}, "sigma_mm_s: required"),
        ({"than": "grid", "sigma_mm_s": None, "sigma_fraction": 3.0}, "less than or equal to 2"),
    ],
)
def test_bad_orderings_are_one_readable_error(order, message):
    obs = {"kind": "order", "substrate": "cardboard", "faster": [3, 5, 4], "sigma_mm_s": 1.0}
    with pytest.raises(Exception, match=message):
        Targets.model_validate({"observations": [{**obs, **order}]})


def test_a_per_substrate_parameter_may_be_limited_to_some_substrates():
    obs = [
        {"kind": "speed", "substrate": s, "joints": [1], "value_mm_s": 1.0, "sigma_mm_s": 1.0}
        for s in ("cardboard", "cloth", "panel")
    ]
    par = {"paths": ["substrate.normal.mu_inf"], "per_substrate": True, "initial": 1.0}
    t = Targets.model_validate(
        {
            "observations": obs,
            "parameters": [
                {**par, "name": "lo", "low": 0.3, "high": 1.0, "substrates": ["cardboard"]},
                {**par, "name": "hi", "low": 1.0, "high": 1.6, "substrates": ["cloth", "panel"]},
            ],
        }
    )
    problem = build_problem(t, parameters=t.parameters)
    assert problem.names == ["lo[cardboard]", "hi[cloth]", "hi[panel]"]
    with pytest.raises(Exception, match="per_substrate"):
        Targets.model_validate(
            {"observations": obs, "parameters": [{**par, "per_substrate": False, "name": "x",
             "low": 0.3, "high": 1.0, "substrates": ["cardboard"]}]}
        )  # fmt: skip
    t = Targets.model_validate(
        {"observations": obs, "parameters": [{**par, "name": "x", "low": 0.3, "high": 1.0,
         "substrates": ["pomc"]}]}
    )  # fmt: skip
    with pytest.raises(ConfigError, match="pomc"):
        build_problem(t, parameters=t.parameters)


def test_every_evaluation_is_reported_with_its_phase_for_progress():
    t = targets([truth(x) for x in XS], 0.1, [param(k, v) for k, v in TRUE.items()])
    problem = build_problem(t, parameters=t.parameters)
    seen = []
    result = fit(
        problem,
        stand_in,
        FitSettings(n_starts=2, seed=7, profiles=False),
        on_evaluation=seen.append,
    )
    assert seen == result.evaluations and len(seen) > 2
    phases = list(dict.fromkeys(e.purpose for e in seen))
    assert phases[:3] == ["initial", "start 0", "start 1"]


def test_calibrate_progress_says_each_phase_then_at_most_one_line_per_interval():
    from types import SimpleNamespace

    from undulate.calibration.workflow import _Progress

    lines = []
    tell = _Progress(lines.append, every_s=3600.0)
    tell.start("actuation.mode=absolute")
    for purpose, chi2 in [
        ("initial", 40.0),
        ("start 0", 30.0),
        ("start 0", 10.0),
        ("start 0", 20.0),
    ]:
        tell(SimpleNamespace(purpose=purpose, chi2=chi2))
    tell(SimpleNamespace(purpose="grid check 1", chi2=50.0))
    assert len(lines) == 3  # a line per new phase; none in between within the interval
    assert lines[1].startswith("  actuation.mode=absolute, start 0: evaluation 2, cost 15")
    assert "evaluation 5, cost 25, lowest so far 5;" in lines[2]
