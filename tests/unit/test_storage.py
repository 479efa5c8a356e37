"""undulate.storage: atomic writes, Parquet metadata and units, checksums, quarantine and the
checks of an output folder before any work is done."""

from __future__ import annotations

import fnmatch
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import yaml

from undulate import storage
from undulate.errors import StorageError

NAN = float("nan")


def temporaries(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if p.name.endswith(".tmp")]


# --- atomic writes ---------------------------------------------------------------------------


def test_atomic_write_replaces_the_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "a.json"
    storage.write_json(path, {"v": 1})
    storage.write_json(path, {"v": 2})
    assert json.loads(path.read_text()) == {"v": 2}
    assert temporaries(tmp_path) == []


def test_atomic_write_creates_missing_parent_folders(tmp_path):
    path = storage.write_text(tmp_path / "x" / "y" / "a.txt", "hello")
    assert path.read_text() == "hello"


def test_a_writer_that_fails_midway_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "a.txt"
    path.write_text("old")
    with pytest.raises(RuntimeError, match="midway"), storage.atomic_path(path) as tmp:
        tmp.write_text("half of the new")
        raise RuntimeError("midway")
    assert path.read_text() == "old"
    assert temporaries(tmp_path) == []


def test_a_parquet_serializer_that_fails_midway_leaves_the_old_table(tmp_path, monkeypatch):
    path = tmp_path / "points.parquet"
    storage.write_parquet(path, pd.DataFrame({"speed_mm_s": [1.0]}))
    before = path.read_bytes()

    def half_written(table, where, *args, **kwargs):
        Path(where).write_bytes(b"PAR1 and then nothing")
        raise ValueError("serializer failed")

    monkeypatch.setattr(pq, "write_table", half_written)
    with pytest.raises(ValueError, match="serializer failed"):
        storage.write_parquet(path, pd.DataFrame({"speed_mm_s": [2.0]}))
    assert path.read_bytes() == before
    assert temporaries(tmp_path) == []


