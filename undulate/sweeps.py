"""Grids of simulations: the points of a sweep, the parallel runner, failed points, resumption.

A sweep folder holds ``points/<config-hash>.json`` (one file per finished point, written
atomically as it arrives), so an interrupted or killed sweep resumes where it stopped and a
finished one re-runs instantly. The tables are rebuilt from that store in grid order, so they
do not depend on the number of workers or on the order in which points finish.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import math
import os
import re
import signal
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from undulate import __version__, storage
from undulate import config as cfg
from undulate.errors import IntegrationError, StorageError, UndulateError

if TYPE_CHECKING:
    from concurrent.futures import Future

STATUSES = ("ok", "not_converged", "failed")
TIMING_COLUMNS = (
    "wall_time_s",
    "integration_wall_s",
)  # measured: left out of comparisons and hashes


class SweepInterrupted(UndulateError):
    """Ctrl-C or SIGTERM: finished points are kept; re-running resumes."""

    exit_code = 130


class PointsFailed(UndulateError):
    """The sweep completed but some points failed (they are rows of the table)."""

    exit_code = 3


@dataclass(frozen=True)
class Point:
    """One simulation of a sweep: where it sits in the grid and its resolved experiment."""

    index: int
    substrate: str
    materials: tuple[cfg.Material, ...]
    omega_rad_s: float
    experiment: dict[str, Any]
    key: str


def _point(
    index: int,
    settings: cfg.RunSettings,
    substrate: cfg.Substrate,
    materials: Iterable[cfg.Material],
    omega_rad_s: float | None = None,
) -> Point:
    actuation = settings.actuation
    if omega_rad_s is not None:
        actuation = cfg.Actuation.model_validate(
            {**actuation.model_dump(mode="json"), "omega_rad_s": omega_rad_s}
        )
    materials = tuple(materials)
    exp = cfg.Experiment(
        substrate=substrate,
        joints=list(materials),
        actuation=actuation,
        body=settings.body,
        gravity_m_s2=settings.gravity_m_s2,
        protocol=settings.protocol,
        solver=settings.solver,
    )
    return Point(
        index=index,
        substrate=substrate.name,
        materials=materials,
        omega_rad_s=actuation.omega_rad_s,
        experiment=exp.model_dump(mode="json"),
        key=cfg.config_hash(exp),
    )


# Memory of one Point per byte of its experiment's JSON: the dicts, strings and floats of a
# model dump take about 1.7 times their JSON text (measured: 6.4 KB for 3.7 KB of JSON).
POINT_BYTES_PER_JSON_BYTE = 1.75
MEMORY_SHARE = 0.5  # the point descriptions may take at most this share of available memory


def available_memory_bytes() -> int:
    """Memory this process can still take without swapping (Linux MemAvailable), else the
    physical memory."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def check_grid_memory(n_points: int, first: Point) -> None:
    """Refuse, before building it, a grid whose point descriptions would not fit in memory."""
    per_point = POINT_BYTES_PER_JSON_BYTE * len(json.dumps(first.experiment))
    need, have = n_points * per_point, available_memory_bytes()
    if need > MEMORY_SHARE * have:
        raise cfg.ConfigError(
            f"the grid has {n_points} points; their descriptions alone would need about "
            f"{_size(need)} of memory ({per_point / 1e3:.1f} KB each), more than "
            f"{MEMORY_SHARE:.0%} of the {_size(have)} available: sweep fewer substrates, "
            "materials or frequencies at a time"
        )


def _size(n_bytes: float) -> str:
    return f"{n_bytes / 1e9:.1f} GB" if n_bytes >= 1e9 else f"{n_bytes / 1e6:.0f} MB"


def stiffness_points(sweep: cfg.StiffnessSweep) -> list[Point]:
    """Every combination of the sweep's materials over the passive joints, per substrate."""
    n_joints = sweep.body.n_links - 2
    n_points = len(sweep.substrates) * len(sweep.materials) ** n_joints
    first = (sweep.materials[0],) * n_joints
    check_grid_memory(n_points, _point(0, sweep, sweep.substrates[0], first))
    combos = list(itertools.product(sweep.materials, repeat=n_joints))
    return [
        _point(i, sweep, s, combo)
        for i, (s, combo) in enumerate(itertools.product(sweep.substrates, combos))
    ]


def frequency_points(sweep: cfg.FrequencySweep) -> list[Point]:
    """Substrates x joint sets x drive frequencies."""
    omegas = sweep.omega.values()
    n_points = len(sweep.substrates) * len(sweep.joint_sets) * len(omegas)
    first = _point(0, sweep, sweep.substrates[0], sweep.joint_sets[0], omegas[0])
    check_grid_memory(n_points, first)
    grid = itertools.product(sweep.substrates, sweep.joint_sets, omegas)
    return [_point(i, sweep, s, js, w) for i, (s, js, w) in enumerate(grid)]


