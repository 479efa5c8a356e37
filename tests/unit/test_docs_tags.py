"""The provenance tags that docs/parameters.md gives agree with those of the shipped configs:
the joint materials (§3), the default actuation (§4) and the settings shared by the shipped
experiments (§6), in every experiment file that has the field."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from undulate import config as cfg
from undulate.sweeps.kinds import KINDS, get_kind

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "parameters.md").read_text()
TAGS = ("published", "derived", "estimated", "measured", "fitted")


def _section(number: int) -> str:
    start = DOC.index(f"\n## {number}. ")
    end = DOC.find("\n## ", start + 1)
    return DOC[start:end]


def _rows(text: str) -> list[list[str]]:
    rows = []
    for line in text.splitlines():
        if line.startswith("|") and not line.startswith("|---"):
            rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    return rows


def _tag(cell: str) -> str | None:
    """The tag a cell states: its first word, if that is a tag."""
    first = cell.split(" ")[0] if cell else ""
    return first if first in TAGS else None


def _documented(section: int, prefix: str = "") -> dict[str, str]:
    """Config path -> tag of the rows whose first cell names fields (in backticks)."""
    out = {}
    for row in _rows(_section(section)):
        if len(row) < 3:
            continue
        tag = _tag(row[2])
        for name in re.findall(r"`([a-z_][a-z0-9_.]*)`", row[0]):
            if tag and ("." in name or name.endswith(("_rad", "_rad_s", "_m_s2")) or prefix):
                out[prefix + name] = tag
    return out


def test_the_documented_actuation_tags_are_the_default_actuations():
    documented = _documented(4, prefix="actuation.")
    assert {"actuation.mode", "actuation.waveform.beta", "actuation.waveform.shape"} <= set(
        documented
    )
    experiment = cfg.load_config(cfg.Experiment, cfg.CONFIG_ROOT / "experiments" / "simulate.yaml")
    tags = cfg.value_sources(experiment)
    assert {k: tags.get(k) for k in documented} == documented


def test_the_documented_material_tags_are_the_material_files():
    rows = [r for r in _rows(_section(3)) if r and r[0].isdigit()]
    assert len(rows) == 5
    for label, file, _name, _k, k_tag, _b, b_tag in rows:
        material = cfg.load_config(
            cfg.Material, cfg.CONFIG_ROOT / "materials" / f"{file.strip('`')}.yaml"
        )
        assert material.label == int(label)
        assert (material.stiffness_source, material.damping_source) == (k_tag, b_tag), file


def _experiment_files() -> list[Path]:
    root = cfg.CONFIG_ROOT / "experiments"
    return sorted([*root.glob("*.yaml"), *(root / "paper").glob("fig*.yaml")])


def _tags_of(path: Path) -> dict[str, str]:
    doc = cfg.read_yaml(path)
    kind = next(
        (k for k in KINDS if get_kind(k).config_model().model_fields.keys() >= doc.keys()), None
    )
    model = (
        get_kind(kind).config_model()
        if kind and ("omega" in doc or "materials" in doc)
        else cfg.Experiment
    )
    return cfg.value_sources(cfg.load_config(model, path))


@pytest.mark.parametrize("path", _experiment_files(), ids=lambda p: p.name)
def test_the_documented_shared_settings_tags_are_every_experiments(path):
    documented = _documented(6)
    assert {"protocol.n_periods", "solver.rtol", "omega.step_rad_s", "gravity_m_s2"} <= set(
        documented
    )
    tags = _tags_of(path)
    shared = {k: tags[k] for k in documented if k in tags}
    assert shared, f"{path.name} has none of the documented settings"
    assert shared == {k: documented[k] for k in shared}, path.name
