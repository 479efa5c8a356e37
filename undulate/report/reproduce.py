"""``undulate reproduce``: run every study of the paper's manifest into one results folder.

Each sweep study runs with the ordinary sweep runner into ``<out>/<study id>/`` (its tables,
figures and point store, resumable like any sweep). Studies share points: before a study runs,
every point it needs that another study of the folder has stored is linked into its store (a
hard link, else a copy), where the store checks it like any stored point; so the points of
figure 8, table 1 and the false-law test, all points of the figure 10 grid, are computed once.
An ``optima-runs`` study runs each substrate's optimum of an earlier stiffness study as a
simulate run folder (``<out>/<study id>/<substrate>/``) with its centreline snapshots and an
animation, reused while its config hash is unchanged.

``<out>/reproduce.json`` records what ran: the manifest, every study's folder, counts and
overrides, the wall time and the machine's load. A folder holds one protocol: a run whose
``--set`` overrides differ from those its studies were reproduced with is refused.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from undulate import __version__, storage
from undulate import config as cfg
from undulate.animation import animate_run
from undulate.config.loader import read_text
from undulate.errors import StorageError
from undulate.paths import display_path
from undulate.plots.run import plot_snapshots
from undulate.provenance import now_iso
from undulate.report.spec import DEFAULT_MANIFEST, OPTIMA_RUNS, Manifest, Study, resolve
from undulate.runs import run_simulation
from undulate.sweeps import run_sweep, status_counts
from undulate.sweeps.cache import RunCache
from undulate.sweeps.execution import ExecutionSettings, sharing_workers
from undulate.sweeps.kinds import get_kind
from undulate.sweeps.progress import stderr_warning
from undulate.sweeps.tables import material_hash, n_folded

RECORD = "reproduce.json"
ANIMATION = "animation.gif"
SNAPSHOTS = "snapshots.png"
# the report's animations: small enough to embed four in one page
ANIMATION_OPTIONS = {"n_frames": 40, "n_periods": 10.0, "fps": 8, "width_px": 480, "height_px": 200}


@dataclass
class StudyRun:
    study: Study
    out_dir: Path
    n_points: int
    n_computed: int
    n_reused: int
    n_linked: int
    wall_time_s: float
    statuses: dict[str, int] = field(default_factory=dict)
    n_folded: int = 0  # of the not_converged points, those whose body folded

    def line(self) -> str:
        counts = ", ".join(f"{n} {s}" for s, n in self.statuses.items() if n)
        if self.n_folded:
            counts += f", {self.n_folded} of them folded"
        linked = f" ({self.n_linked} from other studies)" if self.n_linked else ""
        return (
            f"{self.study.id:<10} {self.study.kind:<16} {self.n_points:5d} points ({counts}); "
            f"computed {self.n_computed}, reused {self.n_reused}{linked}; "
            f"{self.wall_time_s:.1f} s"
        )


@dataclass
class Reproduced:
    out_dir: Path
    runs: list[StudyRun]
    wall_time_s: float

    @property
    def n_computed(self) -> int:
        return sum(r.n_computed for r in self.runs)

    def report(self) -> str:
        lines = [r.line() for r in self.runs]
        n_points = sum(r.n_points for r in self.runs)
        lines.append(
            f"{len(self.runs)} studies, {n_points} points ({self.n_computed} computed); "
            f"{self.wall_time_s:.1f} s wall"
        )
        lines.append(f"files: {display_path(self.out_dir)}")
        return "\n".join(lines)


def _other_caches(out_dir: Path, but: Path, share_with: Sequence[Path] = ()) -> list[Any]:
    """The run caches of the folder's studies other than ``but``, in name order, then those of
    the studies of the ``share_with`` folders."""

    mine = [d for d in sorted(out_dir.iterdir()) if d.is_dir() and d != but]
    theirs = [d for folder in share_with for d in sorted(folder.iterdir()) if d.is_dir()]
    return [RunCache(d / "points") for d in [*mine, *theirs]]


def _shared_folders(share_with: Sequence[str | Path], out_dir: Path) -> list[Path]:
    """The ``--share-with`` folders, each checked to be another reproduce folder (a
    StorageError otherwise): their runs are only read, and linked in by run key, which names
    a run's physics, so a shared run is the run this folder would compute."""
    folders = []
    for given in share_with:
        folder = Path(given)
        if not folder.is_dir() or storage.folder_kind(folder) != "reproduce":
            raise StorageError(f"--share-with {folder}: not a folder written by undulate reproduce")
        if out_dir.exists() and folder.resolve() == out_dir.resolve():
            raise StorageError(f"--share-with {folder}: that is the --out folder itself")
        folders.append(folder)
    return folders