# --------------------------------------------------------------------------- one point
def run_point(key: str, experiment_doc: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """Simulate one point; any failure becomes a row with its message (never an exception)."""
    from undulate.metrics import compute_metrics
    from undulate.simulation import simulate

    exp = cfg.Experiment.model_validate(experiment_doc)
    _ensure_warm(exp)
    start = time.perf_counter()
    row: dict[str, Any]
    try:
        traj = simulate(exp)
        metrics = compute_metrics(traj, exp)
        row = {
            **metrics.flat(),
            "n_rhs_evals": traj.n_rhs_evals,
            "integrator": traj.integrator,
            "integration_wall_s": traj.integration_wall_s,
        }
        if metrics.converged:
            row.update(status="ok", message="")
        else:
            row.update(
                status="not_converged",
                message=(
                    f"per-period displacement changed by {metrics.convergence_rel_change:.3g} "
                    f"> convergence_tol {exp.protocol.convergence_tol:g}"
                ),
            )
    except IntegrationError as exc:
        row = {
            "status": "failed",
            "message": str(exc),
            "n_rhs_evals": None,
            "integrator": exp.solver.integrator,
        }
    except Exception as exc:
        row = {
            "status": "failed",
            "message": f"internal error: {type(exc).__name__}: {exc}",
            "n_rhs_evals": None,
            "integrator": exp.solver.integrator,
        }
    row["wall_time_s"] = time.perf_counter() - start
    return key, row


# --------------------------------------------------------------------------- the point store
POINT_FORMAT = "undulate-point/1"
_NUMBER = (int, float)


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
    for name in _metric_order(n_links):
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


def _stderr_warning(message: str) -> None:
    sys.stderr.write(f"warning: {message}\n")
    sys.stderr.flush()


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


def _ensure_warm(exp: cfg.Experiment) -> None:
    """Run the kernels of this experiment's solver once in this process, on a two-period copy.

    A process's first call of a kernel loads it from numba's cache (or compiles it), which
    takes far longer than a short integration; done here, before a point's clock starts, it
    never counts against ``solver.max_wall_s``, so no point fails for being a worker's first.
    """
    signature = (exp.solver.integrator, exp.solver.method)
    if signature in _WARMED:
        return
    _WARMED.add(signature)
    from undulate.metrics import compute_metrics
    from undulate.simulation import simulate

    doc = exp.model_dump(mode="json")
    doc["protocol"].update(n_periods=2, n_avg=2, samples_per_period=8)
    # generous, so loading the kernels completes; bounded, so a pathological point cannot hang
    doc["solver"]["max_wall_s"] = max(exp.solver.max_wall_s, 30.0)
    warm = cfg.Experiment.model_validate(doc)
    with contextlib.suppress(Exception):  # the point itself reports whatever goes wrong
        compute_metrics(simulate(warm), warm)


def warm_up_kernels(point: Point) -> None:
    """Compile (or load from the numba cache) every kernel a point uses, once, in this process,
    so that worker processes start from a warm cache instead of compiling side by side."""
    _ensure_warm(cfg.Experiment.model_validate(point.experiment))


# --------------------------------------------------------------------------- interrupts
class _Interrupts:
    """SIGINT and SIGTERM become KeyboardInterrupt, except inside :meth:`protected`, where
    the signal is held until the block ends or :meth:`poll` is called (a point being stored is
    always stored whole; a process pool is never interrupted half-way through a call)."""

    def __init__(self) -> None:
        self.depth = 0
        self.pending = False

    def _handler(self, signum: int, frame: Any) -> None:
        if self.depth:
            self.pending = True
        else:
            raise KeyboardInterrupt

    @contextlib.contextmanager
    def installed(self) -> Iterator[None]:
        try:
            previous = {s: signal.signal(s, self._handler) for s in (signal.SIGINT, signal.SIGTERM)}
        except ValueError:  # not the main thread: leave signals alone
            yield
            return
        try:
            yield
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)

    @contextlib.contextmanager
    def protected(self) -> Iterator[None]:
        self.depth += 1
        try:
            yield
        finally:
            self.depth -= 1
        if not self.depth:
            self.poll()

    def poll(self) -> None:
        """Raise the KeyboardInterrupt held since the last poll, if any: the one safe place
        for it inside a protected block."""
        if self.pending:
            self.pending = False
            raise KeyboardInterrupt


PARENT_POLL_S = 0.5


def _worker_init(parent_pid: int) -> None:
    """Set up a worker process: signals are the parent's to handle (Ctrl-C reaches the whole
    process group; the parent stores what finished and kills the workers), and the worker
    exits within a second of losing its parent, even one killed with SIGKILL."""
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="undulate-parent-watchdog", daemon=True).start()


# --------------------------------------------------------------------------- executors
DASK_CONNECT_TIMEOUT_S = 5  # a scheduler that does not answer within this is unreachable

Store = Callable[[str, dict[str, Any]], None]


