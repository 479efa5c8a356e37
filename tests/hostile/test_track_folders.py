"""Trial and compare folders keep the study-folder rules (issue 21 point 6, issue 22 "Data loss
and mixing", for the commands of issue 26): ``track import`` and ``compare`` check the folder's
identity before any work, never write into a folder of another kind, and write their manifest
last; no other command writes into theirs. Inputs are the shipped synthetic examples.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.hostile.test_folders import copy_of, one_error_line, simulate, snapshot, sweep
from tests.integration.helpers import ROOT, SHORT, run_cli
from undulate import storage

TRACKS = ROOT / "examples" / "tracks"
SPEC = TRACKS / "kinovea.yaml"


def track_import(export: str, out: Path) -> tuple[int, str]:
    return run_cli("track", "import", str(TRACKS / export), "--spec", str(SPEC), "--out", str(out))


@pytest.fixture(scope="module")
def made(tmp_path_factory) -> dict[str, Path]:
    """A simulate run, a trial of the first Kinovea example and their comparison."""
    root = tmp_path_factory.mktemp("tracks")
    run = simulate(root / "run")
    code, output = track_import("kinovea_trial1.csv", root / "trial")
    assert code == 0, output
    code, output = run_cli("compare", str(root / "trial"), str(run), "--out", str(root / "cmp"))
    assert code == 0, output
    return {"simulate": run, "trial": root / "trial", "compare": root / "cmp"}


def test_trial_and_compare_folders_have_a_finished_manifest_with_their_inputs(made):
    trial = storage.read_manifest(made["trial"])
    assert (trial.kind, trial.status) == ("trial", "finished")
    prov = json.loads((made["trial"] / "provenance.json").read_text())
    assert trial.identity == prov["source_sha256"]
    assert [i.sha256 for i in trial.inputs if i.role == "export"] == [prov["source_sha256"]]
    assert [i.role for i in trial.inputs] == ["export", "track yaml"]
    assert trial.files == ["provenance.json", "summary.json", "trajectory.parquet", "trial.yaml"]
    compare = storage.read_manifest(made["compare"])
    assert (compare.kind, compare.status) == ("compare", "finished")
    assert [i.role for i in compare.inputs] == ["trial trajectory", "run trajectory"]
    assert (
        compare.inputs[0].sha256
        == storage.file_input("", made["trial"] / "trajectory.parquet")["sha256"]
    )
    assert "compare.png" in compare.files and "compare.json" in compare.files


@pytest.mark.parametrize("other", ["simulate", "sweep", "compare"])
def test_track_import_into_a_folder_of_another_kind_is_refused_and_writes_nothing(
    made, other, tmp_path
):
    if other == "sweep":
        target = tmp_path / "sweep"
        assert sweep(target)[0] == 0
    else:
        target = copy_of(made[other], tmp_path)
    before = snapshot(target)
    # a missing export: the folder is refused before the export is read
    line = one_error_line(*track_import("missing.csv", target))
    assert f"is a {other} folder" in line and "undulate track import does not write" in line
    line = one_error_line(*track_import("kinovea_trial1.csv", target))
    assert f"is a {other} folder" in line
    assert snapshot(target) == before


@pytest.mark.parametrize("other", ["simulate", "trial"])
def test_compare_into_a_folder_of_another_kind_is_refused_and_writes_nothing(made, other, tmp_path):
    target = copy_of(made[other], tmp_path)
    before = snapshot(target)
    line = one_error_line(
        *run_cli("compare", str(made["trial"]), str(made["simulate"]), "--out", str(target))
    )
    assert f"is a {other} folder" in line and "undulate compare does not write" in line
    assert snapshot(target) == before


def test_no_other_command_writes_into_a_trial_folder(made, tmp_path):
    trial = copy_of(made["trial"], tmp_path)
    before = snapshot(trial)
    assert "is a trial folder" in one_error_line(*sweep(trial))
    line = one_error_line(*run_cli("simulate", *SHORT, "--overwrite", "--out", str(trial)))
    assert "is a trial folder" in line
    line = one_error_line(*run_cli("animate", str(trial)))
    assert "is a trial folder" in line and "simulate folders only" in line
    assert snapshot(trial) == before


def test_a_reimport_of_the_same_export_replaces_the_trial_another_export_is_refused(made, tmp_path):
    trial = copy_of(made["trial"], tmp_path)
    first = storage.read_manifest(trial)
    code, output = track_import("kinovea_trial1.csv", trial)
    assert code == 0, output
    again = storage.read_manifest(trial)
    assert again.status == "finished" and again.identity == first.identity
    assert again.files == first.files
    before = snapshot(trial)
    line = one_error_line(*track_import("kinovea_trial2.csv", trial))
    assert "holds the trial of another export" in line
    assert snapshot(trial) == before


def test_a_compare_rerun_replaces_the_comparison(made, tmp_path):
    cmp = copy_of(made["compare"], tmp_path)
    code, output = run_cli("compare", str(made["trial"]), str(made["simulate"]), "--out", str(cmp))
    assert code == 0, output
    assert storage.read_manifest(cmp).status == "finished"
    assert sorted(p.name for p in cmp.iterdir()) == sorted(
        ["compare.csv", "compare.json", "compare.png", "manifest.json", "provenance.json"]
    )


def test_both_commands_refuse_a_folder_of_foreign_files(made, tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    for result in (
        track_import("kinovea_trial1.csv", mine),
        run_cli("compare", str(made["trial"]), str(made["simulate"]), "--out", str(mine)),
    ):
        line = one_error_line(*result)
        assert "did not write" in line and "thesis.tex" in line
    assert sorted(p.name for p in mine.iterdir()) == ["thesis.tex"]


def test_an_import_that_fails_while_writing_says_so_and_is_never_compared(
    made, tmp_path, monkeypatch
):
    real = storage.write_json

    def disk_full(path, data):
        if Path(path).name == "provenance.json":
            raise storage.StorageError("disk full")
        return real(path, data)

    monkeypatch.setattr(storage, "write_json", disk_full)
    out = tmp_path / "trial"
    assert "disk full" in one_error_line(*track_import("kinovea_trial1.csv", out))
    monkeypatch.setattr(storage, "write_json", real)
    manifest = storage.read_manifest(out)
    assert manifest.status == "failed" and "disk full" in manifest.message
    code, shown = run_cli("show", str(out))
    assert code == 0 and "trial (failed: disk full" in shown, shown
    line = one_error_line(*run_cli("compare", str(out), str(made["simulate"])))
    assert "not a finished trial folder" in line and "failed" in line


def test_a_trial_folder_written_before_manifests_is_a_trial_not_a_simulate_run(made, tmp_path):
    legacy = copy_of(made["trial"], tmp_path)
    (legacy / "manifest.json").unlink()
    assert storage.folder_kind(legacy) == "trial"
    code, shown = run_cli("show", str(legacy))
    assert code == 0 and "kind         trial (written before manifests" in shown, shown
    line = one_error_line(*run_cli("simulate", *SHORT, "--overwrite", "--out", str(legacy)))
    assert "is a trial folder" in line
    code, output = track_import("kinovea_trial1.csv", legacy)  # its import gives it a manifest
    assert code == 0, output
    assert storage.read_manifest(legacy).status == "finished"


def test_a_bad_reimport_leaves_the_finished_trial_as_it_was(made, tmp_path):
    trial = copy_of(made["trial"], tmp_path)
    before = snapshot(trial)
    no_scale = tmp_path / "spec.yaml"
    no_scale.write_text(
        "".join(ln for ln in SPEC.read_text().splitlines(True) if not ln.startswith("scale:"))
    )
    args = ["track", "import", str(TRACKS / "kinovea_trial1.csv"), "--spec", str(no_scale)]
    assert "no scale" in one_error_line(*run_cli(*args, "--out", str(trial)))
    assert snapshot(trial) == before
    assert storage.read_manifest(trial).status == "finished"
