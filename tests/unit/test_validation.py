"""A small part of the validation set (undulate.validation): a few short cases against short
references, run through the run cache as ``undulate validate`` runs them."""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest

from undulate import config as cfg
from undulate import validation as V
from undulate.sweeps import ExecutionSettings

SHORT = (
    "protocol.stop=fixed",
    "protocol.n_periods=4",
    "protocol.n_avg=2",
    "protocol.samples_per_period=40",
)
SIZE = V.ReferenceSize(min_s=0.0, min_factor=4)  # 16 periods, checked against 8


def _case(name: str, *overrides: str) -> V.Case:
    exp = cfg.load_config(
        cfg.Experiment, cfg.CONFIG_ROOT / "experiments" / "simulate.yaml", [*SHORT, *overrides]
    )
    return V.Case(name, "test", exp)


@pytest.fixture(scope="module")
def result(tmp_path_factory: pytest.TempPathFactory) -> V.ValidationResult:
    cases = [
        _case("default"),
        _case("loose", "solver.rtol=1e-4", "solver.atol=1e-6"),
        _case("longer", "protocol.n_periods=8"),
    ]
    out = tmp_path_factory.mktemp("validate")
    return V.run_validation(
        out_dir=out, settings=ExecutionSettings(n_jobs=1), cases=cases, size=SIZE
    )


def _speed(result: V.ValidationResult, case: str) -> pd.Series:
    t = result.table
    return t[(t["case"] == case) & (t["metric"] == "speed_mm_s")].iloc[0]


def test_reference_is_long_and_tight() -> None:
    exp = _case("default").experiment
    runs = V.variants(V.Case("default", "test", exp), SIZE)
    assert runs["reference"].protocol.n_periods == 16
    assert runs["reference_half"].protocol.n_periods == 8
    assert runs["tight"].protocol == exp.protocol  # the same protocol, tolerances only
    for name in ("tight", "reference", "reference_half"):
        assert runs[name].solver.rtol == 1e-12
    assert runs["default"] == exp
    # sized in simulated time: 32 s at 50 rad/s are 255 periods, more than 4 x 20
    slow = cfg.load_config(
        cfg.Experiment,
        cfg.CONFIG_ROOT / "experiments" / "simulate.yaml",
        ["actuation.omega_rad_s=50"],
    )
    n = math.ceil(32.0 / (2 * math.pi / 50.0))
    assert V.ReferenceSize().periods(slow) == n + n % 2 == 256
    assert V.ReferenceSize().periods(exp) == 80  # 32 s of 0.4 s periods, not 4 x 4
    assert V.ReferenceSize(min_s=0.0).periods(exp) == 4 * 4


def test_loose_tolerance_has_the_larger_integrator_share(result: V.ValidationResult) -> None:
    loose, default = _speed(result, "loose"), _speed(result, "default")
    assert loose["error_integrator"] > 10 * default["error_integrator"]
    # the shipped tolerances: the integrator's share is far inside the speed budget
    assert default["error_integrator"] < 0.01 * default["tolerance"]
    # both runs share the protocol, so their protocol shares agree (same tight run)
    assert loose["error_protocol"] == pytest.approx(default["error_protocol"], rel=1e-9)


def test_protocol_share_falls_with_run_length(result: V.ValidationResult) -> None:
    short, longer = _speed(result, "default"), _speed(result, "longer")
    assert longer["error_protocol"] < short["error_protocol"]
    # the reference moved less between P/2 and P than the 4-period run is off
    assert short["reference_uncertainty"] < short["error_protocol"]
    # 4 periods of a transient that lasts seconds are outside the budget
    assert not short["within_tolerance"]


def test_outputs(result: V.ValidationResult) -> None:
    t = result.table
    assert set(t["case"]) == {"default", "loose", "longer"}
    assert (t["tolerance"] > 0).all()
    assert {"speed_mm_s", "amplitude_p0_mm", "phase_lag_rad"} <= set(t["metric"])
    assert t.set_index("metric")["unit"].to_dict()["speed_mm_s"] == "mm/s"
    # 16 periods are short of the budget, so the reference may be not_converged; never failed
    assert t["status_reference"].isin(["ok", "not_converged"]).all()
    assert t["value_reference"][t["metric"] == "speed_mm_s"].notna().all()
    names = {p.name for p in result.files}
    assert names == {"validation.parquet", "summary.json", "summary.txt", "errors.png"}
    folder = result.files[0].parent
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["n_cases"] == 3
    worst = summary["speed_worst"][0]
    assert worst["over_tolerance"] == pytest.approx(
        t["total_over_tolerance"][t["metric"] == "speed_mm_s"].max()
    )
    assert "worst speed errors" in (folder / "summary.txt").read_text()
    assert pd.read_parquet(folder / "validation.parquet").shape == t.shape


def test_tolerance_is_the_larger_of_floor_and_relative() -> None:
    assert V.tolerance("speed_mm_s", 20.0) == pytest.approx(0.005)
    assert V.tolerance("speed_mm_s", 100.0) == pytest.approx(0.01)
    assert V.tolerance("phase_lag_rad", 3.0) == pytest.approx(1e-3)
    assert V.tolerance("cost_of_transport", 2.0) == pytest.approx(2e-3)
    assert V.difference(math.nan, math.nan) == 0.0
    assert V.difference(1.0, math.nan) == math.inf


def test_rank_orders_count_flipped_pairs() -> None:
    rows = [
        {
            "group": "grid:x",
            "body": b,
            "metric": "speed_mm_s",
            "value_reference": r,
            "value_default": d,
            "reference_uncertainty": 0.01,
        }
        for b, r, d in (("a", 1.0, 1.0), ("b", 2.0, 3.5), ("c", 3.0, 3.0), ("d", 3.001, 2.9))
    ]
    (order,) = V.rank_orders(pd.DataFrame(rows))
    # b/c flipped; c/d are closer than their uncertainty (undecided); d/a, d/b: b/d flipped
    assert order["decided_pairs"] == 5
    assert order["discordant_pairs"] == 2
    assert order["optimum_reference"] == "d" and order["optimum_default"] == "b"


def test_overrides_change_the_settings_under_test_only() -> None:
    case = _case("default")
    runs = V.variants(case, SIZE, ["solver.rtol=1e-6", "solver.atol=1e-8"])
    assert (runs["default"].solver.rtol, runs["default"].solver.atol) == (1e-6, 1e-8)
    assert runs["tight"].solver.rtol == runs["reference"].solver.rtol == 1e-12
    assert runs["reference"] == V.variants(case, SIZE)["reference"]
    with pytest.raises(cfg.ConfigError, match="rtol"):
        V.variants(case, SIZE, ["solver.rtol=7"])


def test_integrator_study_error_falls_and_cost_rises_with_tighter_rtol(tmp_path) -> None:
    table = V.run_integrator_study(
        out_dir=tmp_path,
        settings=ExecutionSettings(n_jobs=1),
        cases=[_case("default")],
        methods=("DOP853", "RK45"),
        rtols=(1e-4, 1e-8),
    )
    for method, g in table.groupby("method"):
        loose, tight = g.set_index("rtol").loc[1e-4], g.set_index("rtol").loc[1e-8]
        assert loose["speed_error_mm_s"] > tight["speed_error_mm_s"], method
        assert loose["n_rhs_evals"] < tight["n_rhs_evals"] < tight["n_rhs_evals_tight"], method
        assert tight["worst_over_tolerance"] < 1.0, method
    assert "DOP853" in (tmp_path / "integrators.txt").read_text()
