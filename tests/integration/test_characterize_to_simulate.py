"""Bench data -> fitted YAML -> `undulate simulate --set substrate=PATH`, through the main CLI."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from undulate.cli import app

from .helpers import FEW_PERIODS

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "bench-data"


def test_fitted_files_plug_into_simulate(tmp_path):
    run = CliRunner()
    r = run.invoke(
        app,
        [
            "characterize",
            "friction",
            str(EXAMPLES / "friction_normal.csv"),
            "--direction",
            "normal",
            "--name",
            "mat",
            "--out",
            str(tmp_path / "n"),
        ],
    )
    assert r.exit_code == 0, r.output
    r = run.invoke(
        app,
        [
            "characterize",
            "stiffness",
            str(EXAMPLES / "cantilever.csv"),
            "--length",
            "0.03",
            "--damping",
            "2e-5",
            "--name",
            "joint",
            "--out",
            str(tmp_path / "k"),
        ],
    )
    assert r.exit_code == 0, r.output
    r = run.invoke(
        app,
        [
            "simulate",
            "--set",
            f"substrate={tmp_path / 'n' / 'mat.yaml'}",
            "--set",
            f"joints.1={tmp_path / 'k' / 'joint.yaml'}",
            *FEW_PERIODS,
            "--out",
            str(tmp_path / "sim"),
        ],
    )
    assert r.exit_code == 0, r.output
    resolved = (tmp_path / "sim" / "config.resolved.yaml").read_text()
    assert "name: mat" in resolved and "name: joint" in resolved and "source: fitted" in resolved
    assert json.loads((tmp_path / "sim" / "summary.json").read_text())["metrics"]["speed_mm_s"] > 0
