"""A folded body (a joint bent past body.max_bend_rad) is reported as outside the model: by
``undulate simulate``, in a sweep's table and in its summary line. The default run bends its
joints by about 0.7 rad; a limit of 0.3 rad makes it fold."""

from __future__ import annotations

import json
import math

import pandas as pd
from typer.testing import CliRunner

from undulate.cli import app
from undulate.config.schema.body import DEFAULT_MAX_BEND_RAD

from .helpers import FEW_PERIODS

LOW_LIMIT = ["--set", "body.max_bend_rad=0.3"]


def invoke(*args: object):
    return CliRunner().invoke(app, [str(a) for a in args])


def test_simulate_marks_a_folded_body_and_leaves_it_unbounded(tmp_path):
    result = invoke("simulate", *FEW_PERIODS, *LOW_LIMIT, "--out", tmp_path / "f")
    assert result.exit_code == 0, result.output
    assert "FOLDED: past body.max_bend_rad 0.30 rad" in result.output
    summary = json.loads((tmp_path / "f" / "summary.json").read_text())
    m = summary["metrics"]
    assert summary["status"] == "not_converged" and m["steady_error_mm_s"] is None
    assert 0.3 < m["bend_max_rad"] < DEFAULT_MAX_BEND_RAD
    # a signal bounded by M has a first harmonic of at most 4 M / pi (a square wave's)
    first = max(m[f"bend_amplitude_joint{j}_rad"] for j in range(1, 5))
    assert math.pi / 4 * first <= m["bend_max_rad"] <= 2 * first

    same = invoke("simulate", *FEW_PERIODS, "--out", tmp_path / "d")
    assert same.exit_code == 0 and "FOLDED" not in same.output
    default = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert default["metrics"]["bend_max_rad"] == m["bend_max_rad"]  # the same run
    assert default["config_hash"] != summary["config_hash"]  # a set limit is in its identity


def test_a_sweep_counts_its_folded_points(tmp_path):
    out = tmp_path / "s"
    result = invoke(
        "sweep-stiffness", *FEW_PERIODS, *LOW_LIMIT, "--set", "materials=[1, 5]",
        "--substrate", "cardboard", "--out", out,
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    table = pd.read_parquet(out / "points.parquet")
    folded = table["message"].fillna("").str.startswith("folded body")
    assert folded.sum() == (table["bend_max_rad"] > 0.3).sum() > 0
    assert (table.loc[folded, "status"] == "not_converged").all()
    assert f"({folded.sum()} of them folded: outside the model" in result.output
