"""Unsettled runs on a real sweep and on show: ranked with their error bounds, never left out;
tables made by the rule before (unsettled runs left out) are rebuilt once without computing."""

from __future__ import annotations

import math

import pandas as pd
from typer.testing import CliRunner

from undulate import storage
from undulate.cli import app
from undulate.storage import read_parquet_metadata
from undulate.sweeps.tables import ORDERING_RULE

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


def test_unsettled_points_are_ranked_with_their_bounds_on_sweep_and_show(tmp_path):
    out = tmp_path / "sweep"
    report = run(*SMALL, "--out", str(out))
    t = pd.read_parquet(out / "points.parquet")
    ok, nc = t["status"] == "ok", t["status"] == "not_converged"
    assert ok.sum() >= 1 and nc.sum() >= 1  # the probe needs both kinds
    assert f"use {nc.sum()} not_converged points" in report
    assert sorted(t["rank"]) == list(range(1, 9))
    s = pd.read_parquet(out / "summary.parquet").iloc[0]
    fastest = t.loc[t["speed_mm_s"].idxmax()]
    assert s["optimum"] == fastest["combination"]
    assert s["n_unsettled_used"] == nc.sum() and s["n_left_out"] == 0
    # decided exactly when the optimum is further than both bounds from every other point
    err = t["steady_error_mm_s"].fillna(math.inf)
    lower = fastest["speed_mm_s"] - err[fastest.name]
    others = t.drop(index=fastest.name)
    assert s["optimum_decided"] == bool(lower > (others["speed_mm_s"] + err[others.index]).max())
    assert read_parquet_metadata(out / "points.parquet")["ordering"] == ORDERING_RULE
    shown = run("show", str(out))
    assert f"uses {nc.sum()} not_converged points" in shown
    assert f"cardboard: {fastest['combination']} {fastest['speed_mm_s']:.2f} mm/s" in shown

    # a folder whose tables the old rule made: rebuilt from the store, nothing computed
    old_summary = pd.read_parquet(out / "summary.parquet").drop(columns=["optimum_decided"])
    meta = read_parquet_metadata(out / "points.parquet")
    meta["include_unconverged"] = False
    del meta["ordering"]
    storage.write_parquet(out / "summary.parquet", old_summary, meta)
    storage.write_parquet(out / "points.parquet", t, meta)
    again = run(*SMALL, "--out", str(out))
    assert "computed 0, reused 8" in again
    assert "optimum_decided" in pd.read_parquet(out / "summary.parquet")
    assert read_parquet_metadata(out / "points.parquet")["ordering"] == ORDERING_RULE
