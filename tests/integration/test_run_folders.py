"""Run folders: a reused --out is refused, --overwrite empties only run folders, output paths
are checked before any work, and ``show`` describes or refuses every kind of folder in one line.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from undulate.cli import app

from .helpers import FEW_PERIODS

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "examples" / "bench-data"
SHORT = FEW_PERIODS
TINY = {
    "sweep-stiffness": ["--set", "materials=[1, 5]"],
    "sweep-frequency": ["--set", "joint_sets=[[1, 1, 1]]", "--set", "omega.stop_rad_s=2"],
}


def invoke(*args: str):
    return CliRunner().invoke(app, [str(a) for a in args])


def one_error_line(result) -> str:
    """The run failed with exit status 2 and exactly one ``error:`` line, no traceback."""
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.output
    return lines[0]


def simulate(out: Path, *extra: str):
    return invoke("simulate", *SHORT, "--out", out, *extra)


# --------------------------------------------------------------------------- simulate --out
def test_reused_out_is_refused_and_overwrite_replaces_the_whole_run(tmp_path):
    out = tmp_path / "X"
    assert simulate(out, "--set", "substrate=panel").exit_code == 0
    first = json.loads((out / "provenance.json").read_text())

    refused = simulate(out, "--set", "substrate=cloth")
    line = one_error_line(refused)
    assert "is not empty" in line and "--overwrite" in line
    assert json.loads((out / "provenance.json").read_text()) == first  # untouched

    replaced = simulate(out, "--set", "substrate=cloth", "--overwrite")
    assert replaced.exit_code == 0, replaced.output
    prov = json.loads((out / "provenance.json").read_text())
    summary = json.loads((out / "summary.json").read_text())
    assert prov["config_hash"] == summary["config_hash"] != first["config_hash"]
    shown = invoke("show", out)
    assert shown.exit_code == 0 and "substrate cloth" in shown.output


@pytest.mark.parametrize("content", ["notes.txt", "points/"])
def test_overwrite_never_empties_a_folder_that_is_not_a_simulate_run(tmp_path, content):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    if content.endswith("/"):
        (out / content).mkdir()
    else:
        (out / content).write_text("precious")
    line = one_error_line(simulate(out, "--overwrite"))
    assert "does not look like a simulate run folder" in line and content.rstrip("/") in line
    assert (out / content.rstrip("/")).exists() and (out / "summary.json").exists()


def test_show_says_a_run_without_provenance_is_incomplete_and_refuses_a_mixed_one(tmp_path):
    out = tmp_path / "run"
    assert simulate(out).exit_code == 0
    prov = json.loads((out / "provenance.json").read_text())

    (out / "provenance.json").write_text(json.dumps({**prov, "config_hash": "0" * 64}))
    line = one_error_line(invoke("show", out))
    assert "mixes two runs" in line

    (out / "provenance.json").unlink()
    line = one_error_line(invoke("show", out))  # its manifest says finished: a file is lost
    assert "damaged" in line and "provenance.json" in line

    (out / "manifest.json").unlink()  # a run of an older undulate killed before its last file
    shown = invoke("show", out)
    assert shown.exit_code == 0, shown.output
    assert "INCOMPLETE" in shown.output and "speed" in shown.output


# --------------------------------------------------------------------------- output paths
def _command(kind: str, out: Path) -> list[str]:
    if kind == "simulate":
        return ["simulate", *SHORT, "--out", str(out)]
    if kind == "characterize":
        csv = str(BENCH / "cantilever.csv")
        return ["characterize", "stiffness", csv, "--length", "0.03", "--out", str(out)]
    return [kind, *SHORT, *TINY[kind], "--substrate", "cardboard", "-j", "1", "--out", str(out)]


KINDS = ["simulate", "sweep-stiffness", "sweep-frequency", "characterize"]


@pytest.mark.parametrize("kind", KINDS)
def test_output_path_problems_are_named_before_any_work(tmp_path, kind):
    a_file = tmp_path / "a_file"
    a_file.write_text("not a folder")
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    broken = tmp_path / "broken"
    broken.symlink_to(tmp_path / "nowhere")
    bad_name = tmp_path / os.fsdecode(b"bad\xffname")
    cases = [
        (a_file, "a_file is a file, not a folder"),
        (a_file / "sub", "a_file is a file, not a folder"),
        (loop, "is a symlink loop"),
        (broken, "is a broken symlink"),
        (bad_name, "not valid UTF-8"),
    ]
    for out, expected in cases:
        line = one_error_line(CliRunner().invoke(app, _command(kind, out)))
        assert expected in line, (out, line)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file", "broken", "loop"]


# --------------------------------------------------------------------------- show
def _corrupt_run(folder: Path, name: str, content: bytes) -> Path:
    folder.mkdir()
    (folder / "provenance.json").write_text(json.dumps({"command": ["x"], "config_hash": "h"}))
    (folder / "summary.json").write_text(json.dumps({"metrics": {}, "config_hash": "h"}))
    (folder / name).write_bytes(content)
    return folder


def test_show_refuses_what_is_not_a_readable_run_folder_in_one_line(tmp_path):
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "empty").mkdir()
    (tmp_path / "unrelated").mkdir()
    (tmp_path / "unrelated" / "notes.txt").write_text("x")
    sweep = tmp_path / "sweep"
    (sweep / "points").mkdir(parents=True)
    (sweep / "points.parquet").write_bytes(b"PAR1 truncated")
    cases = {
        tmp_path / "missing": "does not exist",
        tmp_path / "a_file": "is a file, not a run folder",
        tmp_path / "empty": "is empty",
        tmp_path / "unrelated": "is not an undulate run folder",
        _corrupt_run(tmp_path / "p", "provenance.json", b"{bad"): "provenance.json is corrupt",
        _corrupt_run(tmp_path / "s", "summary.json", b"{bad"): "summary.json is corrupt",
        _corrupt_run(tmp_path / "l", "summary.json", b"[1, 2]"): "summary.json is corrupt",
        _corrupt_run(tmp_path / "k", "summary.json", b"{}"): "summary.json is corrupt",
        _corrupt_run(tmp_path / "b", "summary.json", b"\xff\xfe"): "summary.json is corrupt",
        _corrupt_run(tmp_path / "y", "config.resolved.yaml", b"joints: [1"): "config.resolved",
        sweep: "points.parquet cannot be read",
    }
    for folder, expected in cases.items():
        line = one_error_line(invoke("show", folder))
        assert expected in line, (folder, line)


def test_show_describes_a_characterize_fit(tmp_path):
    out = tmp_path / "fit"
    made = invoke(
        "characterize", "stiffness", BENCH / "cantilever.csv", "--length", "0.03", "--out", out
    )
    assert made.exit_code == 0, made.output
    shown = invoke("show", out)
    assert shown.exit_code == 0, shown.output
    fit = json.loads((out / "fit.json").read_text())
    assert "provenance" not in shown.output
    assert f"k = {fit['stiffness_N_m_per_rad']:.4g}" in shown.output
    assert "cantilever.csv" in shown.output and "cantilever.yaml" in shown.output


def test_show_prints_paths_relative_to_the_working_directory(tmp_path, monkeypatch):
    out = tmp_path / "fit"
    shutil.copytree(ROOT / "examples" / "bench-data", tmp_path / "data")
    csv = tmp_path / "data" / "cantilever.csv"
    made = invoke("characterize", "stiffness", csv, "--length", "0.03", "--out", out)
    assert made.exit_code == 0, made.output
    monkeypatch.chdir(tmp_path)
    shown = invoke("show", out)
    assert shown.exit_code == 0 and "folder       fit\n" in shown.output
    assert str(tmp_path) not in shown.output.split("command")[0]
