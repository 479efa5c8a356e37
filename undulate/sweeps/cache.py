"""The run cache: one checksummed file per simulated run, keyed by the physics of the run, with
its raw results; metric columns are computed from those when a table is read.

Every study (the sweeps, optimize, sensitivity, calibrate, reproduce) keeps its runs in one
``points/`` folder of this kind, each written atomically as its run finishes, so an interrupted
or killed study resumes where it stopped.

- **Key.** A run is ``points/<run key>.run``; the run key (:func:`run_key`) is the sha256
  of the resolved experiment without its descriptive fields (names, stiffness labels,
  descriptions, provenance tags: :func:`undulate.config.hashing.physics_content`), so the same
  physics has one key whichever command built it. The experiment holds the protocol and the
  solver settings, so they are part of the key.
- **Physics.** Each record holds the physics digest it was made with
  (:func:`undulate.digest.physics_digest`: the kernel's sources and the modules that build and
  drive a run, ``assemble.py``, ``simulation.py``, ``steady.py``). A record of another digest
  is *stale*: it is
  recomputed, or, when the caller asks for it (``--reuse-stale``), used and marked ``stale`` in
  every row and table made from it.
- **Raw results.** A record (format ``undulate-run/3``) is a header line of canonical JSON,
  with the run's facts (status, message, integrator, right-hand-side evaluations, timings),
  the layout and sha256 of its raw bytes and its own checksum, followed by its
  :class:`~undulate.metrics.RawWindow` (the averaging window's sampled states and servo couple
  and the centre of mass at every period mark) as one zlib stream of per-column bit
  differences of the float64 arrays (:func:`encode_arrays`). A failed run has no raw results.
- **Metrics on read.** :meth:`RunCache.rows` computes the metric columns
  (:data:`undulate.metrics.METRIC_SETS`) of each run and keeps them in
  ``points/metrics/<metrics version>/<run key>.json`` with the record's checksum; a new metric
  is a new metrics version, filled from the stored runs with no simulation. A metric that
  raises makes a row of status ``metric_error`` (with its message); the stored run is untouched.
- **Integrity.** A file that does not parse, whose checksum does not match, whose key is not its
  file name or whose content does not fit the record schema is moved to ``quarantine/`` with one
  warning and its run recomputed. Records of ``undulate-run/2`` (``<run key>.run.json``, one
  JSON document with base64 arrays) are converted once, with one warning; files of the earlier
  format ``undulate-point/1`` (named ``<config hash>.json``, no raw results) are moved to
  ``legacy/`` once, with one warning.
"""

from __future__ import annotations

import base64
import contextlib
import fcntl
import functools
import hashlib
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

RUN_FORMAT = "undulate-run/3"
SUFFIX = ".run"
V2_FORMAT = "undulate-run/2"  # one JSON document, arrays as base64 text: converted when read
V2_SUFFIX = ".run.json"
LEGACY_FORMAT = "undulate-point/1"
RUN_STATUSES = ("ok", "failed")  # of a stored simulation
STATUSES = ("ok", "not_converged", "failed", "metric_error")  # of a row of a table
METRICS_FOLDER = "metrics"
METRICS_FORMAT = "undulate-metrics/1"
_LEGACY_NAME = re.compile(r"[0-9a-f]{64}\.json")
_NUMBER = (int, float)
# Largest decoded raw array: far above any run the protocol limits allow (a refused file is
# quarantined, never decompressed past this).
MAX_ARRAY_BYTES = 1 << 28
MAX_RECORD_BYTES = MAX_ARRAY_BYTES  # a larger file is refused before it is read
_DTYPES = {"<f8": np.dtype("<f8"), "|b1": np.dtype("|b1")}
ZLIB_LEVEL = 6  # level 9 packs the raw arrays no smaller and takes longer
_RECORD_FIELDS = ("format", "run_key", "physics_digest", "undulate_version", "run", "raw")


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


def _columns_shape(shape: tuple[int, ...]) -> tuple[int, int]:
    """An array of ``shape`` as (columns, samples): the first axis is time (or the only axis),
    every other axis one column of it."""
    if not shape:
        return 1, 1
    return math.prod(shape[1:]), shape[0]


