"""Everything that leaves a run goes through here: run folders, atomic writes, Parquet tables.

Files are written to a temporary sibling and renamed into place, so a reader never sees a
half-written file, whatever happens to the writing process.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import errno
import functools
import hashlib
import json
import os
import stat
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Literal

import pyarrow as pa
import pyarrow.parquet as pq
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from undulate import __version__
from undulate.digest import physics_digest
from undulate.errors import StorageError, UndulateError
from undulate.paths import display_path, printable
from undulate.provenance import now_iso


def _file_mode() -> int:
    """Permissions of a new file under the current umask (mkstemp alone would give 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


_FILE_MODE = _file_mode()


@contextmanager
def atomic_path(path: str | Path, *, fsync: bool = True) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success it is renamed onto ``path`` (after
    an fsync unless ``fsync=False``: for caches, whose loss in a crash costs a recomputation)."""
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
        if fsync:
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


def write_text(path: str | Path, text: str, *, fsync: bool = True) -> Path:
    """Write a text file atomically."""
    with atomic_path(path, fsync=fsync) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_json(path: str | Path, data: Any, *, fsync: bool = True) -> Path:
    """Write JSON atomically (sorted keys, NaN written as null)."""
    text = json.dumps(_json_safe(data), indent=2, sort_keys=True) + "\n"
    return write_text(path, text, fsync=fsync)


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
    meta = pq.read_schema(path).metadata or {}
    raw = meta.get(b"undulate")
    return json.loads(raw) if raw else {}


def new_run_dir(root: str | Path, kind: str, config_hash: str) -> Path:
    """A fresh folder ``root/kind/<UTC time>-<hash8>`` (never an existing one)."""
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
# dimensionless numbers ('1', the one spelling used everywhere), counts ('1'), or labels,
# flags, hashes and text (''); ``column_units`` says which.
UNIT_SUFFIXES = (
    ("_N_m_per_rad", "N m/rad"),
    ("_N_m_s_per_rad", "N m s/rad"),
    ("_mm_s", "mm/s"),
    ("_rad_s", "rad/s"),
    ("_m_s", "m/s"),
    ("_N_m", "N m"),
    ("_mm", "mm"),
    ("_rad", "rad"),
    ("_pct", "%"),
    ("_W", "W"),
    ("_m", "m"),
    ("_s", "s"),
)
DIMENSIONLESS = {
    "froude",
    "cost_of_transport",
    "mu_n_max",
    "convergence_rel_change",
    "steady_rel_change",
    "gait_multiplier",
    "periods_integrated",
    "waves_on_body",
    "law_top5",
    "law_top10",
    "law_all",
}
COUNT_PREFIX = "n_"  # n_points, n_ok, n_rhs_evals, ...: counts, unit '1'


def column_units(columns: list[str]) -> dict[str, str]:
    """The unit of every column from its name ('1' dimensionless or a count, '' for labels,
    flags, hashes and text)."""
    units = {}
    for col in columns:
        unit = next((u for suffix, u in UNIT_SUFFIXES if col.endswith(suffix)), None)
        if unit is None:
            unit = "1" if col in DIMENSIONLESS or col.startswith(COUNT_PREFIX) else ""
        units[col] = unit
    return units


def check_output_dir(path: str | Path, what: str = "output folder") -> Path:
    """Refuse an output folder that cannot be used, before any work is done; create nothing.

    One line says what is wrong: a name that is not valid UTF-8 (Parquet needs one), a file in
    the way, a symlink loop or a broken symlink, or no permission to write. The folder need not
    exist yet: then its nearest existing parent must be a writable folder.
    """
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


def canonical_json(data: Any) -> str:
    """One fixed text for a JSON document (sorted keys, no spaces, NaN as null): what
    checksums are taken of, so a value that round-trips through JSON keeps its checksum."""
    return json.dumps(_json_safe(data), sort_keys=True, separators=(",", ":"))


def content_sha256(data: Any) -> str:
    """The sha256 (hex) of a JSON document's canonical text."""
    return hashlib.sha256(canonical_json(data).encode()).hexdigest()


def quarantine(path: str | Path, folder: str | Path) -> Path:
    """Move a file into ``folder`` (created if needed) under a name not yet taken there;
    return its new path. Hold the enclosing folder's lock to call."""
    path, folder = Path(path), Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        target, n = folder / path.name, 1
        while target.exists():
            target = folder / f"{path.stem}.{n}{path.suffix}"
            n += 1
        os.replace(path, target)
    except OSError as exc:
        raise StorageError(f"cannot move {path} into {folder}: {exc.strerror or exc}") from None
    return target


# --------------------------------------------------------------------------- folder manifests
# Every command that writes a folder says in ``manifest.json`` what the folder is: its kind,
# the command, the versions, the physics digest, its status and its inputs. It is written when
# the command claims the folder (status running) and again as the folder's last file (finished,
# or interrupted / failed). See docs/architecture.md, "Study folders".
MANIFEST = "manifest.json"
MANIFEST_FORMAT = "undulate-folder"
MANIFEST_VERSION = 1
MANIFEST_MAX_BYTES = 1_000_000  # a manifest is a few kB; a larger file is not one of ours
FOLDER_KINDS = (
    "simulate",
    "sweep-stiffness",
    "sweep-frequency",
    "sweep",
    "characterize",
    "calibrate",
    "optimize",
    "sensitivity",
    "robustness",
    "reproduce",
    "report",
    "trial",
    "compare",
)
# the command that writes a kind, where it is not ``undulate <kind>``
KIND_COMMANDS = {"trial": "track import"}
FOLDER_STATUSES = ("running", "finished", "interrupted", "failed")
# what a command may add to a folder of another kind (reach into a sweep, a GIF into a run)
ADDITIONS = {"reach": ("sweep-stiffness", "sweep-frequency", "sweep"), "animate": ("simulate",)}
# suffixes of the files commands write: a stale file is removed only if it has one of them
OUTPUT_SUFFIXES = (".parquet", ".json", ".yaml", ".png", ".gif", ".txt", ".md", ".html", ".svg")


@functools.cache
def _manifest_models() -> tuple[type, type, type]:
    """The pydantic models of a manifest (built on first use: pydantic is not imported by
    every command that stores a file)."""
    strict = ConfigDict(extra="forbid", frozen=True)
    text = Field(max_length=4096)

    class Input(BaseModel):
        model_config = strict
        role: str = text
        path: str | None = Field(default=None, max_length=4096)
        sha256: str = Field(max_length=128)

    class Addition(BaseModel):
        model_config = strict
        command: list[str] | None = Field(default=None, max_length=1000)
        updated: str = text
        inputs: list[Input] = Field(default_factory=list, max_length=1000)
        files: list[str] = Field(default_factory=list, max_length=10_000)

    class FolderManifest(BaseModel):
        model_config = strict
        format: Literal["undulate-folder"]
        format_version: int = Field(ge=1, le=MANIFEST_VERSION)
        kind: Literal[FOLDER_KINDS]  # type: ignore[valid-type]
        status: Literal[FOLDER_STATUSES]  # type: ignore[valid-type]
        command: list[str] | None = Field(default=None, max_length=1000)
        undulate_version: str = text
        physics_digest: str = text
        started: str = text
        updated: str = text
        identity: str | None = Field(default=None, max_length=256)
        inputs: list[Input] = Field(default_factory=list, max_length=1000)
        files: list[str] = Field(default_factory=list, max_length=10_000)
        additions: dict[Literal[tuple(ADDITIONS)], Addition] = Field(  # type: ignore[misc]
            default_factory=dict
        )
        message: str = Field(default="", max_length=4096)

    return FolderManifest, Input, Addition


def read_manifest(folder: str | Path) -> Any | None:
    """The validated manifest of ``folder`` (a ``FolderManifest``), or None if it has none.

    The file is read as data only (at most ``MANIFEST_MAX_BYTES``, a regular file, JSON, every
    field checked); anything else is a one-line :class:`StorageError`.
    """
    path = Path(folder) / MANIFEST
    shown = display_path(path)
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise StorageError(f"{shown} cannot be read: {exc.strerror or exc}") from None
    if not stat.S_ISREG(info.st_mode):
        raise StorageError(f"{shown} is damaged (not a regular file)")
    if info.st_size > MANIFEST_MAX_BYTES:
        raise StorageError(f"{shown} is damaged ({info.st_size} bytes; a manifest is < 1 MB)")
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MANIFEST_MAX_BYTES + 1)
        doc = json.loads(raw.decode("utf-8"))
    except OSError as exc:
        raise StorageError(f"{shown} cannot be read: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, ValueError) as exc:
        raise StorageError(f"{shown} is damaged (not JSON: {str(exc)[:80]})") from None
    model = _manifest_models()[0]
    version = doc.get("format_version") if isinstance(doc, dict) else None
    newer = isinstance(version, int) and version > MANIFEST_VERSION
    if newer and doc.get("format") == MANIFEST_FORMAT:
        raise StorageError(
            f"{shown} has format version {version}, newer than this undulate reads "
            f"({MANIFEST_VERSION}); upgrade undulate"
        )
    try:
        manifest = model.model_validate(doc)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(map(str, err["loc"])) or "(top level)"
        raise StorageError(f"{shown} is damaged ({where}: {err['msg']})") from None
    for name in [*manifest.files, *(f for a in manifest.additions.values() for f in a.files)]:
        if not _inside(name):
            raise StorageError(f"{shown} is damaged (file {name!r} is not inside the folder)")
    return manifest


def _inside(name: str) -> bool:
    """Whether ``name`` is a relative path that stays inside its folder."""
    parts = Path(name).parts
    return bool(parts) and not Path(name).is_absolute() and ".." not in parts and "\\" not in name


def file_input(role: str, path: str | Path | None) -> dict[str, Any] | None:
    """A manifest input: a regular file's path and sha256 (None for no file or not a file)."""
    if path is None:
        return None
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return None
        digest = hashlib.sha256()
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                digest.update(block)
    except OSError:
        return None
    return {"role": role, "path": Path(path).as_posix(), "sha256": digest.hexdigest()}


def hash_input(role: str, sha256: str, path: str | Path | None = None) -> dict[str, Any]:
    """A manifest input known by its hash (a resolved config, a file already read)."""
    return {"role": role, "path": None if path is None else Path(path).as_posix(), "sha256": sha256}


def _command_line(command: list[str] | None) -> list[str] | None:
    if command:
        return [str(c) for c in command]
    program = Path(sys.argv[0])
    if program.name == "undulate" or program.parts[-3:] == ("undulate", "cli", "__main__.py"):
        return ["undulate", *sys.argv[1:]]  # the undulate command itself
    return None  # a library call


def write_manifest(
    folder: str | Path,
    *,
    kind: str,
    status: str,
    started: str,
    command: list[str] | None = None,
    identity: str | None = None,
    inputs: list[dict[str, Any] | None] = (),  # type: ignore[assignment]
    files: list[str] = (),  # type: ignore[assignment]
    additions: dict[str, Any] | None = None,
    message: str = "",
) -> Path:
    """Validate and write ``folder/manifest.json`` atomically."""
    model = _manifest_models()[0]
    doc = model.model_validate(
        {
            "format": MANIFEST_FORMAT,
            "format_version": MANIFEST_VERSION,
            "kind": kind,
            "status": status,
            "command": _command_line(command),
            "undulate_version": __version__,
            "physics_digest": physics_digest(),
            "started": started,
            "updated": now_iso(),
            "identity": identity,
            "inputs": [i for i in inputs if i is not None],
            "files": sorted(dict.fromkeys(files)),
            "additions": additions or {},
            "message": message[:4096],
        }
    )
    return write_json(Path(folder) / MANIFEST, doc.model_dump(mode="json"))


# Folders written before manifests, recognised by their files (the one place that does it): a
# kind whose files are all present, first match wins.
_LEGACY = (
    ("report", ("claims.json", "index.html")),
    ("reproduce", ("reproduce.json",)),
    ("calibrate", ("problem.json",)),
    ("optimize", ("study.yaml",)),
    ("sensitivity", ("sensitivity.json",)),
    ("sweep", ("sweep.resolved.yaml",)),
    ("sweep", ("points.parquet",)),
    ("characterize", ("fit.json",)),
    ("trial", ("trial.yaml", "trajectory.parquet")),  # before simulate: it has a trajectory too
    ("compare", ("compare.json",)),
    *(
        ("simulate", (name,))
        for name in (
            "provenance.json",
            "summary.json",
            "config.resolved.yaml",
            "trajectory.parquet",
        )
    ),
    ("points?", ("points",)),  # a point store alone: a study killed before its first table
)
STORE_KINDS = (
    "sweep-stiffness",
    "sweep-frequency",
    "sweep",
    "calibrate",
    "optimize",
    "sensitivity",
    "robustness",
)


def legacy_kind(folder: str | Path) -> str | None:
    """The kind of a folder without a manifest, from its files (None: not an undulate folder).

    A legacy sweep is ``sweep-stiffness``, ``sweep-frequency`` or ``sweep`` as its
    ``points.parquet`` says, else ``"sweep?"`` (a sweep of unknown kind); a folder with only a
    point store is ``"points?"`` (a study killed before its first table).
    """
    folder = Path(folder)
    try:
        names = {p.name for p in folder.iterdir()}
    except OSError:
        return None
    for kind, markers in _LEGACY:
        if names >= set(markers):
            if kind == "sweep":
                return _legacy_sweep_kind(folder)
            return kind
    return None


_SWEEP_KIND_NAMES = {
    "stiffness": "sweep-stiffness",
    "frequency": "sweep-frequency",
    "fields": "sweep",
    "sweep-stiffness": "sweep-stiffness",
    "sweep-frequency": "sweep-frequency",
    "sweep": "sweep",
}


def _legacy_sweep_kind(folder: Path) -> str:
    try:
        kind = read_parquet_metadata(folder / "points.parquet").get("kind")
    except Exception:  # absent or damaged: the kind is unknown
        kind = None
    return _SWEEP_KIND_NAMES.get(str(kind), "sweep?")


def folder_kind(folder: str | Path) -> str | None:
    """What ``folder`` is: its manifest's kind, else its legacy kind, else None."""
    manifest = read_manifest(folder)
    return manifest.kind if manifest is not None else legacy_kind(folder)


class Claim:
    """A command's hold on its output folder: made by :func:`claim_folder`, closed by
    :meth:`finish` (or, when the command ends with an error, :func:`settle_claims`)."""

    def __init__(
        self,
        folder: Path,
        kind: str,
        started: str,
        previous: Any | None,
        command: list[str] | None,
        identity: str | None,
        inputs: list[dict[str, Any] | None],
    ) -> None:
        self.folder, self.kind, self.started = folder, kind, started
        self.previous, self.command, self.identity = previous, command, identity
        # what the folder's previous run wrote: its manifest's list, or for a sweep written
        # before manifests the figures its points table names
        self.previous_files = (
            list(previous.files) if previous is not None else _legacy_sweep_files(folder, kind)
        )
        self.inputs = list(inputs)
        self.open = False

    def start(self) -> Claim:
        """Create the folder and mark it as this command's (manifest ``running``)."""
        ensure_writable_dir(self.folder)
        self.write("running", self.previous_files)
        self.open = True
        _OPEN_CLAIMS[self.folder] = self
        return self

    def stop(self, status: str = "interrupted", message: str = "") -> None:
        """End the claim without finishing: the folder says ``interrupted`` or ``failed``."""
        if self.open and (self.folder / MANIFEST).is_file():
            with contextlib.suppress(StorageError, OSError):  # gone: nothing to mark
                self.write(status, self.previous_files, message)
        self.open = False
        _OPEN_CLAIMS.pop(self.folder, None)

    def _additions(self) -> dict[str, Any]:
        if self.previous is None:
            return {}
        return {k: v.model_dump(mode="json") for k, v in self.previous.additions.items()}

    def write(self, status: str, files: list[str] = (), message: str = "") -> Path:  # type: ignore[assignment]
        return write_manifest(
            self.folder,
            kind=self.kind,
            status=status,
            started=self.started,
            command=self.command,
            identity=self.identity,
            inputs=self.inputs,
            files=list(files),
            additions=self._additions(),
            message=message,
        )

    def finish(self, files: list[str | Path], *, inputs: list[Any] = ()) -> Path:  # type: ignore[assignment]
        """Remove the files the folder's previous run of this kind wrote and this one did not
        (its figures of another grid, say), then write the manifest, finished, last."""
        names = [self._relative(f) for f in files if (self.folder / self._relative(f)).exists()]
        self.inputs += list(inputs)
        for stale in sorted(set(self.previous_files) - set(names)):
            path = self.folder / stale
            if path.suffix in OUTPUT_SUFFIXES and path.is_file() and not path.is_symlink():
                path.unlink()
        path = self.write("finished", names)
        self.open = False
        _OPEN_CLAIMS.pop(self.folder, None)
        return path

    def _relative(self, f: str | Path) -> str:
        """A written file's name relative to the folder (``points/``: a sub-folder)."""
        p = Path(f)
        try:
            name = p.relative_to(self.folder).as_posix()
        except ValueError:
            name = p.as_posix()
        if not _inside(name):
            raise ValueError(f"{f} is not inside {self.folder}")
        return name + ("/" if (self.folder / name).is_dir() and not name.endswith("/") else "")


def _legacy_sweep_files(folder: Path, kind: str) -> list[str]:
    """The figures a sweep folder without a manifest lists in its ``points.parquet``."""
    if not kind.startswith("sweep") or not (folder / "points.parquet").is_file():
        return []
    try:
        figures = read_parquet_metadata(folder / "points.parquet").get("figures", [])
    except Exception:  # a damaged table: the sweep rebuilds it; no figure is known
        return []
    return [f for f in figures if isinstance(f, str) and _inside(f) and "/" not in f]


_OPEN_CLAIMS: dict[Path, Claim] = {}


def check_folder(
    folder: str | Path,
    *,
    kind: str,
    what: str = "output folder",
    identity: str | None = None,
    other_identity: str | None = None,
    command: list[str] | None = None,
    inputs: list[dict[str, Any] | None] = (),  # type: ignore[assignment]
) -> Claim:
    """Check what ``folder`` is before anything is written to it; write nothing.

    A new or empty folder is taken. A folder of another kind (by its manifest, or by its files
    if it was written before manifests), a folder of files undulate did not write, or a damaged
    manifest is refused with one line (:class:`StorageError`, exit 2). A folder of the same kind
    is a re-run: when ``other_identity`` is given (what to say, e.g. "holds another study;
    choose another --out") and the folder's manifest has another ``identity``, it is refused.
    :meth:`Claim.start` then marks the folder as this command's.
    """
    if kind not in FOLDER_KINDS:
        raise ValueError(f"unknown folder kind {kind!r}")
    folder = check_output_dir(Path(folder), what)
    shown = f"{what} {display_path(folder)}"
    previous = read_manifest(folder) if folder.is_dir() else None
    visible = (
        sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))
        if folder.is_dir()
        else []
    )
    if previous is not None:
        found = previous.kind
    elif visible:
        found = legacy_kind(folder)
        if found is None:
            more = f" and {len(visible) - 3} more" if len(visible) > 3 else ""
            raise StorageError(
                f"{shown} holds files that undulate did not write "
                f"({', '.join(visible[:3])}{more}); choose an empty or new folder"
            )
        if (found == "sweep?" and kind.startswith("sweep")) or (
            found == "points?" and kind in STORE_KINDS
        ):
            found = kind  # a legacy sweep of unknown kind, or a point store: resumable
    else:
        found = kind  # new or empty
    if found != kind:
        found = {"sweep?": "sweep", "points?": "point store"}.get(found, found)
        article = "an" if found[0] in "aeiou" else "a"
        raise StorageError(
            f"{shown} is {article} {found} folder; undulate {KIND_COMMANDS.get(kind, kind)} "
            "does not write into it; "
            "choose another --out"
        )
    if (
        other_identity is not None
        and previous is not None
        and previous.identity not in (None, identity)
    ):
        raise StorageError(f"{shown} {other_identity}")
    return Claim(folder, kind, now_iso(), previous, command, identity, list(inputs))


