"""Sensitivity indices through the code path of ``undulate sensitivity``, on the Ishigami
function (known Sobol indices) with a fourth input the function ignores."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from undulate.config.space import Variable
from undulate.errors import ConfigError
from undulate.studies.sensitivity import sensitivity

A, B = 7.0, 0.1
VARIABLES = [Variable(f"x{i}", -math.pi, math.pi) for i in (1, 2, 3)] + [Variable("x4", 0.0, 1.0)]
# Ishigami & Homma (1990): V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2
V = A**2 / 8 + B * math.pi**4 / 5 + B**2 * math.pi**8 / 18 + 0.5
V1 = 0.5 * (1 + B * math.pi**4 / 5) ** 2
V2 = A**2 / 8
V13 = B**2 * math.pi**8 * (1 / 18 - 1 / 50)
KNOWN_S1 = {"x1": V1 / V, "x2": V2 / V, "x3": 0.0, "x4": 0.0}
KNOWN_ST = {"x1": (V1 + V13) / V, "x2": V2 / V, "x3": V13 / V, "x4": 0.0}


def ishigami(values: list[dict[str, float]]) -> list[dict[str, float]]:
    out = []
    for v in values:
        x1, x2, x3 = v["x1"], v["x2"], v["x3"]
        y = math.sin(x1) + A * math.sin(x2) ** 2 + B * x3**4 * math.sin(x1)
        out.append({"y": y, "status": "ok"})
    return out


def test_known_indices():
    assert KNOWN_S1["x1"] == pytest.approx(0.3139, abs=1e-4)
    assert KNOWN_S1["x2"] == pytest.approx(0.4424, abs=1e-4)
    assert KNOWN_ST["x3"] == pytest.approx(0.2437, abs=1e-4)


def test_sobol_recovers_the_ishigami_indices(tmp_path):
    res = sensitivity(
        variables=VARIABLES,
        outputs=["y"],
        model=ishigami,
        method="sobol",
        samples=1024,
        seed=1,
        out_dir=tmp_path,
        figures=True,
    )
    idx = res.indices.set_index("parameter")
    for name in KNOWN_S1:
        assert abs(idx.loc[name, "S1"] - KNOWN_S1[name]) <= idx.loc[name, "S1_conf"], name
        assert abs(idx.loc[name, "ST"] - KNOWN_ST[name]) <= idx.loc[name, "ST_conf"], name
    assert abs(idx.loc["x4", "ST"]) < 1e-12  # the ignored input
    assert list(idx.sort_values("rank").index[:2]) == ["x1", "x2"]
    stored = pd.read_parquet(tmp_path / "indices.parquet")
    pd.testing.assert_frame_equal(stored, res.indices)
    samples = pd.read_parquet(tmp_path / "samples.parquet")
    assert len(samples) == 1024 * (4 + 2)
    assert (tmp_path / "indices.png").is_file()


def test_morris_ranks_the_ignored_input_last(tmp_path):
    res = sensitivity(
        variables=VARIABLES,
        outputs=["y"],
        model=ishigami,
        method="morris",
        samples=40,
        seed=0,
        out_dir=tmp_path,
        figures=False,
    )
    idx = res.indices.set_index("parameter")
    assert idx.loc["x4", "mu_star"] == 0.0 and idx.loc["x4", "rank"] == 4
    assert len(res.samples) == 40 * 5
    again = sensitivity(
        variables=VARIABLES,
        outputs=["y"],
        model=ishigami,
        method="morris",
        samples=40,
        seed=0,
        out_dir=tmp_path / "again",
        figures=False,
    )
    pd.testing.assert_frame_equal(res.indices, again.indices)


def test_log_inputs_are_sampled_in_log(tmp_path):
    seen = []

    def model(values):
        seen.extend(v["k"] for v in values)
        return [{"y": math.log10(v["k"])} for v in values]

    sensitivity(
        variables=[Variable("k", 1e-3, 1.0, "log"), Variable("z", 0.0, 1.0)],
        outputs=["y"],
        model=model,
        method="sobol",
        samples=64,
        seed=0,
        out_dir=tmp_path,
        figures=False,
    )
    logs = np.log10(seen)
    assert logs.min() >= -3 and logs.max() <= 0 and abs(np.median(logs) + 1.5) < 0.3


def test_sobol_needs_a_power_of_two_and_missing_values_are_reported(tmp_path):
    with pytest.raises(ConfigError, match="power of 2"):
        sensitivity(
            variables=VARIABLES,
            outputs=["y"],
            model=ishigami,
            method="sobol",
            samples=100,
            seed=0,
            out_dir=tmp_path,
        )
    res = sensitivity(
        variables=VARIABLES[:2],
        outputs=["y"],
        model=lambda vs: [{"y": math.nan} for _ in vs],
        method="morris",
        samples=4,
        seed=0,
        out_dir=tmp_path / "nan",
        figures=False,
    )
    assert len(res.indices) == 0 and "no value" in res.notes[0]
