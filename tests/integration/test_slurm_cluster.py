"""The README's Slurm cluster, as far as a machine without Slurm allows: its snippet (run as
written) starts a dask-jobqueue SLURMCluster whose adaptive scaling submits a job with
``sbatch``; a stand-in ``sbatch`` on PATH keeps the job script, which must carry the documented
settings as ``#SBATCH`` lines and start workers of this installation on the cluster's
scheduler. (That such workers run a sweep, and that one killed mid-sweep loses no point, is
tests/integration/test_dask_backend.py.)"""

from __future__ import annotations

import re
import shlex
import socket
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from undulate.cli import app

pytest.importorskip("dask_jobqueue")

ROOT = Path(__file__).resolve().parents[2]

FAKE_SBATCH = """#!/bin/sh
cp "$1" "{jobs}/job-$$.sh"
echo "Submitted batch job $$"
"""
FAKE_SCANCEL = """#!/bin/sh
echo "$@" >> "{jobs}/cancelled"
"""


def readme_snippet(language: str, after: str) -> str:
    """The first ``language`` code block of the README after the text ``after``."""
    text = (ROOT / "README.md").read_text()
    block = re.search(rf"```{language}\n(.*?)```", text[text.index(after) :], re.S)
    assert block, f"no {language} block after {after!r} in the README"
    return block.group(1)


def test_the_readme_slurm_cluster_submits_the_documented_job(tmp_path, monkeypatch):
    jobs = tmp_path / "jobs"
    jobs.mkdir()
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for name, text in (("sbatch", FAKE_SBATCH), ("scancel", FAKE_SCANCEL)):
        (bin_dir / name).write_text(text.format(jobs=jobs))
        (bin_dir / name).chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}:{Path(sys.executable).parent}:/usr/bin:/bin")
    monkeypatch.chdir(tmp_path)  # dask-jobqueue writes its temporary job script here

    snippet = readme_snippet("python", "start the cluster with dask-jobqueue")
    namespace: dict = {}
    exec(compile(snippet, "README.md (Slurm snippet)", "exec"), namespace)
    cluster = namespace["cluster"]
    try:
        deadline = time.time() + 30
        while not list(jobs.glob("job-*.sh")) and time.time() < deadline:
            time.sleep(0.05)  # adapt() submits from the cluster's event loop
        submitted = sorted(jobs.glob("job-*.sh"))
        assert submitted, "adapt(minimum_jobs=1) submitted no job"
        script = submitted[0].read_text()
        address = cluster.scheduler_address
    finally:
        cluster.close()

    sbatch = [line for line in script.splitlines() if line.startswith("#SBATCH")]
    for line in (
        "#SBATCH --cpus-per-task=8",
        "#SBATCH -t 02:00:00",
        "#SBATCH --partition=compute",
    ):
        assert line in sbatch, (line, script)
    memory = next(line for line in sbatch if line.startswith("#SBATCH --mem="))
    assert re.fullmatch(r"#SBATCH --mem=1[45]G", memory), memory  # 16 GB in GiB, rounded
    worker = shlex.split(script.strip().splitlines()[-1])
    # the same Python (the shared installation) starts 8 single-threaded workers on the
    # scheduler whose address the README passes to --scheduler
    assert worker[:3] == [sys.executable, "-m", "distributed.cli.dask_worker"], worker
    assert worker[3] == address and address.startswith("tcp://"), (worker, address)
    assert worker[worker.index("--nthreads") + 1] == "1"
    assert worker[worker.index("--nworkers") + 1] == "8"


def test_the_readme_sweep_command_takes_the_address(tmp_path):
    """The README's command, with a port where no scheduler listens: its options are accepted
    and the address is tried (one line, exit 2), not refused as a usage error."""
    command = shlex.split(readme_snippet("bash", "pass it to --scheduler"))
    assert command[0] == "undulate" and "tcp://HOST:PORT" in command, command
    with socket.socket() as free:
        free.bind(("127.0.0.1", 0))
        port = free.getsockname()[1]
    args = [a.replace("tcp://HOST:PORT", f"tcp://127.0.0.1:{port}") for a in command[1:]]
    args[args.index("--out") + 1] = str(tmp_path / "stiffness")
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2, result.output
    assert "cannot reach the dask scheduler" in result.output, result.output
