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
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from undulate import __version__, storage
from undulate import config as cfg
from undulate.errors import IntegrationError, StorageError, UndulateError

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


def stiffness_points(sweep: cfg.StiffnessSweep) -> list[Point]:
    """Every combination of the sweep's materials over the passive joints, per substrate."""
    n_joints = sweep.body.n_links - 2
    combos = list(itertools.product(sweep.materials, repeat=n_joints))
    return [
        _point(i, sweep, s, combo)
        for i, (s, combo) in enumerate(itertools.product(sweep.substrates, combos))
    ]


def frequency_points(sweep: cfg.FrequencySweep) -> list[Point]:
    """Substrates x joint sets x drive frequencies."""
    grid = itertools.product(sweep.substrates, sweep.joint_sets, sweep.omega.values())
    return [_point(i, sweep, s, js, w) for i, (s, js, w) in enumerate(grid)]


# --------------------------------------------------------------------------- one point
def run_point(key: str, experiment_doc: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """Simulate one point; any failure becomes a row with its message (never an exception)."""
    from undulate.metrics import compute_metrics
    from undulate.simulation import simulate

    start = time.perf_counter()
    exp = cfg.Experiment.model_validate(experiment_doc)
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


class PointStore:
    """Finished points as ``<key>.json`` files, each written atomically."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder

    def keys(self) -> set[str]:
        if not self.folder.is_dir():
            return set()
        return {p.stem for p in self.folder.glob("*.json")}

    def read(self, key: str) -> dict[str, Any]:
        return json.loads((self.folder / f"{key}.json").read_text())

    def write(self, key: str, row: dict[str, Any]) -> None:
        storage.write_json(self.folder / f"{key}.json", row)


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


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    def handler(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def warm_up_kernels(point: Point) -> None:
    """Compile (or load from the numba cache) every kernel a point uses, once, in this process,
    so that worker processes start from a warm cache instead of compiling side by side."""
    doc = json.loads(json.dumps(point.experiment))
    doc["protocol"].update(n_periods=2, n_avg=2, samples_per_period=8)
    run_point(point.key, doc)


# --------------------------------------------------------------------------- executors
def _execute(
    todo: list[Point], *, n_jobs: int, backend: str, scheduler: str | None
) -> Iterator[tuple[str, dict]]:
    """Yield ``(key, row)`` as points finish, on joblib processes or a dask cluster."""
    from joblib import Parallel, delayed, parallel_config

    tasks = (delayed(run_point)(pt.key, pt.experiment) for pt in todo)
    if backend == "dask":
        try:
            from dask.distributed import Client
        except ImportError:
            raise UndulateError(
                "--backend dask needs dask.distributed: pip install 'undulate[dask]'"
            ) from None
        try:
            client = (
                Client(scheduler, timeout=30)
                if scheduler
                else Client(processes=True, n_workers=n_jobs)
            )
        except OSError as exc:
            raise UndulateError(f"cannot reach the dask scheduler {scheduler}: {exc}") from None
        with client, parallel_config(backend="dask"):
            gen = Parallel(n_jobs=-1, return_as="generator_unordered")(tasks)
            try:
                yield from gen
            finally:
                gen.close()
        return
    if n_jobs == 1:
        for pt in todo:
            yield run_point(pt.key, pt.experiment)
        return
    gen = Parallel(n_jobs=n_jobs, backend="loky", return_as="generator_unordered", batch_size=1)(
        tasks
    )
    try:
        yield from gen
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
def _material_columns(pt: Point) -> dict[str, Any]:
    cols: dict[str, Any] = {}
    for j, mat in enumerate(pt.materials, start=1):
        cols[f"k{j}_label"] = mat.label
        cols[f"k{j}_material"] = mat.name
        cols[f"k{j}_stiffness_N_m_per_rad"] = mat.stiffness_N_m_per_rad
    return cols


def combination_name(pt: Point) -> str:
    """``(3,5,4)`` from labels, or material names where a material has no label."""
    parts = [str(m.label) if m.label is not None else m.name for m in pt.materials]
    return "(" + ",".join(parts) + ")"


def build_table(
    points: list[Point], rows: dict[str, dict[str, Any]], sweep_hash: str
) -> pd.DataFrame:
    """One row per point in grid order; failed points keep their row with NaN metrics."""
    records = []
    for pt in points:
        row = rows[pt.key]
        records.append(
            {
                "point": pt.index,
                "substrate": pt.substrate,
                "combination": combination_name(pt),
                **_material_columns(pt),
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
    ranked = frame["status"] != "failed"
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
    grid = [
        c for c in frame.columns if re.fullmatch(r"k\d+_(label|material|stiffness_N_m_per_rad)", c)
    ]
    metrics = [c for c in _metric_order(n_joints + 2) if c in frame.columns and c not in first]
    order = first + grid + metrics
    return frame[order + [c for c in frame.columns if c not in order]]


def _metric_order(n_links: int) -> list[str]:
    """Metric columns in the order of :class:`undulate.metrics.Metrics`."""
    from dataclasses import fields

    from undulate.metrics import Metrics

    names: list[str] = []
    for f in fields(Metrics):
        if f.name == "link_amplitudes_mm":
            names += [f"amplitude_link{i}_mm" for i in range(1, n_links + 1)]
        elif f.name != "period_displacement_mm":
            names.append(f.name)
    return names


def stiffness_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per substrate: optimum, best uniform body, gain, how the top 5/10 obey ``k1 <= k2 > k3``."""
    out = []
    n_joints = sum(1 for c in table.columns if c.endswith("_stiffness_N_m_per_rad"))
    for substrate, sub in table.groupby("substrate", sort=False):
        valid = sub[sub["status"] != "failed"].sort_values(
            ["speed_mm_s", "point"], ascending=[False, True]
        )
        stiff = [f"k{j}_stiffness_N_m_per_rad" for j in range(1, n_joints + 1)]
        uniform = valid[valid[stiff].nunique(axis=1) == 1]
        best = valid.iloc[0] if len(valid) else None
        best_u = uniform.iloc[0] if len(uniform) else None
        rec: dict[str, Any] = {
            "substrate": substrate,
            "n_points": len(sub),
            "n_ok": int((sub["status"] == "ok").sum()),
            "n_not_converged": int((sub["status"] == "not_converged").sum()),
            "n_failed": int((sub["status"] == "failed").sum()),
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
        out.append(rec)
    return pd.DataFrame(out)


def frequency_peaks(table: pd.DataFrame) -> pd.DataFrame:
    """Every local maximum of speed against omega, per (substrate, stiffness distribution)."""
    from scipy.signal import find_peaks

    out = []
    for (substrate, combo), group in table.groupby(["substrate", "combination"], sort=False):
        curve = group[group["status"] != "failed"].sort_values("omega_rad_s")
        speed = curve["speed_mm_s"].to_numpy()
        if speed.size < 3:
            continue
        idx, props = find_peaks(speed, prominence=0.0)
        top = int(np.argmax(speed))
        for i, prom in zip(idx, props["prominences"]):
            out.append(
                {
                    "substrate": substrate,
                    "combination": combo,
                    "omega_rad_s": float(curve["omega_rad_s"].iloc[i]),
                    "speed_mm_s": float(speed[i]),
                    "prominence_mm_s": float(prom),
                    "is_curve_maximum": bool(i == top),
                }
            )
    cols = [
        "substrate",
        "combination",
        "omega_rad_s",
        "speed_mm_s",
        "prominence_mm_s",
        "is_curve_maximum",
    ]
    return pd.DataFrame(out, columns=cols)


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
            lines.append("highest peak per curve (omega rad/s: speed mm/s):")
            best = self.extra[self.extra["is_curve_maximum"]]
            for _, r in best.iterrows():
                lines.append(
                    f"  {r['substrate']:<10} {r['combination']:>10}  "
                    f"{r['omega_rad_s']:6.2f}: {r['speed_mm_s']:.2f}"
                )
        lines.append(f"files: {self.out_dir}")
        return "\n".join(lines)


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
) -> SweepResult:
    """Run (or resume) a sweep into ``out_dir`` and write its tables and figures."""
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
    with folder_lock(out_dir):
        storage.remove_stale_temporaries(out_dir, out_dir / "points")
        storage.write_yaml(
            out_dir / "sweep.resolved.yaml",
            sweep.model_dump(mode="json"),
            header=f"Resolved {kind} configuration. sweep_hash: {sweep_hash}",
        )
        done = store.keys()
        if retry_failed:
            done = {k for k in done if store.read(k).get("status") != "failed"}
        todo = list({pt.key: pt for pt in points if pt.key not in done}.values())
        n_reused = len({pt.key for pt in points}) - len(todo)
        bar = Progress(len(todo), kind, enabled=progress)
        try:
            if todo and backend == "local":
                warm_up_kernels(todo[0])
            with _sigterm_as_interrupt():
                for key, row in _execute(todo, n_jobs=n_jobs, backend=backend, scheduler=scheduler):
                    store.write(key, row)
                    bar.advance(row["status"] == "failed")
        except KeyboardInterrupt:
            bar.close()
            remaining = len({pt.key for pt in points} - store.keys())
            raise SweepInterrupted(
                f"interrupted: {len(points) - remaining} of {len(points)} points are stored in "
                f"{out_dir / 'points'}; run the same command again to resume"
            ) from None
        finally:
            bar.close()

        extra_name = "summary.parquet" if kind == "sweep-stiffness" else "peaks.parquet"
        digest = hashlib.sha256("\n".join(pt.key for pt in points).encode()).hexdigest()
        current = (
            _current_outputs(out_dir, extra_name, sweep_hash, digest, figures) if not todo else None
        )
        if current is not None:  # nothing new: the tables and figures on disk are these points'
            table, extra, figs = current
        else:
            rows = {key: store.read(key) for key in {pt.key for pt in points}}
            table = build_table(points, rows, sweep_hash)
            extra = (
                stiffness_summary(table) if kind == "sweep-stiffness" else frequency_peaks(table)
            )
            figs = _sweep_figures(kind, table, extra, out_dir) if figures else []
            meta = {
                "sweep_hash": sweep_hash,
                "points_digest": digest,
                "kind": kind,
                "undulate_version": __version__,
                "figures": [f.name for f in figs],
            }
            storage.write_parquet(
                out_dir / extra_name, extra, {**meta, "units": storage.column_units(list(extra))}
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
    return SweepResult(
        kind=kind,
        out_dir=out_dir,
        table=table,
        extra=extra,
        n_computed=len(todo),
        n_reused=n_reused,
        wall_time_s=wall,
        figures=figs,
    )


def _current_outputs(
    out_dir: Path, extra_name: str, sweep_hash: str, digest: str, figures: bool
) -> tuple[pd.DataFrame, pd.DataFrame, list[Path]] | None:
    """The tables and figures on disk, if they were made from exactly these points."""
    table_path, extra_path = out_dir / "points.parquet", out_dir / extra_name
    if not (table_path.is_file() and extra_path.is_file()):
        return None
    meta = storage.read_parquet_metadata(table_path)
    if meta.get("sweep_hash") != sweep_hash or meta.get("points_digest") != digest:
        return None
    figs = [out_dir / name for name in meta.get("figures", [])]
    if figures and (not figs or not all(f.is_file() for f in figs)):
        return None
    return pd.read_parquet(table_path), pd.read_parquet(extra_path), figs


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
        chosen = [sweep.substrate(name) for name in substrates]  # type: ignore[attr-defined]
        sweep = model.model_validate(
            {
                **sweep.model_dump(mode="json"),
                "substrates": [s.model_dump(mode="json") for s in chosen],
            }
        )
    points = make_points(sweep)
    out = Path(out_dir) if out_dir else default_out_dir(kind, sweep)
    result = run_sweep(kind=kind, sweep=sweep, points=points, out_dir=out, **run_options)
    return result
