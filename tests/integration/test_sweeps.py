"""Sweeps on small grids: schema, worker independence, failed points, resumption, figures, lock."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from undulate import sweeps
from undulate.errors import IntegrationError, StorageError

from .helpers import SHORT, run_cli, settling, start_cli, wait_for_points

ROOT = Path(__file__).resolve().parents[2]
SMALL_STIFFNESS = [
    *settling(0.1),  # all 8 converged
    "--set",
    "materials=[1, 5]",
    "--substrate",
    "cardboard",
]  # 2 x 2 x 2 = 8 points


def stiffness(out: Path, *extra: str, n_jobs: int = 2) -> pd.DataFrame:
    code, output = run_cli(
        "sweep-stiffness", *SMALL_STIFFNESS, "--n-jobs", str(n_jobs), "--out", str(out), *extra
    )
    assert code == 0, output
    return pd.read_parquet(out / "points.parquet")


@pytest.fixture(scope="module")
def reference_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ref") / "sweep"
    stiffness(out, n_jobs=1)
    return out


@pytest.fixture(scope="module")
def reference_table(reference_dir) -> pd.DataFrame:
    return pd.read_parquet(reference_dir / "points.parquet")


def test_table_schema_and_units(reference_table, reference_dir):
    t = reference_table
    assert len(t) == 8 and list(t["point"]) == list(range(8))
    for col in (
        "substrate",
        "k1_label",
        "k2_stiffness_N_m_per_rad",
        "k3_material",
        "speed_mm_s",
        "net_speed_mm_s",
        "drift_rad",
        "amplitude_link1_mm",
        "wavelength_mm",
        "froude",
        "tau_mean_abs_N_m",
        "power_mean_positive_W",
        "cost_of_transport",
        "status",
        "message",
        "n_rhs_evals",
        "wall_time_s",
        "config_hash",
        "rank",
        "law_k1_le_k2_gt_k3",
        "integrator",
    ):
        assert col in t.columns, col
    assert set(t["status"]) <= {"ok", "not_converged", "failed"}
    assert t["config_hash"].is_unique
    # ranks order every finished point; failed ones get none
    done = t["status"].isin(["ok", "not_converged"])
    assert sorted(t.loc[done, "rank"]) == list(range(1, done.sum() + 1))
    assert t.loc[~done, "rank"].isna().all()
    assert t.loc[t["combination"] == "(1,5,1)", "law_k1_le_k2_gt_k3"].item()
    assert not t.loc[t["combination"] == "(5,5,5)", "law_k1_le_k2_gt_k3"].item()
    from undulate.storage import read_parquet_metadata

    meta = read_parquet_metadata(reference_dir / "points.parquet")
    assert (
        meta["units"]["speed_mm_s"] == "mm/s"
        and meta["units"]["k1_stiffness_N_m_per_rad"] == "N m/rad"
    )
    assert meta["units"]["froude"] == "1" and meta["sweep_hash"] == t["sweep_hash"].iloc[0]


def test_summary_table(reference_table, reference_dir):
    out = reference_dir
    summary = pd.read_parquet(out / "summary.parquet")
    t = reference_table
    valid = t[t["status"].isin(["ok", "not_converged"])]  # every finished point, with its bound
    best = valid.loc[valid["speed_mm_s"].idxmax()]
    row = summary.iloc[0]
    assert row["n_used"] == len(valid) and row["n_left_out"] == len(t) - len(valid)
    assert row["optimum"] == best["combination"] and row["optimum_speed_mm_s"] == best["speed_mm_s"]
    uniform = valid[valid["combination"].isin(["(1,1,1)", "(5,5,5)"])]
    assert row["best_uniform_speed_mm_s"] == uniform["speed_mm_s"].max()
    assert row["gain_over_uniform_pct"] == pytest.approx(
        100 * (row["optimum_speed_mm_s"] / row["best_uniform_speed_mm_s"] - 1)
    )
    for name in ("ranking_cardboard.png", "heatmaps_cardboard.png", "uniform.png"):
        assert (out / name).stat().st_size > 10_000


def test_n_jobs_does_not_change_the_table(reference_table, tmp_path):
    parallel = stiffness(tmp_path / "par", n_jobs=2)
    pd.testing.assert_frame_equal(sweeps.comparable(parallel), sweeps.comparable(reference_table))


def test_rerun_is_instant_and_identical(reference_table, tmp_path):
    out = tmp_path / "again"
    first = stiffness(out, n_jobs=1)
    start = time.perf_counter()
    code, output = run_cli("sweep-stiffness", *SMALL_STIFFNESS, "--out", str(out))
    assert code == 0 and "computed 0, reused 8" in output
    assert time.perf_counter() - start < 5.0
    pd.testing.assert_frame_equal(
        sweeps.comparable(pd.read_parquet(out / "points.parquet")), sweeps.comparable(first)
    )


def test_failing_point_becomes_a_row(monkeypatch, tmp_path):
    execution = sweeps.execution  # run_point runs in this process for n_jobs=1
    original = execution.simulate

    def flaky(exp):
        if [m.label for m in exp.joints] == [5, 1, 5]:
            raise IntegrationError("solver failed (DOP853): deliberately broken point")
        return original(exp)

    monkeypatch.setattr(execution, "simulate", flaky)
    code, output = run_cli(
        "sweep-stiffness", *SMALL_STIFFNESS, "--n-jobs", "1", "--out", str(tmp_path / "f")
    )
    assert code == 3 and "1 of 8 points failed" in output and "Traceback" not in output
    t = pd.read_parquet(tmp_path / "f" / "points.parquet")
    bad = t[t["combination"] == "(5,1,5)"].iloc[0]
    assert (
        bad["status"] == "failed"
        and "deliberately broken" in bad["message"]
        and pd.isna(bad["speed_mm_s"])
    )
    assert (t["status"] != "failed").sum() == 7


def test_time_limit_fails_points_and_the_sweep_completes(tmp_path):
    code, output = run_cli(
        "sweep-stiffness",
        *SMALL_STIFFNESS,
        "--set",
        "solver.max_wall_s=0.0001",
        "--set",
        "protocol.stop=fixed",
        "--set",
        "protocol.n_periods=400",
        "--n-jobs",
        "1",
        "--out",
        str(tmp_path / "t"),
    )
    assert code == 3 and "8 of 8 points failed" in output
    t = pd.read_parquet(tmp_path / "t" / "points.parquet")
    assert (t["status"] == "failed").all() and t["message"].str.contains("time limit").all()


def test_time_limit_counts_integration_only(tmp_path):
    """Each worker's first point used to pay for loading the compiled kernels (about 0.5 s)
    inside its time limit and failed "at t = 0 s" with 2 workers, not with 1. Fresh processes
    (the command line), so no worker is warm from an earlier test; a point integrates in about
    0.015 s, ten times under the limit."""
    tables = {}
    for n_jobs in (1, 2):
        out = tmp_path / f"j{n_jobs}"
        args = [*SHORT, "--set", "materials=[1, 5]", "--substrate", "cardboard"]
        args += ["--set", "body.n_links=3", "--set", "solver.max_wall_s=0.15"]
        args += ["--n-jobs", str(n_jobs)]  # 2 points: with 2 workers, each is a worker's first
        proc = subprocess.run(
            [sys.executable, "-m", "undulate.cli", "sweep-stiffness", *args, "--out", str(out)],
            check=False,
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == 0, proc.stdout + proc.stderr
        tables[n_jobs] = pd.read_parquet(out / "points.parquet")
    assert (tables[2]["status"] != "failed").all()
    pd.testing.assert_frame_equal(sweeps.comparable(tables[2]), sweeps.comparable(tables[1]))


def test_killed_sweep_resumes_to_the_same_table(tmp_path):
    out = tmp_path / "killed"
    sweep = ["sweep-stiffness", *SHORT, "--set", "materials=[1, 3, 5]", "--substrate", "cardboard"]
    sweep += ["--n-jobs", "2"]
    proc = start_cli(*sweep, "--out", str(out))
    wait_for_points(out, 3)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    stored = list((out / "points").glob("*.run"))
    assert 3 <= len(stored) < 27, "the kill must land mid-run"
    assert not (out / "points.parquet").exists()
    store = sweeps.RunCache(out / "points")
    for f in stored:  # nothing visible is half-written (a write in flight stays a hidden temporary)
        store.read(f.name.removesuffix(".run"), n_links=5)  # BadRun if it were

    code, output = run_cli(*sweep, "--out", str(out))
    assert code == 0, output
    assert f"reused {len(stored)}" in output
    assert not list(out.rglob(".*.tmp")), "the resumed sweep removes temporaries of the killed one"
    resumed = pd.read_parquet(out / "points.parquet")
    code, _ = run_cli(*sweep, "--out", str(tmp_path / "clean"))
    clean = pd.read_parquet(tmp_path / "clean" / "points.parquet")
    pd.testing.assert_frame_equal(sweeps.comparable(resumed), sweeps.comparable(clean))


def test_second_sweep_on_the_same_folder_is_refused(tmp_path):
    out = tmp_path / "locked"
    out.mkdir()
    with sweeps.folder_lock(out):
        code, output = run_cli("sweep-stiffness", *SMALL_STIFFNESS, "--out", str(out))
    assert code == 2 and "another undulate sweep" in output and "Traceback" not in output
    with pytest.raises(StorageError), sweeps.folder_lock(out), sweeps.folder_lock(out):
        pass


def test_frequency_sweep_small_grid(tmp_path):
    out = tmp_path / "freq"
    code, output = run_cli(
        "sweep-frequency",
        *SHORT,
        "--set",
        "omega={start_rad_s: 10.0, stop_rad_s: 20.0, step_rad_s: 5.0}",
        "--set",
        "joint_sets=[[3, 5, 4], [1, 1, 1]]",
        "--substrate",
        "panel",
        "--out",
        str(out),
    )
    assert code == 0, output
    t = pd.read_parquet(out / "points.parquet")
    assert len(t) == 6 and sorted(set(t["omega_rad_s"])) == [10.0, 15.0, 20.0]
    # runs scale with periods: every point integrates the same number of drive periods
    assert (t["period_s"] * 4).round(12).tolist() == (
        4 * 2 * 3.141592653589793 / t["omega_rad_s"]
    ).round(12).tolist()
    peaks = pd.read_parquet(out / "peaks.parquet")
    assert list(peaks.columns) == [
        "substrate",
        "combination",
        "body_hash",
        "omega_rad_s",
        "speed_mm_s",
        "error_mm_s",
        "prominence_mm_s",
        "is_curve_maximum",
        "decided",
        "maximum_decided",
        "neighbours_adjacent",
        "n_curve_points",
        "n_unsettled",
        "n_left_out",
    ]
    for _, pk in peaks.iterrows():  # a peak is higher than both neighbours on its curve
        finished = t["status"].isin(["ok", "not_converged"])
        on_curve = (t["body_hash"] == pk["body_hash"]) & finished
        curve = t[on_curve].sort_values("omega_rad_s").reset_index()
        i = curve.index[curve["omega_rad_s"] == pk["omega_rad_s"]][0]
        assert curve["speed_mm_s"][i] > max(curve["speed_mm_s"][i - 1], curve["speed_mm_s"][i + 1])
    assert (out / "speed_vs_omega.png").stat().st_size > 10_000


def test_unknown_substrate_option_is_a_clean_error(tmp_path):
    code, output = run_cli(
        "sweep-stiffness", "--substrate", "granite", "--out", str(tmp_path / "x")
    )
    assert code == 2 and "granite" in output and "allowed: cardboard, cloth, panel, pomc" in output


def test_a_grid_too_big_for_memory_is_refused_before_it_is_built(monkeypatch):
    """4 substrates x 5 materials over 5 joints: 12500 points of about 7 KB each (88 MB), with
    50 MB available. It used to build every point description first (25 GB near the limit)."""
    monkeypatch.setattr(sweeps.grid, "available_memory_bytes", lambda: 50_000_000)

    def no_work(**kwargs):
        raise AssertionError("the sweep started")

    monkeypatch.setattr(sweeps.runner, "run_sweep", no_work)
    start = time.perf_counter()
    code, output = run_cli("sweep-stiffness", "--set", "body.n_links=7", "--out", "unused")
    elapsed = time.perf_counter() - start
    assert code == 2 and "Traceback" not in output, output
    (line,) = output.strip().splitlines()
    assert line.startswith("error: the grid has 12500 points") and "of the 50 MB available" in line
    estimate_mb = float(line.split("about ")[1].split(" MB")[0])
    assert 50 < estimate_mb < 200, line
    assert elapsed < 2.0
