"""Named parameter sets: paper-estimate (the shipped configs) and the sets under
configs/parameter_sets/, selected by one switch (``parameter_set``)."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import pytest

from undulate import config as cfg
from undulate.config import resolution
from undulate.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
SIMULATE = ROOT / "configs" / "experiments" / "simulate.yaml"
SWEEP = ROOT / "configs" / "experiments" / "sweep_stiffness.yaml"
CALIBRATED = ROOT / "configs" / "parameter_sets" / "paper-calibrated"


def test_default_is_paper_estimate_and_naming_it_changes_nothing():
    default = cfg.load_config(cfg.Experiment, SIMULATE)
    named = cfg.load_config(cfg.Experiment, SIMULATE, ["parameter_set=paper-estimate"])
    assert default.parameter_set == "paper-estimate"
    assert cfg.config_hash(default) == cfg.config_hash(named)
    assert "parameter_set" not in default.model_dump()


def test_unknown_parameter_set_is_one_readable_error():
    with pytest.raises(ConfigError, match="unknown parameter set 'nope'; allowed: paper-estimate"):
        cfg.load_config(cfg.Experiment, SIMULATE, ["parameter_set=nope"])


def test_a_set_replaces_the_files_it_holds_and_keeps_the_others(tmp_path, monkeypatch):
    root = tmp_path / "configs"
    shutil.copytree(ROOT / "configs", root, ignore=shutil.ignore_patterns("parameter_sets"))
    folder = root / "parameter_sets" / "mine" / "substrates"
    folder.mkdir(parents=True)
    text = (root / "substrates" / "cardboard.yaml").read_text()
    (folder / "cardboard.yaml").write_text(text.replace("mu_inf: 0.06 ", "mu_inf: 0.09 "))
    monkeypatch.setattr(resolution, "CONFIG_ROOT", root)
    base = cfg.load_config(cfg.Experiment, root / "experiments" / "simulate.yaml")
    mine = cfg.load_config(
        cfg.Experiment,
        root / "experiments" / "simulate.yaml",
        ["parameter_set=mine", "substrate.normal.mu0=0.5"],  # an override inlines the set's file
    )
    assert base.substrate.tangential.mu_inf == 0.06
    assert mine.substrate.tangential.mu_inf == 0.09 and mine.substrate.normal.mu0 == 0.5
    assert mine.joints == base.joints and mine.actuation == base.actuation
    sweep = cfg.load_config(
        cfg.StiffnessSweep, root / "experiments" / "sweep_stiffness.yaml", ["parameter_set=mine"]
    )
    assert sweep.substrates[0].tangential.mu_inf == 0.09
    assert cfg.config_hash(mine) != cfg.config_hash(base)


def test_shipped_paper_calibrated_set_is_fitted_to_figure_10():
    targets = ROOT / "configs" / "targets" / "paper_fig10.yaml"
    sha = hashlib.sha256(targets.read_bytes()).hexdigest()
    files = sorted(CALIBRATED.glob("*/*.yaml"))
    assert {p.parent.name for p in files} >= {"substrates", "materials", "actuation"}
    models = {"substrates": cfg.Substrate, "materials": cfg.Material, "actuation": cfg.Actuation}
    for path in files:
        obj = cfg.load_config(models[path.parent.name], path)
        # the least certain value: estimated while the file still holds paper-estimate's
        assert "fitted" in cfg.value_sources(obj).values(), path
        estimated = "estimated" in cfg.value_sources(obj).values()
        assert obj.provenance.source == ("estimated" if estimated else "fitted"), path
        assert obj.provenance.data_sha256 == sha, path
        assert Path(obj.provenance.data_file).name == "paper_fig10.yaml", path
        assert "undulate calibrate" in obj.provenance.created_by, path
    exp = cfg.load_config(cfg.Experiment, SIMULATE, ["parameter_set=paper-calibrated"])
    assert exp.substrate.tangential.source == "fitted"
    assert all(j.damping_source == "fitted" for j in exp.joints)
    assert cfg.value_sources(exp)["actuation.waveform.beta"] == "fitted"
    sweep = cfg.load_config(cfg.StiffnessSweep, SWEEP, ["parameter_set=paper-calibrated"])
    assert all(s.tangential.source == "fitted" for s in sweep.substrates)
