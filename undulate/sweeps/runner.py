"""The sweep runner: run (or resume) a grid of points into a folder and write its tables,
summary and figures. It knows kinds of study only through :mod:`undulate.sweeps.kinds`.

The tables are rebuilt from the point store in grid order, so they do not depend on the
number of workers or on the order in which points finish; a re-run whose points are all
stored rewrites nothing.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from undulate import __version__, storage
from undulate import config as cfg
from undulate.errors import UndulateError, one_line
from undulate.provenance import describe, now_iso
from undulate.sweeps.batch import compute_points, resumable
from undulate.sweeps.cache import STATUSES, RunCache
from undulate.sweeps.execution import ExecutionSettings
from undulate.sweeps.grid import Point
from undulate.sweeps.kinds import get_kind
from undulate.sweeps.progress import stderr_warning
from undulate.sweeps.tables import ORDERING_RULE, UNSETTLED_NOTE, n_folded, shared_names_note


class PointsFailed(UndulateError):
    """The sweep completed but some points failed (they are rows of the table)."""

    exit_code = 3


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
    n_stale: int = 0

    @property
    def n_failed(self) -> int:
        return int((self.table["status"] == "failed").sum())

    def report(self) -> str:
        t = self.table
        counts = ", ".join(f"{n} {s}" for s, n in status_counts(t).items())
        folded = n_folded(t)
        if folded:
            counts += f" ({folded} of them folded: outside the model, no error bound)"
        lines = [
            f"{self.kind}: {len(t)} points ({counts}); computed {self.n_computed}, "
            f"reused {self.n_reused}, {self.wall_time_s:.1f} s wall"
        ]
        if self.n_stale:
            lines.append(
                f"{self.n_stale} points are stale (--reuse-stale): made by other physics than "
                "this undulate's; column 'stale' marks them"
            )
        n_metric = int((t["status"] == "metric_error").sum())
        if n_metric:
            lines.append(
                f"{n_metric} points have a metric error (a bug in a metric, not a failed run; "
                "reason in 'message')"
            )
        lines += self._left_out_lines()
        note = shared_names_note(t)
        if note:
            lines.append(f"note: {note} (kept apart by content hash)")
        lines += get_kind(self.kind).report_lines(self.table, self.extra)
        lines.append(f"files: {self.out_dir}")
        return "\n".join(lines)

    def _left_out_lines(self) -> list[str]:
        """How the summary, ranks and peaks use the unsettled points, and how many they leave
        out (failed)."""
        t = self.table
        n_nc = int((t["status"] == "not_converged").sum())
        n_failed = int((t["status"] == "failed").sum())
        what = get_kind(self.kind).summary_users
        lines = []
        if n_nc:
            lines.append(f"{what} use {n_nc} not_converged points: {UNSETTLED_NOTE}")
        if n_failed:
            lines.append(f"{what} leave out {n_failed} failed points (reason in 'message')")
        return lines


def run_sweep(
    *,
    kind: str,
    sweep: cfg.Model,
    points: list[Point],
    out_dir: Path,
    execution: ExecutionSettings | None = None,
    figures: bool = True,
    command: list[str] | None = None,
    warn: Callable[[str], None] = stderr_warning,
) -> SweepResult:
    """Run (or resume) a sweep into ``out_dir`` and write its tables and figures.

    Summaries, peaks and ranks use every finished point with its error bound.
    Stored runs are checked first (:meth:`RunCache.load`); ``warn`` receives one line per
    file moved to quarantine or table rebuilt. ``execution`` defaults to two local workers
    with progress on stderr.
    """
    execution = execution or ExecutionSettings(progress=True)
    sweep_kind = get_kind(kind)
    started = now_iso()
    t0 = time.perf_counter()
    sweep_hash = cfg.config_hash(sweep)
    claim = storage.check_folder(  # before anything is written: a folder of this kind only
        out_dir,
        kind=sweep_kind.command,
        what="sweep folder",
        identity=sweep_hash,
        command=command,
        inputs=[storage.hash_input("sweep", sweep_hash)],
    )
    out_dir = storage.ensure_writable_dir(out_dir)
    store = RunCache(out_dir / "points")
    wanted_keys = {pt.run_key for pt in points}

    def interrupted() -> str:
        n_stored = len(store.stored_keys() & wanted_keys)
        return (
            f"interrupted: {n_stored} of {len(wanted_keys)} points are stored in "
            f"{out_dir / 'points'}; run the same command again to resume"
        )

    with resumable(out_dir, interrupted) as interrupts:  # what is stored stays
        claim.start()
        storage.remove_stale_temporaries(out_dir, out_dir / "points")
        storage.write_yaml(
            out_dir / "sweep.resolved.yaml",
            sweep.model_dump(mode="json"),
            header=f"Resolved {kind} configuration. sweep_hash: {sweep_hash}",
        )
        computed = compute_points(points, store, interrupts, execution, label=kind, warn=warn)
        rows, n_computed, n_reused = computed.rows, computed.n_computed, computed.n_reused

        extra_name = sweep_kind.summary_file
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
            )
            if not n_computed
            else None
        )
        if current is not None:  # nothing new: the tables and figures on disk are these points'
            table, extra, figs = current
        else:
            table = sweep_kind.table(points, rows, sweep_hash)
            extra = sweep_kind.summarise(table)
            figs = sweep_kind.figures(table, extra, out_dir) if figures else []
            meta = {
                "sweep_hash": sweep_hash,
                "points_digest": digest,
                "kind": kind,
                "ordering": ORDERING_RULE,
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
                    n_computed=n_computed,
                    n_reused=n_reused,
                    backend=execution.backend,
                    n_jobs=execution.n_jobs,
                    wall_time_s=wall,
                ),
            )
        owned = ["points", "sweep.resolved.yaml", extra_name, "points.parquet", "provenance.json"]
        claim.finish([*owned, *figs])  # last; removes the figures of an earlier grid
    return SweepResult(
        kind=kind,
        out_dir=out_dir,
        table=table,
        extra=extra,
        n_computed=n_computed,
        n_reused=n_reused,
        wall_time_s=wall,
        figures=figs,
        n_stale=computed.n_stale,
    )


def status_counts(table: pd.DataFrame) -> dict[str, int]:
    """Points per status: ok, not_converged and failed always, metric_error when there is one."""
    counts = {s: int((table["status"] == s).sum()) for s in STATUSES}
    if not counts["metric_error"]:
        del counts["metric_error"]
    return counts


def points_digest(points: list[Point], rows: dict[str, dict[str, Any]]) -> str:
    """What a sweep's tables were made from: every point's hash and its row's checksum, in
    grid order."""
    lines = (f"{pt.key} {storage.content_sha256(rows[pt.run_key])}" for pt in points)
    return hashlib.sha256("\n".join(lines).encode()).hexdigest()


def _current_outputs(
    out_dir: Path,
    extra_name: str,
    sweep_hash: str,
    points: list[Point],
    digest: str,
    figures: bool,
    warn: Callable[[str], None],
) -> tuple[pd.DataFrame, pd.DataFrame, list[Path]] | None:
    """The tables and figures on disk, if they were made from exactly these stored points (and
    by today's rule of which points an ordering uses); None (rebuild them) otherwise, with a
    warning if a table cannot be read."""
    table_path, extra_path = out_dir / "points.parquet", out_dir / extra_name
    if not (table_path.is_file() and extra_path.is_file()):
        return None
    try:
        meta = storage.read_parquet_metadata(table_path)
    except Exception as exc:  # any damage to a file we wrote: rebuild it from the store
        warn(f"{table_path} cannot be read ({one_line(exc)}); rebuilding it from the point store")
        return None
    if meta.get("sweep_hash") != sweep_hash or meta.get("points_digest") != digest:
        return None
    if meta.get("ordering") != ORDERING_RULE:  # made by an older rule: rebuilt once
        return None
    figs = [out_dir / name for name in meta.get("figures", [])]
    if figures and (not figs or not all(f.is_file() for f in figs)):
        return None
    frames = []
    for path in (table_path, extra_path):
        try:
            frames.append(pd.read_parquet(path))
        except Exception as exc:
            warn(f"{path} cannot be read ({one_line(exc)}); rebuilding it from the point store")
            return None
    table, extra = frames
    if list(table.get("config_hash", [])) != [pt.key for pt in points]:
        warn(f"{table_path} does not list this sweep's points; rebuilding the tables")
        return None
    return table, extra, figs


def default_out_dir(kind: str, sweep: cfg.Model) -> Path:
    """``results/<kind>/<sweep hash>``: the same config lands in the same folder and resumes."""
    return Path("results") / kind / cfg.config_hash(sweep)[:12]


def sweep_from_config(
    *,
    kind: str,
    config_path: str | Path,
    overrides: list[str],
    substrates: list[str] | None = None,
    out_dir: str | Path | None = None,
    kind_options: Mapping[str, Any] | None = None,
    **run_options: Any,
) -> SweepResult:
    """Load a sweep (:meth:`~undulate.sweeps.kinds.base.SweepKind.load`: its config with
    ``--set`` overrides, a ``--substrate`` selection and the kind's own options, such as the
    field grid's ``grid``) and run it."""
    sweep_kind = get_kind(kind)
    sweep = sweep_kind.load(
        config_path=config_path,
        overrides=overrides,
        substrates=substrates,
        **dict(kind_options or {}),
    )
    points = sweep_kind.points(sweep)
    out = storage.check_output_dir(Path(out_dir) if out_dir else default_out_dir(kind, sweep))
    result = run_sweep(kind=kind, sweep=sweep, points=points, out_dir=out, **run_options)
    return result