def _run_sweep_study(
    study: Study,
    config_path: Path,
    out_dir: Path,
    overrides: list[str],
    run_options: dict[str, Any],
    share_with: Sequence[Path] = (),
) -> tuple[StudyRun, Any, Any]:

    kind = get_kind(study.kind)
    sweep = cfg.load_config(kind.config_model(), config_path, overrides)
    points = kind.points(sweep)
    study_dir = storage.check_output_dir(out_dir / study.id, f"study folder of {study.id}")
    cache = RunCache(study_dir / "points")
    linked = cache.adopt([p.run_key for p in points], _other_caches(out_dir, study_dir, share_with))
    result = run_sweep(
        kind=study.kind,
        sweep=sweep,
        points=points,
        out_dir=study_dir,
        figures=study.figures,
        **run_options,
    )
    statuses = status_counts(result.table)
    run = StudyRun(
        study=study,
        out_dir=study_dir,
        n_points=len(points),
        n_computed=result.n_computed,
        n_reused=result.n_reused,
        n_linked=linked,
        wall_time_s=result.wall_time_s,
        statuses=statuses,
        n_folded=n_folded(result.table),
    )
    return run, result, sweep


def optimum_overrides(summary_row: Any, table: Any, sweep: Any = None) -> list[str]:
    """``--set`` overrides that make an experiment the optimum of a stiffness summary row.

    With the stiffness ``sweep`` the row came from, the substrate and the materials are the
    sweep's own (written inline), not whatever a shipped file of the same name or label holds:
    a study run on a substrate file named ``panel`` re-runs that file's optimum."""
    best = table[
        (table["substrate"] == summary_row["substrate"])
        & (table["combination"] == summary_row["optimum"])
    ].iloc[0]
    n = sum(1 for c in table.columns if c.endswith("_stiffness_N_m_per_rad"))
    joints = []
    for j in range(1, n + 1):
        label = best.get(f"k{j}_label")
        joints.append(str(int(label)) if label is not None and label == label else None)
    if sweep is not None:
        materials = {material_hash(m): m for m in sweep.materials}
        used = [materials.get(best.get(f"k{j}_material_hash")) for j in range(1, n + 1)]
        if all(m is not None for m in used):
            joints = [_inline(m) for m in used]
    if any(j is None for j in joints):
        raise StorageError(
            f"the optimum {summary_row['optimum']} on {summary_row['substrate']} has a material "
            "without a stiffness label; optima runs need labelled materials"
        )
    substrate = str(summary_row["substrate"])
    if sweep is not None:
        substrate = _inline(sweep.substrate(substrate))
    return [f"substrate={substrate}", f"joints=[{','.join(joints)}]"]


def _inline(model: Any) -> str:
    """A config model as a ``--set`` value (JSON is a YAML flow mapping)."""
    return json.dumps(model.model_dump(mode="json"), sort_keys=True)


def _current_run(run_dir: Path, digest: str) -> bool:
    """Whether ``run_dir`` holds a finished run of this config with its report figures."""
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return False
    needed = ("provenance.json", "trajectory.parquet", SNAPSHOTS, ANIMATION)
    return summary.get("config_hash") == digest and all((run_dir / n).is_file() for n in needed)


def _run_optima(
    study: Study,
    config_path: Path,
    out_dir: Path,
    overrides: list[str],
    source: Any,
    command: list[str],
    source_sweep: Any = None,
) -> StudyRun:
    t0 = time.perf_counter()
    study_dir = storage.check_output_dir(out_dir / study.id, f"study folder of {study.id}")
    n_computed = n_reused = 0
    statuses = {"ok": 0, "not_converged": 0}
    for _, row in source.extra.iterrows():
        if pd.isna(row["optimum"]):  # no used run on this substrate: no optimum to re-run
            continue
        sets = optimum_overrides(row, source.table, source_sweep) + list(overrides)
        experiment = cfg.load_config(cfg.Experiment, config_path, sets)
        digest = cfg.config_hash(experiment)
        run_dir = study_dir / str(row["substrate"])
        if _current_run(run_dir, digest):
            n_reused += 1
            status = json.loads((run_dir / "summary.json").read_text())["status"]
        else:
            result = run_simulation(
                config_path=config_path,
                overrides=sets,
                out_dir=run_dir,
                command=command,
                figures=False,
                overwrite=True,
            )
            _run_figures(run_dir, result.metrics.period_s, experiment.protocol.n_avg)
            n_computed += 1
            status = "ok" if result.metrics.converged else "not_converged"
        statuses[status] += 1
    return StudyRun(
        study=study,
        out_dir=study_dir,
        n_points=n_computed + n_reused,
        n_computed=n_computed,
        n_reused=n_reused,
        n_linked=0,
        wall_time_s=time.perf_counter() - t0,
        statuses=statuses,
    )


def _run_figures(run_dir: Path, period_s: float, n_avg: int) -> None:

    frame = pd.read_parquet(run_dir / "trajectory.parquet")
    plot_snapshots(frame, run_dir / SNAPSHOTS, period_s)
    animate_run(run_dir=run_dir, out=run_dir / ANIMATION, **ANIMATION_OPTIONS)


