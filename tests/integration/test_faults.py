"""Faults: SIGTERM mid-sweep, unwritable and full output folders."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
from typer.testing import CliRunner

from undulate import storage, sweeps
from undulate.cli import app

ROOT = Path(__file__).resolve().parents[2]
ARGS = [
    "sweep-stiffness",
    "--set",
    "protocol.n_periods=4",
    "--set",
    "protocol.n_avg=2",
    "--set",
    "protocol.samples_per_period=25",
    "--set",
    "materials=[1, 3, 5]",
    "--substrate",
    "cardboard",
]


def test_sigterm_keeps_finished_points_and_says_how_to_resume(tmp_path):
    out = tmp_path / "term"
    proc = subprocess.Popen(
        [sys.executable, "-m", "undulate.cli", *ARGS, "--n-jobs", "2", "--out", str(out)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    deadline = time.time() + 120
    while time.time() < deadline and len(list((out / "points").glob("*.json"))) < 3:
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    output, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130, output
    assert "run the same command again to resume" in output and "Traceback" not in output
    kept = len(list((out / "points").glob("*.json")))
    assert 3 <= kept < 27
    result = CliRunner().invoke(app, [*ARGS, "--n-jobs", "2", "--out", str(out)])
    assert result.exit_code == 0 and f"reused {kept}" in result.output
    assert len(pd.read_parquet(out / "points.parquet")) == 27


def test_unwritable_output_is_refused_before_any_work(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    for command in (["simulate"], ARGS):
        result = CliRunner().invoke(app, [*command, "--out", str(blocker / "run")])
        assert result.exit_code == 2, result.output
        assert "a_file is a file, not a folder" in result.output
        assert "Traceback" not in result.output


def test_full_disk_at_the_table_write_leaves_no_corrupt_table(tmp_path, monkeypatch):
    out = tmp_path / "full"
    real_replace = os.replace

    def replace(src, dst):
        if Path(dst).name == "points.parquet":
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_replace(src, dst)

    monkeypatch.setattr(storage.os, "replace", replace)
    result = CliRunner().invoke(
        app, [*ARGS, "--set", "materials=[1, 5]", "--n-jobs", "1", "--out", str(out)]
    )
    assert result.exit_code == 2 and "No space left on device" in result.output
    assert not (out / "points.parquet").exists()
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]
    assert len(list((out / "points").glob("*.json"))) == 8  # the computed points survive
    monkeypatch.setattr(storage.os, "replace", real_replace)
    result = CliRunner().invoke(
        app, [*ARGS, "--set", "materials=[1, 5]", "--n-jobs", "1", "--out", str(out)]
    )
    assert result.exit_code == 0 and "computed 0, reused 8" in result.output
    assert len(sweeps.comparable(pd.read_parquet(out / "points.parquet"))) == 8


def test_second_sweep_process_on_a_running_folder_is_refused(tmp_path):
    out = tmp_path / "busy"
    slow = [
        "--set",
        "protocol.n_periods=60",
    ]  # about 0.2 s a point: still running when the second comes
    proc = subprocess.Popen(
        [sys.executable, "-m", "undulate.cli", *ARGS, *slow, "--n-jobs", "1", "--out", str(out)],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not list((out / "points").glob("*.json")):
            time.sleep(0.02)
        assert proc.poll() is None, "the first sweep must still be running"
        result = CliRunner().invoke(app, [*ARGS, "--out", str(out)])
        assert result.exit_code == 2, result.output
        assert (
            f"another undulate sweep (pid {proc.pid})" in result.output
            and "Traceback" not in result.output
        )
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    # the lock dies with its process: a later sweep takes the folder and resumes
    result = CliRunner().invoke(app, [*ARGS, "--n-jobs", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
