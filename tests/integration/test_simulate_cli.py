"""`undulate simulate` on the shipped default writes every promised file."""

from __future__ import annotations

import json

import pandas as pd
from typer.testing import CliRunner

from undulate.cli import app
from undulate.storage import read_parquet_metadata

from .helpers import FEW_PERIODS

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
    # acceptance: shipped defaults (cardboard, (3,5,4), absolute) crawl at 15-40 mm/s; the
    # status is the budget on the estimated remaining error of the speed
    assert 15.0 < m["speed_mm_s"] < 40.0
    inside = m["steady_error_mm_s"] <= max(1e-4 * m["steady_speed_mm_s"], 0.005)
    assert summary["status"] == ("ok" if inside else "not_converged")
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
    assert len(frame) == m["periods_integrated"] * 100 + 1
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
            "protocol.stop=fixed",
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
            *FEW_PERIODS,
            "--out",
            str(tmp_path / "seven"),
        ],
    )
    assert result.exit_code == 0, result.output
    frame = pd.read_parquet(tmp_path / "seven" / "trajectory.parquet")
    assert "theta7_rad" in frame.columns and "x_p7_m" in frame.columns


SHORT = FEW_PERIODS


def test_simulate_names_the_compile_only_when_the_kernel_cache_is_cold(tmp_path, monkeypatch):
    import undulate.physics
    from undulate.runs import COMPILE_MESSAGE

    runner = CliRunner()
    warm = runner.invoke(app, ["simulate", *SHORT, "--out", str(tmp_path / "warm")])
    assert warm.exit_code == 0, warm.output
    assert COMPILE_MESSAGE not in warm.output  # the cache of this tree is warm
    summary = json.loads((tmp_path / "warm" / "summary.json").read_text())
    assert summary["kernel_load_s"] >= 0 and summary["wall_time_s"] > 0
    # a cold cache (no compiled integrator for these sources): said once, on stderr
    monkeypatch.setattr(undulate.physics, "CACHE_DIR", tmp_path / "empty-cache")
    (tmp_path / "empty-cache").mkdir()
    assert undulate.physics.kernel_cached() is False
    cold = runner.invoke(app, ["simulate", *SHORT, "--out", str(tmp_path / "cold")])
    assert cold.exit_code == 0, cold.output
    assert cold.output.count(COMPILE_MESSAGE) == 1
    assert "kernel compiled in" in cold.output and "kernel compiled in" not in warm.output


def test_the_timed_run_leaves_the_kernel_load_out(tmp_path):
    """wall_time_s is the run's own: two runs of one config take about the same time, whatever
    the first one spent loading the kernel."""
    from undulate.config import CONFIG_ROOT
    from undulate.runs import run_simulation

    config = CONFIG_ROOT / "experiments" / "simulate.yaml"
    overrides = ["protocol.stop=fixed", "protocol.n_periods=4", "protocol.n_avg=2"]
    a = run_simulation(
        config_path=config, overrides=overrides, out_dir=tmp_path / "a", figures=False
    )
    b = run_simulation(
        config_path=config, overrides=overrides, out_dir=tmp_path / "b", figures=False
    )
    assert abs(a.wall_time_s - b.wall_time_s) < max(a.kernel_load_s, 0.5 * b.wall_time_s, 0.2)
