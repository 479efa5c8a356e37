"""``optimize`` resumes from a checkpoint that is data only: a study folder from elsewhere
cannot run code on resume, a damaged or forged checkpoint is one error line, and resuming still
ends with the trials of an uninterrupted run, bit for bit.

Before the fix ``optimize`` resumed from ``checkpoint.pkl`` with ``pickle.load``: a pickle in a
copied study folder ran its code (issue 22)."""

from __future__ import annotations

import json
import os
import pickle
from pathlib import Path

import pandas as pd
import pytest

from undulate import config as cfg
from undulate.studies.design import expand_all, parse_design_variable
from undulate.studies.optimize import optimize
from undulate.studies.trials import Constraints
from undulate.sweeps.execution import ExecutionSettings

from .support import SHORT, files, refused

ROOT = Path(__file__).resolve().parents[2]
TIMINGS = ["wall_time_s", "integration_wall_s", "generation_wall_s"]  # differ run to run
VARY = "joints.*.stiffness_N_m_per_rad=1e-3:1:log"
OPTIMIZE = ["optimize", *SHORT, "--vary", VARY, "--budget", "12", "--popsize", "6"]
OPTIMIZE += ["--seed", "1", "--allow-unconverged", "--no-snap", "--n-jobs", "1"]


class _RunsCode:
    """Unpickling this creates the file named by its argument: proof that code ran."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


def test_a_pickle_in_a_study_folder_is_never_loaded(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "study"
    out.mkdir()
    marker = tmp_path / "CODE_RAN"
    (out / "checkpoint.pkl").write_bytes(pickle.dumps({"format": _RunsCode(marker)}))
    line = refused(*OPTIMIZE, "--out", out)
    assert "checkpoint.pkl" in line  # refused by name (a foreign file, or an old pickle)
    assert not marker.exists()
    assert not (out / "points").exists()  # refused before any run


@pytest.mark.parametrize(
    "content",
    [
        b"\x80\x04K\x01.",  # a pickle under the new name
        b"[1, 2, 3]",
        b'{"format": "undulate-optimize/2", "study_hash": "x"}',
        b"not json at all",
    ],
)
def test_a_damaged_or_foreign_checkpoint_is_one_line(tmp_path, content):
    out = tmp_path / "study"
    out.mkdir()
    (out / "checkpoint.json").write_bytes(content)
    refused(*OPTIMIZE, "--out", out)
    assert not (out / "points").exists()


def test_a_checkpoint_that_is_a_fifo_or_a_device_is_refused(tmp_path):
    out = tmp_path / "study"
    out.mkdir()
    os.mkfifo(out / "checkpoint.json")  # a FIFO no one writes to would hang a plain read
    # refused without a hang: by the folder check (a file undulate did not write there) or,
    # in a folder of this study, by the reader (not a regular file)
    assert "checkpoint.json" in refused(*OPTIMIZE, "--out", out)
    (out / "checkpoint.json").unlink()
    (out / "checkpoint.json").symlink_to("/dev/zero")
    assert "checkpoint.json" in refused(*OPTIMIZE, "--out", out)


def _base() -> cfg.Experiment:
    overrides = [SHORT[i + 1] for i in range(0, len(SHORT), 2)]
    return cfg.load_config(cfg.Experiment, ROOT / "configs/experiments/simulate.yaml", overrides)


def _trials(out: Path) -> pd.DataFrame:
    t = pd.read_parquet(out / "trials.parquet")
    return t.drop(columns=[c for c in TIMINGS if c in t])


def _kwargs(objective: str) -> dict:
    base = _base()
    variables = expand_all([parse_design_variable(VARY)], base.model_dump(mode="json"))
    return dict(
        base=base,
        variables=variables,
        objective=objective,
        budget=12,
        popsize=6,
        seed=1,
        constraints=Constraints(converged_only=False),
        snap_materials=False,
        tight_check=False,
        figures=False,
        execution=ExecutionSettings(n_jobs=1),
    )


@pytest.mark.parametrize("objective", ["speed", "pareto"])
def test_resume_from_the_data_checkpoint_is_bit_identical(objective, tmp_path):
    kwargs = _kwargs(objective)
    whole = optimize(**kwargs, out_dir=tmp_path / "whole")
    optimize(**kwargs, out_dir=tmp_path / "part", stop_after_generations=1)
    state = json.loads((tmp_path / "part" / "checkpoint.json").read_text())
    assert state["generation"] == 1 and len(state["asked"]) == 1
    rest = optimize(**kwargs, out_dir=tmp_path / "part")
    pd.testing.assert_frame_equal(_trials(tmp_path / "whole"), _trials(tmp_path / "part"))
    assert rest.best["optima"] == whole.best["optima"]


def test_a_checkpoint_of_this_study_that_is_a_device_is_refused_by_the_reader(tmp_path):
    out = tmp_path / "part"
    optimize(**_kwargs("speed"), out_dir=out, stop_after_generations=1)
    (out / "checkpoint.json").unlink()
    (out / "checkpoint.json").symlink_to("/dev/zero")
    assert "regular file" in refused(*OPTIMIZE, "--out", out)


def test_a_forged_design_in_the_checkpoint_does_not_replay(tmp_path):
    kwargs = _kwargs("speed")
    out = tmp_path / "part"
    optimize(**kwargs, out_dir=out, stop_after_generations=1)
    state = json.loads((out / "checkpoint.json").read_text())
    state["asked"][0][0][0] = 0.123456789
    (out / "checkpoint.json").write_text(json.dumps(state))
    before = files(out)
    line = refused(*OPTIMIZE, "--out", out)
    assert "does not replay" in line
    assert files(out) == before
