"""What the integration tests share: the short protocol of their sweeps, one CLI call in-process
and one in a process of its own, and the wait for a sweep to store its first points."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

from typer.testing import CliRunner

from undulate.cli import app

ROOT = Path(__file__).resolve().parents[2]
# few periods, averaged over fewer: most bodies do not settle, which several tests rely on
FEW_PERIODS = [
    "--set",
    "protocol.stop=fixed",
    "--set",
    "protocol.n_periods=4",
    "--set",
    "protocol.n_avg=2",
]
SHORT = [*FEW_PERIODS, "--set", "protocol.samples_per_period=25"]


def settling(rtol: float) -> list[str]:
    """A short protocol under which bodies can settle, inside a loose budget ``rtol``: the
    steady-state stop from 5 periods to at most 12 (4 periods are too few for any estimate, so
    under SHORT no run is converged). The estimate counts the present drift over 75 periods
    (``steady.DRIFT_HORIZON_PERIODS``), so in 12 periods only a loose budget is met: on
    cardboard with materials [1, 5], 5 of the 8 bodies are converged at ``rtol`` 0.05 and all
    8 at 0.1."""
    return [
        *("--set", "protocol.stop=converged", "--set", "protocol.min_periods=5"),
        *("--set", "protocol.max_periods=12", "--set", "protocol.n_avg=2"),
        *("--set", "protocol.samples_per_period=25", "--set", f"protocol.steady_rtol={rtol}"),
    ]


# a 27-point stiffness sweep of the short protocol on one substrate (the interrupt tests)
SMALL_SWEEP = [
    "sweep-stiffness",
    *SHORT,
    "--set",
    "materials=[1, 3, 5]",
    "--substrate",
    "cardboard",
]


def run_cli(*args: str) -> tuple[int, str]:
    """Run the command line in-process: its exit code and output."""
    result = CliRunner().invoke(app, list(args))
    return result.exit_code, result.output


def start_cli(*args: str) -> subprocess.Popen:
    """Start the command line in a process and session of its own (a test can kill its whole
    group), from the repository root, output discarded."""
    return subprocess.Popen(
        [sys.executable, "-m", "undulate.cli", *args],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )


def wait_for_points(out: Path, n: int, timeout_s: float = 120) -> None:
    """Wait until the sweep writing to ``out`` has stored ``n`` points (or the time is up)."""
    deadline = time.time() + timeout_s
    while time.time() < deadline and len(list((out / "points").glob("*.run"))) < n:
        time.sleep(0.02)