def encode_arrays(arrays: Mapping[str, np.ndarray]) -> tuple[list[list[Any]], bytes]:
    """Arrays as a record's layout (``[name, dtype, shape]`` each) and one zlib stream.

    Each float64 array is taken column by column along its first axis (time), and each
    sample's bits are stored as their integer difference from the previous sample's bits
    (wrapping, so exactly reversible: the floats come back bit for bit); the bytes are then
    shuffled (byte k of every element together). Smooth states share their sign, exponent and
    leading mantissa bits from one sample to the next, so the differences are mostly zero
    bytes, which zlib packs: 43 kB for the 65 kB of the shipped protocol's window, against
    53 kB for shuffled bytes alone.
    """
    layout, parts = [], []
    for name, array in arrays.items():
        a = np.asarray(array)
        dtype = _DTYPES.get(a.dtype.str)
        if dtype is None:
            raise ValueError(f"raw {name} has dtype {a.dtype}, not one of {', '.join(_DTYPES)}")
        k, n = _columns_shape(a.shape)
        cols = np.ascontiguousarray(a.reshape(n, k).T)
        if dtype.kind == "f":
            bits = cols.view("<u8")
            cols = bits.copy()
            cols[:, 1:] -= bits[:, :-1]  # wraps modulo 2**64: reversed exactly by a cumsum
        flat = cols.reshape(-1).view(np.uint8).reshape(-1, dtype.itemsize)
        parts.append(flat.T.tobytes())
        layout.append([name, dtype.str, list(a.shape)])
    return layout, zlib.compress(b"".join(parts), ZLIB_LEVEL)


def _array_header(dtype_str: Any, shape: Any) -> np.dtype:
    """The dtype of an array's stored (dtype name, shape); ValueError if the name is not one of
    :data:`_DTYPES` or the shape is not a list of sizes."""
    dtype = _DTYPES.get(dtype_str) if isinstance(dtype_str, str) else None
    if dtype is None:
        raise ValueError(f"array dtype {dtype_str!r} is not one of {', '.join(_DTYPES)}")
    if not (
        isinstance(shape, list)
        and all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape)
    ):
        raise ValueError(f"array shape {shape!r} is not a list of sizes")
    return dtype


def decode_arrays(layout: Any, payload: bytes) -> dict[str, np.ndarray]:
    """The arrays of :func:`encode_arrays`; ValueError if ``layout`` is not one or the payload
    does not hold exactly its bytes (never decompressed past :data:`MAX_ARRAY_BYTES`)."""
    if not isinstance(layout, list):
        raise ValueError("the array layout is not a list")
    specs = []
    for entry in layout:
        if not (isinstance(entry, list) and len(entry) == 3 and isinstance(entry[0], str)):
            raise ValueError("an array is not [name, dtype, shape]")
        name, dtype_str, shape = entry
        dtype = _array_header(dtype_str, shape)
        specs.append((name, dtype, tuple(shape), math.prod(shape) * dtype.itemsize))
    names = [s[0] for s in specs]
    if len(set(names)) != len(names):
        raise ValueError("an array name is repeated")
    total = sum(s[3] for s in specs)
    if total > MAX_ARRAY_BYTES:
        raise ValueError(f"arrays of {total} bytes exceed {MAX_ARRAY_BYTES}")
    try:
        inflate = zlib.decompressobj()
        data = inflate.decompress(payload, total + 1)
    except zlib.error as exc:
        raise ValueError(f"array data cannot be decoded ({exc})") from None
    if len(data) != total or not inflate.eof or inflate.unused_data:
        raise ValueError(f"array data holds other than the {total} bytes of its layout")
    out, at = {}, 0
    for name, dtype, shape, n_bytes in specs:
        chunk = np.frombuffer(data, np.uint8, n_bytes, at)
        at += n_bytes
        k, n = _columns_shape(shape)
        flat = chunk.reshape(dtype.itemsize, -1).T.copy()
        if dtype.kind == "f":
            cols = np.cumsum(flat.view("<u8").reshape(k, n), axis=1, dtype=np.uint64)
        else:
            cols = flat.view(dtype).reshape(k, n)
        # C order, as the arrays were made: numpy's sums depend on the layout
        out[name] = np.ascontiguousarray(cols.view(dtype).T).reshape(shape)
    return out