def _execute(
    todo: list[Point],
    store: Store,
    interrupts: _Interrupts,
    *,
    n_jobs: int,
    backend: str,
    scheduler: str | None,
) -> None:
    """Run the points and ``store(key, row)`` each as it finishes, on this process, local
    worker processes or a dask cluster. On an interrupt, every point that has finished is
    stored before the KeyboardInterrupt propagates."""
    if backend == "dask":
        _execute_dask(todo, store, interrupts, n_jobs=n_jobs, scheduler=scheduler)
    elif n_jobs == 1:
        for pt in todo:
            result = run_point(pt.key, pt.experiment)
            with interrupts.protected():
                store(*result)
    else:
        _execute_local(todo, store, interrupts, n_jobs=n_jobs)


INTERRUPT_POLL_S = 0.1  # how often the local executor looks for a held Ctrl-C or SIGTERM
SETTLE_TIMEOUT_S = 5.0  # longest wait for the pool to take up points already submitted


def _execute_local(
    todo: list[Point], store: Store, interrupts: _Interrupts, *, n_jobs: int
) -> None:
    """A fresh loky process pool, at most two points in flight per worker (so an interrupt
    has little to cancel), killed (SIGKILL) when the sweep ends or is interrupted.

    The whole loop is protected: a signal is held and taken up between calls into loky, never
    raised inside one (it used to leave loky's queues half-updated). And the pool is killed
    only once every submitted point has left loky's queue of work ids: killing it before made
    loky's manager thread fail with a KeyError and leave its queues unclosed, and the resource
    tracker then warned at exit of a leaked semaphore.
    """
    from concurrent.futures import FIRST_COMPLETED, wait

    from joblib.externals.loky.process_executor import ProcessPoolExecutor

    executor = ProcessPoolExecutor(
        max_workers=n_jobs, initializer=_worker_init, initargs=(os.getpid(),)
    )
    pending = iter(todo)
    running: set[Future] = set()

    def top_up() -> None:
        while len(running) < 2 * n_jobs and (pt := next(pending, None)) is not None:
            running.add(executor.submit(run_point, pt.key, pt.experiment))

    def store_done(done: Iterable[Future]) -> None:
        for fut in done:
            running.discard(fut)
            if fut.cancelled():
                continue
            exc = fut.exception()
            if exc is not None:  # run_point never raises: a worker died (killed, memory)
                raise UndulateError(
                    f"a worker process died ({_one_line(exc)}); finished points are "
                    "stored, run the same command again to resume"
                )
            store(*fut.result())

    with interrupts.protected():  # a second Ctrl-C waits until the workers are gone
        try:
            top_up()
            while running:
                done, _ = wait(running, timeout=INTERRUPT_POLL_S, return_when=FIRST_COMPLETED)
                store_done(done)
                interrupts.poll()
                top_up()
        except KeyboardInterrupt:
            store_done([f for f in list(running) if f.done()])  # finished while told to stop
            raise
        finally:
            _settle(running)
            executor.shutdown(wait=True, kill_workers=True)


def _settle(futures: Iterable[Future]) -> None:
    """Wait until loky has taken up every submitted point (it is running or done): a work id
    still queued when the pool is killed is looked up after loky has dropped its work item."""
    deadline = time.monotonic() + SETTLE_TIMEOUT_S
    while time.monotonic() < deadline and not all(f.running() or f.done() for f in futures):
        time.sleep(0.005)


def _execute_dask(
    todo: list[Point],
    store: Store,
    interrupts: _Interrupts,
    *,
    n_jobs: int,
    scheduler: str | None,
) -> None:
    from joblib import Parallel, delayed, parallel_config

    from undulate.errors import BackendError

    try:
        from dask.distributed import Client
    except ImportError:
        raise BackendError(
            "--backend dask needs dask.distributed: pip install 'undulate[dask]'"
        ) from None
    try:
        client = (
            Client(scheduler, timeout=DASK_CONNECT_TIMEOUT_S)
            if scheduler
            else Client(processes=True, n_workers=n_jobs)
        )
    except (OSError, ValueError) as exc:  # unreachable (OSError) or malformed (ValueError)
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise BackendError(f"cannot reach the dask scheduler {scheduler}: {reason}") from None
    tasks = (delayed(run_point)(pt.key, pt.experiment) for pt in todo)
    with client, parallel_config(backend="dask"):
        gen = Parallel(n_jobs=-1, return_as="generator_unordered")(tasks)
        try:
            for result in gen:
                with interrupts.protected():
                    store(*result)
        finally:
            gen.close()


class Progress:
    """Points done, failures and an ETA: a live bar on a terminal, a line per 10 % elsewhere."""

    def __init__(self, total: int, label: str, enabled: bool = True) -> None:
        from rich.console import Console

        self.total, self.done, self.failed = total, 0, 0
        self.start = time.perf_counter()
        self.console = Console(stderr=True)
        self.enabled = enabled and total > 0
        self.live = self.enabled and self.console.is_terminal
        self._next_line = 0.1
        if self.live:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )
            from rich.progress import Progress as RichProgress

            self.bar = RichProgress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[failed]} failed"),
                TimeElapsedColumn(),
                TextColumn("ETA"),
                TimeRemainingColumn(),
                console=self.console,
            )
            self.task = self.bar.add_task(label, total=total, failed=0)
            self.bar.start()

    def advance(self, failed: bool) -> None:
        self.done += 1
        self.failed += int(failed)
        if self.live:
            self.bar.update(self.task, advance=1, failed=self.failed)
        elif self.enabled and self.done >= self._next_line * self.total:
            elapsed = time.perf_counter() - self.start
            eta = elapsed / self.done * (self.total - self.done)
            self.console.print(
                f"  {self.done}/{self.total} points, {self.failed} failed, "
                f"{elapsed:.0f} s elapsed, ETA {eta:.0f} s",
                highlight=False,
            )
            self._next_line += 0.1

    def close(self) -> None:
        if self.live:
            self.bar.stop()


