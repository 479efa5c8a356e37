"""The run cache: one checksummed file per simulated run, keyed by the physics of the run, with
its raw results; metric columns are computed from those when a table is read.

Every study (the sweeps, optimize, sensitivity, calibrate, reproduce) keeps its runs in one
``points/`` folder of this kind, each written atomically as its run finishes, so an interrupted
or killed study resumes where it stopped.

- **Key.** A run is ``points/<run key>.run.json``; the run key (:func:`run_key`) is the sha256
  of the resolved experiment without its descriptive fields (names, stiffness labels,
  descriptions, provenance tags: :func:`undulate.config.hashing.physics_content`), so the same
  physics has one key whichever command built it. The experiment holds the protocol and the
  solver settings, so they are part of the key.
- **Physics.** Each record holds the physics digest it was made with
  (:func:`undulate.physics.source_digest`). A record of another digest is *stale*: it is
  recomputed, or, when the caller asks for it (``--reuse-stale``), used and marked ``stale`` in
  every row and table made from it.
- **Raw results.** A record holds the run's facts (status, message, integrator, right-hand-side
  evaluations, timings) and its :class:`~undulate.metrics.RawWindow`: the averaging window's
  sampled states and servo couple and the centre of mass at every period mark, as byte-shuffled,
  zlib-compressed float64 arrays. A failed run has no raw results.
- **Metrics on read.** :meth:`RunCache.rows` computes the metric columns
  (:data:`undulate.metrics.METRIC_SETS`) of each run and keeps them in
  ``points/metrics/<metrics version>/<run key>.json`` with the record's checksum; a new metric
  is a new metrics version, filled from the stored runs with no simulation. A metric that
  raises makes a row of status ``metric_error`` (with its message); the stored run is untouched.
- **Integrity.** A file that does not parse, whose checksum does not match, whose key is not its
  file name or whose content does not fit the record schema is moved to ``quarantine/`` with one
  warning and its run recomputed. Files of the earlier format ``undulate-point/1`` (named
  ``<config hash>.json``, no raw results) are moved to ``legacy/`` once, with one warning.
"""

from __future__ import annotations

import base64
import contextlib
import fcntl
import functools
import json
import math
import os
import re
import shutil
import zlib
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from undulate import __version__, storage
from undulate.config.hashing import physics_content
from undulate.errors import StorageError, one_line
from undulate.metrics import RawWindow, metric_row, metrics_version, not_converged_message

if TYPE_CHECKING:
    from undulate import config as cfg

RUN_FORMAT = "undulate-run/2"
LEGACY_FORMAT = "undulate-point/1"
SUFFIX = ".run.json"
RUN_STATUSES = ("ok", "failed")  # of a stored simulation
STATUSES = ("ok", "not_converged", "failed", "metric_error")  # of a row of a table
METRICS_FOLDER = "metrics"
METRICS_FORMAT = "undulate-metrics/1"
_LEGACY_NAME = re.compile(r"[0-9a-f]{64}\.json")
_NUMBER = (int, float)
# Largest decoded raw array: far above any run the protocol limits allow (a refused file is
# quarantined, never decompressed past this).
MAX_ARRAY_BYTES = 1 << 28
_DTYPES = {"<f8": np.dtype("<f8"), "|b1": np.dtype("|b1")}


@functools.cache
def physics_digest() -> str:
    """The physics digest of this installation (the one folder manifests record, read once per
    process)."""
    return storage.physics_digest()


def run_key(experiment: cfg.Experiment | Mapping[str, Any]) -> str:
    """The run cache's key of a resolved experiment (a model or its JSON dump): the sha256 of
    what its numbers depend on (names, labels and provenance tags left out)."""
    doc = experiment if isinstance(experiment, Mapping) else experiment.model_dump(mode="json")
    return storage.content_sha256({"format": RUN_FORMAT, "experiment": physics_content(doc)})


# ------------------------------------------------------------------------- the record schema
def run_schema(status: str) -> dict[str, tuple[tuple[type, ...], bool]]:
    """The fields of a stored run's facts with this status, exactly: each maps to its allowed
    types and whether it may be null. :func:`~undulate.sweeps.execution.run_point` makes runs
    of this shape and the cache refuses anything else."""
    schema: dict[str, tuple[tuple[type, ...], bool]] = {
        "status": ((str,), False),
        "message": ((str,), False),
        "integrator": ((str,), False),
        "wall_time_s": (_NUMBER, False),
    }
    if status == "failed":
        schema["n_rhs_evals"] = ((int,), True)
        return schema
    schema["n_rhs_evals"] = ((int,), False)
    schema["integration_wall_s"] = (_NUMBER, False)
    return schema