def _earlier_studies(out: Path, overrides: list[str]) -> list[dict[str, Any]]:
    """The studies an earlier ``reproduce`` recorded in ``out`` (kept in the new record), after
    checking that they ran with these ``--set`` overrides: one folder holds one protocol, so a
    report never mixes studies run with different settings (a StorageError otherwise)."""
    path = out / RECORD
    if not path.exists():
        return []

    try:
        record = json.loads(read_text(path, RECORD, max_bytes=16 * 1024 * 1024, error=StorageError))
        studies = record["studies"]
        if not isinstance(studies, list) or not all(isinstance(x, dict) for x in studies):
            raise TypeError("studies is not a list of records")
    except (ValueError, KeyError, TypeError) as exc:
        raise StorageError(
            f"{path}: not a record of undulate reproduce ({exc}); choose another --out"
        ) from None
    for study in studies:
        theirs = study.get("overrides", record.get("overrides", []))
        if theirs != overrides:
            shown = " ".join(f"--set {o}" for o in theirs) or "no --set"
            mine = " ".join(f"--set {o}" for o in overrides) or "no --set"
            raise StorageError(
                f"{out}: study {study.get('id')} was reproduced with {shown}, this run has "
                f"{mine}; one folder holds one protocol: use the same settings, or another --out"
            )
    return studies


@sharing_workers  # one worker pool for every study
def run_studies(
    *,
    manifest_path: str | Path = DEFAULT_MANIFEST,
    out_dir: str | Path = Path("results") / "paper",
    overrides: list[str] | None = None,
    only: list[str] | None = None,
    execution: ExecutionSettings | None = None,
    command: list[str] | None = None,
    warn: Callable[[str], None] = stderr_warning,
    share_with: Sequence[str | Path] = (),
) -> Reproduced:
    """Run the manifest's studies in order into ``out_dir`` (``only``: these ids, and the
    studies their optima runs need); ``overrides`` apply to every study's config.
    ``share_with``: other reproduce folders (another parameter set's, say) whose stored runs
    are linked into a study's store wherever a point's physics is the same as theirs."""
    execution = execution or ExecutionSettings(progress=True)
    t0 = time.perf_counter()
    started = now_iso()
    load_start = os.getloadavg()
    manifest_path = Path(manifest_path)
    manifest: Manifest = cfg.load_config(Manifest, manifest_path)
    wanted = set(only or [s.id for s in manifest.studies])
    unknown = wanted - {s.id for s in manifest.studies}
    if unknown:
        raise cfg.ConfigError(
            f"--only: no study {', '.join(sorted(unknown))}; "
            f"known: {', '.join(s.id for s in manifest.studies)}"
        )
    for s in manifest.studies:
        if s.id in wanted and s.optima_of:
            wanted.add(s.optima_of)
    check = storage.check_folder(  # never into a folder of another kind; writes nothing
        out_dir,
        kind="reproduce",
        command=list(command or []),
        inputs=[storage.file_input("manifest", manifest_path)],
    )
    earlier = _earlier_studies(check.folder, list(overrides or []))
    shared = _shared_folders(share_with, Path(out_dir))
    claim = check.start()
    out = claim.folder
    options = {
        "execution": execution,
        "command": list(command or []),
        "warn": warn,
    }
    runs: list[StudyRun] = []
    results: dict[str, Any] = {}
    sweeps: dict[str, Any] = {}  # each sweep study's validated config (its own files)
    for study in manifest.studies:
        if study.id not in wanted:
            continue
        config_path = resolve(manifest_path, study.config)
        if study.kind == OPTIMA_RUNS:
            run = _run_optima(
                study,
                config_path,
                out,
                list(overrides or []),
                results[study.optima_of],
                list(command or []),
                sweeps[study.optima_of],
            )
        else:
            run, results[study.id], sweeps[study.id] = _run_sweep_study(
                study, config_path, out, list(overrides or []), options, shared
            )
        runs.append(run)
    wall = time.perf_counter() - t0
    ran = {r.study.id for r in runs}
    storage.write_json(
        out / RECORD,
        {
            "manifest": str(manifest_path.resolve()),
            "paper": manifest.paper,
            "overrides": list(overrides or []),
            "studies": [s for s in earlier if s.get("id") not in ran]
            + [
                {
                    "id": r.study.id,
                    "kind": r.study.kind,
                    "title": r.study.title,
                    "config": str(resolve(manifest_path, r.study.config).resolve()),
                    "folder": r.out_dir.name,
                    "n_points": r.n_points,
                    "n_computed": r.n_computed,
                    "n_reused": r.n_reused,
                    "n_linked": r.n_linked,
                    "wall_time_s": r.wall_time_s,
                    "statuses": r.statuses,
                    "n_folded": r.n_folded,
                    "overrides": list(overrides or []),
                }
                for r in runs
            ],
            "n_jobs": execution.n_jobs,
            "backend": execution.backend,
            "started": started,
            "finished": now_iso(),
            "wall_time_s": wall,
            "load_average_start": list(load_start),
            "load_average_end": list(os.getloadavg()),
            "cpu_count": os.cpu_count(),
            "undulate_version": __version__,
            "command": list(command or []),
        },
    )
    studies = [f"{s.id}/" for s in manifest.studies if (out / s.id).is_dir()]
    claim.finish([RECORD, *studies])  # the last file
    return Reproduced(out_dir=out, runs=runs, wall_time_s=wall)
