"""Sizes are bounded before any work starts: a study too large to run, a grid counted before it
is built, an animation too large to draw, a bench file of too many specimens, and a file that
is a FIFO or a device (it would hang or fill memory) are each one error line, exit 2.

Before the fix each of these ran, allocated without bound or hung (issue 22)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pandas as pd
import pytest

from undulate.config import limits

from .support import SHORT, files, refused

ROOT = Path(__file__).resolve().parents[2]
INPUTS = {"targets.yaml", "cantilever.csv"}  # the files the tests themselves write
VARY = ["--vary", "joints.0.stiffness_N_m_per_rad=1e-3:1:log"]
TARGETS = """observations:
  - {kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 10.0, sigma_mm_s: 1.0}
parameters:
  - {name: mu_t, paths: [substrate.tangential.mu_inf], low: 0.02, high: 0.2, scale: log}
"""


@pytest.fixture()
def folder(tmp_path, monkeypatch):
    """The working directory: every default output folder lands here, and the test checks
    that a refusal wrote nothing at all."""
    monkeypatch.chdir(tmp_path)
    yield tmp_path
    written = {p.name for p in files(tmp_path)} - INPUTS
    assert not written, f"a refused command wrote {sorted(written)}"


def _targets(folder: Path, text: str = TARGETS) -> Path:
    path = folder / "targets.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "args,says",
    [
        (["optimize", *VARY, "--popsize", "10000000"], "--popsize"),
        (["optimize", *VARY, "--budget", "2000000000"], "--budget"),
        (["optimize", *VARY, "--seed", str(2**40)], "--seed"),
        (["sensitivity", *VARY, "-n", "1000000"], "--samples"),
        (["sensitivity", *VARY, "--method", "sobol", "-n", str(2**30)], "--samples"),
        (["sensitivity", *VARY, "--seed", str(2**33)], "--seed"),
        (["sweep", "--grid", "actuation.omega_rad_s=log:1:1000:1000000000"], "1000000000"),
        (["sweep", "--grid", "gravity_m_s2=1:2:1e-320"], "too close to zero"),
        (["sweep", "--grid", "gravity_m_s2=log:1e-320:1:4"], "too close to zero"),
        (["sweep", "--grid", "gravity_m_s2=0:1e300:1e-299"], "more than 10000"),
    ],
)
def test_a_study_too_large_is_refused_before_it_starts(folder, args, says):
    line = refused(*args, *SHORT, "--out", folder / "out")
    assert says in line


@pytest.mark.parametrize(
    "extra,says",
    [
        (["--n-starts", "1000000000"], "--n-starts"),
        (["--profile-points", "1000000000"], "--profile-points"),
        (["--seed", "-5"], "--seed"),
        (["--profile-se", ""], "--profile-se"),
        (["--profile-se", "inf"], "--profile-se"),
        (["--profile-se", "2,nan"], "--profile-se"),
        (["--profile-se", "1e300"], "--profile-se"),
    ],
)
def test_calibrate_bounds_every_count_and_multiple(folder, extra, says):
    line = refused("calibrate", "--targets", _targets(folder), *SHORT, *extra)
    assert says in line


def test_calibrate_counts_the_alternatives_before_building_them(folder):
    values = ", ".join(str(0.05 + 0.001 * i) for i in range(200))
    text = (
        TARGETS
        + "alternatives:\n"
        + "".join(
            f"  {p}: [{values}]\n"
            for p in ("substrate.normal.mu_inf", "gravity_m_s2", "actuation.omega_rad_s")
        )
    )
    line = refused("calibrate", "--targets", _targets(folder, text), *SHORT)
    assert "8000000 combinations" in line


def _fake_run(folder: Path, drop: str | None = None) -> Path:
    run = folder / "run"
    run.mkdir()
    n = 3
    cols = {"time_s": [0.0, 0.1, 0.2], "x_com_m": [0.0] * 3, "y_com_m": [0.0] * 3}
    for i in range(n):
        cols[f"x_c{i}_m"] = [0.0] * 3
    for j in range(n + 1):
        cols[f"x_p{j}_m"] = [0.01 * j] * 3
        cols[f"y_p{j}_m"] = [0.0] * 3
    if drop:
        del cols[drop]
    pd.DataFrame(cols).to_parquet(run / "trajectory.parquet")
    (run / "summary.json").write_text(json.dumps({"metrics": {"period_s": 1.0, "speed_mm_s": 1}}))
    return run


@pytest.mark.parametrize(
    "extra,says",
    [
        (["--frames", "100000"], "100000 frames"),
        (["--width", "100000"], "100000 x"),
        (["--height", "100000"], "x 100000 px"),
        (["--fps", "100000"], "100000 fps"),
    ],
)
def test_animate_refuses_an_animation_too_large_to_draw(tmp_path, extra, says):
    run = _fake_run(tmp_path)
    before = files(tmp_path)
    line = refused("animate", run, *extra)
    assert says in line
    assert files(tmp_path) == before


def test_animate_refuses_a_trajectory_missing_a_column(tmp_path):
    run = _fake_run(tmp_path, drop="y_p2_m")
    before = files(tmp_path)
    line = refused("animate", run)
    assert "y_p2_m" in line
    assert files(tmp_path) == before


def test_characterize_refuses_thirty_thousand_one_row_specimens(folder):
    rows = "".join(f"{0.01 * (i % 7 + 1)},{0.001 * (i % 7 + 1)},s{i}\n" for i in range(30_000))
    data = folder / "cantilever.csv"
    data.write_text("force_N,deflection_m,specimen\n" + rows)
    line = refused("characterize", "stiffness", data, "--length", "0.03", "--out", folder / "o")
    assert "30000 specimens" in line and str(limits.MAX_SPECIMENS) in line


# ------------------------------------------------------------------ files that never end
def _special(folder: Path, kind: str) -> Path:
    if kind == "fifo":
        path = folder / "pipe.yaml"
        os.mkfifo(path)  # no writer: a plain open() would wait for ever
        return path
    path = folder / "zero.yaml"
    path.symlink_to("/dev/zero")  # endless NUL bytes
    return path


def _report_studies(folder: Path) -> Path:
    studies = folder / "studies"
    studies.mkdir()
    return studies


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_show_refuses_a_fifo_or_a_device_in_a_run_folder(tmp_path, kind):
    run = _fake_run(tmp_path)
    (run / "summary.json").unlink()
    fake = _special(tmp_path, kind)
    (run / "summary.json").symlink_to(fake)
    line = refused("show", run)
    assert "summary.json" in line and "regular file" in line


@pytest.mark.parametrize("kind", ["fifo", "device"])
@pytest.mark.parametrize(
    "command",
    [
        lambda f, p: ["simulate", "--config", p, "--out", f / "run"],
        lambda f, p: ["simulate", "--set", f"substrate={p}", "--out", f / "run"],
        lambda f, p: ["sweep-stiffness", "--config", p, "--out", f / "out"],
        lambda f, p: ["calibrate", "--targets", p, "--out", f / "out"],
        lambda f, p: ["reach", f / "sweep", "--targets", p],
        lambda f, p: ["reproduce", "--studies", p, "--out", f / "out"],
        lambda f, p: ["report", "--studies", f / "studies", "--check", p, "--out", f / "r"],
        lambda f, p: ["report", "--studies", f / "studies", "--update-readme", p, "--out", f / "r"],
        lambda f, p: ["characterize", "stiffness", p, "--length", "0.03", "--out", f / "o"],
    ],
    ids=[
        "simulate-config",
        "simulate-substrate",
        "sweep-config",
        "calibrate-targets",
        "reach-targets",
        "reproduce-studies",
        "report-check",
        "report-update-readme",
        "characterize-data",
    ],
)
def test_a_fifo_or_a_device_as_a_file_is_refused(tmp_path, kind, command):
    path = _special(tmp_path, kind)
    (tmp_path / "sweep").mkdir()
    _report_studies(tmp_path)
    (tmp_path / "studies" / "reproduce.json").write_text("{}")
    before = files(tmp_path)
    refused(*command(tmp_path, path))
    assert files(tmp_path) == before