def run_problem(run: Any) -> str | None:
    """Why ``run`` is not a valid stored run (None if it is)."""
    if not isinstance(run, dict):
        return f"the run is a {type(run).__name__}, not a mapping"
    status = run.get("status")
    if status not in RUN_STATUSES:
        return f"status is {status!r}, not one of {', '.join(RUN_STATUSES)}"
    schema = run_schema(status)
    missing = [c for c in schema if c not in run]
    if missing:
        return f"missing field{'s' if len(missing) > 1 else ''} {', '.join(missing)}"
    unknown = [c for c in run if c not in schema]
    if unknown:
        return f"unknown field{'s' if len(unknown) > 1 else ''} {', '.join(unknown)}"
    for name, (types, nullable) in schema.items():
        value = run[name]
        if value is None and nullable:
            continue
        # bool is an int in Python: accept it only where a bool is asked for
        if isinstance(value, bool) != (types == (bool,)) or not isinstance(value, types):
            return f"{name} is {value!r}, not {' or '.join(t.__name__ for t in types)}"
    if (status == "failed") != (run["n_rhs_evals"] is None):
        return "n_rhs_evals must be null exactly when the run failed"
    return None


def encode_array(a: np.ndarray) -> dict[str, Any]:
    """An array as JSON: dtype, shape and its bytes shuffled (byte k of every element together,
    which lets zlib find the repeated exponents of smooth data), zlib-compressed, base64."""
    a = np.ascontiguousarray(a)
    shuffled = a.reshape(-1).view(np.uint8).reshape(-1, a.itemsize).T.tobytes()
    return {
        "dtype": a.dtype.str,
        "shape": list(a.shape),
        "zlib_b64": base64.b64encode(zlib.compress(shuffled, 9)).decode("ascii"),
    }


def decode_array(doc: Any) -> np.ndarray:
    """The array of :func:`encode_array`; ValueError if ``doc`` is not one."""
    if not isinstance(doc, dict) or set(doc) != {"dtype", "shape", "zlib_b64"}:
        raise ValueError("an array is not {dtype, shape, zlib_b64}")
    dtype = _DTYPES.get(doc["dtype"]) if isinstance(doc["dtype"], str) else None
    shape = doc["shape"]
    if dtype is None:
        raise ValueError(f"array dtype {doc['dtype']!r} is not one of {', '.join(_DTYPES)}")
    if not (
        isinstance(shape, list)
        and all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape)
    ):
        raise ValueError(f"array shape {shape!r} is not a list of sizes")
    n_bytes = math.prod(shape) * dtype.itemsize
    if n_bytes > MAX_ARRAY_BYTES:
        raise ValueError(f"array of {n_bytes} bytes exceeds {MAX_ARRAY_BYTES}")
    if not isinstance(doc["zlib_b64"], str):
        raise ValueError("array data is not text")
    try:
        packed = base64.b64decode(doc["zlib_b64"], validate=True)
        inflate = zlib.decompressobj()
        data = inflate.decompress(packed, n_bytes + 1)
    except (ValueError, zlib.error) as exc:
        raise ValueError(f"array data cannot be decoded ({exc})") from None
    if len(data) != n_bytes or not inflate.eof:
        raise ValueError(f"array data holds other than the {n_bytes} bytes of its shape")
    flat = np.frombuffer(data, np.uint8).reshape(dtype.itemsize, -1).T.copy()
    return flat.view(dtype).reshape(shape)


def encode_raw(raw: RawWindow) -> dict[str, Any]:
    return {name: encode_array(a) for name, a in raw.arrays().items()}


