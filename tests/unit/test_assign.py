"""Values at config paths (undulate.config.assign): one grammar, one value rule, one apply, and
the same experiment (or the same kind of refusal, before any run) through every command that
takes an assignment: ``--set``, ``sweep --grid``, ``optimize --vary``, ``sensitivity --vary``,
``calibrate --fit`` and ``reach``'s axes."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from undulate import config as cfg
from undulate.calibration.problem import SimulationEvaluator, build_problem, check_problem
from undulate.calibration.reach import body_axes, reach
from undulate.calibration.targets import Targets
from undulate.calibration.workflow import parse_fit_option
from undulate.config.assign import (
    N_LINKS_RANGE,
    apply,
    parse_assignment,
    parse_path,
    parse_value,
    resize_joints,
    value_text,
)
from undulate.config.loading import experiment_at
from undulate.config.schema.body import Body
from undulate.config.space import parse_variable
from undulate.errors import ConfigError
from undulate.studies.design import parse_design_variable
from undulate.studies.optimize import checked_design, decode
from undulate.sweeps.kinds.fields import field_points, field_sweep_config

SIMULATE = cfg.CONFIG_ROOT / "experiments" / "simulate.yaml"
K = "stiffness_N_m_per_rad"

# name -> the assignments (path -> value), in the order a user gives them
CASES = {
    "scalar": {"actuation.omega_rad_s": 12.0},
    "joint by index": {f"joints.1.{K}": 0.05},
    "joint wildcard": {f"joints.*.{K}": 0.05},
    "material name": {"joints.0": "flexible_80a"},
    "n_links with a joint": {"body.n_links": 7, f"joints.4.{K}": 0.05},
    "n_links with joints.*": {"body.n_links": 7, f"joints.*.{K}": 0.05},
}


def _numeric(values: dict) -> bool:
    return all(isinstance(v, (int, float)) for v in values.values())


def via_set(values: dict) -> cfg.Experiment:
    return cfg.load_config(
        cfg.Experiment, SIMULATE, [f"{p}={value_text(v)}" for p, v in values.items()]
    )


def via_grid(values: dict) -> cfg.Experiment:
    grid = [f"{p}={value_text(v)}" for p, v in values.items()]
    sweep = field_sweep_config(config_path=SIMULATE, overrides=[], grid=grid)
    [point] = field_points(sweep)
    return cfg.validate(cfg.Experiment, point.experiment)


def _range(path: str, value) -> str:
    """A design variable whose range holds ``value`` (a choice for a name)."""
    if isinstance(value, str):
        return f"{path}={value},pdms"
    if isinstance(value, int):
        return f"{path}={value - 2}:{value}"
    return f"{path}={value / 2!r}:{value * 2!r}:log"


def _design(values: dict, parse) -> cfg.Experiment:
    """A design of ``values`` as optimize and sensitivity build it: the --vary texts through
    the command's checks, decoded at the unit positions of the values."""
    texts = [_range(p, v) for p, v in values.items()]
    base, variables = checked_design(config_path=SIMULATE, overrides=[], vary=texts, parse=parse)
    wanted = {
        var.path: next(v for p, v in values.items() if _matches(p, var.path)) for var in variables
    }
    unit = [
        var.options.index(wanted[var.path]) / len(var.options)
        if hasattr(var, "options")
        else var.to_unit(wanted[var.path])
        for var in variables
    ]
    return experiment_at(base, decode(variables, unit))


def _matches(pattern: str, path: str) -> bool:
    a, b = pattern.split("."), path.split(".")
    return len(a) == len(b) and all(x in ("*", y) for x, y in zip(a, b))


def via_optimize(values: dict) -> cfg.Experiment:
    return _design(values, parse_design_variable)


def via_sensitivity(values: dict) -> cfg.Experiment:
    return _design(values, lambda t: parse_variable(t, option="--vary"))


