"""`undulate simulate` on the shipped default writes every promised file."""

from __future__ import annotations

import json

import pandas as pd
from typer.testing import CliRunner

from undulate.cli import app
from undulate.storage import read_parquet_metadata

EXPECTED_FILES = {
    "trajectory.parquet",
    "summary.json",
    "config.resolved.yaml",
    "provenance.json",
    "paths.png",
    "snapshots.png",
    "joints_torque.png",
}


def test_simulate_default_writes_every_file(tmp_path):
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["simulate", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert {p.name for p in out.iterdir()} >= EXPECTED_FILES
    assert "mm/s" in result.output and str(out) in result.output

    summary = json.loads((out / "summary.json").read_text())
    m = summary["metrics"]
    # acceptance: shipped defaults (cardboard, (3,5,4), absolute) crawl at 15-40 mm/s,
    # converged to 1 %
    assert 15.0 < m["speed_mm_s"] < 40.0
    assert m["convergence_rel_change"] < 0.01 and summary["status"] == "ok"
    assert summary["units"]["speed_mm_s"] == "mm/s"
    assert len(m["link_amplitudes_mm"]) == 5

    frame = pd.read_parquet(out / "trajectory.parquet")
    for col in (
        "time_s",
        "u1_m",
        "theta5_rad",
        "dtheta1_rad_s",
        "x_c3_m",
        "x_com_m",
        "y_com_m",
        "tau_N_m",
    ):
        assert col in frame.columns
    assert len(frame) == 20 * 100 + 1
    meta = read_parquet_metadata(out / "trajectory.parquet")
    assert (
        meta["config_hash"] == summary["config_hash"]
        and meta["integrator"] == summary["integrator"]
    )
    assert meta["units"]["tau_N_m"] == "N m" and meta["units"]["dtheta1_rad_s"] == "rad/s"

    prov = json.loads((out / "provenance.json").read_text())
    assert prov["config_hash"] == summary["config_hash"] and prov["versions"]["numba"]


def test_simulate_reports_failed_integration_cleanly(tmp_path):
    result = CliRunner().invoke(
        app,
        [
            "simulate",
            "--out",
            str(tmp_path / "r"),
            "--set",
            "solver.max_wall_s=0.001",
            "--set",
            "protocol.n_periods=200",
        ],
    )
    assert result.exit_code == 1
    assert "time limit" in result.output and "Traceback" not in result.output


def test_shipped_example_experiment_runs(tmp_path):
    from pathlib import Path

    example = Path(__file__).resolve().parents[2] / "examples" / "experiments" / "seven_links.yaml"
    result = CliRunner().invoke(
        app,
        [
            "simulate",
            "--config",
            str(example),
            "--set",
            "protocol.n_periods=4",
            "--set",
            "protocol.n_avg=2",
            "--out",
            str(tmp_path / "seven"),
        ],
    )
    assert result.exit_code == 0, result.output
    frame = pd.read_parquet(tmp_path / "seven" / "trajectory.parquet")
    assert "theta7_rad" in frame.columns and "x_p7_m" in frame.columns