def decode_raw(doc: Any, n_links: int) -> RawWindow:
    """The raw window of a record; ValueError if it is not one of a body of ``n_links``."""
    if not isinstance(doc, dict):
        raise ValueError("raw results are not a mapping")
    names = set(RawWindow.ARRAYS)
    required = names - {"phi_cmd_rad", "servo_saturated"}
    if not required <= set(doc) <= names:
        raise ValueError(f"raw results hold {sorted(doc)}, not {sorted(required)} (+ servo)")
    arrays = {k: decode_array(v) for k, v in doc.items()}
    n_samples = arrays["t_s"].shape[0] if arrays["t_s"].ndim == 1 else -1
    expected = {
        "t_s": (n_samples,),
        "q": (n_samples, n_links + 2),
        "dq": (n_samples, n_links + 2),
        "tau_N_m": (n_samples,),
        "lengths_m": (n_links,),
        "masses_kg": (n_links,),
        "phi_cmd_rad": (n_samples,),
        "servo_saturated": (n_samples,),
    }
    for name, a in arrays.items():
        shape = expected.get(name)
        if name == "period_com_m":
            ok = a.ndim == 2 and a.shape[1] == 2 and a.shape[0] >= 3
        else:
            ok = a.shape == shape
        if not ok or n_samples < 2:
            raise ValueError(f"raw {name} has shape {a.shape}, not that of a {n_links}-link run")
        if (a.dtype == bool) != (name == "servo_saturated"):
            raise ValueError(f"raw {name} has dtype {a.dtype}")
    return RawWindow(**arrays)


class BadRun(Exception):
    """A stored run that must not be used; the message says why."""


@dataclass(frozen=True)
class StoredRun:
    """One valid record: its run facts, raw window (None for a failed run), the physics digest
    it was made with and its checksum (what the metrics cache is keyed by)."""

    key: str
    run: dict[str, Any]
    raw: RawWindow | None
    physics_digest: str
    sha256: str


