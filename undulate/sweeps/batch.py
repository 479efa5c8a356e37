"""Batches of points through the point store: what every study (a sweep, a calibration, an
optimisation generation, a sensitivity sample) does to get its rows.

:func:`compute_points` loads the stored rows of a batch and runs the missing points;
:func:`evaluate` wraps it for studies that are not grids of the sweep kinds: a list of
experiments in, their rows out in the same order, each point computed at most once per store
(repeated experiments and re-runs are free, a killed batch resumes).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from undulate import config as cfg
from undulate import storage
from undulate.sweeps.execution import Interrupts, execute, warm_up_kernels
from undulate.sweeps.grid import Point
from undulate.sweeps.progress import Progress, stderr_warning
from undulate.sweeps.store import PointStore


@dataclass
class Computed:
    """What :func:`compute_points` did: every wanted row by key, and how it got there."""

    rows: dict[str, dict[str, Any]]
    n_computed: int
    n_reused: int


def compute_points(
    points: Sequence[Point],
    store: PointStore,
    interrupts: Interrupts,
    *,
    label: str,
    warn: Callable[[str], None],
    n_jobs: int = 2,
    backend: str = "local",
    scheduler: str | None = None,
    retry_failed: bool = False,
    progress: bool = True,
) -> Computed:
    """The rows of ``points``: valid stored rows are reused, the others computed and stored
    as they finish (duplicated points once). The caller holds the folder lock and has
    ``interrupts`` installed."""
    wanted = {pt.key: len(pt.materials) + 2 for pt in points}
    rows = store.load(wanted, warn)
    done = {k for k, r in rows.items() if not (retry_failed and r["status"] == "failed")}
    todo = list({pt.key: pt for pt in points if pt.key not in done}.values())
    bar = Progress(len(todo), label, enabled=progress)

    def keep(key: str, row: dict[str, Any]) -> None:
        rows[key] = store.write(key, row)
        bar.advance(row["status"] == "failed")

    try:
        if todo and backend == "local":
            warm_up_kernels(todo[0])
        execute(todo, keep, interrupts, n_jobs=n_jobs, backend=backend, scheduler=scheduler)
    finally:
        bar.close()
    return Computed(rows=rows, n_computed=len(todo), n_reused=len(wanted) - len(todo))


def point_of(index: int, experiment: cfg.Experiment) -> Point:
    """The point of one resolved experiment (its key is the experiment's config hash)."""
    return Point(
        index=index,
        substrate=experiment.substrate.name,
        materials=tuple(experiment.joints),
        omega_rad_s=experiment.actuation.omega_rad_s,
        experiment=experiment.model_dump(mode="json"),
        key=cfg.config_hash(experiment),
    )


def evaluate(
    experiments: Sequence[cfg.Experiment],
    *,
    store_dir: Path,
    n_jobs: int = 2,
    backend: str = "local",
    scheduler: str | None = None,
    retry_failed: bool = False,
    progress: bool = False,
    label: str = "batch",
    warn: Callable[[str], None] = stderr_warning,
) -> list[dict[str, Any]]:
    """The rows (metrics, ``status``, ``message``) of ``experiments``, in their order.

    Points are stored in ``store_dir`` (one JSON file per config hash, as in a sweep's
    ``points/``), under an exclusive lock; a Ctrl-C or SIGTERM keeps every finished point and
    raises :class:`~undulate.sweeps.runner.SweepInterrupted`.
    """
    from undulate.sweeps.runner import resumable

    points = [point_of(i, exp) for i, exp in enumerate(experiments)]
    store_dir = storage.ensure_writable_dir(Path(store_dir))
    store = PointStore(store_dir)
    interrupted = (
        f"interrupted: finished points are stored in {store_dir}; "
        "run the same command again to resume"
    )
    with resumable(store_dir, lambda: interrupted) as interrupts:
        storage.remove_stale_temporaries(store_dir)
        computed = compute_points(
            points,
            store,
            interrupts,
            label=label,
            warn=warn,
            n_jobs=n_jobs,
            backend=backend,
            scheduler=scheduler,
            retry_failed=retry_failed,
            progress=progress,
        )
    return [computed.rows[pt.key] for pt in points]