def claim_folder(folder: str | Path, *, kind: str, **check: Any) -> Claim:
    """:func:`check_folder`, then :meth:`Claim.start`: the folder is this command's."""
    return check_folder(folder, kind=kind, **check).start()


def settle_claims(status: str, message: str = "") -> None:
    """Mark every folder this process claimed and has not finished as ``interrupted`` or
    ``failed`` (the command line calls this when a command ends with an error)."""
    for claim in list(_OPEN_CLAIMS.values()):
        claim.stop(status, message)


@contextmanager
def claims_settled() -> Iterator[None]:
    """Settle the open claims when the block ends with an error, then let it propagate: an
    interrupt (Ctrl-C, or an error with exit status 130) leaves them ``interrupted``, any
    other error ``failed`` with its message. Round every command (the CLI) and every API
    call that writes a folder, so that no folder says ``running`` once nothing runs."""
    try:
        yield
    except UndulateError as exc:
        settle_claims("interrupted" if exc.exit_code == 130 else "failed", str(exc))
        raise
    except KeyboardInterrupt:
        settle_claims("interrupted")
        raise
    except Exception:  # a bug: the traceback follows, the folder says failed
        settle_claims("failed")
        raise


def add_to_manifest(
    folder: str | Path,
    *,
    addition: str,
    files: list[str],
    inputs: list[dict[str, Any] | None] = (),  # type: ignore[assignment]
    command: list[str] | None = None,
) -> None:
    """Record in a folder's manifest what another command (``reach``, ``animate``) added to it;
    a folder without a manifest (written before them) is left as it is."""
    manifest = read_manifest(folder)
    if manifest is None:
        return
    doc = manifest.model_dump(mode="json")
    before = doc["additions"].get(addition, {}).get("files", [])
    kept = [f for f in before if (Path(folder) / f).is_file()]  # earlier ones still there
    doc["additions"][addition] = {
        "command": _command_line(command),
        "updated": now_iso(),
        "inputs": [i for i in inputs if i is not None],
        "files": sorted({*kept, *files}),
    }
    write_json(
        Path(folder) / MANIFEST, _manifest_models()[0].model_validate(doc).model_dump(mode="json")
    )


def check_addition(folder: str | Path, addition: str, what: str) -> str:
    """The kind of ``folder`` if ``addition`` may add its files to it; else a one-line
    :class:`StorageError`."""
    kind = folder_kind(folder)
    allowed = ADDITIONS[addition]
    if kind == "sweep?" and any(k.startswith("sweep") for k in allowed):
        return kind
    if kind not in allowed:
        article = "an" if kind and kind[0] in "aeiou" else "a"
        described = f"{article} {kind.rstrip('?')} folder" if kind else "not an undulate folder"
        raise StorageError(
            f"{what} {display_path(Path(folder))} is {described}; undulate {addition} adds to "
            f"{' or '.join(allowed)} folders only"
        )
    return kind
