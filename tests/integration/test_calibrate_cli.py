"""``undulate calibrate`` through real simulations (a short protocol): a synthetic round trip,
resumption after SIGKILL, the run folder, and bad targets files."""

from __future__ import annotations

import json
import os
import signal
import textwrap
import time

import pytest

from undulate import config as cfg
from undulate.config.loading import experiment_at
from undulate.sweeps.batch import evaluate
from undulate.sweeps.execution import ExecutionSettings

from .helpers import ROOT, SHORT, run_cli, start_cli

SIMULATE = ROOT / "configs" / "experiments" / "simulate.yaml"
BODIES = ([3, 5, 4], [1, 1, 1])
MU_TRUE = 0.07
OVERRIDES = [s for s in SHORT if s != "--set"]


def synthetic_targets(tmp_path, initial: float) -> tuple[object, list[str]]:
    """Speeds made by the model itself at mu_t = MU_TRUE (no noise)."""
    base = cfg.load_config(cfg.Experiment, SIMULATE, OVERRIDES)
    exps = [experiment_at(base, {"substrate.tangential.mu_inf": MU_TRUE}) for _ in BODIES]
    exps = [
        cfg.validate(cfg.Experiment, {**e.model_dump(mode="json"), "joints": list(b)})
        for e, b in zip(exps, BODIES)
    ]
    rows = evaluate(exps, ExecutionSettings(n_jobs=1), store_dir=tmp_path / "truth")
    obs = "\n".join(
        f"  - {{kind: speed, substrate: cardboard, joints: {list(b)}, "
        f"value_mm_s: {r['speed_mm_s']!r}, sigma_mm_s: 0.1}}"
        for b, r in zip(BODIES, rows)
    )
    path = tmp_path / "targets.yaml"
    path.write_text(
        "observations:\n" + obs + "\nparameters:\n"
        "  - {name: mu_t, paths: [substrate.tangential.mu_inf], low: 0.02, high: 0.2,\n"
        f"     scale: log, initial: {initial!r}}}\n"
    )
    args = ["calibrate", "--targets", str(path), *SHORT, "--n-starts", "2", "--max-nfev", "20"]
    return path, [*args, "--profile-points", "3", "--profile-max-nfev", "3"]


def test_round_trip_through_simulations_and_the_run_folder(tmp_path):
    _, args = synthetic_targets(tmp_path, initial=MU_TRUE * 1.3)
    out = tmp_path / "fit"
    code, output = run_cli(*args, "--n-jobs", "1", "--out", str(out))
    assert code == 0, output
    doc = json.loads((out / "fit.json").read_text())
    (par,) = doc["alternatives"][0]["parameters"]
    assert par["estimate"] == pytest.approx(MU_TRUE, rel=1e-3)
    assert par["initial"] == pytest.approx(MU_TRUE * 1.3)
    assert par["label"] == "identifiable"
    lo, hi = par["profile_interval_95"]
    assert lo < par["estimate"] < hi
    assert doc["alternatives"][0]["chi2"] < 1e-3 < doc["alternatives"][0]["chi2_initial"]
    for name in ("evaluations.parquet", "observed_predicted.png", "profiles.png", "summary.txt"):
        assert (out / name).is_file(), name
    assert "mu_t" in output and "identifiable" in output
    # the calibrated substrate plugs into simulate, and says where it comes from
    fitted = out / "configs" / "substrates" / "cardboard.yaml"
    exp = cfg.load_config(cfg.Experiment, SIMULATE, [f"substrate={fitted}"])
    assert exp.substrate.tangential.mu_inf == pytest.approx(par["estimate"])
    assert exp.substrate.tangential.source == "fitted"
    prov = exp.substrate.provenance
    # the file's summary tag is its least certain value: the normal law is still an estimate
    assert prov.source == "estimated" and prov.data_sha256 == doc["provenance"]["targets_sha256"]
    assert "calibrate" in (prov.created_by or "") and prov.data_file.endswith("targets.yaml")


def test_killed_calibration_resumes_to_the_same_estimates(tmp_path):
    _, args = synthetic_targets(tmp_path, initial=MU_TRUE * 0.7)
    out = tmp_path / "killed"
    proc = start_cli(*args, "--n-jobs", "2", "--out", str(out))
    deadline = time.time() + 180
    while time.time() < deadline and len(list((out / "points").glob("*.run"))) < 8:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    stored = len(list((out / "points").glob("*.run")))
    assert stored >= 8 and not (out / "fit.json").exists(), "the kill must land mid-run"

    code, output = run_cli(*args, "--n-jobs", "2", "--out", str(out))
    assert code == 0, output
    resumed = json.loads((out / "fit.json").read_text())
    assert resumed["n_runs_computed"] < resumed["n_points_stored"]
    assert resumed["n_points_stored"] - resumed["n_runs_computed"] == stored

    code, output = run_cli(*args, "--n-jobs", "1", "--out", str(tmp_path / "clean"))
    assert code == 0, output
    clean = json.loads((tmp_path / "clean" / "fit.json").read_text())
    for key in ("parameters", "chi2", "starts", "terms"):
        assert resumed["alternatives"][0][key] == clean["alternatives"][0][key], key
    assert resumed["n_points_stored"] == clean["n_points_stored"]