def check_raw(arrays: dict[str, np.ndarray], n_links: int) -> RawWindow:
    """The raw window of these arrays; ValueError if they are not one of a body of
    ``n_links``."""

    names = set(RawWindow.ARRAYS)
    required = names - {"phi_cmd_rad", "servo_saturated", "extrapolated_at", "gait_multiplier"}
    if not required <= set(arrays) <= names:
        raise ValueError(f"raw results hold {sorted(arrays)}, not {sorted(required)} (+ servo)")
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
        elif name == "gait_multiplier":
            ok = a.shape == (1,) and a.dtype.kind == "f"
        elif name == "extrapolated_at":
            n_periods = arrays["period_com_m"].shape[0] - 1 if "period_com_m" in arrays else 0
            ok = (
                a.ndim == 1
                and a.dtype.kind == "f"
                and bool(np.all(a == np.round(a)))
                and bool(np.all((a >= 1) & (a < n_periods)))
                and bool(np.all(np.diff(a) > 0))
            )
        else:
            ok = a.shape == shape
        if not ok or n_samples < 2:
            raise ValueError(f"raw {name} has shape {a.shape}, not that of a {n_links}-link run")
        if (a.dtype == bool) != (name == "servo_saturated"):
            raise ValueError(f"raw {name} has dtype {a.dtype}")
    return RawWindow(**{k: arrays[k] for k in RawWindow.ARRAYS if k in arrays})


def decode_array_v2(doc: Any) -> np.ndarray:
    """An array of a record of the earlier format ``undulate-run/2`` (dtype, shape, shuffled
    zlib bytes as base64 text); ValueError if ``doc`` is not one."""
    if not isinstance(doc, dict) or set(doc) != {"dtype", "shape", "zlib_b64"}:
        raise ValueError("an array is not {dtype, shape, zlib_b64}")
    shape = doc["shape"]
    dtype = _array_header(doc["dtype"], shape)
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


def _sha256(data: bytes) -> str:

    return hashlib.sha256(data).hexdigest()


def _read_record_bytes(path: Path) -> bytes:
    """A record file's bytes; BadRun if it cannot be read, is empty or is larger than any run
    record may be (refused before it is read)."""
    try:
        size = path.stat().st_size
        if size > MAX_RECORD_BYTES:
            raise BadRun(f"is {size} bytes, more than a run record may be ({MAX_RECORD_BYTES})")
        data = path.read_bytes()
    except OSError as exc:
        raise BadRun(f"cannot be read: {exc.strerror or exc}") from None
    if not data.strip():
        raise BadRun("is empty")
    return data


def _json_header(text: bytes) -> dict[str, Any]:
    """A JSON document that is a mapping with a checksum; BadRun if it is not."""
    try:
        doc = json.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise BadRun("is not a run record: its header is not UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise BadRun(
            f"is not a run record: its header is not valid JSON ({exc.msg} at line "
            f"{exc.lineno} column {exc.colno}; truncated or damaged)"
        ) from None
    if not isinstance(doc, dict) or "sha256" not in doc:
        raise BadRun("is not a run record: it has no checksum")
    return doc


def _header_and_payload(path: Path) -> tuple[dict[str, Any], bytes]:
    """A record's header (its first line) and the raw bytes after it; BadRun if the file
    cannot be read or does not start with such a header."""
    line, newline, payload = _read_record_bytes(path).partition(b"\n")
    header = _json_header(line)
    if not newline:
        raise BadRun("is not a run record: its header does not end (truncated or damaged)")
    return header, payload


def record_header(path: Path) -> dict[str, Any]:
    """The header of a record file of this format (its run facts, physics digest, raw layout
    and checksums), unchecked; BadRun if the file has none."""
    return _header_and_payload(Path(path))[0]


def _check_header(doc: dict[str, Any], path: Path, key: str, fmt: str, suffix: str) -> None:
    """BadRun unless ``doc`` is a valid record header of format ``fmt`` for ``key``."""
    if set(doc) != {*_RECORD_FIELDS, "sha256"} or doc["format"] != fmt:
        raise BadRun(f"is not a run record of format {fmt}")
    body = {k: v for k, v in doc.items() if k != "sha256"}
    if storage.content_sha256(body) != doc["sha256"]:
        raise BadRun("its checksum does not match its content (edited or damaged)")
    stored = doc["run_key"]
    if stored != path.name[: -len(suffix)]:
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


