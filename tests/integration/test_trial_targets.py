"""``kind: trial`` observations: a targets file pointing at trial folders expands, when it
loads, into exactly the observations ``undulate track targets`` writes; a missing, foreign or
damaged folder, an unknown metric or too many trials is one error and exit 2 before any run."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from undulate.calibration.targets import load_targets
from undulate.cli import app
from undulate.config.limits import MAX_TRIALS_PER_OBSERVATION

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "tracks"
TRIALS = ("k1", "k2", "k3")
MANY = ", ".join(f"t{i}" for i in range(MAX_TRIALS_PER_OBSERVATION + 1))


def invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def trials(tmp_path_factory):
    """The three shipped synthetic Kinovea trials, imported with the CLI."""
    root = tmp_path_factory.mktemp("trials")
    for k, name in enumerate(TRIALS, start=1):
        r = invoke(
            "track",
            "import",
            EXAMPLES / f"kinovea_trial{k}.csv",
            "--spec",
            EXAMPLES / "kinovea.yaml",
            "--out",
            root / name,
        )
        assert r.exit_code == 0, r.output
    return root


def targets_file(folder: Path, body: str) -> Path:
    path = folder / "targets.yaml"
    path.write_text("observations:\n" + body)
    return path


TRIAL_OBSERVATION = """\
  - kind: trial
    trials: [k1, k2, k3]
    substrate: cardboard
    joints: [3, 5, 4]