# --------------------------------------------------------------------------- tables
# Statuses a summary, a peak table or a rank uses: converged points only, unless asked.
USED_DEFAULT = ("ok",)
USED_WITH_UNCONVERGED = ("ok", "not_converged")
NOT_CONVERGED_WHY = (
    "their per-period displacement still changed by more than protocol.convergence_tol between "
    "the last two periods; run more periods (raise protocol.n_periods) or pass "
    "--include-unconverged to use them anyway"
)


def used_statuses(include_unconverged: bool) -> tuple[str, ...]:
    """The statuses a summary, peak table, rank or 'best' uses."""
    return USED_WITH_UNCONVERGED if include_unconverged else USED_DEFAULT


def _content_hash(doc: Any) -> str:
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def material_hash(material: cfg.Material) -> str:
    """Content hash of a resolved material: every field, so another damping is another hash."""
    return cfg.config_hash(material)


def body_hash(pt: Point) -> str:
    """The identity of a point's body: its geometry and every joint's material, by content
    (never by labels or names), so two bodies that differ in any value never share a curve."""
    return _content_hash({"body": pt.experiment["body"], "joints": pt.experiment["joints"]})


SHORT_HASH = 8  # hex digits of a material's hash in its display name


@dataclass(frozen=True)
class MaterialNames:
    """How a sweep shows its materials: a name per material hash, unique within the sweep.

    Materials that share a name but differ in any value are shown as ``name#<hash prefix>``;
    a label stands for a material in combination names only while it names one material.
    """

    display: dict[str, str]  # material hash -> display name
    label_unique: dict[int, bool]  # label -> does it name a single material in this sweep?

    @classmethod
    def of(cls, points: list[Point]) -> MaterialNames:
        by_hash: dict[str, cfg.Material] = {}
        for pt in points:
            for mat in pt.materials:
                by_hash.setdefault(material_hash(mat), mat)
        names: dict[str, set[str]] = {}
        labels: dict[int, set[str]] = {}
        for h, mat in by_hash.items():
            names.setdefault(mat.name, set()).add(h)
            if mat.label is not None:
                labels.setdefault(mat.label, set()).add(h)
        display = {
            h: mat.name if len(names[mat.name]) == 1 else f"{mat.name}#{h[:SHORT_HASH]}"
            for h, mat in by_hash.items()
        }
        return cls(display=display, label_unique={k: len(v) == 1 for k, v in labels.items()})

    def part(self, mat: cfg.Material) -> str:
        if mat.label is not None and self.label_unique[mat.label]:
            return str(mat.label)
        return self.display[material_hash(mat)]


def _material_columns(pt: Point, names: MaterialNames) -> dict[str, Any]:
    cols: dict[str, Any] = {}
    for j, mat in enumerate(pt.materials, start=1):
        h = material_hash(mat)
        cols[f"k{j}_label"] = mat.label
        cols[f"k{j}_material"] = names.display[h]
        cols[f"k{j}_stiffness_N_m_per_rad"] = mat.stiffness_N_m_per_rad
        cols[f"k{j}_damping_N_m_s_per_rad"] = mat.damping_N_m_s_per_rad
        cols[f"k{j}_material_hash"] = h
    return cols


def combination_name(pt: Point, names: MaterialNames | None = None) -> str:
    """``(3,5,4)`` from labels; a material's display name where it has no label or where its
    label stands for more than one material in the sweep, so different bodies never share one."""
    names = names or MaterialNames.of([pt])
    return "(" + ",".join(names.part(m) for m in pt.materials) + ")"


JOINT_COLUMN = re.compile(
    r"k\d+_(label|material|stiffness_N_m_per_rad|damping_N_m_s_per_rad|material_hash)"
)