def test_a_failed_rename_is_a_storage_error_and_leaves_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "a.json"
    storage.write_json(path, {"v": "old"})

    def no_space(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(storage.os, "replace", no_space)
    with pytest.raises(StorageError, match="No space left on device") as info:
        storage.write_json(path, {"v": "new"})
    assert "a.json" in str(info.value)
    monkeypatch.undo()
    assert json.loads(path.read_text()) == {"v": "old"}
    assert temporaries(tmp_path) == []


def test_an_unusable_parent_is_a_storage_error(tmp_path):
    (tmp_path / "file").write_text("in the way")
    with pytest.raises(StorageError, match="cannot write to"):
        storage.write_text(tmp_path / "file" / "a.txt", "x")


def test_a_written_file_has_the_umask_permissions_not_0600(tmp_path):
    mask = os.umask(0)
    os.umask(mask)
    path = storage.write_text(tmp_path / "a.txt", "x")
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask


@pytest.mark.parametrize(
    ("mask", "mode"),
    [(0o002, 0o664), (0o022, 0o644), (0o027, 0o640)],
    ids=["umask-002", "umask-022", "umask-027"],
)
def test_permissions_follow_the_umask_of_the_process(tmp_path, mask, mode):
    path = tmp_path / "a.txt"
    script = (
        f"import os; os.umask({mask:#o}); from undulate import storage; "
        f"storage.write_text({str(path)!r}, 'x')"
    )
    subprocess.run([sys.executable, "-c", script], check=True)
    assert path.stat().st_mode & 0o777 == mode


def test_the_temporary_is_a_hidden_sibling_that_remove_stale_temporaries_matches(tmp_path):
    path = tmp_path / "a.json"
    with storage.atomic_path(path) as tmp:
        assert tmp.parent == tmp_path and fnmatch.fnmatch(tmp.name, ".*.tmp")
        assert tmp.name.startswith(".a.json.")
        tmp.write_text("{}")


# --- JSON and YAML ---------------------------------------------------------------------------


def strict_json(text: str):
    def refuse(token):
        raise AssertionError(f"{token} is not JSON")

    return json.loads(text, parse_constant=refuse)


def test_write_json_writes_nan_as_null_with_sorted_keys(tmp_path):
    path = storage.write_json(
        tmp_path / "a.json",
        {"b": NAN, "a": [1.0, NAN, (2, NAN)], "c": np.float64("nan"), "d": {"x": np.int64(3)}},
    )
    text = path.read_text()
    assert strict_json(text) == {"a": [1.0, None, [2, None]], "b": None, "c": None, "d": {"x": 3}}
    assert text.index('"a"') < text.index('"b"') < text.index('"c"') and text.endswith("}\n")


def test_write_yaml_writes_the_header_as_comments_and_nan_as_null(tmp_path):
    path = storage.write_yaml(tmp_path / "a.yaml", {"z": NAN, "a": 1}, header="one\ntwo")
    text = path.read_text()
    assert text.startswith("# one\n# two\n")
    assert yaml.safe_load(text) == {"z": None, "a": 1}
    assert text.index("z:") < text.index("a:")  # the order as given


# --- Parquet ---------------------------------------------------------------------------------


def test_parquet_round_trip_of_table_metadata_and_units(tmp_path):
    frame = pd.DataFrame(
        {"speed_mm_s": [1.5, NAN], "n_rhs_evals": [10, 20], "config_hash": ["ab", "cd"]}
    )
    meta = {
        "units": storage.column_units(list(frame.columns)),
        "sweep_hash": "0123abcd",
        "missing": NAN,
        "scalar": np.float64(0.25),
    }
    path = storage.write_parquet(tmp_path / "t.parquet", frame, meta)
    back = storage.read_parquet_metadata(path)
    assert back == {
        "units": {"speed_mm_s": "mm/s", "n_rhs_evals": "1", "config_hash": ""},
        "sweep_hash": "0123abcd",
        "missing": None,
        "scalar": 0.25,
    }
    assert b"pandas" in pq.read_schema(path).metadata  # next to pandas' own
    pd.testing.assert_frame_equal(pd.read_parquet(path), frame)


def test_parquet_without_metadata_reads_as_empty(tmp_path):
    path = storage.write_parquet(tmp_path / "t.parquet", pd.DataFrame({"a": [1]}))
    assert storage.read_parquet_metadata(path) == {}


@pytest.mark.parametrize(
    ("column", "unit"),
    [
        ("speed_mm_s", "mm/s"),
        ("net_speed_mm_s", "mm/s"),
        ("speed_m_s", "m/s"),
        ("omega_rad_s", "rad/s"),
        ("drift_rad", "rad"),
        ("k2_stiffness_N_m_per_rad", "N m/rad"),
        ("k1_damping_N_m_s_per_rad", "N m s/rad"),
        ("tau_mean_abs_N_m", "N m"),
        ("wavelength_mm", "mm"),
        ("length_m", "m"),
        ("power_mean_positive_W", "W"),
        ("wall_time_s", "s"),
        ("gain_over_uniform_pct", "%"),
        ("froude", "1"),
        ("cost_of_transport", "1"),
        ("law_top5", "1"),
        ("n_points", "1"),
        ("n_ok", "1"),
        ("n_rhs_evals", "1"),
        ("converged", ""),
        ("law_k1_le_k2_gt_k3", ""),
        ("config_hash", ""),
        ("sweep_hash", ""),
        ("k1_material_hash", ""),
        ("status", ""),
        ("substrate", ""),
        ("message", ""),
    ],
)
def test_column_units_from_the_name(column, unit):
    assert storage.column_units([column]) == {column: unit}


def test_column_units_keeps_every_column_in_order():
    columns = ["status", "speed_mm_s", "n_ok"]
    assert list(storage.column_units(columns)) == columns


# --- temporaries, checksums, quarantine ------------------------------------------------------


def test_remove_stale_temporaries_removes_hidden_temporaries_only(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    for name in (".p.json.x1y2.tmp", ".points.parquet.zz.tmp"):
        (a / name).write_text("half")
    (b / ".q.json.k.tmp").write_text("half")
    for name in ("keep.tmp", ".hidden.json", "p.json"):
        (a / name).write_text("kept")
    assert storage.remove_stale_temporaries(a, b, tmp_path / "missing") == 3
    assert sorted(p.name for p in a.iterdir()) == [".hidden.json", "keep.tmp", "p.json"]
    assert list(b.iterdir()) == []
    assert storage.remove_stale_temporaries(a, b) == 0


def test_canonical_json_does_not_depend_on_key_order():
    one = {"b": 1, "a": {"d": [1, 2], "c": "x"}}
    two = {"a": {"c": "x", "d": [1, 2]}, "b": 1}
    assert storage.canonical_json(one) == storage.canonical_json(two)
    assert storage.canonical_json(one) == '{"a":{"c":"x","d":[1,2]},"b":1}'
    assert storage.content_sha256(one) == storage.content_sha256(two)


def test_canonical_json_writes_nan_as_null_and_keeps_its_checksum_through_json():
    data = {"x": NAN, "y": [1.5, np.float64(NAN)], "z": np.float64(2.5)}
    text = storage.canonical_json(data)
    assert text == '{"x":null,"y":[1.5,null],"z":2.5}'
    assert storage.content_sha256(json.loads(text)) == storage.content_sha256(data)


def test_content_sha256_is_the_sha256_of_the_canonical_text():
    data = {"b": [1, 2.5], "a": "x"}
    expected = hashlib.sha256(b'{"a":"x","b":[1,2.5]}').hexdigest()
    assert storage.content_sha256(data) == expected
    # the point store holds these checksums: they must not change between versions
    assert expected == "66efddae6a97500318e4c6cdc4bc04149f340a165a7ef2d830393048b67b7a31"
    assert storage.content_sha256({"a": "x", "b": [1, 2.5000001]}) != expected


def test_quarantine_moves_under_a_name_not_yet_taken(tmp_path):
    folder = tmp_path / "quarantine"
    moved = []
    for i in range(3):
        path = tmp_path / "points.parquet"
        path.write_text(f"copy {i}")
        moved.append(storage.quarantine(path, folder))
        assert not path.exists()
    assert [p.name for p in moved] == ["points.parquet", "points.1.parquet", "points.2.parquet"]
    assert [p.read_text() for p in moved] == ["copy 0", "copy 1", "copy 2"]
    assert all(p.parent == folder for p in moved)


def test_quarantine_of_a_missing_file_is_a_storage_error(tmp_path):
    with pytest.raises(StorageError, match="cannot move"):
        storage.quarantine(tmp_path / "gone.json", tmp_path / "q")


# --- run folders -----------------------------------------------------------------------------


def test_new_run_dir_never_names_an_existing_folder(tmp_path):
    first = storage.new_run_dir(tmp_path, "simulate", "0123456789abcdef")
    assert first.parent == tmp_path / "simulate" and first.name.endswith("-01234567")
    assert not first.exists()
    first.mkdir(parents=True)
    second = storage.new_run_dir(tmp_path, "simulate", "0123456789abcdef")
    assert second != first and not second.exists()


def test_ensure_writable_dir_creates_the_folder_and_leaves_no_probe(tmp_path):
    path = storage.ensure_writable_dir(tmp_path / "a" / "b")
    assert path.is_dir() and list(path.iterdir()) == []


# --- check_output_dir ------------------------------------------------------------------------


def test_check_output_dir_accepts_a_nonexistent_nested_path_and_creates_nothing(tmp_path):
    path = tmp_path / "a" / "b" / "c"
    assert storage.check_output_dir(path) == path
    assert list(tmp_path.iterdir()) == []


def test_check_output_dir_accepts_an_existing_folder(tmp_path):
    assert storage.check_output_dir(tmp_path) == tmp_path


def test_check_output_dir_refuses_a_file_in_the_way(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(StorageError, match=r"output folder .*f is a file, not a folder$"):
        storage.check_output_dir(tmp_path / "f")
    with pytest.raises(StorageError, match=r"out .*f/sub: .*f is a file, not a folder$"):
        storage.check_output_dir(tmp_path / "f" / "sub", what="out")


def test_check_output_dir_refuses_a_symlink_loop(tmp_path):
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    with pytest.raises(StorageError, match=r"is a symlink loop$"):
        storage.check_output_dir(tmp_path / "a")
    with pytest.raises(StorageError, match=r"a/run: .*a is a symlink loop$"):
        storage.check_output_dir(tmp_path / "a" / "run")


def test_check_output_dir_refuses_a_broken_symlink(tmp_path):
    (tmp_path / "link").symlink_to(tmp_path / "nowhere")
    with pytest.raises(StorageError, match=r"link is a broken symlink \(to .*nowhere\)$"):
        storage.check_output_dir(tmp_path / "link")
    with pytest.raises(StorageError, match=r"link/run: .*link is a broken symlink"):
        storage.check_output_dir(tmp_path / "link" / "run")
    assert not (tmp_path / "nowhere").exists()


def test_check_output_dir_refuses_a_name_that_is_not_utf8(tmp_path):
    path = tmp_path / os.fsdecode(b"out\xff")
    with pytest.raises(StorageError, match=r"not valid UTF-8 \(byte 0xff\)") as info:
        storage.check_output_dir(path)
    str(info.value).encode("utf-8")  # the message itself is printable
    assert list(tmp_path.iterdir()) == []


def test_check_output_dir_refuses_an_unwritable_parent(tmp_path, monkeypatch):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    if os.access(locked, os.W_OK):  # root may write anywhere: let the folder say no instead
        real_access = os.access

        def access(path, mode, **kwargs):
            if Path(path) == locked and mode & os.W_OK:
                return False
            return real_access(path, mode, **kwargs)

        monkeypatch.setattr(os, "access", access)
    try:
        with pytest.raises(StorageError, match="is not writable"):
            storage.check_output_dir(locked)
        with pytest.raises(StorageError, match=r"cannot be created: .*locked is not writable"):
            storage.check_output_dir(locked / "a" / "b")
    finally:
        locked.chmod(0o700)