class RunCache:
    """The runs of one ``points/`` folder (see the module docstring)."""

    def __init__(self, folder: Path, *, digest: str | None = None) -> None:
        self.folder = Path(folder)
        self.quarantine_folder = self.folder / "quarantine"
        self.legacy_folder = self.folder / "legacy"
        self._digest = digest

    @property
    def digest(self) -> str:
        """The physics digest that makes a record fresh (this installation's unless given);
        looked up when first needed, so listing a cache imports no physics."""
        if self._digest is None:
            self._digest = physics_digest()
        return self._digest

    # ---------------------------------------------------------------- files
    def path(self, key: str) -> Path:
        return self.folder / f"{key}{SUFFIX}"

    def stored_keys(self) -> set[str]:
        """The run keys of every record in the folder (whatever its physics or validity)."""
        if not self.folder.is_dir():
            return set()
        return {p.name[: -len(SUFFIX)] for p in self.folder.glob(f"*{SUFFIX}")}

    def count(self) -> int:
        """How many runs are stored."""
        return len(self.stored_keys())

    def paths(self) -> dict[str, Path]:
        """Every record file by run key."""
        return {k: self.path(k) for k in sorted(self.stored_keys())}

    def adopt(self, keys: Iterable[str], sources: Iterable[RunCache]) -> int:
        """Link (a hard link, else an atomic copy) every run of ``keys`` that this cache lacks
        and one of ``sources`` holds; return how many. A linked record is checked when it is
        read, like any other."""
        self.folder.mkdir(parents=True, exist_ok=True)
        pool: dict[str, Path] = {}
        for source in sources:
            for key, path in source.paths().items():
                pool.setdefault(key, path)
        n = 0
        for key in dict.fromkeys(keys):
            src, dst = pool.get(key), self.path(key)
            if src is None or dst.exists():
                continue
            try:
                os.link(src, dst)
            except FileExistsError:
                continue
            except OSError:  # another file system, or no hard links
                with storage.atomic_path(dst) as tmp:
                    shutil.copyfile(src, tmp)
            n += 1
        return n

    # ---------------------------------------------------------------- records
    def record(self, key: str, run: dict[str, Any], raw: RawWindow | None) -> dict[str, Any]:
        """The stored document of one run, with its checksum."""
        body = {
            "format": RUN_FORMAT,
            "run_key": key,
            "physics_digest": self.digest,
            "undulate_version": __version__,
            "run": run,
            "raw": None if raw is None else encode_raw(raw),
        }
        return {**body, "sha256": storage.content_sha256(body)}

    def write(self, key: str, run: dict[str, Any], raw: RawWindow | None) -> StoredRun:
        """Store a run; return it as a later read gives it back."""
        record = self.record(key, run, raw)
        storage.write_json(self.path(key), record)
        stored_run = json.loads(storage.canonical_json(run))
        return StoredRun(key, stored_run, raw, self.digest, record["sha256"])

    def read(self, key: str, n_links: int) -> StoredRun:
        """The valid record of ``key`` for a body of ``n_links`` links; :class:`BadRun` if the
        file is missing, damaged, edited, of another run or does not fit the schema."""
        path = self.path(key)
        try:
            raw_bytes = path.read_bytes()
        except OSError as exc:
            raise BadRun(f"cannot be read: {exc.strerror or exc}") from None
        if not raw_bytes.strip():
            raise BadRun("is empty")
        try:
            doc = json.loads(raw_bytes.decode("utf-8"))
        except UnicodeDecodeError:
            raise BadRun("is not UTF-8 text") from None
        except json.JSONDecodeError as exc:
            raise BadRun(
                f"is not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno}; "
                "truncated or damaged)"
            ) from None
        if not isinstance(doc, dict) or "sha256" not in doc:
            raise BadRun("is not a run record: it has no checksum")
        expected = {"format", "run_key", "physics_digest", "undulate_version", "run", "raw"}
        if set(doc) != {*expected, "sha256"} or doc["format"] != RUN_FORMAT:
            raise BadRun(f"is not a run record of format {RUN_FORMAT}")
        body = {k: v for k, v in doc.items() if k != "sha256"}
        if storage.content_sha256(body) != doc["sha256"]:
            raise BadRun("its checksum does not match its content (edited or damaged)")
        stored = doc["run_key"]
        if stored != path.name[: -len(SUFFIX)]:
            raise BadRun(
                f"holds run {str(stored)[:12]}, not the {key[:12]} of its file name "
                "(copied or renamed from another run)"
            )
        if stored != key:
            raise BadRun(f"holds run {str(stored)[:12]}, not the {key[:12]} asked for")
        if not isinstance(doc["physics_digest"], str):
            raise BadRun("its physics digest is not text")
        problem = run_problem(doc["run"])
        if problem:
            raise BadRun(f"its run does not fit the record schema: {problem}")
        if (doc["run"]["status"] == "failed") != (doc["raw"] is None):
            raise BadRun("it must hold raw results exactly when its run did not fail")
        try:
            raw = None if doc["raw"] is None else decode_raw(doc["raw"], n_links)
        except ValueError as exc:
            raise BadRun(f"its raw results do not fit the record schema: {exc}") from None
        return StoredRun(key, doc["run"], raw, doc["physics_digest"], doc["sha256"])

    def load(self, wanted: Mapping[str, int], warn: Callable[[str], None]) -> dict[str, StoredRun]:
        """The valid records of the ``wanted`` runs (run key -> number of links), whatever their
        physics digest (see :meth:`is_stale`).

        A file that fails :meth:`read` is moved to ``quarantine/`` with a one-line warning, so
        its run is recomputed; files of runs not wanted here are left alone, but for records of
        the earlier format, moved to ``legacy/`` with one warning for all of them.
        """
        self._retire_legacy(warn)
        present = self.stored_keys()
        runs = {}
        for key, n_links in wanted.items():
            if key not in present:
                continue
            try:
                runs[key] = self.read(key, n_links)
            except BadRun as exc:
                moved = storage.quarantine(self.path(key), self.quarantine_folder)
                warn(
                    f"{self.path(key)} {exc}; moved to {moved.parent}{os.sep}, "
                    "the run will be recomputed"
                )
        return runs

    def is_stale(self, stored: StoredRun) -> bool:
        """Whether a record was made by other physics than this installation's."""
        return stored.physics_digest != self.digest

    def _retire_legacy(self, warn: Callable[[str], None]) -> None:
        if not self.folder.is_dir():
            return
        old = [p for p in self.folder.iterdir() if _LEGACY_NAME.fullmatch(p.name)]
        if not old:
            return
        for path in old:
            storage.quarantine(path, self.legacy_folder)
        warn(
            f"{len(old)} runs in {self.folder} were stored by an earlier undulate (format "
            f"{LEGACY_FORMAT}: keyed with names and provenance tags, without raw results); "
            f"moved to {self.legacy_folder}{os.sep}, they are computed again once"
        )

    # ---------------------------------------------------------------- rows
    def rows(
        self,
        runs: Mapping[str, StoredRun],
        experiments: Mapping[str, cfg.Experiment],
    ) -> dict[str, dict[str, Any]]:
        """The row of every run: its metric columns (computed from its raw window, or taken
        from the metrics cache), ``status`` and ``message``, its run facts, and ``stale``."""
        version = metrics_version()
        folder = self.folder / METRICS_FOLDER / version
        out = {}
        for key, stored in runs.items():
            metrics, error = None, None
            if stored.raw is not None:
                metrics = _MEMO.get((version, stored.sha256))
                if metrics is None:
                    metrics = _read_metrics(folder / f"{key}.json", version, stored.sha256)
                if metrics is None:
                    metrics, error = _metrics(stored.raw, experiments[key])
                    if metrics is not None:
                        doc = {
                            "format": METRICS_FORMAT,
                            "metrics_version": version,
                            "record": stored.sha256,
                            "metrics": metrics,
                        }
                        with contextlib.suppress(StorageError, OSError):  # a cache: harmless
                            storage.write_json(folder / f"{key}.json", doc)
                if metrics is not None:
                    _MEMO[(version, stored.sha256)] = metrics
            out[key] = _row(stored, metrics, error, experiments[key], self.is_stale(stored))
        return out


