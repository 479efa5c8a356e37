"""The run cache and the tables are checked before they are used: a damaged, edited, swapped
or foreign run file is quarantined and recomputed, an unreadable table is rebuilt, and the
results equal those of an undamaged sweep."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from undulate import storage, sweeps
from undulate.cli import app

from .helpers import SHORT

TINY = [
    "sweep-stiffness",
    "--set",
    "body.n_links=3",
    "--set",
    "materials=[1, 5]",
    *SHORT,
    "--substrate",
    "cardboard",
    "--n-jobs",
    "1",
]  # one passive joint, two materials: 2 points


def run(out: Path, *extra: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, [*TINY, "--out", str(out), *extra])
    return result.exit_code, result.output


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("store") / "ref"
    code, output = run(out)
    assert code == 0, output
    return out


def _split(path: Path) -> tuple[dict, bytes]:
    line, _, payload = path.read_bytes().partition(b"\n")
    return json.loads(line), payload


def _rewrite(path: Path, edit) -> None:
    """Edit a valid record's header and give it a matching checksum (a well-formed lie)."""
    doc, payload = _split(path)
    body = {k: v for k, v in doc.items() if k != "sha256"}
    edit(body)
    header = storage.canonical_json({**body, "sha256": storage.content_sha256(body)})
    path.write_bytes(header.encode() + b"\n" + payload)


def _drop_field(body):
    del body["run"]["integrator"]


def _text_count(body):
    body["run"]["n_rhs_evals"] = "many"


def _foreign_hash(body):
    body["run_key"] = "0" * 64


def _reshape_raw(body):
    q = next(entry for entry in body["raw"]["arrays"] if entry[0] == "q")
    q[2] = [1, 2]


def _drop_raw(body):
    body["raw"] = None


def _edit_value(path: Path) -> None:
    doc, payload = _split(path)
    doc["run"]["n_rhs_evals"] *= 2  # checksum left as it was
    path.write_bytes(json.dumps(doc).encode() + b"\n" + payload)


def _flip_raw_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[-10] ^= 0xFF  # inside the compressed arrays; the header untouched
    path.write_bytes(bytes(data))


CORRUPTIONS = {
    "empty": (lambda victim, other: victim.write_text(""), "is empty"),
    "truncated": (
        lambda victim, other: victim.write_bytes(victim.read_bytes()[:200]),
        "is not valid JSON",
    ),
    "garbage": (lambda victim, other: victim.write_bytes(b"\xff\x00\x13 garbage"), "UTF-8"),
    "bare-row": (lambda victim, other: victim.write_text("{}"), "no checksum"),
    "wrong-schema": (
        lambda victim, other: _rewrite(victim, _drop_field),
        "missing field integrator",
    ),
    "wrong-type": (lambda victim, other: _rewrite(victim, _text_count), "n_rhs_evals is 'many'"),
    "raw-shape": (lambda victim, other: _rewrite(victim, _reshape_raw), "raw results do not fit"),
    "no-raw": (lambda victim, other: _rewrite(victim, _drop_raw), "raw results exactly when"),
    "edited": (lambda victim, other: _edit_value(victim), "checksum does not match"),
    "raw-bytes": (lambda victim, other: _flip_raw_byte(victim), "do not match their checksum"),
    "no-header-end": (
        lambda victim, other: victim.write_bytes(victim.read_bytes().partition(b"\n")[0]),
        "header does not end",
    ),
    "wrong-hash": (lambda victim, other: _rewrite(victim, _foreign_hash), "holds run 000000"),
    "swapped": (lambda victim, other: shutil.copyfile(other, victim), "copied or renamed"),
}
MODES = ("finished", "no-tables", "half-finished", "retry-failed")


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("corruption", list(CORRUPTIONS))
def test_a_bad_point_file_is_quarantined_and_recomputed(reference, tmp_path, corruption, mode):
    out = tmp_path / "sweep"
    shutil.copytree(reference, out)
    victim, other = sorted((out / "points").glob("*.run"))
    damage, reason = CORRUPTIONS[corruption]
    damage(victim, other)
    extra, n_computed = [], 1
    if mode != "finished":
        (out / "points.parquet").unlink()
        (out / "summary.parquet").unlink()
    if mode == "half-finished":
        other.unlink()
        n_computed = 2
    if mode == "retry-failed":
        extra = ["--retry-failed"]

    code, output = run(out, *extra)

    assert code == 0, output
    assert "Traceback" not in output
    warning = next(line for line in output.splitlines() if line.startswith("warning:"))
    assert str(victim) in warning and reason in warning and "quarantine" in warning, warning
    assert (out / "points" / "quarantine" / victim.name).is_file()
    assert f"computed {n_computed}, reused {2 - n_computed}" in output
    for name in ("points.parquet", "summary.parquet"):
        pd.testing.assert_frame_equal(
            sweeps.comparable(pd.read_parquet(out / name)),
            sweeps.comparable(pd.read_parquet(reference / name)),
        )
    code, output = run(out)  # the recomputed point is a valid record: nothing more to do
    assert code == 0 and "warning" not in output and "computed 0, reused 2" in output


@pytest.mark.parametrize("table", ["points.parquet", "summary.parquet"])
@pytest.mark.parametrize("damage", ["truncated", "garbage", "empty"])
def test_an_unreadable_table_is_rebuilt_from_the_store(reference, tmp_path, table, damage):
    out = tmp_path / "sweep"
    shutil.copytree(reference, out)
    path = out / table
    content = {
        "truncated": path.read_bytes()[: path.stat().st_size // 2],
        "garbage": b"PAR1 not really",
        "empty": b"",
    }[damage]
    path.write_bytes(content)

    code, output = run(out)

    assert code == 0 and "Traceback" not in output, output
    assert f"warning: {path} cannot be read" in output
    assert "computed 0, reused 2" in output
    for name in ("points.parquet", "summary.parquet"):
        pd.testing.assert_frame_equal(
            pd.read_parquet(out / name).drop(columns=["wall_time_s"], errors="ignore"),
            pd.read_parquet(reference / name).drop(columns=["wall_time_s"], errors="ignore"),
        )


def test_a_table_of_other_points_is_rebuilt(reference, tmp_path):
    """Metadata that vouches for these points is not enough: the rows must be theirs."""
    out = tmp_path / "sweep"
    shutil.copytree(reference, out)
    table = pd.read_parquet(out / "points.parquet")
    meta = storage.read_parquet_metadata(out / "points.parquet")
    storage.write_parquet(out / "points.parquet", table.iloc[::-1].reset_index(drop=True), meta)

    code, output = run(out)

    assert code == 0 and "does not list this sweep's points" in output, output
    pd.testing.assert_frame_equal(
        pd.read_parquet(out / "points.parquet"), pd.read_parquet(reference / "points.parquet")
    )


def test_every_run_run_point_makes_fits_the_schema(reference):
    """The schema is the one definition of a stored run: a real ok run and a failed one fit."""
    store = sweeps.RunCache(reference / "points")
    assert store.count() == 2
    for key in store.stored_keys():
        stored = store.read(key, n_links=3)
        assert sweeps.run_problem(stored.run) is None and stored.raw is not None
    failed = {
        "status": "failed",
        "message": "time limit",
        "n_rhs_evals": None,
        "integrator": "compiled:DOP853",
        "wall_time_s": 0.1,
    }
    assert sweeps.run_problem(failed) is None
    assert "n_rhs_evals" in sweeps.run_problem({**failed, "n_rhs_evals": True})
    assert "status" in sweeps.run_problem({**failed, "status": None})
    assert "status" in sweeps.run_problem({**failed, "status": "not_converged"})
