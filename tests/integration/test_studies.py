"""The design studies end to end on tiny problems: ``undulate sweep`` against the paper's named
sweeps, optimisations (determinism, resumption after SIGKILL, a 1-D optimum against a fine
scan), and the one-line errors of bad ``--grid``/``--vary`` specifications."""

from __future__ import annotations

import json
import os
import re
import signal
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from undulate import config as cfg
from undulate.studies.design import expand_all, parse_design_variable
from undulate.studies.optimize import Constraints, optimize
from undulate.sweeps.execution import ExecutionSettings
from undulate.sweeps.tables import comparable

from ..conftest import SIMULATE_YAML
from .helpers import SHORT, run_cli, start_cli

ONE = ExecutionSettings(n_jobs=1)

TIMINGS = ["wall_time_s", "integration_wall_s", "generation_wall_s"]


def _metrics(table: pd.DataFrame) -> pd.DataFrame:
    """What two sweeps must agree on: every measured column, timings aside."""
    keep = [
        c
        for c in comparable(table).columns
        if c not in ("point", "sweep_hash", "config_hash", "rank") and "." not in c
    ]
    return table[keep].sort_values(["combination", "omega_rad_s"]).reset_index(drop=True)


def test_sweep_matches_sweep_frequency_on_shared_points(tmp_path):
    code, out = run_cli(
        "sweep-frequency",
        *SHORT,
        "--set",
        "joint_sets=[[3, 5, 4], [3, 2, 4]]",
        "--set",
        "omega={start_rad_s: 10.0, stop_rad_s: 11.0, step_rad_s: 1.0}",
        "--substrate",
        "cardboard",
        "--out",
        str(tmp_path / "freq"),
    )
    assert code == 0, out
    code, out = run_cli(
        "sweep",
        *SHORT,
        "--grid",
        "joints.1=5,2",
        "--grid",
        "actuation.omega_rad_s=10:11:1",
        "--out",
        str(tmp_path / "fields"),
    )
    assert code == 0, out
    freq = pd.read_parquet(tmp_path / "freq" / "points.parquet")
    fields = pd.read_parquet(tmp_path / "fields" / "points.parquet")
    assert len(freq) == len(fields) == 4
    assert list(fields["joints.1"]) == [5, 5, 2, 2]
    assert list(fields["actuation.omega_rad_s"]) == [10, 11, 10, 11]
    pd.testing.assert_frame_equal(_metrics(freq), _metrics(fields[list(freq.columns)]))
    assert (tmp_path / "fields" / "heatmap_cardboard.png").is_file()
    summary = pd.read_parquet(tmp_path / "fields" / "summary.parquet")
    used = fields[fields["status"].isin(["ok", "not_converged"])]  # with their error bounds
    assert summary["n_used"].iloc[0] == len(used)
    if len(used):
        assert summary["best_speed_mm_s"].iloc[0] == used["speed_mm_s"].max()


def test_sweep_matches_sweep_stiffness_on_shared_points(tmp_path):
    code, out = run_cli(
        "sweep-stiffness",
        *SHORT,
        "--set",
        "materials=[4, 5]",
        "--substrate",
        "cardboard",
        "--out",
        str(tmp_path / "stiff"),
    )
    assert code == 0, out
    code, out = run_cli(
        "sweep",
        *SHORT,
        "--grid",
        "joints.0=4,5",
        "--grid",
        "joints.2=4,5",
        "--set",
        "joints.1=5",
        "--out",
        str(tmp_path / "fields"),
    )
    assert code == 0, out
    stiff = pd.read_parquet(tmp_path / "stiff" / "points.parquet")
    fields = pd.read_parquet(tmp_path / "fields" / "points.parquet")
    shared = stiff[stiff["k2_label"] == 5]
    assert len(shared) == len(fields) == 4
    assert "law_k1_le_k2_gt_k3" not in fields  # the stiffness kind's own column
    columns = [c for c in stiff.columns if c != "law_k1_le_k2_gt_k3"]
    pd.testing.assert_frame_equal(_metrics(shared[columns]), _metrics(fields[columns]))


def test_one_field_gives_a_line_plot(tmp_path):
    code, out = run_cli(
        "sweep",
        *SHORT,
        "--grid",
        "substrate.eps_m2_s2=log:1e-4:1e-2:3",
        "-s",
        "cardboard",
        "-s",
        "panel",
        "--out",
        str(tmp_path / "s"),
        "--n-jobs",
        "1",
    )
    assert code == 0, out
    table = pd.read_parquet(tmp_path / "s" / "points.parquet")
    assert list(table["substrate"]) == ["cardboard"] * 3 + ["panel"] * 3
    assert (tmp_path / "s" / "speed_vs_field.png").is_file()