# computed metric columns of this process: (metrics version, record checksum) -> columns
_MEMO: dict[tuple[str, str], dict[str, Any]] = {}


def _read_metrics(path: Path, version: str, record: str) -> dict[str, Any] | None:
    """The cached metric columns of one record, or None if the file is missing, damaged or of
    another record (then they are computed again)."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if (
        isinstance(doc, dict)
        and doc.get("format") == METRICS_FORMAT
        and doc.get("metrics_version") == version
        and doc.get("record") == record
        and isinstance(doc.get("metrics"), dict)
    ):
        return doc["metrics"]
    return None


def _metrics(
    raw: RawWindow, experiment: cfg.Experiment
) -> tuple[dict[str, Any] | None, str | None]:
    """The metric columns of one run as JSON gives them back (NaN as None), or None and the
    error when a metric raises."""
    try:
        return json.loads(storage.canonical_json(metric_row(raw, experiment))), None
    except Exception as exc:  # any bug in a metric: a row of its own, never a failed run
        return None, one_line(exc)


def _row(
    stored: StoredRun,
    metrics: dict[str, Any] | None,
    error: str | None,
    experiment: cfg.Experiment,
    stale: bool,
) -> dict[str, Any]:
    run = stored.run
    if stored.raw is None:  # the simulation failed
        row = {k: run[k] for k in ("status", "message", "n_rhs_evals", "integrator")}
    elif metrics is None:
        row = {
            "status": "metric_error",
            "message": f"metric error: {error}",
            "n_rhs_evals": run["n_rhs_evals"],
            "integrator": run["integrator"],
            "integration_wall_s": run["integration_wall_s"],
        }
    else:
        row = {
            **metrics,
            "n_rhs_evals": run["n_rhs_evals"],
            "integrator": run["integrator"],
            "integration_wall_s": run["integration_wall_s"],
        }
        if metrics.get("converged"):
            row.update(status="ok", message="")
        else:
            row.update(
                status="not_converged",
                message=not_converged_message(
                    metrics.get("steady_error_mm_s"), metrics.get("periods_integrated"), experiment
                ),
            )
    row["wall_time_s"] = run["wall_time_s"]
    row["stale"] = stale
    return dict(sorted(row.items()))  # in key order, as rows of the earlier point store were


@contextlib.contextmanager
def folder_lock(folder: Path) -> Iterator[None]:
    """Exclusive lock on a study folder; a second study on the same folder is refused.

    ``flock`` locks die with their process, so a killed study never leaves a stale lock.
    """
    path = folder / ".lock"
    handle = open(path, "a+")  # noqa: SIM115 (held open for the lock's lifetime, closed below)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.seek(0)
        holder = handle.read().strip() or "unknown"
        handle.close()
        raise StorageError(
            f"another undulate sweep (pid {holder}) is writing to {folder}; "
            "wait for it to finish or choose another --out"
        ) from None
    try:
        handle.seek(0)
        handle.truncate()
        handle.write(str(os.getpid()))
        handle.flush()
        yield
    finally:
        fcntl.flock(handle, fcntl.LOCK_UN)
        handle.close()
