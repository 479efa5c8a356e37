"""A fitted material that keeps a shipped material's label and name but has another damping is
another body: both sweep kinds keep the two apart in curves, ranks, peaks and summaries."""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
from typer.testing import CliRunner

from undulate.cli import app

from . import helpers

ROOT = Path(__file__).resolve().parents[2]
SHORT = [
    *helpers.settling(0.1),  # most bodies converged: the ranks and summaries have points
    "--substrate",
    "cardboard",
    "--n-jobs",
    "1",
]
SHIPPED_DAMPING, FITTED_DAMPING = 2.19e-05, 2.0e-04


def fitted_pdms(tmp_path: Path) -> Path:
    """``pdms`` as ``characterize damping --into pdms`` would leave it: label 3, name pdms."""
    text = (ROOT / "configs" / "materials" / "pdms.yaml").read_text()
    assert str(SHIPPED_DAMPING) in text
    path = tmp_path / "D" / "pdms.yaml"
    path.parent.mkdir()
    path.write_text(text.replace(str(SHIPPED_DAMPING), str(FITTED_DAMPING)))
    return path


def documented_in_readme() -> list[re.Pattern]:
    """Every backticked name in the README's column tables, ``{i}``/``{j}`` as any index."""
    text = (ROOT / "README.md").read_text()
    outputs = text[text.index("## Outputs") : text.index("## Results with the shipped")]
    names = set()
    for line in outputs.splitlines():
        if line.startswith("| `"):
            names |= set(re.findall(r"`([a-z][A-Za-z0-9_{}]*)`", line.split("|")[1]))
    return [re.compile(re.sub(r"\\{[ij]\\}", r"\\d+", re.escape(n))) for n in names]


def assert_documented(columns) -> None:
    patterns = documented_in_readme()
    missing = [c for c in columns if not any(p.fullmatch(c) for p in patterns)]
    assert not missing, f"columns not documented in the README: {missing}"


def run(*args: str) -> str:
    result = CliRunner().invoke(app, list(args))
    assert result.exit_code == 0, result.output
    return result.output


def test_frequency_sweep_draws_one_curve_per_body(tmp_path):
    d = fitted_pdms(tmp_path)
    out = tmp_path / "freq"
    output = run(
        "sweep-frequency",
        *SHORT,
        "--set",
        "omega={start_rad_s: 10.0, stop_rad_s: 19.0, step_rad_s: 3.0}",
        "--set",
        f"joint_sets=[[3, 3, 3], [{d}, {d}, {d}]]",
        "--out",
        str(out),
    )
    t = pd.read_parquet(out / "points.parquet")
    assert t["body_hash"].nunique() == 2 and t["combination"].nunique() == 2
    for _, curve in t.groupby("body_hash"):
        assert curve["omega_rad_s"].tolist() == [10.0, 13.0, 16.0, 19.0]
        assert curve["combination"].nunique() == 1
        assert curve[[f"k{j}_damping_N_m_s_per_rad" for j in (1, 2, 3)]].nunique().max() == 1
    dampings = t.groupby("combination")["k1_damping_N_m_s_per_rad"].first()
    assert sorted(dampings) == [SHIPPED_DAMPING, FITTED_DAMPING]
    assert all(name.startswith("(pdms#") for name in dampings.index)
    assert t["k1_material_hash"].nunique() == 2
    # the two bodies never tie: each converged one has its own rank at its frequency
    for _, at_omega in t[t["status"] == "ok"].groupby("omega_rad_s"):
        assert sorted(at_omega["rank"]) == list(range(1, len(at_omega) + 1))
    peaks = pd.read_parquet(out / "peaks.parquet")
    for _, pk in peaks.iterrows():  # a peak is higher than both neighbours on its own curve
        curve = t[t["body_hash"] == pk["body_hash"]].sort_values("omega_rad_s")
        speed = curve.set_index("omega_rad_s")["speed_mm_s"]
        i = list(speed.index).index(pk["omega_rad_s"])
        assert 0 < i < len(speed) - 1 and speed.iloc[i] > max(speed.iloc[i - 1], speed.iloc[i + 1])
    assert "2 different materials are named 'pdms'" in output
    assert_documented([*t.columns, *peaks.columns])


def test_stiffness_sweep_prints_eight_bodies_as_eight(tmp_path):
    d = fitted_pdms(tmp_path)
    out = tmp_path / "stiff"
    output = run("sweep-stiffness", *SHORT, "--set", f"materials=[3, {d}]", "--out", str(out))
    t = pd.read_parquet(out / "points.parquet")
    assert len(t) == 8 and t["combination"].nunique() == 8 and t["body_hash"].nunique() == 8
    ok = t[t["status"] == "ok"]
    assert len(ok) >= 4  # enough converged points for the checks below to mean something
    assert sorted(ok["rank"]) == list(range(1, len(ok) + 1))  # no ties between different bodies
    summary = pd.read_parquet(out / "summary.parquet").iloc[0]
    same = t[[f"k{j}_material_hash" for j in (1, 2, 3)]].nunique(axis=1) == 1
    assert same.sum() == 2  # only the two all-one-material bodies are uniform
    uniform = t[same & (t["status"] == "ok")]
    best_u = uniform.loc[uniform["speed_mm_s"].idxmax()]
    assert summary["best_uniform"] == best_u["combination"]
    assert summary["best_uniform_speed_mm_s"] == best_u["speed_mm_s"]
    assert summary["optimum"] == ok.loc[ok["speed_mm_s"].idxmax(), "combination"]
    assert "2 different materials are named 'pdms'" in summary["shared_material_names"]
    assert "2 different materials are named 'pdms'" in output
    assert "(3,3,3)" not in output
    assert_documented([*t.columns, *pd.read_parquet(out / "summary.parquet").columns])
