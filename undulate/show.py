"""``undulate show RUN_DIR``: what a run folder is, from its own files.

Three kinds of folder are described: a simulate run (complete once its ``provenance.json``, the
last file written, exists), a sweep (finished or resumable) and a ``characterize`` fit (its
``fit.json``). Anything else (a missing path, a file, an empty or unrelated folder, a file that
does not parse) is a :class:`~undulate.errors.StorageError`: one line, exit status 2.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from undulate.characterize.workflow import show_number as _num
from undulate.errors import StorageError
from undulate.paths import display_path

SIMULATE_FILES = ("summary.json", "config.resolved.yaml", "trajectory.parquet")
SWEEP_FILES = ("points.parquet", "points", "sweep.resolved.yaml")


def describe_run(run_dir: str | Path, include_unconverged: bool = False) -> str:
    """A one-screen description of a simulate, sweep or characterize folder (a sweep's best
    points are converged ones unless ``include_unconverged``)."""
    run = Path(run_dir)
    shown = display_path(run)
    if not run.exists():
        raise StorageError(f"{shown} does not exist")
    if not run.is_dir():
        raise StorageError(f"{shown} is a file, not a run folder")
    try:
        entries = sorted(run.iterdir())
    except OSError as exc:
        raise StorageError(f"{shown} cannot be read: {exc.strerror or exc}") from None
    names = {p.name for p in entries}
    if not [n for n in names if not n.startswith(".")]:
        raise StorageError(f"{shown} is empty: not an undulate run folder")
    if "fit.json" in names:
        lines = _describe_fit(run)
    elif names & {*SIMULATE_FILES, *SWEEP_FILES, "provenance.json"}:
        lines = _describe_run_folder(run, names, include_unconverged)
    else:
        raise StorageError(
            f"{shown} is not an undulate run folder (it has no provenance.json, summary.json, "
            "points.parquet, points/ or fit.json)"
        )
    files = [p.name + ("/" if p.is_dir() else "") for p in entries if not p.name.startswith(".")]
    lines.append("files        " + ", ".join(files))
    return "\n".join(lines)


def _describe_run_folder(run: Path, names: set[str], include_unconverged: bool) -> list[str]:
    is_sweep = bool(names & set(SWEEP_FILES))
    prov = _read_json(run / "provenance.json") if "provenance.json" in names else {}
    lines = [f"run folder   {display_path(run)}"]
    if prov:
        lines += [
            f"command      {' '.join(map(str, prov.get('command') or [])) or '(library call)'}",
            f"made         {prov.get('started')} -> {prov.get('finished')}  "
            f"undulate {prov.get('undulate_version')}"
            f"  git {prov.get('git_commit') or 'unknown'}",
            f"config hash  {prov.get('config_hash')}  integrator {prov.get('integrator')}",
        ]
    elif is_sweep:
        lines.append(
            "provenance   missing (the sweep did not finish; re-run its command to resume)"
        )
    else:
        lines.append(
            "provenance   missing: INCOMPLETE run (it was killed or failed before its last file); "
            "its other files may be partial; run it again with --overwrite"
        )
    if is_sweep:
        try:
            lines += _describe_sweep(run, include_unconverged)
        except (OSError, ValueError, KeyError) as exc:  # pyarrow's errors are ValueErrors
            raise StorageError(
                f"{display_path(run / 'points.parquet')} cannot be read: "
                f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
            ) from None
    elif "summary.json" in names:
        lines += _describe_simulation(run, prov)
    else:
        lines.append("status       no summary.json: the run has no results")
    return lines


def _read_json(path: Path) -> dict[str, Any]:
    """A JSON object from ``path``, or a one-line StorageError saying why not."""
    shown = display_path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise StorageError(f"{shown} cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise StorageError(f"{shown} is corrupt (not UTF-8 text)") from None
    except json.JSONDecodeError as exc:
        raise StorageError(f"{shown} is corrupt (not JSON: {exc})") from None
    if not isinstance(data, dict):
        raise StorageError(f"{shown} is corrupt (a JSON {type(data).__name__}, not an object)")
    return data


def _describe_simulation(run: Path, prov: dict[str, Any]) -> list[str]:
    summary = _read_json(run / "summary.json")
    m = summary.get("metrics")
    if not isinstance(m, dict):
        raise StorageError(f"{display_path(run / 'summary.json')} is corrupt (no 'metrics' object)")
    if prov and summary.get("config_hash") != prov.get("config_hash"):
        raise StorageError(
            f"{display_path(run)} mixes two runs: summary.json has config hash "
            f"{str(summary.get('config_hash'))[:12]}, provenance.json "
            f"{str(prov.get('config_hash'))[:12]}; run it again with --overwrite"
        )
    out = []
    cfg_path = run / "config.resolved.yaml"
    if cfg_path.is_file():
        out.append(_describe_experiment(cfg_path))
    out.append(
        f"status       {summary.get('status', 'n/a')}  "
        f"(per-period change {_num(m.get('convergence_rel_change'), '.2e')})"
    )
    out.append(
        f"speed        {_num(m.get('speed_mm_s'), '.3f')} mm/s, tail amplitude "
        f"{_num(m.get('tail_amplitude_mm'), '.2f')} mm, Froude {_num(m.get('froude'), '.4f')}"
    )
    return out


def _describe_experiment(cfg_path: Path) -> str:
    import yaml

    shown = display_path(cfg_path)
    try:
        c = yaml.safe_load(cfg_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise StorageError(f"{shown} is corrupt ({reason})") from None
    try:
        joints = ", ".join(
            f"{j['name']} ({j['stiffness_N_m_per_rad']} N m/rad)" for j in c["joints"]
        )
        servo = c["actuation"].get("servo")  # absent: the ideal servo
        servo_text = f", {servo['model']} servo" if isinstance(servo, dict) else ""
        return (
            f"experiment   substrate {c['substrate']['name']}; joints tail->head {joints}; "
            f"{c['actuation']['mode']} drive A = {c['actuation']['amplitude_rad']:.4f} rad, "
            f"omega = {c['actuation']['omega_rad_s']} rad/s{servo_text}; "
            f"{c['protocol']['n_periods']} periods"
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise StorageError(
            f"{shown} is not a resolved undulate config (bad or missing {exc})"
        ) from None


def _describe_fit(run: Path) -> list[str]:
    """A characterize folder: what was fitted, from what data, with which result."""
    fit = _read_json(run / "fit.json")
    kind = fit.get("kind")
    data = fit.get("data_file")
    lines = [
        f"fit folder   {display_path(run)}",
        f"fit          {kind} from {display_path(data) if data else 'unknown data'}"
        f" (sha256 {str(fit.get('data_sha256'))[:12]})",
        f"command      {fit.get('created_by') or 'unknown'}",
        f"made         {fit.get('created')}  undulate "
        f"{(fit.get('versions') or {}).get('undulate')}  git {fit.get('git_commit') or 'unknown'}",
    ]
    from undulate.characterize import BENCH_TESTS

    test = BENCH_TESTS.get(kind) if isinstance(kind, str) else None
    if test is None:
        raise StorageError(f"{display_path(run / 'fit.json')} is corrupt (unknown kind {kind!r})")
    lines.append(f"result       {test.result_line(fit)}")
    written = sorted(p.name for p in run.glob("*.yaml"))
    lines.append(f"wrote        {', '.join(written) if written else '(no YAML: removed?)'}")
    return lines


def _describe_sweep(run: Path, include_unconverged: bool = False) -> list[str]:
    import pandas as pd

    from undulate.sweeps.tables import NOT_CONVERGED_WHY, used_statuses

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
        from undulate.sweeps.cache import RunCache

        n = RunCache(run / "points").count()
        out.append(f"sweep        unfinished: {n} points stored; re-run its command to resume")
    return out