def via_calibrate(values: dict) -> cfg.Experiment:
    """Each value as a --fit parameter of a one-observation problem, built at that value."""
    params = [parse_fit_option(_range(p, v)) for p, v in values.items()]
    obs = {"kind": "speed", "substrate": "cardboard", "joints": [3, 5, 4], "value_mm_s": 1.0}
    targets = Targets.model_validate({"observations": [{**obs, "sigma_mm_s": 1.0}]})
    evaluator = SimulationEvaluator(
        base=cfg.load_config(cfg.Experiment, SIMULATE), store_dir=Path()
    )
    problem = build_problem(
        targets, parameters=params, initial_from=lambda par, spec: values[par.paths[0]]
    )
    check_problem(problem, evaluator)
    [request] = problem.requests(list(values.values()))
    return evaluator.build(request)


COMMANDS = {
    "--set": via_set,
    "sweep --grid": via_grid,
    "optimize --vary": via_optimize,
    "sensitivity --vary": via_sensitivity,
    "calibrate --fit": via_calibrate,
}
# what a command refuses, and the words of its one line: every other pair gives --set's
# experiment
REFUSED = {
    ("material name", "sensitivity --vary"): "expected PATH=LOW:HIGH",
    ("material name", "calibrate --fit"): "expected PATH=LOW:HIGH",
    ("n_links with a joint", "calibrate --fit"): "holds a whole number",
    ("n_links with joints.*", "optimize --vary"): "body.n_links is varied too",
    ("n_links with joints.*", "sensitivity --vary"): "body.n_links is varied too",
    ("n_links with joints.*", "calibrate --fit"): "holds a whole number",
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("case", CASES)
def test_every_command_builds_the_same_experiment(case, command):
    values = CASES[case]
    expected = via_set(values)
    if (case, command) in REFUSED:
        with pytest.raises(ConfigError, match=REFUSED[case, command]) as info:
            COMMANDS[command](values)
        assert "\n" not in str(info.value)
        return
    got = COMMANDS[command](values)
    assert got.model_dump(mode="json") == expected.model_dump(mode="json")
    assert cfg.config_hash(got) == cfg.config_hash(expected)


def test_the_cases_mean_what_they_say():
    base = via_set({})
    assert via_set(CASES["scalar"]).actuation.omega_rad_s == 12.0
    assert [j.stiffness_N_m_per_rad for j in via_set(CASES["joint wildcard"]).joints] == [0.05] * 3
    assert via_set(CASES["material name"]).joints[0].name == "flexible_80a"
    long = via_set(CASES["n_links with a joint"])
    # the resized body: each new joint the material of the old one at its relative position
    assert [j.name for j in long.joints] == [base.joints[i].name for i in (0, 0, 1, 2, 2)]
    assert long.joints[4].stiffness_N_m_per_rad == 0.05
    every = via_set(CASES["n_links with joints.*"])
    assert [j.stiffness_N_m_per_rad for j in every.joints] == [0.05] * 5


@pytest.mark.parametrize("case", CASES)
def test_reach_reads_the_axes_of_a_sweep_over_the_case(case):
    """A sweep over the case's paths and the bodies: reach ranks the bodies at each value of
    the parameter axes; ``joints.<i>`` (a material name too) is a body axis, any other path a
    parameter."""
    values = CASES[case]
    bodies = [["flexible_80a", 5, 4], [3, 5, 4]] if case == "material name" else [[3, 5, 4]]
    rows = []
    for n, body in enumerate(bodies * 2):
        rows.append(
            {
                "point": n,
                "substrate": "cardboard",
                "status": "ok",
                "speed_mm_s": 10.0 + n,
                **{p: v for p, v in values.items() if p != "joints.0"},
                **{f"joints.{i}": j for i, j in enumerate(body)},
            }
        )
    table = pd.DataFrame(rows)
    joints, params = body_axes(list(table.columns))
    assert joints == ["joints.0", "joints.1", "joints.2"]
    assert params == [p for p in values if p != "joints.0"]
    faster = bodies[-1]
    obs = {"kind": "order", "substrate": "cardboard", "faster": faster, "sigma_mm_s": 1.0}
    than = [b for b in bodies if b != faster] or [[1, 1, 1]]
    result = reach(table, Targets.model_validate({"observations": [{**obs, "than": than}]}))
    assert result.parameters == params
    assert len(result.table) == 1 and result.lines


# ---------------------------------------------------------------------- the grammar and rule
@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("actuation.omega_rad_s", "expected PATH=VALUE"),
        ("actuation..omega_rad_s=1", "empty part"),
        ("=1", "empty part"),
        ("*.x=1", "starts with *"),
        ("joints.1*.x=1", "whole list index"),
        ("joints.0 .x=1", "white space"),
        ("joints.9.stiffness_N_m_per_rad=1", "not an index of a list of 3"),
        ("gravity_m_s2.x=1", "cannot set 'x' on a float"),
        ("gravity_m_s2.x.y=1", "cannot descend"),
        ("substrate.x.y=[1", "not valid YAML"),
        ("a." + "b." * 200 + "c=1", "at most 100"),  # deeper than any config: refused, no recursion
    ],
)
def test_bad_assignments_are_one_line(text, says):
    with pytest.raises(ConfigError, match=says) as info:
        apply(cfg.read_yaml(SIMULATE), [parse_assignment(text)], SIMULATE.parent)
    assert "\n" not in str(info.value) and "--set" in str(info.value)