def build_table(
    points: list[Point],
    rows: dict[str, dict[str, Any]],
    sweep_hash: str,
    include_unconverged: bool = False,
) -> pd.DataFrame:
    """One row per point in grid order; failed points keep their row with NaN metrics.

    ``rank`` orders the points of one substrate and drive frequency by speed, among converged
    points only (``include_unconverged`` ranks ``not_converged`` points too); others get none.
    """
    names = MaterialNames.of(points)
    records = []
    for pt in points:
        row = rows[pt.key]
        records.append(
            {
                "point": pt.index,
                "substrate": pt.substrate,
                "combination": combination_name(pt, names),
                "body_hash": body_hash(pt),
                **_material_columns(pt, names),
                "omega_rad_s": pt.omega_rad_s,
                **row,
                "config_hash": pt.key,
                "sweep_hash": sweep_hash,
            }
        )
    frame = pd.DataFrame.from_records(records)
    n_joints = len(points[0].materials) if points else 0
    for j in range(1, n_joints + 1):
        frame[f"k{j}_label"] = frame[f"k{j}_label"].astype("Int64")
    frame["n_rhs_evals"] = frame["n_rhs_evals"].astype("Int64")
    if "speed_mm_s" not in frame:  # every point failed
        frame["speed_mm_s"] = np.nan
    frame["speed_mm_s"] = frame["speed_mm_s"].astype(float)
    if n_joints == 3:
        k = [frame[f"k{j}_stiffness_N_m_per_rad"] for j in (1, 2, 3)]
        frame["law_k1_le_k2_gt_k3"] = (k[0] <= k[1]) & (k[1] > k[2])
    ranked = frame["status"].isin(used_statuses(include_unconverged))
    frame["rank"] = (
        frame["speed_mm_s"]
        .where(ranked)
        .groupby([frame["substrate"], frame["omega_rad_s"]])
        .rank(ascending=False, method="min")
        .astype("Int64")
    )
    first = [
        "point",
        "substrate",
        "combination",
        "omega_rad_s",
        "status",
        "message",
        "speed_mm_s",
        "rank",
    ]
    grid = ["body_hash"] + [c for c in frame.columns if JOINT_COLUMN.fullmatch(c)]
    metrics = [c for c in _metric_order(n_joints + 2) if c in frame.columns and c not in first]
    order = first + grid + metrics
    return frame[order + [c for c in frame.columns if c not in order]]


def _metric_order(n_links: int) -> list[str]:
    """Metric columns in the order of :class:`undulate.metrics.Metrics`."""
    from undulate.metrics import flat_columns

    return flat_columns(n_links)


def _n_joints(table: pd.DataFrame) -> int:
    return sum(1 for c in table.columns if re.fullmatch(r"k\d+_stiffness_N_m_per_rad", c))


def shared_names(table: pd.DataFrame) -> dict[str, list[str]]:
    """Material names that stand for more than one material in the table: name -> the display
    names (``name#<hash prefix>``) that keep them apart."""
    pairs: set[tuple[str, str]] = set()
    for j in range(1, _n_joints(table) + 1):
        if f"k{j}_material_hash" not in table or f"k{j}_material" not in table:
            return {}
        for shown, h in zip(table[f"k{j}_material"], table[f"k{j}_material_hash"]):
            pairs.add((shown, h))
    out: dict[str, list[str]] = {}
    for shown, h in sorted(pairs):
        suffix = f"#{h[:SHORT_HASH]}"
        if shown.endswith(suffix):
            out.setdefault(shown.removesuffix(suffix), []).append(shown)
    return out


def _shared_names_note(table: pd.DataFrame) -> str:
    shared = shared_names(table)
    return "; ".join(
        f"{len(shown)} different materials are named {name!r}: {', '.join(shown)}"
        for name, shown in shared.items()
    )


def stiffness_summary(table: pd.DataFrame, include_unconverged: bool = False) -> pd.DataFrame:
    """Per substrate: optimum, best uniform body, gain, how the top 5/10 obey ``k1 <= k2 > k3``.

    Only converged points are ranked unless ``include_unconverged``; ``n_left_out`` says how
    many points of the substrate were not (failed ones never are). A uniform body has the same
    material (by content hash) on every joint.
    """
    out = []
    n_joints = _n_joints(table)
    used = used_statuses(include_unconverged)
    note = _shared_names_note(table)
    for substrate, sub in table.groupby("substrate", sort=False):
        valid = sub[sub["status"].isin(used)].sort_values(
            ["speed_mm_s", "point"], ascending=[False, True]
        )
        same = [f"k{j}_material_hash" for j in range(1, n_joints + 1)]
        if not all(c in valid for c in same):  # a table from before material hashes
            same = [f"k{j}_stiffness_N_m_per_rad" for j in range(1, n_joints + 1)]
        uniform = valid[valid[same].nunique(axis=1) == 1]
        best = valid.iloc[0] if len(valid) else None
        best_u = uniform.iloc[0] if len(uniform) else None
        rec: dict[str, Any] = {
            "substrate": substrate,
            "n_points": len(sub),
            "n_ok": int((sub["status"] == "ok").sum()),
            "n_not_converged": int((sub["status"] == "not_converged").sum()),
            "n_failed": int((sub["status"] == "failed").sum()),
            "n_used": len(valid),
            "n_left_out": len(sub) - len(valid),
            "includes_unconverged": include_unconverged,
            "optimum": best["combination"] if best is not None else None,
            "optimum_speed_mm_s": float(best["speed_mm_s"]) if best is not None else math.nan,
            "best_uniform": best_u["combination"] if best_u is not None else None,
            "best_uniform_speed_mm_s": float(best_u["speed_mm_s"])
            if best_u is not None
            else math.nan,
        }
        rec["gain_over_uniform_pct"] = 100.0 * (
            rec["optimum_speed_mm_s"] / rec["best_uniform_speed_mm_s"] - 1.0
        )
        if "law_k1_le_k2_gt_k3" in valid:
            rec["law_top5"] = int(valid["law_k1_le_k2_gt_k3"].head(5).sum())
            rec["law_top10"] = int(valid["law_k1_le_k2_gt_k3"].head(10).sum())
            rec["law_all"] = int(valid["law_k1_le_k2_gt_k3"].sum())
        rec["shared_material_names"] = note
        out.append(rec)
    return pd.DataFrame(out)


