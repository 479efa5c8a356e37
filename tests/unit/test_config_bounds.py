"""Numeric ranges that mean something: every accepted config is cheap to check and bounded to
run; the three inputs of issue 9 end in exit status 2 with one line naming field and range."""

from __future__ import annotations

import time
import typing
from pathlib import Path

import pytest
from pydantic import BaseModel
from typer.testing import CliRunner

from undulate import config as cfg
from undulate.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "configs" / "experiments"
SIMULATE = EXPERIMENTS / "simulate.yaml"

# recorded, never computed on: characterize writes whatever its fit reports
METADATA_FIELDS = {"fit_statistics", "uncertainty"}


def _invoke(*args: str) -> tuple[int, str, float]:
    from undulate.cli import app

    start = time.perf_counter()
    result = CliRunner().invoke(app, list(args))
    return result.exit_code, result.output, time.perf_counter() - start


def _problem_lines(output: str) -> list[str]:
    return [ln.strip() for ln in output.splitlines()[1:] if ln.strip()]


@pytest.mark.parametrize(
    "args, field, allowed",
    [
        (
            ["sweep-frequency", "--set", "omega.step_rad_s=1e-320"],
            "omega.step_rad_s",
            "allowed: 0.001 <= value <= 1000",
        ),
        (
            ["simulate", "--set", "actuation.omega_rad_s=1e-300"],
            "actuation.omega_rad_s",
            "allowed: 0.01 <= value <= 1000",
        ),
    ],
)
def test_issue_9_inputs_exit_2_at_once_naming_field_and_range(tmp_path, args, field, allowed):
    code, output, elapsed = _invoke(*args, "--out", str(tmp_path / "run"))
    assert code == 2, output
    assert "Traceback" not in output and output.startswith("error: invalid configuration")
    lines = _problem_lines(output)
    assert len(lines) == 1 and lines[0].startswith(f"{field}:") and allowed in lines[0], output
    assert elapsed < 2.0, f"took {elapsed:.2f} s"
    assert not (tmp_path / "run").exists()


def test_omega_grid_tiny_step_is_a_config_error_not_an_overflow():
    start = time.perf_counter()
    with pytest.raises(ConfigError) as info:
        cfg.validate(cfg.OmegaGrid, {"step_rad_s": 1e-320})
    assert info.value.exit_code == 2
    lines = _problem_lines(str(info.value))
    assert lines == [
        "step_rad_s: Input should be greater than or equal to 0.001; "
        "allowed: 0.001 <= value <= 1000 (got 1e-320)"
    ]
    assert time.perf_counter() - start < 2.0


def test_omega_grid_values_never_pass_stop():
    # (stop - start) / step is just below 1, so count() admits a second value that, rounded,
    # lay past stop: 1000.0000005 rad/s, which no Actuation accepts (a traceback in the sweep)
    grid = cfg.OmegaGrid(start_rad_s=1.0, stop_rad_s=1000.0, step_rad_s=999.0000005)
    assert grid.values() == [1.0, 1000.0]
    for omega in grid.values():
        cfg.Actuation(amplitude_rad=0.5, omega_rad_s=omega)


def _float_fields(model: type[BaseModel]):
    """(model, field name) of every float in a model, its nested models and lists."""
    for name, info in model.model_fields.items():
        types = [info.annotation]
        while types:
            t = types.pop()
            if t is float:
                yield model, name
            elif isinstance(t, type) and issubclass(t, BaseModel):
                continue  # visited on its own
            else:
                types.extend(typing.get_args(t))


MODELS = [
    m
    for m in vars(cfg).values()
    if isinstance(m, type) and issubclass(m, cfg.Model) and m is not cfg.Model
]


