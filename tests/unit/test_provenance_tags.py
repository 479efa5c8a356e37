"""Every number of every shipped config carries a machine-readable provenance tag, and the
known estimates are tagged ``estimated``."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import ValidationError

from undulate import config as cfg
from undulate.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
MODELS = {
    "substrates": cfg.Substrate,
    "materials": cfg.Material,
    "actuation": cfg.Actuation,
    "body": cfg.Body,
}
# references to other files (their values are tagged there), not values of this file
REFERENCES = set(cfg.REFERENCE_KINDS)
# targets files are observations, not parameter values: each observation names its source
# (test_every_observation_names_its_source); the parameter sets' files are checked like the
# shipped ones
TARGETS = sorted((ROOT / "configs" / "targets").glob("*.yaml"))
FILES = sorted(
    [
        # priors are ranges over the estimated values, not values: the priors model requires a
        # reason for each range and choice (undulate.config.schema.priors)
        *(
            p
            for p in (ROOT / "configs").glob("*/*.yaml")
            if p.parent.name not in ("targets", "priors")
        ),
        *(ROOT / "configs" / "parameter_sets").glob("*/*/*.yaml"),
        # a track spec (examples/tracks/) describes a recording (markers, scale, frame rate),
        # not model parameters: its model is undulate.tracks.schema, checked by its own tests
        *(p for p in (ROOT / "examples").glob("*/*.yaml") if p.parent.name != "tracks"),
    ],
    key=lambda p: p.as_posix(),
)


def _model_of(path: Path) -> type[cfg.Model]:
    kind = path.parent.name
    if kind in MODELS:
        return MODELS[kind]
    doc = cfg.read_yaml(path)
    if "materials" in doc:
        return cfg.StiffnessSweep
    if "joint_sets" in doc:
        return cfg.FrequencySweep
    return cfg.Experiment


def _numbers(doc: object, prefix: str = "") -> list[str]:
    """Field paths of every number in a YAML document (a list of numbers is one value)."""
    if isinstance(doc, dict):
        out = []
        for key, value in doc.items():
            # an uncertainty map holds the standard errors of its siblings, not values
            # (test_every_uncertainty_belongs_to_a_tagged_value)
            if key in ("provenance", "uncertainty") or (
                not prefix and key in REFERENCES and not isinstance(value, dict)
            ):
                continue
            out += _numbers(value, f"{prefix}{key}.")
        return out
    if isinstance(doc, list):
        if doc and all(isinstance(v, int | float) and not isinstance(v, bool) for v in doc):
            return [prefix.rstrip(".")]
        return [p for i, v in enumerate(doc) for p in _numbers(v, f"{prefix}{i}.")]
    if isinstance(doc, int | float) and not isinstance(doc, bool):
        return [prefix.rstrip(".")]
    return []


def test_the_shipped_files_are_all_checked():
    names = {p.relative_to(ROOT).as_posix() for p in FILES}
    assert "configs/actuation/default.yaml" in names and "configs/body/default.yaml" in names
    assert "examples/substrates/table_friction.yaml" in names
    assert len(names) >= 18  # 17 under configs/ and at least one example


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_number_has_a_tag(path):
    model = cfg.load_config(_model_of(path), path)
    tags = cfg.value_sources(model)
    numbers = _numbers(cfg.read_yaml(path))
    assert numbers
    untagged = [n for n in numbers if n not in tags]
    assert not untagged, f"{path.name}: no provenance tag for {untagged}"


def _uncertainties(doc: object, prefix: str = "") -> list[str]:
    """Field paths of the values that ``uncertainty`` maps give standard errors for."""
    out: list[str] = []
    if isinstance(doc, dict):
        for key, value in doc.items():
            if key == "uncertainty" and isinstance(value, dict):
                out += [f"{prefix}{k}" for k in value]
            elif isinstance(value, dict | list) and key != "provenance":
                out += _uncertainties(value, f"{prefix}{key}.")
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += _uncertainties(v, f"{prefix}{i}.")
    return out


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_uncertainty_belongs_to_a_tagged_value(path):
    model = cfg.load_config(_model_of(path), path)
    tags = cfg.value_sources(model)
    doc = cfg.read_yaml(path)
    numbers = set(_numbers(doc))
    for field in _uncertainties(doc):
        assert field in numbers and field in tags, f"{path.name}: uncertainty of {field}"


def _tags(kind: str, name: str) -> dict[str, str]:
    model = cfg.load_config(MODELS[kind], cfg.CONFIG_ROOT / kind / f"{name}.yaml")
    return cfg.value_sources(model) | {"(file)": model.provenance.source}


def test_known_estimates_are_tagged_estimated():
    actuation = _tags("actuation", "default")
    assert actuation["waveform.beta"] == "estimated"
    assert actuation["waveform.shape"] == "estimated"  # the tanh formula
    assert actuation["amplitude_rad"] == actuation["omega_rad_s"] == "published"
    assert actuation["mode"] == "derived"
    body = _tags("body", "default")
    for split in ("link_lengths_m", "link_masses_kg", "link_inertias_kg_m2"):
        assert body[split] == "estimated"
    assert body["total_length_m"] == body["total_mass_kg"] == "published"
    for name in cfg.shipped_names("materials"):
        tags = _tags("materials", name)
        assert tags["damping_N_m_s_per_rad"] == "estimated"
        assert tags["stiffness_N_m_per_rad"] == "published"
    for name in cfg.shipped_names("substrates"):
        tags = _tags("substrates", name)
        coefficients = {k: v for k, v in tags.items() if k.startswith(("normal.", "tangential."))}
        assert coefficients and set(coefficients.values()) == {"estimated"}
        assert tags["eps_m2_s2"] == "published"


PARAMETER_FILES = [p for p in FILES if p.parent.name in MODELS]


@pytest.mark.parametrize("path", PARAMETER_FILES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_a_file_holding_an_estimate_is_not_tagged_published(path):
    model = cfg.load_config(_model_of(path), path)
    if "estimated" in cfg.value_sources(model).values():
        assert model.provenance.source == "estimated"


def test_no_shipped_comment_cites_files_users_do_not_have():
    for path in FILES:
        assert "shared/" not in path.read_text(), path


def test_a_tag_must_name_a_field():
    doc = cfg.read_yaml(cfg.CONFIG_ROOT / "actuation" / "default.yaml")
    doc["provenance"]["values"]["waveform.betta"] = "estimated"
    with pytest.raises(ValidationError, match=r"waveform\.betta"):
        cfg.Actuation.model_validate(doc)
    doc["provenance"]["values"] = {"omega_rad_s": "guessed"}
    with pytest.raises(ValidationError, match="omega_rad_s"):
        cfg.Actuation.model_validate(doc)


def test_overriding_the_waveform_keeps_the_config_valid():
    exp = cfg.load_config(
        cfg.Experiment,
        cfg.CONFIG_ROOT / "experiments" / "simulate.yaml",
        ["actuation.waveform={shape: sine}"],
    )
    tags = cfg.value_sources(exp)
    assert "actuation.waveform.beta" not in tags  # a sine has no beta
    assert tags["actuation.omega_rad_s"] == "published"


def test_a_misspelt_tag_is_a_config_error(tmp_path):
    body = tmp_path / "body.yaml"
    body.write_text(
        "total_length_m: 0.3\ntotal_mass_kg: 0.1\n"
        "provenance:\n  source: measured\n  values:\n    total_mass_g: measured\n"
    )
    with pytest.raises(ConfigError, match="total_mass_g"):
        cfg.load_config(cfg.Body, body)


@pytest.mark.parametrize("path", TARGETS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_observation_names_its_source(path):
    from undulate.calibration import load_targets

    targets, _ = load_targets(path)
    assert "Yaqoob et al. 2023" in targets.source
    for obs in targets.observations:
        assert "figure" in obs.source or "table" in obs.source, obs