def _read_v2(path: Path, key: str) -> tuple[dict[str, Any], RawWindow | None]:
    """A valid ``undulate-run/2`` record (one JSON document) and its raw window; BadRun if it
    is not one. Its number of links is that of its stored link lengths (checked against the
    other arrays)."""
    header = _json_header(_read_record_bytes(path))
    _check_header(header, path, key, V2_FORMAT, V2_SUFFIX)
    doc = header["raw"]
    if doc is None:
        return header, None
    try:
        if not isinstance(doc, dict):
            raise ValueError("raw results are not a mapping")
        arrays = {k: decode_array_v2(v) for k, v in doc.items()}
        lengths = arrays.get("lengths_m")
        n_links = lengths.shape[0] if lengths is not None and lengths.ndim == 1 else -1
        return header, check_raw(arrays, n_links)
    except ValueError as exc:
        raise BadRun(f"its raw results do not fit the record schema: {exc}") from None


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
        """The run keys of every record in the folder (whatever its physics, format or
        validity)."""
        return set(self.paths())

    def count(self) -> int:
        """How many runs are stored."""
        return len(self.stored_keys())

    def paths(self) -> dict[str, Path]:
        """Every record file by run key (a run of both formats: its current one)."""
        if not self.folder.is_dir():
            return {}
        found: dict[str, Path] = {}
        for suffix in (V2_SUFFIX, SUFFIX):  # the current format last: it wins
            for p in self.folder.glob(f"*{suffix}"):
                found[p.name[: -len(suffix)]] = p
        return dict(sorted(found.items()))

    def adopt(self, keys: Iterable[str], sources: Iterable[RunCache]) -> int:
        """Link (a hard link, else an atomic copy) every run of ``keys`` that this cache lacks
        and one of ``sources`` holds; return how many. A linked record is checked when it is
        read, like any other (one of the earlier format is converted then)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        pool: dict[str, Path] = {}
        for source in sources:
            for key, path in source.paths().items():
                pool.setdefault(key, path)
        have = self.stored_keys()
        n = 0
        for key in dict.fromkeys(keys):
            src = pool.get(key)
            if src is None or key in have:
                continue
            dst = self.folder / src.name  # the same format as its source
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
    def record(
        self,
        key: str,
        run: dict[str, Any],
        raw: RawWindow | None,
        *,
        digest: str | None = None,
        version: str = __version__,
    ) -> bytes:
        """The stored bytes of one run: a header line of canonical JSON (the run's facts, the
        raw arrays' layout and the sha256 of their bytes, and the sha256 of the rest of the
        header) and the raw arrays as one zlib stream (:func:`encode_arrays`)."""
        payload = b""
        layout = None
        if raw is not None:
            layout, payload = encode_arrays(raw.arrays())
        body = {
            "format": RUN_FORMAT,
            "run_key": key,
            "physics_digest": self.digest if digest is None else digest,
            "undulate_version": version,
            "run": run,
            "raw": None
            if raw is None
            else {"arrays": layout, "bytes": len(payload), "sha256": _sha256(payload)},
        }
        header = {**body, "sha256": storage.content_sha256(body)}
        return storage.canonical_json(header).encode() + b"\n" + payload

    def write(self, key: str, run: dict[str, Any], raw: RawWindow | None) -> StoredRun:
        """Store a run; return it as a later read gives it back."""
        data = self.record(key, run, raw)
        with storage.atomic_path(self.path(key)) as tmp:
            tmp.write_bytes(data)
        header = json.loads(data[: data.index(b"\n")])
        return StoredRun(key, header["run"], raw, self.digest, header["sha256"])

    def read(self, key: str, n_links: int) -> StoredRun:
        """The valid record of ``key`` for a body of ``n_links`` links; :class:`BadRun` if the
        file is missing, damaged, edited, of another run or does not fit the schema."""
        path = self.path(key)
        header, payload = _header_and_payload(path)
        _check_header(header, path, key, RUN_FORMAT, SUFFIX)
        raw_doc = header["raw"]
        raw = None
        if raw_doc is not None:
            if not (
                isinstance(raw_doc, dict)
                and set(raw_doc) == {"arrays", "bytes", "sha256"}
                and raw_doc["bytes"] == len(payload)
                and raw_doc["sha256"] == _sha256(payload)
            ):
                raise BadRun("its raw results do not match their checksum (truncated or edited)")
            try:
                raw = check_raw(decode_arrays(raw_doc["arrays"], payload), n_links)
            except ValueError as exc:
                raise BadRun(f"its raw results do not fit the record schema: {exc}") from None
        elif payload:
            raise BadRun("it holds raw bytes but no raw results")
        return StoredRun(key, header["run"], raw, header["physics_digest"], header["sha256"])

    def load(self, wanted: Mapping[str, int], warn: Callable[[str], None]) -> dict[str, StoredRun]:
        """The valid records of the ``wanted`` runs (run key -> number of links), whatever their
        physics digest (see :meth:`is_stale`).

        A file that fails :meth:`read` is moved to ``quarantine/`` with a one-line warning, so
        its run is recomputed; files of runs not wanted here are left alone, but for records of
        the earlier formats: ``undulate-run/2`` records are converted to this format (one
        warning for all of them), ``undulate-point/1`` ones moved to ``legacy/`` (one warning).
        """
        self._retire_legacy(warn)
        self._convert_v2(warn)
        present = self.stored_keys()
        runs = {}
        for key, n_links in wanted.items():
            if key not in present:
                continue
            try:
                runs[key] = self.read(key, n_links)
            except BadRun as exc:
                self._quarantine(self.path(key), exc, warn)
        return runs

    def _quarantine(self, path: Path, exc: BadRun, warn: Callable[[str], None]) -> None:
        moved = storage.quarantine(path, self.quarantine_folder)
        warn(f"{path} {exc}; moved to {moved.parent}{os.sep}, the run will be recomputed")

    def _convert_v2(self, warn: Callable[[str], None]) -> None:
        """Rewrite every ``undulate-run/2`` record in this format, with its physics digest and
        version as they were (a damaged one is quarantined as when read)."""
        if not self.folder.is_dir():
            return
        old = sorted(self.folder.glob(f"*{V2_SUFFIX}"))
        n = 0
        for path in old:
            key = path.name[: -len(V2_SUFFIX)]
            try:
                doc, raw = _read_v2(path, key)
            except BadRun as exc:
                self._quarantine(path, exc, warn)
                continue
            data = self.record(
                key,
                doc["run"],
                raw,
                digest=doc["physics_digest"],
                version=str(doc["undulate_version"]),
            )
            with storage.atomic_path(self.path(key)) as tmp:
                tmp.write_bytes(data)
            path.unlink()
            n += 1
        if n:
            warn(
                f"{n} runs in {self.folder} were stored in the earlier format {V2_FORMAT} "
                f"(JSON with base64 arrays); converted to {RUN_FORMAT} (binary, smaller) once, "
                "nothing is recomputed"
            )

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
    def keep_metrics(self, stored: StoredRun, version: str, metrics: dict[str, Any]) -> None:
        """Keep the metric columns of a run computed where it ran (a worker, with the metrics
        version it had), so :meth:`rows` does not compute them again; columns of another
        metrics version than this process's are ignored."""

        if stored.raw is not None and version == metrics_version():
            self._cache_metrics(stored, version, metrics)

    def _cache_metrics(self, stored: StoredRun, version: str, metrics: dict[str, Any]) -> None:
        _MEMO[(version, stored.sha256)] = metrics
        doc = {
            "format": METRICS_FORMAT,
            "metrics_version": version,
            "record": stored.sha256,
            "metrics": metrics,
        }
        path = self.folder / METRICS_FOLDER / version / f"{stored.key}.json"
        # a cache: a file lost in a crash is computed again, so it is not worth an fsync
        with contextlib.suppress(StorageError, OSError):
            storage.write_json(path, doc, fsync=False)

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
                    if metrics is not None:
                        _MEMO[(version, stored.sha256)] = metrics
                if metrics is None:
                    metrics, error = metric_columns(stored.raw, experiments[key])
                    if metrics is not None:
                        self._cache_metrics(stored, version, metrics)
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


def metric_columns(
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
                    metrics.get("steady_error_mm_s"),
                    metrics.get("periods_integrated"),
                    experiment,
                    metrics.get("gait_multiplier"),
                    metrics.get("bend_max_rad"),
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