PEAK_COLUMNS = [
    "substrate",
    "combination",
    "body_hash",
    "omega_rad_s",
    "speed_mm_s",
    "prominence_mm_s",
    "is_curve_maximum",
    "neighbours_adjacent",
    "n_curve_points",
    "n_left_out",
]


def frequency_peaks(table: pd.DataFrame, include_unconverged: bool = False) -> pd.DataFrame:
    """Every local maximum of forward speed against omega, one curve per substrate and body.

    A curve is one body (``body_hash``, its content: never a label or name) on one substrate,
    through its converged points (``include_unconverged`` adds the ``not_converged`` ones).
    A local maximum at a speed <= 0 is not listed: it is the slowest backward motion, not a
    peak of forward speed. ``is_curve_maximum`` marks the peak at the curve's highest point;
    ``neighbours_adjacent`` is False when points left out of the curve lie between the peak
    and a neighbour it was compared with; ``n_left_out`` counts the curve's unused points.
    """
    from scipy.signal import find_peaks

    used = used_statuses(include_unconverged)
    key = "body_hash" if "body_hash" in table else "combination"
    out = []
    for (substrate, _), group in table.groupby(["substrate", key], sort=False):
        grid = group.sort_values("omega_rad_s").reset_index(drop=True)
        keep = grid["status"].isin(used).to_numpy()
        curve = grid[keep]
        speed = curve["speed_mm_s"].to_numpy()
        if speed.size < 3:
            continue
        idx, props = find_peaks(speed, prominence=0.0)
        top = int(np.argmax(speed))
        at = curve.index.to_numpy()  # positions on the full grid
        for i, prom in zip(idx, props["prominences"]):
            if speed[i] <= 0.0:
                continue
            out.append(
                {
                    "substrate": substrate,
                    "combination": curve["combination"].iloc[i],
                    "body_hash": curve[key].iloc[i],
                    "omega_rad_s": float(curve["omega_rad_s"].iloc[i]),
                    "speed_mm_s": float(speed[i]),
                    "prominence_mm_s": float(prom),
                    "is_curve_maximum": bool(i == top),
                    "neighbours_adjacent": bool(at[i + 1] - at[i - 1] == 2),
                    "n_curve_points": int(speed.size),
                    "n_left_out": int((~keep).sum()),
                }
            )
    return pd.DataFrame(out, columns=PEAK_COLUMNS)


def comparable(table: pd.DataFrame) -> pd.DataFrame:
    """The table without measured timings: what 'identical tables' compares."""
    return table.drop(columns=[c for c in TIMING_COLUMNS if c in table.columns])


# --------------------------------------------------------------------------- the runner
@dataclass
class SweepResult:
    kind: str
    out_dir: Path
    table: pd.DataFrame
    extra: pd.DataFrame
    n_computed: int
    n_reused: int
    wall_time_s: float
    figures: list[Path] = field(default_factory=list)
    include_unconverged: bool = False

    @property
    def n_failed(self) -> int:
        return int((self.table["status"] == "failed").sum())

    def report(self) -> str:
        t = self.table
        counts = ", ".join(f"{(t['status'] == s).sum()} {s}" for s in STATUSES)
        lines = [
            f"{self.kind}: {len(t)} points ({counts}); computed {self.n_computed}, "
            f"reused {self.n_reused}, {self.wall_time_s:.1f} s wall"
        ]
        lines += self._left_out_lines()
        note = _shared_names_note(t)
        if note:
            lines.append(f"note: {note} (kept apart by content hash)")
        if self.kind == "sweep-stiffness" and len(self.extra):
            lines.append(
                f"{'substrate':<10} {'optimum':>10} {'speed':>8}  {'best uniform':>12} "
                f"{'speed':>8} {'gain':>7}  law top5/top10"
            )
            for _, r in self.extra.iterrows():
                law = f"{r.get('law_top5', '-')}/{r.get('law_top10', '-')}"
                lines.append(
                    f"{r['substrate']:<10} {r['optimum']!s:>10} {r['optimum_speed_mm_s']:8.2f}  "
                    f"{r['best_uniform']!s:>12} {r['best_uniform_speed_mm_s']:8.2f} "
                    f"{r['gain_over_uniform_pct']:6.1f}%  {law}"
                )
            lines.append("(speeds in mm/s)")
        elif self.kind == "sweep-frequency" and len(self.extra):
            lines.append("highest forward-speed peak per curve (omega rad/s: speed mm/s):")
            best = self.extra[self.extra["is_curve_maximum"]]
            for _, r in best.iterrows():
                lines.append(
                    f"  {r['substrate']:<10} {r['combination']:>10}  "
                    f"{r['omega_rad_s']:6.2f}: {r['speed_mm_s']:.2f}"
                )
        lines.append(f"files: {self.out_dir}")
        return "\n".join(lines)

    def _left_out_lines(self) -> list[str]:
        """How many points the summary, ranks and peaks leave out, and why."""
        t = self.table
        n_nc = int((t["status"] == "not_converged").sum())
        n_failed = int((t["status"] == "failed").sum())
        what = "ranks and summary" if self.kind == "sweep-stiffness" else "ranks and peaks"
        lines = []
        if n_nc and self.include_unconverged:
            lines.append(
                f"{what} include {n_nc} not_converged points (--include-unconverged): "
                "their speeds are not steady-state values"
            )
        elif n_nc:
            lines.append(f"{what} leave out {n_nc} not_converged points: {NOT_CONVERGED_WHY}")
        if n_failed:
            lines.append(f"{what} leave out {n_failed} failed points (reason in 'message')")
        return lines


