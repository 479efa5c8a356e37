"""--include-unconverged on a real sweep and on show: left out by default, back on request, and
the tables follow the choice (a re-run with the other choice rebuilds them without computing)."""

from __future__ import annotations

import pandas as pd
from typer.testing import CliRunner

from undulate.cli import app
from undulate.storage import read_parquet_metadata

from .helpers import settling

# 12 periods are too few for some of these bodies to settle to 5 %: 3 of the 8 do not
SMALL = [
    "sweep-stiffness",
    *settling(0.05),
    "--set",
    "materials=[1, 5]",
    "--substrate",
    "cardboard",
    "--n-jobs",
    "1",
]


def run(*args: str) -> str:
    result = CliRunner().invoke(app, list(args))
    assert result.exit_code == 0, result.output
    return result.output


def test_include_unconverged_on_sweep_and_show(tmp_path):
    out = tmp_path / "sweep"
    default = run(*SMALL, "--out", str(out))
    t = pd.read_parquet(out / "points.parquet")
    ok, nc = t["status"] == "ok", t["status"] == "not_converged"
    assert ok.sum() >= 1 and nc.sum() >= 1  # the probe needs both kinds
    assert f"leave out {nc.sum()} not_converged points" in default
    assert "protocol.n_periods" in default
    assert t.loc[nc, "rank"].isna().all()
    s = pd.read_parquet(out / "summary.parquet").iloc[0]
    assert s["optimum"] == t.loc[t.loc[ok, "speed_mm_s"].idxmax(), "combination"]
    assert s["n_left_out"] == nc.sum() and not s["includes_unconverged"]
    assert read_parquet_metadata(out / "points.parquet")["include_unconverged"] is False
    shown = run("show", str(out))
    assert f"leaves out {nc.sum()} not_converged points" in shown

    everything = run(*SMALL, "--out", str(out), "--include-unconverged")
    assert "computed 0, reused 8" in everything
    assert f"include {nc.sum()} not_converged points" in everything
    t_all = pd.read_parquet(out / "points.parquet")
    assert sorted(t_all["rank"]) == list(range(1, 9))
    s_all = pd.read_parquet(out / "summary.parquet").iloc[0]
    assert s_all["optimum"] == t_all.loc[t_all["speed_mm_s"].idxmax(), "combination"]
    assert s_all["includes_unconverged"] and s_all["n_left_out"] == 0
    fastest = t_all.loc[t_all["speed_mm_s"].idxmax()]
    shown_all = run("show", str(out), "--include-unconverged")
    assert f"cardboard: {fastest['combination']} {fastest['speed_mm_s']:.2f} mm/s" in shown_all