"""


def test_trial_observations_expand_into_what_track_targets_writes(trials):
    written = trials / "written.yaml"
    r = invoke(
        "track",
        "targets",
        *(trials / t for t in TRIALS),
        "--substrate",
        "cardboard",
        "--joints",
        "[3, 5, 4]",
        "--out",
        written,
    )
    assert r.exit_code == 0, r.output
    expected, _ = load_targets(written)
    got, sha = load_targets(targets_file(trials, TRIAL_OBSERVATION))
    assert [o.kind for o in got.observations] == ["speed"] + ["metric"] * 7
    assert [o.model_dump() for o in got.observations] == [
        o.model_dump() for o in expected.observations
    ]
    # the hash covers the trials' values, not only the file's bytes
    import hashlib

    assert sha != hashlib.sha256((trials / "targets.yaml").read_bytes()).hexdigest()


def test_metrics_choose_the_observations_and_set_label_pass_through(trials):
    body = TRIAL_OBSERVATION + (
        "    metrics: [speed_mm_s, amplitude_link3_mm]\n"
        "    label: robot\n"
        "    set: {actuation.omega_rad_s: 15.7}\n"
    )
    got, _ = load_targets(targets_file(trials, body))
    speed, amp = got.observations
    assert (speed.kind, amp.kind, amp.metric) == ("speed", "metric", "amplitude_link3_mm")
    assert speed.label == "robot speed_mm_s" and amp.label == "robot amplitude_link3_mm"
    assert amp.set == {"actuation.omega_rad_s": 15.7} and 3.0 < amp.value < 3.8


def _simulate_folder(root: Path) -> Path:
    from undulate import storage

    folder = root / "sim"
    if not folder.exists():
        claim = storage.check_folder(folder, kind="simulate", what="run folder")
        claim.start()
        claim.finish([storage.write_json(folder / "summary.json", {"kind": "simulate"})])
    return folder


@pytest.mark.parametrize(
    ("case", "body", "message"),
    [
        ("missing", "  - {kind: trial, trials: [k1, nope], substrate: cardboard, joints: [3]}\n",
         "trial folder not found: nope"),
        ("simulate", "  - {kind: trial, trials: [sim], substrate: cardboard, joints: [3]}\n",
         "is a simulate folder, not a trial folder"),
        ("damaged", "  - {kind: trial, trials: [broken], substrate: cardboard, joints: [3]}\n",
         "broken"),
        ("metric", TRIAL_OBSERVATION + "    metrics: [speed_mm_s, wavelength_mm]\n",
         "'wavelength_mm' is not a trial metric"),
        ("link", TRIAL_OBSERVATION + "    metrics: [amplitude_link9_mm]\n",
         "no marker at the centre of link 9"),
        ("absolute", "  - {kind: trial, trials: [/etc], substrate: cardboard, joints: [3]}\n",
         "relative to the targets file"),
        ("unknown key", TRIAL_OBSERVATION + "    folder: k1\n", "folder"),
        ("too many", f"  - {{kind: trial, trials: [{MANY}], substrate: cardboard, joints: [3]}}\n",
         f"at most {MAX_TRIALS_PER_OBSERVATION}"),
    ],
)  # fmt: skip
def test_bad_trial_observations_are_one_error_and_exit_2(trials, tmp_path, case, body, message):
    _simulate_folder(trials)
    broken = trials / "broken"
    if not broken.exists():  # a trial folder whose trajectory was damaged after import
        import shutil

        shutil.copytree(trials / "k1", broken)
        (broken / "trajectory.parquet").write_bytes(b"not parquet")
    folder = tmp_path / "case"
    folder.mkdir()
    path = trials / f"bad-{case.replace(' ', '-')}.yaml"
    path.write_text("observations:\n" + body)
    r = invoke(
        "calibrate",
        "--targets",
        path,
        "--fit",
        "substrate.tangential.mu_inf=0.02:0.2:log",
        "--out",
        folder / "cal",
    )
    assert r.exit_code == 2, r.output
    # one error: its line, or for a field of the file the file's line and the field's
    lines = [line for line in r.output.splitlines() if line.strip()]
    assert lines[0].startswith("error: ") and len(lines) <= 2, r.output
    assert message in lines[-1] and "Traceback" not in r.output
    assert not (folder / "cal").exists()  # refused before any run


def test_calibrating_the_tangential_plateau_from_three_trials_recovers_it(trials, tmp_path):
    """The acceptance of issue 26: the shipped trials were filmed from the default run
    (cardboard); calibrating its tangential plateau on their mean speed (kind: trial) gives
    the generating value within two standard errors (about 20 model runs)."""
    import json

    from undulate import config as cfg
    from undulate.cli.support import EXPERIMENTS_DIR

    true = cfg.load_config(cfg.Experiment, EXPERIMENTS_DIR / "simulate.yaml")
    true_mu = true.substrate.tangential.mu_inf
    body = TRIAL_OBSERVATION + "    metrics: [speed_mm_s]\n"
    r = invoke(
        "calibrate",
        "--targets",
        targets_file(trials, body),
        "--fit",
        "substrate.tangential.mu_inf=0.02:0.2:log",
        "--n-starts",
        "1",
        # the shipped synthetic trials were filmed from 20-period runs: the same protocol
        "--set",
        "protocol.stop=fixed",
        "--out",
        tmp_path / "cal",
    )
    assert r.exit_code == 0, r.output
    fit = json.loads((tmp_path / "cal" / "fit.json").read_text())
    (p,) = fit["alternatives"][0]["parameters"]
    assert 0 < p["standard_error"] < 0.01 * true_mu
    assert abs(p["estimate"] - true_mu) < 2.0 * p["standard_error"], p


def test_froude_without_a_substrate_is_left_out_by_default_and_refused_by_name(tmp_path):
    """A trial imported without a substrate has no Froude number: the default metrics leave
    it out (as track targets does), a metrics: list naming it is refused."""
    r = invoke(
        "track",
        "import",
        EXAMPLES / "kinovea_trial1.csv",
        "--spec",
        EXAMPLES / "kinovea.yaml",
        "--set",
        "substrate=null",
        "--out",
        tmp_path / "k1",
    )
    assert r.exit_code == 0, r.output
    one = "  - {kind: trial, trials: [k1], substrate: cardboard, joints: [3, 5, 4]}\n"
    got, _ = load_targets(targets_file(tmp_path, one))
    names = [getattr(o, "metric", "speed") for o in got.observations]
    assert "froude" not in names and names[:2] == ["speed", "stride_length_mm"]
    asked = one.replace("}\n", ", metrics: [froude]}\n")
    r = invoke("calibrate", "--targets", targets_file(tmp_path, asked), "--out", tmp_path / "c")
    assert r.exit_code == 2 and "the trials give no value" in r.output, r.output
    assert len(r.output.strip().splitlines()) == 1 and not (tmp_path / "c").exists()
