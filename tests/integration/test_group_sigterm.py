"""SIGTERM sent to the whole process group (as ``timeout`` and Slurm send it) ends a sweep like
SIGTERM to the parent alone: exit 130 and the resume hint, never exit 1 "a worker process died"
(a worker killed by the same signal used to be reported before the parent's own signal)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from undulate import sweeps
from undulate.cli import app

from .helpers import SMALL_SWEEP, wait_for_points

ROOT = Path(__file__).resolve().parents[2]
ARGS = [*SMALL_SWEEP, "--n-jobs", "2"]


def _wait_for_workers(pid: int, n: int, timeout_s: float = 60) -> None:
    """Wait until process ``pid`` has started ``n`` loky worker processes (still starting up:
    none has stored a point yet)."""
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        workers = 0
        for stat in Path("/proc").glob("[0-9]*/stat"):
            try:
                ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
                cmdline = (stat.parent / "cmdline").read_bytes()
            except (OSError, ValueError, IndexError):
                continue  # gone meanwhile
            workers += ppid == pid and b"loky" in cmdline
        if workers >= n:
            return
        time.sleep(0.01)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="finds workers through /proc")
@pytest.mark.parametrize("moment", ["workers starting", "points stored"])
def test_sigterm_to_the_process_group_exits_130_and_resumes(tmp_path, moment):
    out = tmp_path / "term"
    proc = subprocess.Popen(
        [sys.executable, "-m", "undulate.cli", *ARGS, "--out", str(out)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    if moment == "workers starting":  # a worker that has not yet set its signals up dies
        _wait_for_workers(proc.pid, 2)
    else:
        wait_for_points(out, 3)
    os.killpg(proc.pid, signal.SIGTERM)
    output, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130, output
    assert "run the same command again to resume" in output, output
    assert "worker process died" not in output and "Traceback" not in output, output
    resumed = CliRunner().invoke(app, [*ARGS, "--out", str(out)])
    assert resumed.exit_code == 0, resumed.output
    whole = CliRunner().invoke(app, [*ARGS, "--out", str(tmp_path / "whole")])
    assert whole.exit_code == 0, whole.output
    pd.testing.assert_frame_equal(
        sweeps.comparable(pd.read_parquet(out / "points.parquet")),
        sweeps.comparable(pd.read_parquet(tmp_path / "whole" / "points.parquet")),
    )


def _catches(pid: int, signum: int) -> bool:
    """Whether process ``pid`` has a handler for ``signum`` (its SigCgt mask in /proc)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    caught = next(line for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(int(caught.split()[1], 16) >> (signum - 1) & 1)


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads handlers from /proc")
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_as_the_program_starts_exits_130(tmp_path, signum):
    """The signal is sent the moment the program has a handler for SIGTERM, which must be while
    it still imports its commands, long before the sweep makes its folder (undulate used to
    catch SIGTERM only once the sweep ran: a signal in that first second gave exit -15, and
    Ctrl-C a traceback)."""
    out = tmp_path / "early"
    proc = subprocess.Popen(
        [sys.executable, "-m", "undulate.cli", *ARGS, "--out", str(out)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    deadline = time.time() + 60
    while not _catches(proc.pid, signal.SIGTERM) and proc.poll() is None:
        assert time.time() < deadline, "the program never caught SIGTERM"
        time.sleep(0.001)
    folder_made = out.exists()
    os.killpg(proc.pid, signum)
    output, _ = proc.communicate(timeout=60)
    assert not folder_made, "SIGTERM was caught only once the sweep had started"
    assert proc.returncode == 130, output
    assert output.startswith("error: interrupted"), output
    assert "Traceback" not in output, output
