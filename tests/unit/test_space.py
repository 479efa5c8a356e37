"""Variables over config fields (undulate.config.space)."""

from __future__ import annotations

import math

import pytest

from undulate import config as cfg
from undulate.config.loading import experiment_at
from undulate.config.space import Variable, check_paths, expand, parse_variable
from undulate.errors import ConfigError

SIMULATE = cfg.CONFIG_ROOT / "experiments" / "simulate.yaml"


def test_parse_scales_and_unit_round_trip():
    v = parse_variable("joints.0.stiffness_N_m_per_rad=1e-3:1:log")
    assert (v.path, v.low, v.high, v.scale) == ("joints.0.stiffness_N_m_per_rad", 1e-3, 1.0, "log")
    assert v.from_unit(0.5) == pytest.approx(math.sqrt(1e-3))
    for x in (1e-3, 0.02, 1.0):
        assert v.from_unit(v.to_unit(x)) == pytest.approx(x, rel=1e-12)
    lin = parse_variable("actuation.omega_rad_s=5:30")
    assert lin.scale == "linear" and lin.from_unit(0.2) == pytest.approx(10.0)
    n = parse_variable("body.n_links=3:12:int")
    assert n.from_unit(0.5) == 8 and isinstance(n.from_unit(0.5), int)


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("actuation.omega_rad_s", "expected PATH=LOW:HIGH"),
        ("actuation.omega_rad_s=30:5", "lower bound must be below"),
        ("substrate.eps_m2_s2=-1:1:log", "positive bounds"),
        ("substrate.eps_m2_s2=0:1:log", "positive bounds"),
        ("actuation.omega_rad_s=a:b", "not numbers"),
        ("actuation.omega_rad_s=1:2:cubic", "optional :log or :int"),
        ("body.n_links=3.5:9:int", "integer bounds"),
        ("actuation..omega=1:2", "empty part"),
        ("actuation.omega_rad_s=1:inf", "finite"),
    ],
)
def test_bad_specs_are_one_line_config_errors(text, says):
    with pytest.raises(ConfigError, match=says) as info:
        parse_variable(text)
    assert "\n" not in str(info.value) and str(info.value).startswith("--vary ")


def test_expand_star_and_apply_values():
    exp = cfg.load_config(cfg.Experiment, SIMULATE)
    [v] = [parse_variable("joints.*.stiffness_N_m_per_rad=1e-3:1:log")]
    joints = expand(v, exp.model_dump(mode="json"))
    assert [j.path for j in joints] == [
        f"joints.{i}.stiffness_N_m_per_rad" for i in range(len(exp.joints))
    ]
    check_paths(exp, joints)
    new = experiment_at(exp, {"joints.1.stiffness_N_m_per_rad": 0.0123})
    assert new.joints[1].stiffness_N_m_per_rad == 0.0123
    assert new.joints[0] == exp.joints[0] and new.actuation == exp.actuation
    same = experiment_at(exp, {})
    assert cfg.config_hash(same) == cfg.config_hash(exp)


def test_unknown_paths_and_refused_values_name_the_field():
    exp = cfg.load_config(cfg.Experiment, SIMULATE)
    with pytest.raises(ConfigError, match="no such field"):
        check_paths(exp, [Variable("actuation.omega_rads", 1.0, 2.0)])
    with pytest.raises(ConfigError, match="not a number"):
        check_paths(exp, [Variable("actuation.mode", 1.0, 2.0)])
    with pytest.raises(ConfigError, match="omega_rad_s"):
        experiment_at(exp, {"actuation.omega_rad_s": -3.0})
