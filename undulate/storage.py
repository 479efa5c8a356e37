"""Everything that leaves a run goes through here: run folders, atomic writes, Parquet tables.

Files are written to a temporary sibling and renamed into place, so a reader never sees a
half-written file, whatever happens to the writing process.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml

from undulate.errors import StorageError


def _file_mode() -> int:
    """Permissions of a new file under the current umask (mkstemp alone would give 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


_FILE_MODE = _file_mode()


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success it is renamed onto ``path``."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
    except OSError as exc:
        raise StorageError(f"cannot write to {path.parent}: {exc.strerror or exc}") from None
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        with open(tmp_path, "rb") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp_path, _FILE_MODE)
        os.replace(tmp_path, path)
    except OSError as exc:
        raise StorageError(f"cannot write {path}: {exc.strerror or exc}") from None
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def remove_stale_temporaries(*folders: Path) -> int:
    """Delete temporaries that a killed writer left behind (hold the folder's lock to call)."""
    removed = 0
    for folder in folders:
        for tmp in Path(folder).glob(".*.tmp") if Path(folder).is_dir() else ():
            tmp.unlink(missing_ok=True)
            removed += 1
    return removed


def write_text(path: str | Path, text: str) -> Path:
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_json(path: str | Path, data: Any) -> Path:
    """Write JSON atomically (sorted keys, NaN written as null)."""
    return write_text(path, json.dumps(_json_safe(data), indent=2, sort_keys=True) + "\n")


def write_yaml(path: str | Path, data: Any, header: str = "") -> Path:
    """Write YAML atomically, with an optional comment header."""
    comment = "".join(f"# {line}\n" for line in header.splitlines()) if header else ""
    return write_text(path, comment + yaml.safe_dump(_json_safe(data), sort_keys=False))


def _json_safe(value: Any) -> Any:
    if isinstance(value, float) and value != value:  # NaN
        return None
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if hasattr(value, "item") and callable(value.item) and getattr(value, "ndim", 1) == 0:
        return _json_safe(value.item())
    return value


def write_parquet(path: str | Path, frame: Any, metadata: dict[str, Any] | None = None) -> Path:
    """Write a DataFrame as Parquet atomically; ``metadata`` goes into the file's key-value
    metadata under ``undulate`` (JSON), next to pandas' own."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    if metadata:
        meta = dict(table.schema.metadata or {})
        meta[b"undulate"] = json.dumps(_json_safe(metadata), sort_keys=True).encode()
        table = table.replace_schema_metadata(meta)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)
    return Path(path)


def read_parquet_metadata(path: str | Path) -> dict[str, Any]:
    """The ``undulate`` metadata block of a Parquet file ({} if absent)."""
    import pyarrow.parquet as pq

    meta = pq.read_schema(path).metadata or {}
    raw = meta.get(b"undulate")
    return json.loads(raw) if raw else {}


def new_run_dir(root: str | Path, kind: str, config_hash: str) -> Path:
    """A fresh folder ``root/kind/<UTC time>-<hash8>`` (never an existing one)."""
    import datetime as dt

    stamp = dt.datetime.now(dt.UTC).strftime("%Y%m%d-%H%M%S")
    base = Path(root) / kind / f"{stamp}-{config_hash[:8]}"
    path, n = base, 1
    while path.exists():
        n += 1
        path = base.with_name(f"{base.name}-{n}")
    return path


def ensure_writable_dir(path: str | Path) -> Path:
    """Create ``path`` if needed and prove it is writable, before any work is done."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-probe.", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise StorageError(
            f"output directory {path} is not writable: {exc.strerror or exc}"
        ) from None
    return path


# Column-name suffix -> unit, longest suffix first. Columns without a unit suffix are
# dimensionless numbers, labels, flags or text; ``column_units`` says which.
UNIT_SUFFIXES = (
    ("_N_m_per_rad", "N m/rad"),
    ("_N_m_s_per_rad", "N m s/rad"),
    ("_mm_s", "mm/s"),
    ("_rad_s", "rad/s"),
    ("_m_s", "m/s"),
    ("_N_m", "N m"),
    ("_mm", "mm"),
    ("_rad", "rad"),
    ("_W", "W"),
    ("_m", "m"),
    ("_s", "s"),
)
DIMENSIONLESS = {"froude", "cost_of_transport", "mu_n_max", "convergence_rel_change", "prominence"}


def column_units(columns: list[str]) -> dict[str, str]:
    """The unit of every column from its name ('1' dimensionless, '' for labels, text, flags)."""
    units = {}
    for col in columns:
        unit = next((u for suffix, u in UNIT_SUFFIXES if col.endswith(suffix)), None)
        units[col] = unit if unit is not None else ("1" if col in DIMENSIONLESS else "")
    return units


def check_output_dir(path: str | Path, what: str = "output folder") -> Path:
    """Refuse an output folder that cannot be used, before any work is done; create nothing.

    One line says what is wrong: a name that is not valid UTF-8 (Parquet needs one), a file in
    the way, a symlink loop or a broken symlink, or no permission to write. The folder need not
    exist yet: then its nearest existing parent must be a writable folder.
    """
    import errno
    import stat

    from undulate.paths import display_path, printable

    path = Path(path)
    shown = f"{what} {display_path(path)}"
    absolute = Path(os.path.abspath(path))
    try:
        os.fsencode(absolute).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise StorageError(
            f"{shown}: the name is not valid UTF-8 (byte 0x{exc.object[exc.start]:02x}); "
            "choose a UTF-8 name"
        ) from None

    def subject(part: Path) -> str:
        return shown if part == absolute else f"{shown}: {display_path(part)}"

    existing = absolute
    for part in (*reversed(absolute.parents), absolute):  # from the root down
        try:
            info = os.stat(part)
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise StorageError(f"{subject(part)} is a symlink loop") from None
            if exc.errno != errno.ENOENT:
                raise StorageError(f"{shown} cannot be used: {exc.strerror or exc}") from None
            if part.is_symlink():
                target = printable(os.readlink(part))
                raise StorageError(f"{subject(part)} is a broken symlink (to {target})") from None
            break  # the rest does not exist yet
        if not stat.S_ISDIR(info.st_mode):
            raise StorageError(f"{subject(part)} is a file, not a folder")
        existing = part
    if not os.access(existing, os.W_OK | os.X_OK):
        if existing == absolute:
            raise StorageError(f"{shown} is not writable (permission denied)")
        raise StorageError(
            f"{shown} cannot be created: {display_path(existing)} is not writable "
            "(permission denied)"
        )
    return path
