"""The command line tells the truth: --version, help texts, paths as typed, make-target folders,
and one error line with a documented exit status for usage and environment errors."""

from __future__ import annotations

import re
import socket
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from undulate import __version__, errors, sweeps
from undulate.cli import app

from .helpers import FEW_PERIODS

ROOT = Path(__file__).resolve().parents[2]
COMMANDS = [
    ["simulate"],
    ["sweep-stiffness"],
    ["sweep-frequency"],
    ["show"],
    ["reproduce"],
    ["report"],
    ["animate"],
    ["calibrate"],
    ["reach"],
    ["validate"],
    ["characterize"],
    ["characterize", "stiffness"],
    ["characterize", "damping"],
    ["characterize", "friction"],
]
SHORT_SWEEP = [
    "sweep-stiffness",
    *FEW_PERIODS,
    "--set",
    "materials=[1, 5]",
    "--substrate",
    "cardboard",
]


def invoke(*args: str):
    return CliRunner().invoke(app, [str(a) for a in args])


def test_version_prints_the_version_and_exits_0():
    result = invoke("--version")
    assert result.exit_code == 0, result.output
    assert result.output == f"undulate {__version__}\n"


@pytest.mark.parametrize("command", COMMANDS, ids=" ".join)
def test_help_keeps_units_shows_no_bool_metavar_and_no_absolute_default(command):
    result = invoke(*command, "--help")
    assert result.exit_code == 0, result.output
    assert "<bool>" not in result.output
    assert str(ROOT) not in result.output
    if command[0] in ("simulate", "sweep-stiffness", "sweep-frequency"):
        name = command[0].replace("-", "_")
        assert f"configs/experiments/{name}.yaml" in result.output


def test_help_texts_keep_their_square_bracket_units():
    assert "free length l [m]." in invoke("characterize", "stiffness", "--help").output
    damping = invoke("characterize", "damping", "--help").output
    assert "m [kg]" in damping and "k [N m/rad]" in damping


@pytest.mark.parametrize("kind", ["sweep-stiffness", "sweep-frequency"])
def test_substrate_help_lists_the_shipped_names(kind):
    text = " ".join(invoke(kind, "--help").output.split())
    for name in sorted(p.stem for p in (ROOT / "configs" / "substrates").glob("*.yaml")):
        assert name in text


def test_config_errors_name_the_default_config_relative_to_the_working_directory(monkeypatch):
    monkeypatch.chdir(ROOT)
    result = invoke("simulate", "--set", "joints.0.stiffness_N_m_per_rad=-1")
    assert result.exit_code == 2
    assert "invalid configuration (configs/experiments/simulate.yaml):" in result.output
    assert str(ROOT) not in result.output


def test_simulate_prints_its_folder_relative_to_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "deep" / "run"
    result = invoke("simulate", *FEW_PERIODS, "--out", out)
    assert result.exit_code == 0, result.output
    assert "files            deep/run\n" in result.output and str(tmp_path) not in result.output


def test_make_target_folders_are_apart_from_the_default_folders():
    makefile = (ROOT / "Makefile").read_text()
    for kind, target in (("sweep-stiffness", "sweep"), ("sweep-frequency", "freq")):
        recipe = re.search(rf"^{target}:.*\n\t(.*)$", makefile, re.M)
        assert recipe, target
        out = Path(re.search(r"--out (\S+)", recipe.group(1)).group(1))
        default_root = Path("results") / kind  # default folders: results/<kind>/<hash>
        assert not out.is_relative_to(default_root) and not default_root.is_relative_to(out)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.filterwarnings(
    "ignore::DeprecationWarning", "ignore::ResourceWarning", "ignore::UserWarning"
)
def test_unreachable_or_malformed_dask_scheduler_is_one_line_and_exit_2(tmp_path, monkeypatch):
    pytest.importorskip("distributed", reason="dask.distributed is a test dependency")
    monkeypatch.setattr(sweeps.execution, "DASK_CONNECT_TIMEOUT_S", 1)
    for i, address in enumerate([f"tcp://127.0.0.1:{_free_port()}", "no-port-here"]):
        t0 = time.perf_counter()
        dask = ["--backend", "dask", "--scheduler", address]
        result = invoke(*SHORT_SWEEP, *dask, "--out", tmp_path / str(i))
        assert result.exit_code == 2, result.output
        lines = result.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: cannot reach the dask scheduler")
        assert time.perf_counter() - t0 < 10
    assert sweeps.DASK_CONNECT_TIMEOUT_S <= 10


def test_scheduler_without_dask_backend_is_a_usage_error(tmp_path):
    result = invoke(*SHORT_SWEEP, "--scheduler", "tcp://h:1", "--out", tmp_path / "x")
    assert result.exit_code == 2 and "only used with --backend dask" in result.output
    assert not (tmp_path / "x").exists()


def test_ctrl_c_in_simulate_is_one_line_and_exit_130(monkeypatch, tmp_path):
    import undulate.runs

    def interrupted(**kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(undulate.runs, "run_simulation", interrupted)
    result = invoke("simulate", "--out", tmp_path / "r")
    assert result.exit_code == 130 and result.output == "error: interrupted\n"


def test_readme_documents_every_exit_status_the_code_uses():
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## What happens when things go wrong")[1].split("\n## ")[0]
    classes = [errors.UndulateError, *errors.UndulateError.__subclasses__()]
    classes += [sweeps.SweepInterrupted, sweeps.PointsFailed]
    codes = {0, 2, *(cls.exit_code for cls in classes)}  # 0 success; 2 click usage errors
    for code in sorted(codes):
        assert re.search(rf"\|\s*`{code}`\s*\|", section), f"exit status {code} not documented"
