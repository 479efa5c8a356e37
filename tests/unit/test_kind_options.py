"""A kind's command is made from its data (undulate.cli.sweeps): its own options first, then
the options every sweep command takes; its own options reach SweepKind.load."""

from __future__ import annotations

from typing import Any

import pytest
import typer
from typer.testing import CliRunner

import undulate.sweeps
from undulate.cli import app
from undulate.cli.sweeps import _register_sweep
from undulate.errors import ConfigError
from undulate.sweeps.kinds import KINDS
from undulate.sweeps.kinds.base import KindOption
from undulate.sweeps.kinds.stiffness import StiffnessKind

from ..conftest import SIMULATE_YAML


def _params(command: str) -> list[str]:
    click_app = typer.main.get_command(app)
    return [p.name for p in click_app.commands[command].params]  # type: ignore[attr-defined]


def test_every_kind_command_takes_its_own_options_then_the_shared_ones() -> None:
    shared = _params("sweep-stiffness")
    assert "grid" not in shared
    for kind in KINDS.values():
        own = [o.name for o in kind.options]
        assert _params(kind.command) == own + shared
    assert [o.name for o in KINDS["sweep"].options] == ["grid"]


def test_an_option_declared_as_data_reaches_the_kinds_load(monkeypatch) -> None:
    class Tagged(StiffnessKind):
        command = "sweep-tagged"
        options = (KindOption("tag", ("--tag", "-t"), "T", "A tag (repeatable)."),)

    seen: dict[str, Any] = {}

    def sweep_from_config(**kwargs: Any) -> Any:
        seen.update(kwargs)
        raise ConfigError("stopped before running")

    monkeypatch.setattr(undulate.sweeps, "sweep_from_config", sweep_from_config)
    tagged = typer.Typer()
    _register_sweep(tagged, Tagged())
    tagged.command("other")(lambda: None)  # a group, so the command is named as in undulate
    runner = CliRunner()
    help_text = runner.invoke(tagged, ["sweep-tagged", "--help"]).output
    assert "--tag" in help_text and "A tag (repeatable)." in help_text
    result = runner.invoke(tagged, ["sweep-tagged", "-t", "a", "--tag", "b", "-j", "1"])
    assert result.exit_code == 2
    assert "error: stopped before running" in result.output
    assert seen["kind"] == "sweep-tagged"
    assert seen["kind_options"] == {"tag": ["a", "b"]}
    assert seen["execution"].n_jobs == 1


def test_load_refuses_options_a_kind_does_not_declare() -> None:
    with pytest.raises(TypeError, match="grid"):
        KINDS["sweep-stiffness"].load(config_path="x.yaml", overrides=[], grid=["a=1"])


def test_the_field_grid_load_needs_an_axis() -> None:
    with pytest.raises(ConfigError, match="--grid: give at least one axis"):
        KINDS["sweep"].load(config_path=SIMULATE_YAML, overrides=[], grid=[])
    sweep = KINDS["sweep"].load(
        config_path=SIMULATE_YAML, overrides=[], grid=["actuation.omega_rad_s=5,6"]
    )
    assert [(a.path, a.values) for a in sweep.grid] == [("actuation.omega_rad_s", [5.0, 6.0])]