def test_wildcard_expands_over_the_list_as_it_is_then():
    doc = cfg.read_yaml(SIMULATE)
    # given before the link count, the wildcard still sets every joint of the resized body
    out = apply(doc, {f"joints.*.{K}": 0.5, "body.n_links": 6}, SIMULATE.parent)
    assert len(out["joints"]) == 4 and all(j[K] == 0.5 for j in out["joints"])
    assert doc["joints"] == [3, 5, 4]  # the input is left alone
    with pytest.raises(ConfigError, match="stands for every index of a list"):
        apply(doc, {"actuation.*": 1}, SIMULATE.parent)


def test_a_resized_joint_is_its_own_copy():
    out = apply(
        via_set({}).model_dump(mode="json"), {"body.n_links": 7, f"joints.0.{K}": 0.5}, None
    )
    assert out["joints"][0][K] == 0.5 and out["joints"][1][K] != 0.5


def test_an_out_of_range_link_count_is_left_to_validation():
    for n in (2, N_LINKS_RANGE[1] + 1, 10**9, 7.5, True):
        out = apply(cfg.read_yaml(SIMULATE), {"body.n_links": n}, SIMULATE.parent)
        assert out["joints"] == [3, 5, 4]  # not resized: validation refuses the count
    low, high = (m for m in Body.model_fields["n_links"].metadata)
    assert (low.ge, high.le) == N_LINKS_RANGE


def test_resize_joints_keeps_relative_positions():
    assert resize_joints([3, 5, 4], 5) == [3, 3, 5, 4, 4]
    assert resize_joints([3, 5, 4], 1) == [5]


PLAIN = st.recursive(
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=12),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=8,
)


@given(PLAIN)
def test_value_text_reads_back_as_the_same_value(value):
    back = parse_value(value_text(value), "test")
    assert back == value and type(back) is type(value)


def test_value_text_is_plain_for_names_and_numbers():
    assert value_text("panel") == "panel"
    assert value_text("12") == '"12"'  # a name that YAML would read as a number
    assert value_text(7) == "7" and value_text(1e-8) == "1e-08" and value_text(0.1) == "0.1"
    assert value_text([3, 5, 4]) == "[3, 5, 4]"
    with pytest.raises(ConfigError, match="finite"):
        value_text(math.inf)


def test_parse_path_accepts_the_grammar():
    assert parse_path(" joints.*.x ", "w") == "joints.*.x"
    assert parse_path("joints.-1", "w") == "joints.-1"
