"""Faults: interrupts at any moment, a killed parent, unwritable and full output folders."""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from undulate import storage, sweeps
from undulate.cli import app

from .helpers import SMALL_SWEEP, start_cli, wait_for_points

ROOT = Path(__file__).resolve().parents[2]
ARGS = SMALL_SWEEP


def _no_noise(output: str) -> None:
    """An interrupt ends in one message: no traceback, no joblib or loky warning."""
    assert "Traceback" not in output and "Warning" not in output and "leaked" not in output


@pytest.mark.parametrize(
    ("signum", "whole_group"),
    [(signal.SIGTERM, False), (signal.SIGINT, True)],  # kill PID; Ctrl-C on a terminal
    ids=["sigterm", "ctrl-c"],
)
def test_an_interrupt_keeps_finished_points_and_says_how_to_resume(tmp_path, signum, whole_group):
    out = tmp_path / "term"
    proc = subprocess.Popen(
        [sys.executable, "-m", "undulate.cli", *ARGS, "--n-jobs", "2", "--out", str(out)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    wait_for_points(out, 3)
    if whole_group:  # the terminal sends SIGINT to the workers too
        os.killpg(proc.pid, signum)
    else:
        proc.send_signal(signum)
    output, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130, output
    assert "run the same command again to resume" in output
    _no_noise(output)
    kept = len(list((out / "points").glob("*.run")))
    assert 3 <= kept < 27
    assert f"{kept} of 27 points are stored" in output
    result = CliRunner().invoke(app, [*ARGS, "--n-jobs", "2", "--out", str(out)])
    assert result.exit_code == 0 and f"reused {kept}" in result.output
    assert len(pd.read_parquet(out / "points.parquet")) == 27


SIGNAL_WHILE_PLOTTING = """
import os, signal, sys
from undulate.cli import main
from undulate.plots import sweep as plots
real = plots.plot_uniform
def plot_uniform(*args, **kwargs):
    os.kill(os.getpid(), signal.{name})  # arrives while the figures are written
    return real(*args, **kwargs)
plots.plot_uniform = plot_uniform
sys.argv = ["undulate", *sys.argv[1:]]
main()
"""


@pytest.mark.parametrize("name", ["SIGTERM", "SIGINT"])
def test_an_interrupt_while_figures_are_written_says_how_to_resume(tmp_path, name):
    """It used to end with -15 (SIGTERM) or 130 and no message (Ctrl-C)."""
    out = tmp_path / "figs"
    small = [*ARGS, "--set", "body.n_links=3", "--set", "materials=[1, 5]", "--n-jobs", "1"]
    proc = subprocess.run(
        [sys.executable, "-c", SIGNAL_WHILE_PLOTTING.format(name=name), *small, "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    output = proc.stdout + proc.stderr
    assert proc.returncode == 130, output
    assert "interrupted: 2 of 2 points are stored" in output
    assert "run the same command again to resume" in output
    _no_noise(output)
    assert not (out / "points.parquet").exists()
    result = CliRunner().invoke(app, [*small, "--out", str(out)])
    assert result.exit_code == 0 and "computed 0, reused 2" in result.output, result.output


def test_a_point_that_finishes_during_shutdown_is_stored(tmp_path, monkeypatch):
    """Ctrl-C arrives while the first of two parallel points is being stored; by the time it
    takes effect the second has finished too, and it is kept, not thrown away."""
    real_write = sweeps.RunCache.write
    calls = []

    def write_then_interrupt(self, key, run, raw):
        stored = real_write(self, key, run, raw)
        calls.append(key)
        if len(calls) == 1:
            time.sleep(2.0)  # the other point (about 0.02 s of work) finishes meanwhile
            os.kill(os.getpid(), signal.SIGINT)
        return stored

    monkeypatch.setattr(sweeps.RunCache, "write", write_then_interrupt)
    out = tmp_path / "late"
    small = [*ARGS, "--set", "body.n_links=3", "--set", "materials=[1, 5]", "--n-jobs", "2"]
    result = CliRunner().invoke(app, [*small, "--out", str(out)])
    assert result.exit_code == 130, result.output
    assert "interrupted: 2 of 2 points are stored" in result.output
    assert len(list((out / "points").glob("*.run"))) == 2


def test_workers_exit_soon_after_their_parent_is_killed(tmp_path):
    """SIGKILL of the main process used to leave its workers running for minutes."""
    psutil = pytest.importorskip("psutil")
    out = tmp_path / "orphans"
    slow = [
        "--set",
        "protocol.stop=fixed",
        "--set",
        "protocol.n_periods=400",
    ]  # a point takes seconds: workers are busy
    proc = start_cli(*ARGS, *slow, "--n-jobs", "2", "--out", str(out))
    try:
        parent = psutil.Process(proc.pid)
        deadline = time.time() + 120
        workers = []
        while time.time() < deadline and len(workers) < 3:  # 2 workers and loky's tracker
            workers = [c for c in parent.children() if "loky" in " ".join(c.cmdline()).lower()]
            time.sleep(0.1)
        assert len(workers) == 3, "the sweep must have started its workers"
        time.sleep(1.0)  # workers are computing
        proc.kill()
        proc.wait()
        _, alive = psutil.wait_procs(workers, timeout=5.0)
        assert not alive, f"still running 5 s after their parent died: {alive}"
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)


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
    assert len(list((out / "points").glob("*.run"))) == 8  # the computed points survive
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
        "protocol.stop=fixed",
        "--set",
        "protocol.n_periods=60",
    ]  # about 0.2 s a point: still running when the second comes
    proc = start_cli(*ARGS, *slow, "--n-jobs", "1", "--out", str(out))
    try:
        wait_for_points(out, 1)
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
