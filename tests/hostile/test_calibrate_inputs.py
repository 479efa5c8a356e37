"""``calibrate`` refuses, before any run, a targets file whose answer would be silently wrong or
end in a traceback: numbers whose residuals overflow, an unknown metric (every residual would
be the failure penalty while the summary says "0 failed"), a substrate set twice, orderings no
speeds can satisfy, too many alternatives (issue 22)."""

from __future__ import annotations

import pytest

from .support import SHORT, files, refused
from .support import run as run_cli

SPEED = "{kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 10.0, sigma_mm_s: 1.0}"
PARAMETERS = """parameters:
  - {name: mu_t, paths: [substrate.tangential.mu_inf], low: 0.02, high: 0.2, scale: log}
"""


def _order(faster: str, than: str, substrate: str = "cardboard") -> str:
    return (
        f"{{kind: order, substrate: {substrate}, faster: {faster}, than: {than}, sigma_mm_s: 1.0}}"
    )


CASES = {
    "sigma-tiny": (
        "{kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 10,"
        " sigma_mm_s: 1e-300}",
        "sigma_mm_s",
    ),
    "value-huge": (
        "{kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 1e308, sigma_mm_s: 1}",
        "value_mm_s",
    ),
    "metric-sigma-tiny": (
        "{kind: metric, substrate: cardboard, joints: [3, 5, 4], metric: froude, value: 1,"
        " sigma: 1e-300}",
        "sigma",
    ),
    "unknown-metric": (
        "{kind: metric, substrate: cardboard, joints: [3, 5, 4], metric: sped_mm_s, value: 1,"
        " sigma: 1}",
        "sped_mm_s",
    ),
    "converged-as-metric": (
        "{kind: metric, substrate: cardboard, joints: [3, 5, 4], metric: converged, value: 1,"
        " sigma: 1}",
        "converged",
    ),
    "wall-time-as-metric": (
        "{kind: metric, substrate: cardboard, joints: [3, 5, 4], metric: wall_time_s, value: 1,"
        " sigma: 1}",
        "wall_time_s",
    ),
    "ratio-unknown-metric": (
        "{kind: ratio, substrate: cardboard, numerator: [3, 5, 4], denominator: [1, 1, 1],"
        " metric: status, value: 1, sigma: 0.1}",
        "status",
    ),
    "set-substrate": (
        "{kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 10, sigma_mm_s: 1,"
        " set: {substrate: panel}}",
        "set.substrate",
    ),
    "faster-than-itself": (_order("[3, 5, 4]", "[[1, 1, 1], [3, 5, 4]]"), "faster than itself"),
    "a-cycle": (
        _order("[3, 5, 4]", "[[1, 1, 1]]") + "\n  - " + _order("[1, 1, 1]", "[[3, 5, 4]]"),
        "contradict",
    ),
    "a-longer-cycle": (
        _order("[3, 5, 4]", "[[1, 1, 1]]")
        + "\n  - "
        + _order("[1, 1, 1]", "[[2, 2, 2]]")
        + "\n  - "
        + _order("[2, 2, 2]", "[[3, 5, 4]]"),
        "contradict",
    ),
    "two-grid-optima": (
        _order("[3, 5, 4]", "grid") + "\n  - " + _order("[1, 1, 1]", "grid"),
        "contradict",
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_targets_file_that_cannot_be_fitted_is_refused_up_front(case, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    observation, says = CASES[case]
    path = tmp_path / "targets.yaml"
    path.write_text(f"observations:\n  - {SPEED}\n  - {observation}\n{PARAMETERS}")
    before = files(tmp_path)
    line = refused("calibrate", "--targets", path, *SHORT, "--out", tmp_path / "out")
    assert says in line
    assert files(tmp_path) == before  # refused before any run: no folder, no point


def test_orderings_on_different_substrates_are_not_contradictions(tmp_path):
    from undulate.calibration.targets import load_targets

    path = tmp_path / "targets.yaml"
    path.write_text(
        "observations:\n  - "
        + _order("[3, 5, 4]", "[[1, 1, 1]]")
        + "\n  - "
        + _order("[1, 1, 1]", "[[3, 5, 4]]", substrate="panel")
        + "\n"
        + PARAMETERS
    )
    targets, _ = load_targets(path)
    assert len(targets.observations) == 2


def test_the_shipped_targets_files_are_still_accepted():
    from pathlib import Path

    from undulate.calibration.targets import load_targets

    root = Path(__file__).resolve().parents[2] / "configs" / "targets"
    for path in sorted(root.glob("*.yaml")):
        load_targets(path)


def test_calibrated_files_hold_no_observations_own_settings(tmp_path):
    """The first observation runs at omega 12 (its own ``set:``); the calibrated actuation file
    is the experiment's (omega 15.7, as published) with only the fitted beta changed."""
    from undulate import config as cfg

    path = tmp_path / "targets.yaml"
    path.write_text(
        "observations:\n"
        "  - {kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 10.0,"
        " sigma_mm_s: 1.0, set: {actuation.omega_rad_s: 12.0}}\n"
        "  - {kind: speed, substrate: cardboard, joints: [1, 1, 1], value_mm_s: 5.0,"
        " sigma_mm_s: 1.0}\n"
        "parameters:\n"
        "  - {name: beta, paths: [actuation.waveform.beta], low: 1.0, high: 5.0}\n"
    )
    out = tmp_path / "out"
    code, output = run_cli(
        "calibrate", "--targets", path, *SHORT, "--n-starts", "1", "--max-nfev", "2",
        "--no-profiles", "--n-jobs", "1", "--out", out,
    )  # fmt: skip
    assert code == 0, output
    actuation = cfg.validate(
        cfg.Actuation, cfg.read_yaml(out / "configs" / "actuation" / "default.yaml")
    )
    assert actuation.omega_rad_s == 15.7
    tags = cfg.value_sources(actuation)
    assert tags["omega_rad_s"] == "published" and tags["waveform.beta"] == "fitted"
