"""The Evaluator: experiments in, their rows out, through the run cache
(:mod:`undulate.sweeps.cache`). Every study gets its rows here: a sweep, a calibration, an
optimisation generation, a sensitivity sample, a reproduced paper study.

:func:`compute_points` loads the stored runs of a batch, runs the missing ones and computes the
rows; :func:`evaluate` wraps it for studies that are not grids of the sweep kinds: a list of
experiments in, their rows out in the same order, each run computed at most once per cache
(repeated experiments and re-runs are free, a killed batch resumes).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from undulate import config as cfg
from undulate import storage
from undulate.errors import UndulateError
from undulate.sweeps.cache import RunCache, StoredRun, folder_lock
from undulate.sweeps.execution import ExecutionSettings, Interrupts, execute, warm_up_kernels
from undulate.sweeps.grid import Point
from undulate.sweeps.progress import Progress, stderr_warning

if TYPE_CHECKING:
    from undulate.metrics import RawWindow
    from undulate.sweeps.execution import Measured


class SweepInterrupted(UndulateError):
    """Ctrl-C or SIGTERM: finished points are kept; re-running resumes."""

    exit_code = 130


@contextlib.contextmanager
def resumable(folder: Path, interrupted: Callable[[], str]) -> Iterator[Interrupts]:
    """Hold ``folder``'s exclusive lock with SIGINT and SIGTERM as KeyboardInterrupt (see
    :class:`Interrupts`); an interrupt at any moment ends the block as
    :class:`SweepInterrupted` with the message ``interrupted()``: what is stored stays."""
    interrupts = Interrupts()
    with folder_lock(folder), interrupts.installed():
        try:
            yield interrupts
        except KeyboardInterrupt:
            raise SweepInterrupted(interrupted()) from None


@dataclass
class Computed:
    """What :func:`compute_points` did: every wanted row by run key, and how it got there."""

    rows: dict[str, dict[str, Any]]
    n_computed: int
    n_reused: int
    n_stale: int = 0  # reused runs of other physics (``reuse_stale``)


def compute_points(
    points: Sequence[Point],
    cache: RunCache,
    interrupts: Interrupts,
    settings: ExecutionSettings,
    *,
    label: str,
    warn: Callable[[str], None],
) -> Computed:
    """The rows of ``points``: valid stored runs are reused, the others computed and stored
    as they finish (a run shared by several points once). A run stored by other physics is
    computed again unless ``settings.reuse_stale``; a failed one is reused unless
    ``settings.retry_failed``. The caller holds the folder lock and has ``interrupts``
    installed."""
    by_key = {pt.run_key: pt for pt in points}
    stored = cache.load({k: len(pt.materials) + 2 for k, pt in by_key.items()}, warn)

    def usable(run: StoredRun) -> bool:
        if cache.is_stale(run) and not settings.reuse_stale:
            return False
        return not (settings.retry_failed and run.run["status"] == "failed")

    runs = {k: r for k, r in stored.items() if usable(r)}
    todo = [pt for k, pt in by_key.items() if k not in runs]
    bar = Progress(len(todo), label, enabled=settings.progress)

    def keep(
        key: str, run: dict[str, Any], raw: RawWindow | None, measured: Measured | None
    ) -> None:
        runs[key] = cache.write(key, run, raw)
        if measured is not None:
            cache.keep_metrics(runs[key], *measured)
        bar.advance(run["status"] == "failed")

    try:
        if todo and settings.backend == "local" and settings.n_jobs > 1:
            warm_up_kernels(todo[0])
        execute(todo, keep, interrupts, settings)
    finally:
        bar.close()
    experiments = {k: cfg.Experiment.model_validate(pt.experiment) for k, pt in by_key.items()}
    rows = cache.rows(runs, experiments)
    return Computed(
        rows=rows,
        n_computed=len(todo),
        n_reused=len(by_key) - len(todo),
        n_stale=sum(1 for r in rows.values() if r["stale"]),
    )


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
    settings: ExecutionSettings,
    *,
    store_dir: Path,
    label: str = "batch",
    warn: Callable[[str], None] = stderr_warning,
) -> list[dict[str, Any]]:
    """The rows (metrics, ``status``, ``message``, ``stale``) of ``experiments``, in order.

    Runs are kept in the run cache at ``store_dir`` under an exclusive lock; a Ctrl-C or
    SIGTERM keeps every finished run and raises
    :class:`SweepInterrupted`.
    """
    return evaluate_counted(experiments, settings, store_dir=store_dir, label=label, warn=warn)[0]


def evaluate_counted(
    experiments: Sequence[cfg.Experiment],
    settings: ExecutionSettings,
    *,
    store_dir: Path,
    label: str = "batch",
    warn: Callable[[str], None] = stderr_warning,
) -> tuple[list[dict[str, Any]], int]:
    """:func:`evaluate`, and how many runs it computed (a stale stored run computed again
    counts; a stored one it reused does not)."""
    points = [point_of(i, exp) for i, exp in enumerate(experiments)]
    store_dir = storage.ensure_writable_dir(Path(store_dir))
    cache = RunCache(store_dir)
    interrupted = (
        f"interrupted: finished points are stored in {store_dir}; "
        "run the same command again to resume"
    )
    with resumable(store_dir, lambda: interrupted) as interrupts:
        storage.remove_stale_temporaries(store_dir)
        computed = compute_points(points, cache, interrupts, settings, label=label, warn=warn)
    return [computed.rows[pt.run_key] for pt in points], computed.n_computed