def run_sweep(
    *,
    kind: str,
    sweep: cfg.Model,
    points: list[Point],
    out_dir: Path,
    n_jobs: int = 2,
    backend: str = "local",
    scheduler: str | None = None,
    retry_failed: bool = False,
    progress: bool = True,
    figures: bool = True,
    command: list[str] | None = None,
    include_unconverged: bool = False,
    warn: Callable[[str], None] = _stderr_warning,
) -> SweepResult:
    """Run (or resume) a sweep into ``out_dir`` and write its tables and figures.

    Summaries, peaks and ranks use converged points only unless ``include_unconverged``.
    Stored points are checked first (:meth:`PointStore.load`); ``warn`` receives one line per
    file moved to quarantine or table rebuilt.
    """
    from undulate.provenance import describe, now_iso

    if n_jobs < 1:
        raise cfg.ConfigError(f"--n-jobs: must be at least 1 (got {n_jobs})")
    if backend not in ("local", "dask"):
        raise cfg.ConfigError(f"--backend: {backend!r} is not one of: local, dask")
    started = now_iso()
    t0 = time.perf_counter()
    out_dir = storage.ensure_writable_dir(out_dir)
    sweep_hash = cfg.config_hash(sweep)
    store = PointStore(out_dir / "points")
    wanted_keys = {pt.key for pt in points}
    interrupts = _Interrupts()
    rows: dict[str, dict[str, Any]] = {}
    with folder_lock(out_dir), interrupts.installed():
        try:
            storage.remove_stale_temporaries(out_dir, out_dir / "points")
            storage.write_yaml(
                out_dir / "sweep.resolved.yaml",
                sweep.model_dump(mode="json"),
                header=f"Resolved {kind} configuration. sweep_hash: {sweep_hash}",
            )
            wanted = {pt.key: len(pt.materials) + 2 for pt in points}
            rows.update(store.load(wanted, warn))
            done = {k for k, r in rows.items() if not (retry_failed and r["status"] == "failed")}
            todo = list({pt.key: pt for pt in points if pt.key not in done}.values())
            n_reused = len(wanted) - len(todo)
            bar = Progress(len(todo), kind, enabled=progress)

            def keep(key: str, row: dict[str, Any]) -> None:
                rows[key] = store.write(key, row)
                bar.advance(row["status"] == "failed")

            try:
                if todo and backend == "local":
                    warm_up_kernels(todo[0])
                _execute(
                    todo, keep, interrupts, n_jobs=n_jobs, backend=backend, scheduler=scheduler
                )
            finally:
                bar.close()

            extra_name = "summary.parquet" if kind == "sweep-stiffness" else "peaks.parquet"
            digest = points_digest(points, rows)
            current = (
                _current_outputs(
                    out_dir,
                    extra_name,
                    sweep_hash,
                    points,
                    digest,
                    figures,
                    warn,
                    include_unconverged,
                )
                if not todo
                else None
            )
            if current is not None:  # nothing new: the tables and figures on disk are these points'
                table, extra, figs = current
            else:
                table = build_table(points, rows, sweep_hash, include_unconverged)
                summarise = stiffness_summary if kind == "sweep-stiffness" else frequency_peaks
                extra = summarise(table, include_unconverged)
                figs = _sweep_figures(kind, table, extra, out_dir) if figures else []
                meta = {
                    "sweep_hash": sweep_hash,
                    "points_digest": digest,
                    "kind": kind,
                    "include_unconverged": include_unconverged,
                    "undulate_version": __version__,
                    "figures": [f.name for f in figs],
                }
                storage.write_parquet(
                    out_dir / extra_name,
                    extra,
                    {**meta, "units": storage.column_units(list(extra))},
                )
                # the points table last: its metadata vouches for everything written before it
                storage.write_parquet(
                    out_dir / "points.parquet",
                    table,
                    {**meta, "units": storage.column_units(list(table))},
                )
            wall = time.perf_counter() - t0
            if current is None:
                storage.write_json(
                    out_dir / "provenance.json",
                    describe(
                        command=list(command or []),
                        config_hash=sweep_hash,
                        integrator=sweep.solver.integrator,  # type: ignore[attr-defined]
                        started=started,
                        n_points=len(points),
                        n_computed=len(todo),
                        n_reused=n_reused,
                        backend=backend,
                        n_jobs=n_jobs,
                        wall_time_s=wall,
                    ),
                )
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM at any moment: what is stored stays
            raise SweepInterrupted(
                f"interrupted: {len(rows)} of {len(wanted_keys)} points are stored in "
                f"{out_dir / 'points'}; run the same command again to resume"
            ) from None
    return SweepResult(
        kind=kind,
        out_dir=out_dir,
        table=table,
        extra=extra,
        n_computed=len(todo),
        n_reused=n_reused,
        wall_time_s=wall,
        figures=figs,
        include_unconverged=include_unconverged,
    )


