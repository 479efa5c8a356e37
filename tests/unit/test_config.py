"""Config validation: shipped files validate; bad input gives one readable error."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from undulate import config as cfg
from undulate.calibration.targets import Targets
from undulate.cli import app
from undulate.config.schema.priors import Priors
from undulate.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
SIMULATE = ROOT / "configs" / "experiments" / "simulate.yaml"

MODELS = {
    "substrates": cfg.Substrate,
    "materials": cfg.Material,
    "actuation": cfg.Actuation,
    "body": cfg.Body,
    "targets": Targets,
    "priors": Priors,
}
EXPERIMENTS = {
    "simulate": cfg.Experiment,
    "sweep_stiffness": cfg.StiffnessSweep,
    "sweep_frequency": cfg.FrequencySweep,
    "sweep_frequency_fig13": cfg.FrequencySweep,
}


@pytest.mark.parametrize(
    "path", sorted((ROOT / "configs").glob("*/*.yaml")), ids=lambda p: f"{p.parent.name}/{p.name}"
)
def test_every_shipped_yaml_validates(path):
    model = MODELS.get(path.parent.name) or EXPERIMENTS[path.stem]
    obj = cfg.load_config(model, path)
    # a resolved config round-trips through its own dump
    assert model.model_validate(obj.model_dump(mode="json")) == obj


def test_shipped_defaults_are_the_paper_estimate_set():
    exp = cfg.load_config(cfg.Experiment, SIMULATE)
    assert [m.label for m in exp.joints] == [3, 5, 4]
    assert exp.substrate.name == "cardboard" and exp.actuation.mode == "absolute"
    assert exp.body.lengths_m() == pytest.approx([0.0574] * 5)
    assert exp.body.inertias_kg_m2()[0] == pytest.approx(7.25e-6, rel=1e-3)


@pytest.mark.parametrize(
    "override, field, allowed",
    [
        ("bogus_key=1", "bogus_key", "Extra inputs are not permitted"),
        (
            "joints.0.stiffness_N_m_per_rad=-0.01",
            "joints.0.stiffness_N_m_per_rad",
            "allowed: 1e-09 <= value <= 1000",
        ),
        ("actuation.amplitude_rad=7.0", "actuation.amplitude_rad", "less than or equal to 1.57"),
        ("substrate=granite", "substrate", "allowed: cardboard, cloth, panel, pomc"),
        ("joints=[3, 5, 9]", "joints.2", "allowed labels: 1, 2, 3, 4, 5"),
        ("substrate.eps_m2_s2=0", "substrate.eps_m2_s2", "allowed: 1e-12 <= value <= 1"),
        ("body.n_links=2", "body.n_links", "greater than or equal to 3"),
        (
            "actuation.waveform.shape=sawtooth",
            "actuation.waveform",
            "'trapezoid', 'sine', 'table', 'square'",
        ),
        ("solver.method=Euler", "solver.method", "'RK45'"),
        ("actuation.omega_rad_s=.nan", "actuation.omega_rad_s", "finite number"),
    ],
)
def test_bad_config_gives_one_readable_error(override, field, allowed):
    with pytest.raises(ConfigError) as info:
        cfg.load_config(cfg.Experiment, SIMULATE, [override])
    text = str(info.value)
    lines = [ln for ln in text.splitlines()[1:] if ln.strip()]
    assert len(lines) == 1, text
    assert lines[0].strip().startswith(field + ":"), text
    assert allowed in text, text


def test_unit_overrides_accept_exponent_floats():
    exp = cfg.load_config(
        cfg.Experiment, SIMULATE, ["solver.rtol=1e-6", "substrate.normal.mu0=0.5"]
    )
    assert exp.solver.rtol == 1e-6 and exp.substrate.normal.mu0 == 0.5


def test_broken_yaml_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("substrate: cardboard\njoints: [3, 5\n")
    with pytest.raises(ConfigError, match=r"bad.yaml: broken YAML at line"):
        cfg.load_config(cfg.Experiment, bad)


@pytest.mark.parametrize(
    "override", ["substrate=granite", "joints.0.stiffness_N_m_per_rad=-1", "nokey"]
)
def test_cli_config_error_exits_2_without_traceback(override):
    result = CliRunner().invoke(app, ["simulate", "--set", override])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert "error:" in result.output


def test_substrate_path_reference(tmp_path):
    src = (
        (ROOT / "configs" / "substrates" / "panel.yaml")
        .read_text()
        .replace("name: panel", "name: my_panel")
    )
    (tmp_path / "mine.yaml").write_text(src)
    exp = cfg.load_config(cfg.Experiment, SIMULATE, [f"substrate={tmp_path / 'mine.yaml'}"])
    assert exp.substrate.name == "my_panel"


def test_config_hash_ignores_key_order_but_not_values():
    a = cfg.load_config(cfg.Experiment, SIMULATE)
    b = cfg.load_config(cfg.Experiment, SIMULATE, ["joints=[3, 5, 4]"])
    c = cfg.load_config(cfg.Experiment, SIMULATE, ["joints=[3, 5, 5]"])
    assert cfg.config_hash(a) == cfg.config_hash(b) != cfg.config_hash(c)


def test_table_waveform_file_resolves_relative_to_its_actuation_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # not the configs folder: the CSV must still be found
    exp = cfg.load_config(cfg.Experiment, SIMULATE, ["actuation=measured_servo"])
    wave = exp.actuation.waveform
    assert wave.shape == "table" and wave.file is None and len(wave.angle_rad) == 64
    # the samples are part of the resolved config, so they are part of its hash
    src = ROOT / "configs" / "actuation"
    lines = (src / "measured_servo.csv").read_text().splitlines()
    lines[1] = lines[1].split(",")[0] + ",0.3"
    (tmp_path / "mine.csv").write_text("\n".join(lines) + "\n")
    (tmp_path / "mine.yaml").write_text(
        (src / "measured_servo.yaml").read_text().replace("measured_servo.csv", "mine.csv")
    )
    other = cfg.load_config(cfg.Experiment, SIMULATE, [f"actuation={tmp_path / 'mine.yaml'}"])
    assert other.actuation.waveform.angle_rad[0] == 0.3
    assert cfg.config_hash(exp) != cfg.config_hash(other)


@pytest.mark.parametrize(
    "override, allowed",
    [
        ("substrate.normal.v_c_m_s=0", "allowed: 1e-09 <= value <= 100"),
        ("body.link_lengths_m=[0.05, 0.05, 0, 0.05, 0.05]", "allowed: 0.0001 <= value <= 1000"),
        ("actuation.waveform.beta=0", "allowed: 0.001 <= value <= 50"),
        ("protocol.samples_per_period=2", "allowed: 8 <= value <= 100000"),
    ],
)
def test_range_errors_state_the_whole_allowed_range(override, allowed):
    with pytest.raises(ConfigError, match=allowed):
        cfg.load_config(cfg.Experiment, SIMULATE, [override])