# fields whose lower bound may be zero or negative: none of them is ever a divisor (a tiny
# max_wall_s is refused by the pre-run estimate instead)
SIGNED_OR_ZERO = {
    "max_wall_s",
    "amplitude_rad",
    "slope_s_per_m",
    "angle_rad",
    "phase_rad",
    "mu0",
    "mu_inf",
    "mu",
    "speed_m_s",
    "damping_N_m_s_per_rad",
    "kd_N_m_s_per_rad",  # a servo's derivative gain: 0 is a P loop
    "rotor_inertia_kg_m2",  # added to the links' inertia: 0 is no rotor
    "values",  # a field grid's axis values (undulate sweep): each is validated by its field
    "along_m",  # a contact's position from the link centre (either side)
    "across_m",
    "share",  # a contact's share of the link's weight: 0 < share, never a divisor
}
FLOAT_FIELDS = sorted(
    {p for m in MODELS for p in _float_fields(m) if p[1] not in METADATA_FIELDS},
    key=lambda p: (p[0].__name__, p[1]),
)


@pytest.mark.parametrize(
    "model, name", FLOAT_FIELDS, ids=[f"{m.__name__}.{n}" for m, n in FLOAT_FIELDS]
)
def test_every_float_field_states_a_lower_and_an_upper_bound(model, name):
    is_list = "list" in repr(model.model_fields[name].annotation)
    bounds = cfg._field_bounds(model, (name, 0) if is_list else (name,))
    lower, _, upper = bounds.removeprefix("; allowed: ").partition("value")
    assert lower.endswith(("< ", "<= ")) and upper.startswith((" < ", " <= ")), bounds
    lowest = float(lower.split(" <")[0])
    assert lowest > 0 or name in SIGNED_OR_ZERO, f"{model.__name__}.{name}: {bounds}"


def test_too_many_output_samples_are_refused_before_any_allocation():
    with pytest.raises(ConfigError) as info:
        cfg.load_config(
            cfg.Experiment,
            SIMULATE,
            [
                "protocol.stop=fixed",
                "protocol.n_periods=100000",
                "protocol.samples_per_period=100000",
            ],
        )
    (line,) = _problem_lines(str(info.value))
    assert line.startswith("protocol:") and "10000000001 output samples" in line
    assert "at most 1000000" in line and "protocol.samples_per_period" in line


def test_pre_run_estimate_refuses_a_hopeless_time_limit_before_any_work(tmp_path):
    code, output, elapsed = _invoke(
        "simulate", "--set", "solver.max_wall_s=1e-6", "--out", str(tmp_path / "run")
    )
    assert code == 2 and "Traceback" not in output, output
    (line,) = _problem_lines(output)
    assert line.startswith("solver:") and "at least 2.4e+03" in line, line
    # the shipped configs stop when converged: their least work is min_periods
    assert "solver.max_wall_s" in line and "protocol.min_periods" in line, line
    assert elapsed < 2.0 and not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    "overrides",
    [
        [],  # the shipped defaults
        [
            "solver.max_wall_s=0.0001",
            "protocol.stop=fixed",
            "protocol.n_periods=400",
            "protocol.samples_per_period=25",
        ],
        ["solver.max_wall_s=0.001", "protocol.stop=fixed", "protocol.n_periods=200"],
        [
            "actuation.omega_rad_s=0.01",
            "protocol.stop=fixed",
            "protocol.n_periods=100000",
            "protocol.samples_per_period=8",
        ],
    ],
)
def test_pre_run_estimate_accepts_runs_that_could_finish(overrides):
    # tight limits that the time-limit tests rely on: the run may fail, but it is not refused
    exp = cfg.load_config(cfg.Experiment, SIMULATE, overrides)
    work, wall_s = cfg.estimate_run_cost(exp.protocol)
    assert work > 0 and wall_s <= cfg.COST_REFUSAL_FACTOR * exp.solver.max_wall_s


def test_estimate_is_a_lower_bound_of_a_real_run():
    from undulate.simulation import simulate

    exp = cfg.load_config(
        cfg.Experiment,
        SIMULATE,
        [
            "protocol.stop=fixed",
            "protocol.n_periods=2",
            "protocol.n_avg=2",
            "protocol.samples_per_period=8",
        ],
    )
    traj = simulate(exp)
    assert traj.n_rhs_evals >= cfg.RHS_EVALS_PER_PERIOD_MIN * exp.protocol.n_periods
    assert traj.t_s.size == exp.protocol.n_samples()
