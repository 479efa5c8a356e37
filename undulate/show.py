"""``undulate show RUN_DIR``: what a run folder is, from its own files."""

from __future__ import annotations

import json
from pathlib import Path

from undulate.errors import StorageError


def describe_run(run_dir: str | Path, include_unconverged: bool = False) -> str:
    """A one-screen description of a simulate or sweep folder (a sweep's best points are
    converged ones unless ``include_unconverged``)."""
    run = Path(run_dir)
    if not run.is_dir():
        raise StorageError(f"{run} is not a run folder (it does not exist)")
    prov_path = run / "provenance.json"
    prov = json.loads(prov_path.read_text()) if prov_path.is_file() else {}
    lines = [f"run folder   {run.resolve()}"]
    if prov:
        lines += [
            f"command      {' '.join(prov.get('command', [])) or '(library call)'}",
            f"made         {prov.get('started')} -> {prov.get('finished')}  "
            f"undulate {prov.get('undulate_version')}"
            f"  git {prov.get('git_commit') or 'unknown'}",
            f"config hash  {prov.get('config_hash')}  integrator {prov.get('integrator')}",
        ]
    else:
        lines.append(
            "provenance   missing (the run did not finish, or this is not an undulate folder)"
        )
    if (run / "summary.json").is_file():
        lines += _describe_simulation(run)
    elif (run / "points.parquet").is_file() or (run / "points").is_dir():
        lines += _describe_sweep(run, include_unconverged)
    files = sorted(p.name for p in run.iterdir() if not p.name.startswith("."))
    lines.append("files        " + ", ".join(files))
    return "\n".join(lines)


def _describe_simulation(run: Path) -> list[str]:
    import yaml

    summary = json.loads((run / "summary.json").read_text())
    m = summary["metrics"]
    out = []
    cfg_path = run / "config.resolved.yaml"
    if cfg_path.is_file():
        c = yaml.safe_load(cfg_path.read_text())
        joints = ", ".join(
            f"{j['name']} ({j['stiffness_N_m_per_rad']} N m/rad)" for j in c["joints"]
        )
        out.append(
            f"experiment   substrate {c['substrate']['name']}; joints tail->head {joints}; "
            f"{c['actuation']['mode']} drive A = {c['actuation']['amplitude_rad']:.4f} rad, "
            f"omega = {c['actuation']['omega_rad_s']} rad/s; {c['protocol']['n_periods']} periods"
        )
    out.append(
        f"status       {summary['status']}  (per-period change {m['convergence_rel_change']:.2e})"
    )
    out.append(
        f"speed        {m['speed_mm_s']:.3f} mm/s, tail amplitude {m['tail_amplitude_mm']:.2f} mm, "
        f"Froude {m['froude']:.4f}"
    )
    return out


def _describe_sweep(run: Path, include_unconverged: bool = False) -> list[str]:
    import pandas as pd

    from undulate.sweeps import NOT_CONVERGED_WHY, used_statuses

    out = []
    if (run / "points.parquet").is_file():
        t = pd.read_parquet(run / "points.parquet")
        counts = t["status"].value_counts().to_dict()
        out.append(
            f"sweep        {len(t)} points over {t['substrate'].nunique()} substrate(s): "
            + ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
        )
        valid = t[t["status"].isin(used_statuses(include_unconverged))]
        n_nc = int((t["status"] == "not_converged").sum())
        if n_nc and not include_unconverged:
            out.append(f"best         leaves out {n_nc} not_converged points: {NOT_CONVERGED_WHY}")
        elif n_nc:
            out.append(f"best         includes {n_nc} not_converged points (--include-unconverged)")
        for substrate, sub in valid.groupby("substrate", sort=False):
            best = sub.loc[sub["speed_mm_s"].idxmax()]
            omega = (
                f" at omega {best['omega_rad_s']:g} rad/s" if t["omega_rad_s"].nunique() > 1 else ""
            )
            out.append(
                f"best         {substrate}: {best['combination']}{omega} "
                f"{best['speed_mm_s']:.2f} mm/s"
            )
        failed = t[t["status"] == "failed"]
        for _, row in failed.head(5).iterrows():
            out.append(
                f"failed       point {row['point']} {row['substrate']} {row['combination']}: "
                f"{row['message']}"
            )
    else:
        n = len(list((run / "points").glob("*.json")))
        out.append(f"sweep        unfinished: {n} points stored; re-run its command to resume")
    return out