BAD_TARGETS = {
    "unknown path": (
        """
        observations:
          - {kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 20, sigma_mm_s: 1}
        parameters:
          - {name: p, paths: [substrate.tangential.mu_nope], low: 0.01, high: 0.1}
        """,
        "substrate.tangential.mu_nope",
    ),
    "empty": ("", "empty"),
    "bounds inverted": (
        """
        observations:
          - {kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 20, sigma_mm_s: 1}
        parameters:
          - {name: p, paths: [substrate.tangential.mu_inf], low: 0.1, high: 0.01}
        """,
        "must be below",
    ),
    "initial outside bounds": (
        """
        observations:
          - {kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 20, sigma_mm_s: 1}
        parameters:
          - {name: p, paths: [substrate.tangential.mu_inf], low: 0.01, high: 0.1, initial: 0.5}
        """,
        "outside the bounds",
    ),
    "body that does not exist": (
        """
        observations:
          - {kind: speed, substrate: cardboard, joints: [3, 5, 9], value_mm_s: 20, sigma_mm_s: 1}
        parameters:
          - {name: p, paths: [substrate.tangential.mu_inf], low: 0.01, high: 0.1}
        """,
        "unknown stiffness label 9",
    ),
    "wrong number of joints": (
        """
        observations:
          - {kind: order, substrate: cardboard, faster: [3, 5, 4], than: [[3, 5]], sigma_mm_s: 1}
        parameters:
          - {name: p, paths: [substrate.tangential.mu_inf], low: 0.01, high: 0.1}
        """,
        "passive joints",
    ),
    "unknown substrate": (
        """
        observations:
          - {kind: speed, substrate: carpet, joints: [3, 5, 4], value_mm_s: 20, sigma_mm_s: 1}
        parameters:
          - {name: p, paths: [substrate.tangential.mu_inf], low: 0.01, high: 0.1}
        """,
        "unknown substrate 'carpet'",
    ),
    "experiment value outside the bounds": (
        """
        observations:
          - {kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 20, sigma_mm_s: 1}
        parameters:
          - {name: p, paths: [substrate.tangential.mu_inf], low: 0.1, high: 0.2}
        """,
        "give an initial value inside the bounds",
    ),
}


@pytest.mark.parametrize("case", list(BAD_TARGETS))
def test_bad_targets_file_is_one_readable_error_exit_2(tmp_path, case):
    text, message = BAD_TARGETS[case]
    path = tmp_path / "bad.yaml"
    path.write_text(textwrap.dedent(text))
    code, output = run_cli("calibrate", "--targets", str(path), "--out", str(tmp_path / "o"))
    assert code == 2, output
    # one error: its line, or for a field of the file the file's line and the field's
    lines = [line for line in output.splitlines() if line.strip()]
    assert lines[0].startswith("error: ") and len(lines) <= 2, output
    assert message in lines[-1], output
    assert not (tmp_path / "o").exists(), "nothing is written before the targets are checked"


def test_fit_option_and_inverted_bounds_on_the_command_line(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_text(
        "observations:\n  - {kind: speed, substrate: cardboard, joints: [3, 5, 4],"
        " value_mm_s: 20, sigma_mm_s: 1}\n"
    )
    code, output = run_cli(
        "calibrate", "--targets", str(path), "--fit", "substrate.tangential.mu_inf=0.2:0.01"
    )
    assert code == 2 and output.startswith("error: --fit"), output
    code, output = run_cli("calibrate", "--targets", str(path))
    assert code == 2 and "nothing to fit" in output, output


def test_a_bad_held_out_mode_or_manifest_is_one_error_before_any_run(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_text(
        "observations:\n  - {kind: speed, substrate: cardboard, joints: [3, 5, 4],"
        " value_mm_s: 20, sigma_mm_s: 1}\nparameters:\n"
        "  - {name: p, paths: [substrate.tangential.mu_inf], low: 0.01, high: 0.2}\n"
    )
    out = tmp_path / "o"
    base = ["calibrate", "--targets", str(path), "--out", str(out)]
    code, output = run_cli(*base, "--held-out", "some")
    assert code == 2 and output.startswith("error: --held-out"), output
    assert "not one of none, grid, all" in output, output
    code, output = run_cli(*base, "--held-out", "grid", "--manifest", str(tmp_path / "no.yaml"))
    assert code == 2 and output.startswith("error: ") and "no.yaml" in output, output
    assert not out.exists(), "nothing is written before the held-out claims are checked"