BAD = [
    ("sweep", "--grid", "actuation.omega=1:2:1", "no such field"),
    ("sweep", "--grid", "actuation.omega_rad_s=20:10:1", "below the start"),
    ("sweep", "--grid", "substrate.eps_m2_s2=log:-1e-3:1e-2:4", "positive bounds"),
    ("sweep", "--grid", "joints.1=", "empty"),
    ("sweep", "--grid", "joints.1=,", "empty"),
    ("optimize", "--vary", "joints.9.stiffness_N_m_per_rad=1e-3:1:log", "no such field"),
    ("optimize", "--vary", "joints.0.stiffness_N_m_per_rad=1:1e-3:log", "lower bound"),
    ("optimize", "--vary", "joints.0.stiffness_N_m_per_rad=-1:1:log", "positive bounds"),
    ("optimize", "--vary", "joints.0=", "empty"),
    ("optimize", "--vary", "joints.0.stiffness_N_m_per_rad=1e-12:1:log", "refused"),
    ("sensitivity", "--vary", "substrate.eps_m2_s2=1e-2:1e-3", "lower bound"),
    ("sensitivity", "--vary", "substrate.nothing=0:1", "no such field"),
]


@pytest.mark.parametrize(("command", "option", "spec", "says"), BAD)
def test_bad_specifications_are_one_line_exit_2(command, option, spec, says, tmp_path):
    code, output = run_cli(command, option, spec, "--out", str(tmp_path / "o"))
    assert code == 2, output
    lines = [line for line in output.splitlines() if line.strip()]
    assert lines[0].startswith("error: ") and says in lines[0], output
    if "refused" not in says:
        assert len(lines) == 1, output
    assert not (tmp_path / "o" / "points").exists()  # nothing ran


# ----------------------------------------------------------------------------- optimisation
def _base(*overrides: str) -> cfg.Experiment:
    return cfg.load_config(
        cfg.Experiment,
        SIMULATE_YAML,
        [
            "protocol.stop=fixed",
            "protocol.n_periods=4",
            "protocol.n_avg=2",
            "protocol.samples_per_period=25",
            *overrides,
        ],
    )


def _variables(base: cfg.Experiment, *texts: str) -> list:
    return expand_all([parse_design_variable(t) for t in texts], base.model_dump(mode="json"))


def _trials(out: Path) -> pd.DataFrame:
    t = pd.read_parquet(out / "trials.parquet")
    return t.drop(columns=[c for c in TIMINGS if c in t])


LOOSE = Constraints(converged_only=False)


@pytest.mark.parametrize("objective", ["speed", "pareto"])
def test_optimisation_is_deterministic_given_a_seed(objective, tmp_path):
    base = _base()
    variables = _variables(base, "joints.0.stiffness_N_m_per_rad=1e-3:1:log", "joints.2=1,3,5")
    kwargs = dict(
        base=base,
        variables=variables,
        objective=objective,
        budget=12,
        popsize=6,
        seed=3,
        constraints=LOOSE,
        snap_materials=False,
        tight_check=False,
        figures=False,
    )
    a = optimize(**kwargs, out_dir=tmp_path / "a", execution=ExecutionSettings(n_jobs=2))
    b = optimize(**kwargs, out_dir=tmp_path / "b", execution=ONE)
    pd.testing.assert_frame_equal(_trials(tmp_path / "a"), _trials(tmp_path / "b"))
    assert len(a.trials) == 12 and list(a.trials["generation"]) == [0] * 6 + [1] * 6
    assert a.best["optima"] == b.best["optima"]
    assert set(a.trials["joints.2"]) <= {1, 3, 5}
    optimize(**{**kwargs, "seed": 4}, out_dir=tmp_path / "c", execution=ONE)
    assert not _trials(tmp_path / "c")["joints.0.stiffness_N_m_per_rad"].equals(
        _trials(tmp_path / "a")["joints.0.stiffness_N_m_per_rad"]
    )


def test_stopped_optimisation_resumes_to_the_same_result(tmp_path):
    base = _base()
    variables = _variables(base, "joints.*.stiffness_N_m_per_rad=1e-3:1:log")
    kwargs = dict(
        base=base,
        variables=variables,
        budget=18,
        popsize=6,
        seed=1,
        constraints=LOOSE,
        snap_materials=False,
        tight_check=False,
        figures=False,
        execution=ONE,
    )
    whole = optimize(**kwargs, out_dir=tmp_path / "whole")
    part = optimize(**kwargs, out_dir=tmp_path / "part", stop_after_generations=1)
    assert part.n_generations == 1 and not part.best
    # a point computed but its generation never finished: the resumed run reuses it
    assert json.loads((tmp_path / "part" / "checkpoint.json").read_text())["generation"] == 1
    rest = optimize(**kwargs, out_dir=tmp_path / "part")
    pd.testing.assert_frame_equal(_trials(tmp_path / "whole"), _trials(tmp_path / "part"))
    assert rest.best["optima"] == whole.best["optima"]


