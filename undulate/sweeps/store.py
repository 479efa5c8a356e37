"""The point store: one checksummed JSON file per finished point, the one definition of a stored
row, quarantine of damaged files, and the lock that keeps a second sweep out of a folder.

A sweep folder holds ``points/<config-hash>.json``, each written atomically as its point
arrives, so an interrupted or killed sweep resumes where it stopped.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from undulate import __version__, storage
from undulate.errors import StorageError

STATUSES = ("ok", "not_converged", "failed")
POINT_FORMAT = "undulate-point/1"
_NUMBER = (int, float)


def metric_order(n_links: int) -> list[str]:
    """Metric columns in the order of :class:`undulate.metrics.Metrics`."""
    from undulate.metrics import flat_columns

    return flat_columns(n_links)


def row_schema(n_links: int, status: str) -> dict[str, tuple[tuple[type, ...], bool]]:
    """The columns a stored row of a point with this status must have, exactly: each maps to
    its allowed types and whether it may be null (a metric that was NaN is stored as null).

    This is the one definition of a row; :func:`run_point` makes rows of this shape and the
    point store refuses anything else.
    """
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
    for name in metric_order(n_links):
        schema[name] = ((bool,), False) if name == "converged" else (_NUMBER, True)
    return schema


def row_problem(row: Any, n_links: int) -> str | None:
    """Why ``row`` is not a valid stored row for a body of ``n_links`` links (None if it is)."""
    if not isinstance(row, dict):
        return f"the row is a {type(row).__name__}, not a mapping"
    status = row.get("status")
    if status not in STATUSES:
        return f"status is {status!r}, not one of {', '.join(STATUSES)}"
    schema = row_schema(n_links, status)
    missing = [c for c in schema if c not in row]
    if missing:
        return f"missing column{'s' if len(missing) > 1 else ''} {', '.join(missing)}"
    unknown = [c for c in row if c not in schema]
    if unknown:
        return f"unknown column{'s' if len(unknown) > 1 else ''} {', '.join(unknown)}"
    for name, (types, nullable) in schema.items():
        value = row[name]
        if value is None and nullable:
            continue
        # bool is an int in Python: accept it only where a bool is asked for
        if isinstance(value, bool) != (types == (bool,)) or not isinstance(value, types):
            return f"{name} is {value!r}, not {' or '.join(t.__name__ for t in types)}"
    if (status == "failed") != (row["n_rhs_evals"] is None):
        return "n_rhs_evals must be null exactly when the point failed"
    return None


class BadPoint(Exception):
    """A stored point that must not be used; the message says why."""


class PointStore:
    """Finished points as ``<config hash>.json`` files, each written atomically.

    A file holds the row, the config hash the point was computed from, the undulate version
    and the sha256 of that content's canonical JSON. :meth:`read` returns a row only if the
    file parses, its checksum matches, its hash equals its file name and the hash asked for,
    and its row fits :func:`row_schema`; anything else raises :class:`BadPoint`.
    """

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.quarantine_folder = folder / "quarantine"

    def path(self, key: str) -> Path:
        return self.folder / f"{key}.json"

    def stored_keys(self) -> set[str]:
        if not self.folder.is_dir():
            return set()
        return {p.stem for p in self.folder.glob("*.json")}

    @staticmethod
    def record(key: str, row: dict[str, Any]) -> dict[str, Any]:
        """The stored document of one point, with its checksum."""
        body = {
            "format": POINT_FORMAT,
            "config_hash": key,
            "undulate_version": __version__,
            "row": row,
        }
        return {**body, "sha256": storage.content_sha256(body)}

    def read(self, key: str, n_links: int) -> dict[str, Any]:
        path = self.path(key)
        try:
            raw = path.read_bytes()
        except OSError as exc:
            raise BadPoint(f"cannot be read: {exc.strerror or exc}") from None
        if not raw.strip():
            raise BadPoint("is empty")
        try:
            doc = json.loads(raw.decode("utf-8"))
        except UnicodeDecodeError:
            raise BadPoint("is not UTF-8 text") from None
        except json.JSONDecodeError as exc:
            raise BadPoint(
                f"is not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno}; "
                "truncated or damaged)"
            ) from None
        if not isinstance(doc, dict) or "sha256" not in doc:
            raise BadPoint("is not a point record: it has no checksum")
        expected = {"format", "config_hash", "undulate_version", "row", "sha256"}
        if set(doc) != expected or doc["format"] != POINT_FORMAT:
            raise BadPoint(f"is not a point record of format {POINT_FORMAT}")
        body = {k: v for k, v in doc.items() if k != "sha256"}
        if storage.content_sha256(body) != doc["sha256"]:
            raise BadPoint("its checksum does not match its content (edited or damaged)")
        stored = doc["config_hash"]
        if stored != path.stem:
            raise BadPoint(
                f"holds point {str(stored)[:12]}, not the {path.stem[:12]} of its file name "
                "(copied or renamed from another point)"
            )
        if stored != key:
            raise BadPoint(f"holds point {str(stored)[:12]}, not the {key[:12]} asked for")
        problem = row_problem(doc["row"], n_links)
        if problem:
            raise BadPoint(f"its row does not fit the row schema: {problem}")
        return doc["row"]

    def write(self, key: str, row: dict[str, Any]) -> dict[str, Any]:
        """Store a row; return it as stored (NaN as None, as a later read gives it back)."""
        record = self.record(key, row)
        storage.write_json(self.path(key), record)
        return json.loads(storage.canonical_json(record))["row"]

    def load(
        self, wanted: dict[str, int], warn: Callable[[str], None]
    ) -> dict[str, dict[str, Any]]:
        """The valid stored rows of the ``wanted`` points (config hash -> number of links).

        A file that fails :meth:`read` is moved to ``quarantine/`` with a one-line warning, so
        its point is recomputed; files of points not wanted here are left alone.
        """
        present = self.stored_keys()
        rows = {}
        for key, n_links in wanted.items():
            if key not in present:
                continue
            try:
                rows[key] = self.read(key, n_links)
            except BadPoint as exc:
                moved = storage.quarantine(self.path(key), self.quarantine_folder)
                warn(
                    f"{self.path(key)} {exc}; moved to {moved.parent}{os.sep}, "
                    "the point will be recomputed"
                )
        return rows


@contextlib.contextmanager
def folder_lock(folder: Path) -> Iterator[None]:
    """Exclusive lock on a sweep folder; a second sweep on the same folder is refused.

    ``flock`` locks die with their process, so a killed sweep never leaves a stale lock.
    """
    import fcntl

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


_WARMED: set[tuple[str, str]] = set()  # (integrator, method) whose kernels this process has run
