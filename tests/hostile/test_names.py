"""Names that become part of file names (substrate and material ``name``): refused at the config
schema, so every command is covered, with one line naming the field, the value and the pattern.

Before the fix a substrate file named ``../../../ESCAPED`` used by ``sweep-stiffness`` wrote
``ESCAPED.png`` outside ``--out`` (issue 22)."""

from __future__ import annotations

from pathlib import Path

import pytest

from undulate import config as cfg
from undulate.errors import ConfigError

from .support import SHORT, files, new_files_outside, refused

NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$"  # the contract: shown in every refusal
CONFIGS = Path(__file__).resolve().parents[2] / "configs"
HOSTILE_NAMES = [
    "../../../ESCAPED",
    "sub/dir",
    "back\\slash",
    "nul\x00byte",
    "..",
    "a..b",
    ".hidden",
    "-dash",
    "",
    "x" * 65,
    "space name",
    "caf\u00e9",
]
SAFE_NAMES = ["cardboard", "dragon_skin_10", "A.b-c_1", "9", "x" * 64]


def _doc(kind: str, name: str) -> dict:
    doc = cfg.read_yaml(
        CONFIGS / kind / ("cardboard.yaml" if kind == "substrates" else "pdms.yaml")
    )
    return {**doc, "name": name}


@pytest.mark.parametrize("kind,model", [("substrates", cfg.Substrate), ("materials", cfg.Material)])
@pytest.mark.parametrize("name", HOSTILE_NAMES)
def test_a_name_that_is_not_one_safe_file_name_is_refused(kind, model, name):
    with pytest.raises(ConfigError) as err:
        cfg.validate(model, _doc(kind, name), source="(test)")
    message = str(err.value)
    assert "name" in message and NAME_PATTERN in message
    assert len(message.splitlines()) == 2  # the heading and the one problem


@pytest.mark.parametrize("kind,model", [("substrates", cfg.Substrate), ("materials", cfg.Material)])
@pytest.mark.parametrize("name", SAFE_NAMES)
def test_safe_names_are_accepted(kind, model, name):
    assert cfg.validate(model, _doc(kind, name), source="(test)").name == name


def _hostile_file(tmp_path: Path, kind: str, name: str) -> Path:
    path = tmp_path / f"hostile_{kind}.yaml"
    doc = _doc(kind, name)
    import yaml

    path.write_text(yaml.safe_dump(doc))
    return path


def test_sweep_stiffness_refuses_a_substrate_name_that_leaves_the_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sub = _hostile_file(tmp_path, "substrates", "../../../ESCAPED")
    deep = tmp_path / "a" / "b" / "c"
    deep.mkdir(parents=True)
    before = files(tmp_path)
    line = refused(
        "sweep-stiffness",
        *SHORT,
        "--set",
        "materials=[1, 5]",
        "--set",
        f"substrates=[{sub}]",
        "--out",
        deep / "out",
    )
    assert "substrates.0.name" in line and "ESCAPED" in line and NAME_PATTERN in line
    assert files(tmp_path) == before  # nothing written at all, ESCAPED.png least of all


def test_sweep_stiffness_refuses_a_material_name_with_a_slash(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    mat = _hostile_file(tmp_path, "materials", "sub/dir")
    before = files(tmp_path)
    line = refused(
        "sweep-stiffness",
        *SHORT,
        "--set",
        f"materials=[1, {mat}]",
        "--substrate",
        "cardboard",
        "--out",
        tmp_path / "out",
    )
    assert "materials.1.name" in line and "sub/dir" in line
    assert not new_files_outside(tmp_path, before)


def test_sweep_refuses_a_substrate_name_with_a_slash(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sub = _hostile_file(tmp_path, "substrates", "x/../../y")
    before = files(tmp_path)
    line = refused(
        "sweep",
        *SHORT,
        "--substrate",
        sub,
        "--grid",
        "gravity_m_s2=9,10",
        "--grid",
        "joints.0=1,5",
        "--out",
        tmp_path / "out",
    )
    assert "name" in line and "x/../../y" in line
    assert files(tmp_path) == before


def test_simulate_refuses_a_substrate_name_set_on_the_command_line(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = files(tmp_path)
    line = refused("simulate", *SHORT, "--set", "substrate.name=../up", "--out", tmp_path / "run")
    assert "substrate.name" in line and "../up" in line
    assert files(tmp_path) == before


def test_characterize_refuses_an_unsafe_name(tmp_path):
    from undulate.characterize.workflow import output_name

    with pytest.raises(Exception, match="--name") as err:
        output_name("../evil", tmp_path / "data.csv")
    assert NAME_PATTERN in str(err.value)
    # a data file stem is made safe, never refused
    assert output_name(None, tmp_path / "my data..v2+.csv") == "my_data.v2_"