def test_sigkill_mid_optimisation_resumes_to_the_same_result(tmp_path):
    args = [
        "optimize",
        *SHORT,
        "--vary",
        "joints.*.stiffness_N_m_per_rad=1e-3:1:log",
        "--budget",
        "48",
        "--popsize",
        "6",
        "--seed",
        "2",
        "--allow-unconverged",
        "--no-snap",
        "--n-jobs",
        "1",
    ]
    code, output = run_cli(*args, "--out", str(tmp_path / "whole"))
    assert code == 0, output
    killed = tmp_path / "killed"
    proc = start_cli(*args, "--out", str(killed))
    deadline = time.time() + 120
    while time.time() < deadline and not (killed / "checkpoint.json").is_file():
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (killed / "checkpoint.json").is_file() and not (killed / "best.json").exists()
    code, output = run_cli(*args, "--out", str(killed))
    assert code == 0, output
    pd.testing.assert_frame_equal(_trials(tmp_path / "whole"), _trials(killed))
    whole = (tmp_path / "whole" / "best.json").read_text()
    assert '"optima"' in whole

    a, b = (
        json.loads(p.read_text()) for p in (tmp_path / "whole" / "best.json", killed / "best.json")
    )
    assert a["optima"] == b["optima"]


def test_one_free_joint_optimum_lies_in_the_bracket_of_a_fine_scan(tmp_path):
    """CMA-ES on the head-side joint's stiffness alone lands between the neighbours of the best
    point of a fine log scan over the same range."""
    short = [
        "--set",
        "protocol.stop=fixed",
        "--set",
        "protocol.n_periods=8",
        "--set",
        "protocol.n_avg=2",
        "--set",
        "protocol.samples_per_period=25",
    ]
    code, out = run_cli(
        "sweep",
        *short,
        "--grid",
        "joints.2.stiffness_N_m_per_rad=log:1e-3:1:25",
        "--out",
        str(tmp_path / "scan"),
        "--n-jobs",
        "1",
    )
    assert code == 0, out
    scan = pd.read_parquet(tmp_path / "scan" / "points.parquet")
    k = scan["joints.2.stiffness_N_m_per_rad"].to_numpy()
    i = int(np.argmax(scan["speed_mm_s"].to_numpy()))
    assert 0 < i < len(k) - 1, "the scan's best is at an end: no bracket"
    base = _base("protocol.stop=fixed", "protocol.n_periods=8")
    result = optimize(
        base=base,
        variables=_variables(base, "joints.2.stiffness_N_m_per_rad=1e-3:1:log"),
        budget=36,
        popsize=6,
        seed=0,
        constraints=LOOSE,
        snap_materials=False,
        tight_check=False,
        figures=False,
        out_dir=tmp_path / "opt",
        execution=ONE,
    )
    best = result.best["optima"][0]
    assert k[i - 1] <= best["values"]["joints.2.stiffness_N_m_per_rad"] <= k[i + 1]
    assert best["speed_mm_s"] >= scan["speed_mm_s"].iloc[i - 1]


def test_sensitivity_of_runs_through_the_point_store(tmp_path):
    args = [
        "sensitivity",
        *SHORT,
        "--vary",
        "substrate.tangential.mu0=0.02:0.04",
        "--vary",
        "actuation.waveform.beta=1.5:6:log",
        "--samples",
        "2",
        "--n-jobs",
        "1",
        "--output",
        "speed_mm_s",
        "--out",
        str(tmp_path / "s"),
    ]
    code, output = run_cli(*args)
    assert code == 0, output
    assert "ranking by mu_star" in output
    # progress: each phase, and the runs done of those to compute with an ETA
    for line in (
        "sensitivity: running 6 samples (2 trajectories of 3 runs; stored runs are reused)",
        "sensitivity: 6 samples run;",
        "sensitivity: analysing speed_mm_s (1000 bootstrap resamples);",
        "sensitivity: writing the tables and the bar chart;",
    ):
        assert line in output, output
    assert re.search(r"6/6 points, 0 failed, \d+ s elapsed, ETA 0 s", output), output
    indices = pd.read_parquet(tmp_path / "s" / "indices.parquet")
    assert set(indices["parameter"]) == {"substrate.tangential.mu0", "actuation.waveform.beta"}
    samples = pd.read_parquet(tmp_path / "s" / "samples.parquet")
    assert len(samples) == 2 * 3 and samples["status"].notna().all()
    assert len(list((tmp_path / "s" / "points").glob("*.run"))) == len(set(samples["config_hash"]))
    code, again = run_cli(*args)  # every run is stored: the same indices again
    assert code == 0, again
    pd.testing.assert_frame_equal(indices, pd.read_parquet(tmp_path / "s" / "indices.parquet"))


def test_a_grid_point_at_the_defaults_is_the_simulate_run(tmp_path):
    code, out = run_cli("simulate", *SHORT, "--out", str(tmp_path / "sim"))
    assert code == 0, out
    code, out = run_cli(
        "sweep",
        *SHORT,
        "--grid",
        "actuation.omega_rad_s=15.7,10",
        "--n-jobs",
        "1",
        "--out",
        str(tmp_path / "s"),
    )
    assert code == 0, out

    summary = json.loads((tmp_path / "sim" / "summary.json").read_text())
    row = pd.read_parquet(tmp_path / "s" / "points.parquet").iloc[0]
    assert row["config_hash"] == summary["config_hash"]
    assert row["speed_mm_s"] == summary["metrics"]["speed_mm_s"]
    assert row["cost_of_transport"] == summary["metrics"]["cost_of_transport"]