def points_digest(points: list[Point], rows: dict[str, dict[str, Any]]) -> str:
    """What a sweep's tables were made from: every point's hash and its row's checksum, in
    grid order."""
    lines = (f"{pt.key} {storage.content_sha256(rows[pt.key])}" for pt in points)
    return hashlib.sha256("\n".join(lines).encode()).hexdigest()


def _current_outputs(
    out_dir: Path,
    extra_name: str,
    sweep_hash: str,
    points: list[Point],
    digest: str,
    figures: bool,
    warn: Callable[[str], None],
    include_unconverged: bool = False,
) -> tuple[pd.DataFrame, pd.DataFrame, list[Path]] | None:
    """The tables and figures on disk, if they were made from exactly these stored points (and
    with the same choice of whether unconverged points are used); None (rebuild them)
    otherwise, with a warning if a table cannot be read."""
    table_path, extra_path = out_dir / "points.parquet", out_dir / extra_name
    if not (table_path.is_file() and extra_path.is_file()):
        return None
    try:
        meta = storage.read_parquet_metadata(table_path)
    except Exception as exc:  # any damage to a file we wrote: rebuild it from the store
        warn(f"{table_path} cannot be read ({_one_line(exc)}); rebuilding it from the point store")
        return None
    if meta.get("sweep_hash") != sweep_hash or meta.get("points_digest") != digest:
        return None
    if meta.get("include_unconverged") is not include_unconverged:
        return None
    figs = [out_dir / name for name in meta.get("figures", [])]
    if figures and (not figs or not all(f.is_file() for f in figs)):
        return None
    frames = []
    for path in (table_path, extra_path):
        try:
            frames.append(pd.read_parquet(path))
        except Exception as exc:
            warn(f"{path} cannot be read ({_one_line(exc)}); rebuilding it from the point store")
            return None
    table, extra = frames
    if list(table.get("config_hash", [])) != [pt.key for pt in points]:
        warn(f"{table_path} does not list this sweep's points; rebuilding the tables")
        return None
    return table, extra, figs


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")


def _sweep_figures(
    kind: str, table: pd.DataFrame, extra: pd.DataFrame, out_dir: Path
) -> list[Path]:
    from undulate.plots import sweep as plots

    figs: list[Path] = []
    if kind == "sweep-stiffness":
        for substrate, sub in table.groupby("substrate", sort=False):
            if "law_k1_le_k2_gt_k3" in sub:
                figs.append(
                    plots.plot_stiffness_ranking(
                        sub, out_dir / f"ranking_{substrate}.png", substrate
                    )
                )
                figs.append(
                    plots.plot_stiffness_heatmaps(
                        sub, out_dir / f"heatmaps_{substrate}.png", substrate
                    )
                )
        figs.append(plots.plot_uniform(table, out_dir / "uniform.png"))
    else:
        figs.append(plots.plot_frequency(table, extra, out_dir / "speed_vs_omega.png"))
    return figs


def default_out_dir(kind: str, sweep: cfg.Model) -> Path:
    """``results/<kind>/<sweep hash>``: the same config lands in the same folder and resumes."""
    return Path("results") / kind / cfg.config_hash(sweep)[:12]


SWEEP_KINDS: dict[str, tuple[type[cfg.Model], Callable[[Any], list[Point]]]] = {
    "sweep-stiffness": (cfg.StiffnessSweep, stiffness_points),
    "sweep-frequency": (cfg.FrequencySweep, frequency_points),
}


def sweep_from_config(
    *,
    kind: str,
    config_path: str | Path,
    overrides: list[str],
    substrates: list[str] | None = None,
    out_dir: str | Path | None = None,
    **run_options: Any,
) -> SweepResult:
    """Load a sweep YAML (with ``--set`` overrides and a ``--substrate`` selection) and run it."""
    model, make_points = SWEEP_KINDS[kind]
    sweep = cfg.load_config(model, config_path, overrides)
    if substrates:
        sweep = sweep.select_substrates(substrates)  # type: ignore[attr-defined]
    points = make_points(sweep)
    out = storage.check_output_dir(Path(out_dir) if out_dir else default_out_dir(kind, sweep))
    result = run_sweep(kind=kind, sweep=sweep, points=points, out_dir=out, **run_options)
    return result
