"""``reproduce``: the optima runs (figure 11) use the substrate and materials the stiffness study
used, not a shipped file of the same name; a folder holds one protocol, so studies run with
other ``--set`` overrides than those already in it are refused, and each study's overrides are
recorded (issue 22)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import yaml

from undulate import config as cfg
from undulate.report.reproduce import optimum_overrides

from .support import files, refused

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "configs" / "experiments"


def _own_panel(tmp_path: Path) -> Path:
    """A substrate file named ``panel`` whose friction is not the shipped panel's."""
    doc = cfg.read_yaml(ROOT / "configs" / "substrates" / "panel.yaml")
    doc["normal"] = {"law": "constant", "mu0": 0.123}
    doc["tangential"] = {"law": "constant", "mu0": 0.0456}
    path = tmp_path / "my_panel.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_the_optimum_runs_on_the_substrate_file_the_stiffness_study_used(tmp_path):
    from undulate.sweeps.tables import material_hash

    sweep = cfg.load_config(
        cfg.StiffnessSweep,
        EXPERIMENTS / "sweep_stiffness.yaml",
        [f"substrates=[{_own_panel(tmp_path)}]", "materials=[1, 5]"],
    )
    soft, stiff = sweep.materials
    row = {"substrate": "panel", "combination": "(5,1,5)", "optimum": "(5,1,5)"}
    cols = {"substrate": "panel", "combination": "(5,1,5)"}
    for j, m in enumerate((stiff, soft, stiff), start=1):
        cols.update(
            {
                f"k{j}_label": m.label,
                f"k{j}_material_hash": material_hash(m),
                f"k{j}_stiffness_N_m_per_rad": m.stiffness_N_m_per_rad,
            }
        )
    table = pd.DataFrame([cols])
    sets = optimum_overrides(pd.Series(row), table, sweep)
    exp = cfg.load_config(cfg.Experiment, EXPERIMENTS / "simulate.yaml", sets)
    assert exp.substrate == sweep.substrates[0]
    assert exp.substrate.normal.mu0 == 0.123  # the study's file, not the shipped panel
    assert list(exp.joints) == [stiff, soft, stiff]


def _record(out: Path, overrides: list[str]) -> None:
    out.mkdir()
    (out / "reproduce.json").write_text(
        json.dumps(
            {
                "manifest": str(EXPERIMENTS / "paper" / "studies.yaml"),
                "overrides": overrides,
                "studies": [{"id": "fig10", "overrides": overrides}],
            }
        )
    )


def test_reproduce_refuses_to_mix_protocols_in_one_folder(tmp_path):
    out = tmp_path / "paper"
    _record(out, ["protocol.stop=fixed", "protocol.n_periods=6"])
    before = files(tmp_path)
    line = refused(
        "reproduce",
        "--out",
        out,
        "--only",
        "fig08",
        "--set",
        "protocol.stop=fixed",
        "--set",
        "protocol.n_periods=8",
    )
    assert "fig10" in line and "protocol.n_periods=6" in line and "protocol.n_periods=8" in line
    assert files(tmp_path) == before
    line = refused("reproduce", "--out", out, "--only", "fig08")  # no --set is another protocol
    assert "no --set" in line


def test_reproduce_refuses_a_record_that_is_not_one(tmp_path):
    out = tmp_path / "paper"
    out.mkdir()
    for text in ("{}", "[]", '{"studies": 3}', "not json"):
        (out / "reproduce.json").write_text(text)
        before = files(tmp_path)
        assert "reproduce.json" in refused("reproduce", "--out", out, "--only", "fig08")
        assert files(tmp_path) == before


def test_a_substrate_without_an_optimum_is_skipped_not_a_traceback(tmp_path):
    """A stiffness summary read back from its table holds NaN, not None, where a substrate has
    no used run: the optima study skips that substrate (it raised IndexError)."""
    from types import SimpleNamespace

    from undulate.report.reproduce import _run_optima
    from undulate.report.spec import OPTIMA_RUNS, Study

    study = Study(
        id="fig11", title="optima", kind=OPTIMA_RUNS, config="fig11.yaml", optima_of="fig10"
    )
    source = SimpleNamespace(
        extra=pd.DataFrame([{"substrate": "cardboard", "optimum": float("nan")}]),
        table=pd.DataFrame({"substrate": [], "combination": []}),
    )
    run = _run_optima(study, EXPERIMENTS / "simulate.yaml", tmp_path, [], source, [])
    assert run.statuses == {"ok": 0, "not_converged": 0}
    assert not (tmp_path / "fig11").exists() or not any((tmp_path / "fig11").iterdir())
