"""Hostile values at config paths (issue 22): each case ends the command before any run with
one ``error:`` line and exit status 2, or gives the right experiment; no traceback.

The model is replaced by a stand-in that fails the test if it is ever called, so a case that
is only refused mid-run (after simulations) fails here instead of running them."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from undulate import config as cfg
from undulate.calibration.problem import SimulationEvaluator, build_problem
from undulate.calibration.targets import load_targets
from undulate.calibration.workflow import alternatives, parse_fit_option
from undulate.cli import app

SIMULATE = cfg.CONFIG_ROOT / "experiments" / "simulate.yaml"
K = "stiffness_N_m_per_rad"
SPEED = {"kind": "speed", "substrate": "cardboard", "joints": [3, 5, 4], "value_mm_s": 20.0}


class RanModel(AssertionError):
    """The model was called: the case was not refused up front."""


@pytest.fixture
def no_runs(monkeypatch):
    """Every way a command reaches the model fails the test."""

    def refuse(*args, **kwargs):
        raise RanModel("a run was requested; the input should have been refused up front")

    monkeypatch.setattr(SimulationEvaluator, "__call__", refuse)
    monkeypatch.setattr("undulate.studies.optimize.optimize", refuse)
    monkeypatch.setattr("undulate.studies.sensitivity.sensitivity", refuse)


def _cli(*args: str) -> tuple[int, list[str]]:
    result = CliRunner().invoke(app, list(args))
    if isinstance(result.exception, RanModel):
        raise result.exception
    return result.exit_code, [line for line in result.output.splitlines() if line.strip()]


def _targets(tmp_path: Path, **doc) -> Path:
    path = tmp_path / "targets.yaml"
    body = {"observations": [{**SPEED, "sigma_mm_s": 1.0}], **doc}
    path.write_text(yaml.safe_dump(body))
    return path


def _refused(code: int, lines: list[str], *says: str, config_lines: int = 0) -> None:
    """Exit 2, one ``error:`` line (a config file's validation error: its header and one line
    per problem, ``config_lines`` of them) that says each of ``says``."""
    assert code == 2, lines
    assert len(lines) == 1 + config_lines and lines[0].startswith("error: "), lines
    for text in says:
        assert text in " ".join(lines), lines


# ------------------------------------------------------------------ optimize / sensitivity
@pytest.mark.parametrize("command", ["optimize", "sensitivity"])
def test_joint_wildcard_with_a_varied_link_count_is_refused(command, tmp_path, no_runs):
    # on main, optimize accepted it and varied only the first three joints of longer bodies
    code, lines = _cli(
        command,
        "--vary",
        "body.n_links=5:7",
        "--vary",
        "joints.*.stiffness_N_m_per_rad=1e-3:1:log",
        "--out",
        str(tmp_path / "o"),
    )
    _refused(code, lines, "joints.*.stiffness_N_m_per_rad", "body.n_links")
    assert not (tmp_path / "o").exists()


# ------------------------------------------------------------------------------- calibrate
def test_fit_with_a_joint_wildcard_ties_every_joint(tmp_path):
    # on main: a pydantic ValidationError (the name pattern refuses "*"), a traceback
    par = parse_fit_option("joints.*.stiffness_N_m_per_rad=1e-3:1:log")
    targets = load_targets_doc({"observations": [{**SPEED, "sigma_mm_s": 1.0}]}, tmp_path)
    problem = build_problem(targets, parameters=[par], initial_from=lambda p, s: 0.01)
    evaluator = SimulationEvaluator(base=_base(), store_dir=Path("unused"))
    [request] = problem.requests([0.02])
    exp = evaluator.build(request)
    assert [j.stiffness_N_m_per_rad for j in exp.joints] == [0.02, 0.02, 0.02]


def test_fit_with_a_joint_wildcard_runs_through_the_command(tmp_path, no_runs):
    # refused only by the stand-in model: the problem was built and checked without a traceback
    with pytest.raises(RanModel):
        _cli(
            "calibrate",
            "--targets",
            str(_targets(tmp_path)),
            "--fit",
            "joints.*.stiffness_N_m_per_rad=1e-3:1:log",
            "--out",
            str(tmp_path / "o"),
        )


def test_list_values_in_set_and_alternatives_are_usable(tmp_path):
    # on main: TypeError: unhashable type: 'list' while building the problem
    inertias = [1e-4] * 5
    obs = {**SPEED, "sigma_mm_s": 1.0, "set": {"body.link_inertias_kg_m2": inertias}}
    bodies = [[0.0264] * 5, [0.03] * 5]
    doc = {
        "observations": [obs],
        "alternatives": {"body.total_mass_kg": [None], "body.link_masses_kg": bodies},
    }
    targets = load_targets_doc(doc, tmp_path)
    par = parse_fit_option("actuation.omega_rad_s=5:30")
    evaluator = SimulationEvaluator(base=_base(), store_dir=Path("unused"))
    choices = alternatives(targets)
    assert [c["body.link_masses_kg"] for c in choices] == bodies
    for choice, masses in zip(choices, bodies):
        problem = build_problem(
            targets, parameters=[par], choice=choice, initial_from=lambda p, s: 10.0
        )
        [spec] = problem.specs
        exp = evaluator.experiment(spec)
        assert exp.body.link_inertias_kg_m2 == inertias
        assert exp.body.link_masses_kg == masses


@pytest.mark.parametrize("key", ["joints", "substrate"])
def test_set_of_the_observations_own_fields_is_refused(key, tmp_path, no_runs):
    # on main, set: {joints: [1,1,1]} was a TypeError (unhashable) and set: {substrate: panel}
    # silently ran another substrate than the observation names
    value = [1, 1, 1] if key == "joints" else "panel"
    obs = {**SPEED, "sigma_mm_s": 1.0, "set": {key: value}}
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump({"observations": [obs]}))
    code, lines = _cli(
        "calibrate",
        "--targets",
        str(path),
        "--fit",
        "actuation.omega_rad_s=5:30",
        "--out",
        str(tmp_path / "o"),
    )
    _refused(code, lines, f"set.{key}", config_lines=1)


@pytest.mark.parametrize(
    ("doc", "fit", "says"),
    [
        # alternatives and --fit on one path
        (
            {"alternatives": {"actuation.omega_rad_s": [10.0, 12.0]}},
            ["actuation.omega_rad_s=5:30"],
            "actuation.omega_rad_s",
        ),
        # one path under two names
        (
            {
                "parameters": [
                    {"name": "a", "paths": ["actuation.omega_rad_s"], "low": 5, "high": 30},
                    {"name": "b", "paths": ["actuation.omega_rad_s"], "low": 5, "high": 30},
                ]
            },
            [],
            "actuation.omega_rad_s",
        ),
        # a wildcard and one of its joints
        (
            {},
            [
                "joints.*.stiffness_N_m_per_rad=1e-3:1:log",
                "joints.1.stiffness_N_m_per_rad=1e-3:1:log",
            ],
            "joints.1.stiffness_N_m_per_rad",
        ),
        # a damping ratio and a damping path
        (
            {
                "parameters": [
                    {
                        "name": "zeta",
                        "damping_ratio": {"specimen_inertia_kg_m2": 6e-7},
                        "low": 0.01,
                        "high": 2.0,
                    }
                ]
            },
            ["joints.0.damping_N_m_s_per_rad=1e-6:1e-2:log"],
            "joints.0.damping_N_m_s_per_rad",
        ),
    ],
)
def test_one_path_assigned_twice_is_refused_up_front(doc, fit, says, tmp_path, no_runs):
    # on main these were accepted: the last assignment silently won, mid-fit
    args = [a for text in fit for a in ("--fit", text)]
    code, lines = _cli(
        "calibrate",
        "--targets",
        str(_targets(tmp_path, **doc)),
        *args,
        "--out",
        str(tmp_path / "o"),
    )
    _refused(code, lines, says, "twice")


@pytest.mark.parametrize(
    ("obs_set", "alternatives"),
    [
        ({"actuation.omega_rad_s": 12.0}, {"actuation.omega_rad_s": [10.0, 14.0]}),
        ({f"joints.*.{K}": 0.1}, {f"joints.0.{K}": [0.2, 0.3]}),
    ],
)
def test_set_and_alternatives_on_one_path_are_refused(obs_set, alternatives, tmp_path, no_runs):
    # on main the alternative silently replaced the observation's set: value
    obs = {**SPEED, "sigma_mm_s": 1.0, "set": obs_set}
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump({"observations": [obs], "alternatives": alternatives}))
    code, lines = _cli(
        "calibrate",
        "--targets",
        str(path),
        "--fit",
        "actuation.waveform.beta=0.5:20:log",
        "--out",
        str(tmp_path / "o"),
    )
    _refused(code, lines, "twice", "alternatives")


@pytest.mark.parametrize(
    ("fit", "field", "allowed"),
    [
        ("substrate.tangential.mu_inf=-1:1", "substrate.tangential.mu_inf", "0 <= value <= 10"),
        ("actuation.omega_rad_s=5:1e6:log", "actuation.omega_rad_s", "allowed"),
    ],
)
def test_fit_bounds_outside_the_config_range_are_refused_up_front(
    fit, field, allowed, tmp_path, no_runs
):
    # on main the initial value was checked only: the bounds were refused mid-fit
    code, lines = _cli(
        "calibrate",
        "--targets",
        str(_targets(tmp_path)),
        "--fit",
        fit,
        "--out",
        str(tmp_path / "o"),
    )
    low, high = fit.split("=")[1].split(":")[:2]
    _refused(code, lines, field, allowed, f"[{float(low):g}, {float(high):g}]")


# ----------------------------------------------------------------------------------- helpers
def _base() -> cfg.Experiment:
    return cfg.load_config(cfg.Experiment, SIMULATE)


def load_targets_doc(doc: dict, folder: Path):
    path = folder / "targets.yaml"
    path.write_text(yaml.safe_dump(doc))
    return load_targets(path)[0]


# ----------------------------------------------------------------------------------- reach
@pytest.mark.parametrize(
    ("bodies", "axis"),
    [
        # material names as body axes (a sweep --grid joints.0=pdms,flexible_80a ...)
        ([["pdms", 5, 4], ["flexible_80a", 5, 4]], "actuation.omega_rad_s"),
        # a tied joints.* parameter axis (sweep --grid 'joints.*.stiffness_N_m_per_rad=...')
        ([[3, 5, 4], [1, 5, 4]], f"joints.*.{K}"),
        # a per-joint field axis is a parameter, not a body axis
        ([[3, 5, 4], [1, 5, 4]], f"joints.0.{K}"),
    ],
)
def test_reach_reads_every_axis_of_the_path_grammar(bodies, axis, tmp_path):
    # on main: ValueError from int() on a material name or on "*.stiffness..." (a traceback)
    import pandas as pd

    rows = [
        {"point": n, "substrate": "cardboard", "status": "ok", "speed_mm_s": 10.0 + n + i,
         axis: value, **{f"joints.{j}": m for j, m in enumerate(body)}}
        for n, (value, body) in enumerate((v, b) for v in (0.5, 1.0) for b in bodies)
        for i in [bodies.index(body)]
    ]  # fmt: skip
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    pd.DataFrame(rows).to_parquet(sweep / "points.parquet")
    order = {"kind": "order", "substrate": "cardboard", "faster": bodies[1], "than": [bodies[0]]}
    targets = tmp_path / "t.yaml"
    targets.write_text(yaml.safe_dump({"observations": [{**order, "sigma_mm_s": 1.0}]}))
    code, lines = _cli("reach", str(sweep), "--targets", str(targets))
    assert code == 0, lines
    table = pd.read_parquet(sweep / "reach.parquet")
    assert list(table["holds"]) == [True, True] and list(table[axis]) == [0.5, 1.0]
