"""Grid axes and design variables over config fields (undulate.studies.design)."""

from __future__ import annotations

import pytest

from undulate import config as cfg
from undulate.config.space import Variable
from undulate.errors import ConfigError
from undulate.studies.design import (
    Axis,
    Choice,
    check_design,
    expand_all,
    experiment_at,
    parse_axis,
    parse_design_variable,
    resize_joints,
)

from ..conftest import SIMULATE_YAML


@pytest.fixture(scope="module")
def base() -> cfg.Experiment:
    return cfg.load_config(cfg.Experiment, SIMULATE_YAML)


def test_axis_forms():
    assert parse_axis("actuation.omega_rad_s=5:7:1") == Axis("actuation.omega_rad_s", (5, 6, 7))
    assert parse_axis("a.b=0.1:0.3:0.1").values == (0.1, 0.2, 0.3)
    assert parse_axis("a.b=0:1:0.3").values == (0.0, 0.3, 0.6, 0.9)  # stop not on the step
    log = parse_axis("substrate.eps_m2_s2=log:1e-4:1e-2:3").values
    assert log == (1e-4, 1e-3, 1e-2)
    assert parse_axis("body.n_links=4,5,7").values == (4, 5, 7)
    assert parse_axis("joints.1=1,dragon_skin_10, 2.5").values == (1, "dragon_skin_10", 2.5)
    assert parse_axis("a.b=3").values == (3,)


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("a.b=3:1:1", "stop value is below the start"),
        ("a.b=1:3:0", "step must be positive"),
        ("a.b=1:3", "expected"),
        ("a.b=log:-1:1:3", "positive bounds"),
        ("a.b=log:0:1:3", "positive bounds"),
        ("a.b=log:1:1e-2:3", "lower bound must be below"),
        ("a.b=log:1:2:1", "N must be"),
        ("a.b=", "empty"),
        ("a.b=,", "empty"),
        ("a.b=1,,2", "empty item"),
        ("a.b=1,1", "given twice"),
        ("a.b", "expected"),
        ("a..b=1", "empty part"),
        ("a.b=x:2:1", "not a number"),
    ],
)
def test_bad_axes_say_why(text, says):
    with pytest.raises(ConfigError, match=says) as err:
        parse_axis(text)
    assert "\n" not in str(err.value)


def test_design_variables():
    assert parse_design_variable("x.k=1e-3:1:log") == Variable("x.k", 1e-3, 1.0, "log")
    choice = parse_design_variable("joints.0=1,2,3")
    assert choice == Choice("joints.0", (1, 2, 3))
    assert [choice.from_unit(u) for u in (0.0, 0.33, 0.34, 0.99, 1.0)] == [1, 1, 2, 3, 3]
    for bad in ("a.b=2:1", "a.b=-1:1:log", "a.b=1", "a.b=1,", "a.b=0.5:2:int"):
        with pytest.raises(ConfigError):
            parse_design_variable(bad)


def test_paths_are_checked(base):
    check_design(base, [Variable("actuation.omega_rad_s", 1.0, 2.0)])
    check_design(base, [Axis("joints.1", (1, 5)), Choice("joints.0", ("pdms", 2))])
    with pytest.raises(ConfigError, match="no such field"):
        check_design(base, [Variable("actuation.omega", 1.0, 2.0)])
    with pytest.raises(ConfigError, match="no such field"):
        check_design(base, [Axis("joints.7.stiffness_N_m_per_rad", (1.0,))])
    with pytest.raises(ConfigError, match="not a number"):
        check_design(base, [Variable("solver.method", 1.0, 2.0)])
    expanded = expand_all(
        [Variable("joints.*.stiffness_N_m_per_rad", 1e-3, 1.0, "log")], base.model_dump(mode="json")
    )
    assert [v.path for v in expanded] == [f"joints.{i}.stiffness_N_m_per_rad" for i in range(3)]
    with pytest.raises(ConfigError, match="varied twice"):
        expand_all([Variable("a.b", 0, 1), Variable("a.b", 0, 2)], {})


def test_integer_fields_become_integer_variables(base):
    from undulate.studies.design import integer_fields

    got = integer_fields(base, [Variable("body.n_links", 3, 12), Variable("gravity_m_s2", 9, 10)])
    assert got == [Variable("body.n_links", 3, 12, "int"), Variable("gravity_m_s2", 9, 10)]
    assert [got[0].from_unit(u) for u in (0.0, 0.5, 1.0)] == [3, 8, 12]
    values = [experiment_at(base, {"body.n_links": got[0].from_unit(u)}) for u in (0.0, 1.0)]
    assert [len(e.joints) for e in values] == [1, 10]


def test_resize_joints_keeps_relative_positions():
    assert resize_joints([3, 5, 4], 3) == [3, 5, 4]
    assert resize_joints([3, 5, 4], 1) == [5]
    assert resize_joints([3, 5, 4], 5) == [3, 3, 5, 4, 4]
    assert resize_joints([3, 5, 4], 7) == [3, 3, 5, 5, 5, 4, 4]


def test_experiment_at_sets_values_and_resizes(base):
    exp = experiment_at(base, {"body.n_links": 7, "joints.4": 1, "actuation.omega_rad_s": 12.0})
    assert exp.body.n_links == 7 and len(exp.joints) == 5
    assert exp.actuation.omega_rad_s == 12.0
    assert [j.label for j in exp.joints] == [3, 3, 5, 4, 1]
    assert exp.body.lengths_m() == pytest.approx([0.287 / 7] * 7)
    assert experiment_at(base, {}) == base
    same = experiment_at(base, {"joints.1": "flexible_80a"})
    assert cfg.config_hash(same) == cfg.config_hash(base)  # label 5 is flexible_80a
    with pytest.raises(ConfigError, match="omega_rad_s"):
        experiment_at(base, {"actuation.omega_rad_s": -1.0})
