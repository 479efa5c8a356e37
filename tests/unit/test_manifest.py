"""Folder manifests (``undulate.storage``): the claim of a folder, its checks, the manifest's
round trip and validation, the stale-file rule and the recognition of folders without one."""

from __future__ import annotations

import json

import pytest

from undulate import storage
from undulate.errors import StorageError


def test_a_claim_is_running_until_finished_and_lists_what_it_wrote(tmp_path):
    out = tmp_path / "o"
    claim = storage.claim_folder(out, kind="sensitivity", identity="abc")
    assert storage.read_manifest(out).status == "running"
    (out / "indices.parquet").write_bytes(b"x")
    (out / "points").mkdir()
    claim.finish([out / "indices.parquet", "points", "never-written.png"])
    m = storage.read_manifest(out)
    assert (m.kind, m.status, m.identity) == ("sensitivity", "finished", "abc")
    assert m.files == ["indices.parquet", "points/"]  # only what exists
    assert len(m.physics_digest) == 16 and m.format_version == storage.MANIFEST_VERSION


def test_settle_marks_an_unfinished_claim_and_leaves_a_finished_one(tmp_path):
    a = storage.claim_folder(tmp_path / "a", kind="optimize")
    b = storage.claim_folder(tmp_path / "b", kind="optimize")
    b.finish([])
    storage.settle_claims("interrupted", "Ctrl-C")
    assert storage.read_manifest(tmp_path / "a").status == "interrupted"
    assert storage.read_manifest(tmp_path / "a").message == "Ctrl-C"
    assert storage.read_manifest(tmp_path / "b").status == "finished"
    assert not a.open


def test_another_kind_and_another_identity_are_refused_before_any_write(tmp_path):
    out = tmp_path / "o"
    storage.claim_folder(out, kind="optimize", identity="one").finish([])
    before = (out / storage.MANIFEST).read_bytes()
    with pytest.raises(StorageError, match="is an optimize folder; undulate sweep does not"):
        storage.check_folder(out, kind="sweep")
    with pytest.raises(StorageError, match="holds another"):
        storage.check_folder(out, kind="optimize", identity="two", other_identity="holds another")
    storage.check_folder(out, kind="optimize", identity="one", other_identity="holds another")
    assert (out / storage.MANIFEST).read_bytes() == before


def test_a_rerun_removes_only_the_stale_files_its_previous_manifest_listed(tmp_path):
    out = tmp_path / "o"
    claim = storage.claim_folder(out, kind="sweep")
    for name in ("heatmap_a.png", "points.parquet"):
        (out / name).write_bytes(b"x")
    claim.finish(["heatmap_a.png", "points.parquet"])
    (out / "mine.png").write_bytes(b"not listed")
    storage.claim_folder(out, kind="sweep").finish(["points.parquet"])
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "mine.png", "points.parquet"]


@pytest.mark.parametrize(
    ("files", "kind"),
    [
        (["claims.json", "index.html"], "report"),
        (["reproduce.json"], "reproduce"),
        (["problem.json", "fit.json", "points/"], "calibrate"),
        (["study.yaml", "points/"], "optimize"),
        (["sensitivity.json"], "sensitivity"),
        (["sweep.resolved.yaml", "points/"], "sweep?"),
        (["fit.json", "x.yaml"], "characterize"),
        (["trajectory.parquet"], "simulate"),
        (["trial.yaml", "trajectory.parquet", "provenance.json", "summary.json"], "trial"),
        (["compare.json", "provenance.json"], "compare"),
        (["points/"], "points?"),
        (["index.html", "notes.md"], None),
    ],
)
def test_a_folder_without_manifest_is_recognised_by_its_files(tmp_path, files, kind):
    for name in files:
        if name.endswith("/"):
            (tmp_path / name).mkdir()
        else:
            (tmp_path / name).write_text("{}")
    assert storage.legacy_kind(tmp_path) == kind


def test_a_point_store_alone_may_be_resumed_by_any_study_that_stores_points(tmp_path):
    (tmp_path / "points").mkdir()
    for kind in storage.STORE_KINDS:
        storage.check_folder(tmp_path, kind=kind)
    with pytest.raises(StorageError, match="point store folder"):
        storage.check_folder(tmp_path, kind="report")


@pytest.mark.parametrize(
    "change",
    [
        {"kind": "nonsense"},
        {"status": "done"},
        {"files": ["/etc/passwd"]},
        {"files": ["a/../../b"]},
        {"extra": 1},
        {"identity": "x" * 1000},
    ],
)
def test_a_manifest_that_does_not_validate_is_damaged(tmp_path, change):
    storage.claim_folder(tmp_path, kind="report").finish([])
    doc = json.loads((tmp_path / storage.MANIFEST).read_text())
    (tmp_path / storage.MANIFEST).write_text(json.dumps({**doc, **change}))
    with pytest.raises(StorageError, match=r"manifest\.json is damaged"):
        storage.read_manifest(tmp_path)


def test_a_manifest_that_is_not_a_regular_file_is_never_read(tmp_path):
    (tmp_path / storage.MANIFEST).mkdir()
    with pytest.raises(StorageError, match="not a regular file"):
        storage.read_manifest(tmp_path)


@pytest.mark.parametrize(
    ("error", "status", "code"),
    [(KeyboardInterrupt, "interrupted", 130), (StorageError("disk full"), "failed", 2)],
)
def test_the_command_line_marks_a_claimed_folder_of_a_command_that_ended_with_an_error(
    tmp_path, error, status, code
):
    import typer

    from undulate.cli.support import reports_errors

    @reports_errors
    def command() -> None:
        storage.claim_folder(tmp_path / "o", kind="sweep")
        raise error

    with pytest.raises(typer.Exit) as ended:
        command()
    assert ended.value.exit_code == code
    assert storage.read_manifest(tmp_path / "o").status == status
