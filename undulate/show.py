"""``undulate show RUN_DIR``: what a folder is, from its ``manifest.json``.

Every kind of folder undulate writes is described (simulate, each sweep kind, characterize,
calibrate, optimize, sensitivity, robustness, reproduce, report, trial, compare, and what reach
and animate added): the
manifest says the kind, the command, the versions, the physics digest, the status and the
inputs; the kind's own files give its result. A folder written before manifests is recognised
by its files (:func:`undulate.storage.legacy_kind`). A finished folder is described as
finished; an interrupted one says how to resume. A missing path, a file, an empty or unrelated
folder, a damaged manifest or a result file that does not parse is a
:class:`~undulate.errors.StorageError`: one line, exit status 2.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from undulate import storage
from undulate.characterize import BENCH_TESTS
from undulate.characterize.workflow import show_number as _num
from undulate.characterize.workflow import show_pm as _pm
from undulate.config.limits import MAX_DOCUMENT_BYTES
from undulate.config.loader import parse_yaml, read_text
from undulate.errors import StorageError
from undulate.paths import display_path
from undulate.report.reproduce import RECORD
from undulate.sweeps.cache import RunCache
from undulate.sweeps.tables import UNSETTLED_NOTE, lead, used_runs

MAX_RUN_FILE = 64 * 1024 * 1024  # a summary or fit.json is KBs; the largest provenance some MB
SIMULATE_FILES = ("summary.json", "config.resolved.yaml", "trajectory.parquet")
SWEEP_FILES = ("points.parquet", "points", "sweep.resolved.yaml")


def describe_run(run_dir: str | Path) -> str:
    """A one-screen description of a folder undulate wrote (a sweep's best points are the
    fastest finished ones, said to be undecided where the error bounds leave them open)."""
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
    manifest = storage.read_manifest(run)
    if manifest is not None:
        lines = _manifest_lines(run, manifest)
        finished = manifest.status == "finished"
        if finished:
            _check_listed_files(run, manifest)
        lines += _BODIES[_family(manifest.kind)](run, finished)
        lines += _addition_lines(run, manifest)
    else:
        lines = _describe_legacy(run, names)
    files = [p.name + ("/" if p.is_dir() else "") for p in entries if not p.name.startswith(".")]
    lines.append("files        " + ", ".join(files))
    return "\n".join(lines)


def _check_listed_files(run: Path, m: Any) -> None:
    """A finished folder holds every file its manifest lists (else it is damaged)."""
    missing = [f for f in m.files if not (run / f).exists()]
    if missing:
        more = f" and {len(missing) - 1} more" if len(missing) > 1 else ""
        raise StorageError(
            f"{display_path(run)} is damaged: its manifest says finished but {missing[0]}{more} "
            "is missing; run its command again"
        )


def _family(kind: str) -> str:
    return "sweep" if kind.startswith("sweep") else kind


_STATUS = {
    "finished": "finished",
    "running": "running, or killed while running (no later word): re-run its command to resume",
    "interrupted": "interrupted: re-run its command to resume",
    "failed": "failed",
}


def _manifest_lines(run: Path, m: Any) -> list[str]:
    """What the manifest says: kind and status, command, versions and physics, inputs."""
    status = _STATUS[m.status] + (f": {m.message}" if m.message else "")
    lines = [
        f"folder       {display_path(run)}",
        f"kind         {m.kind} ({status})",
        f"command      {' '.join(m.command) if m.command else '(library call)'}",
        f"made         {m.started} -> {m.updated}  undulate {m.undulate_version}",
    ]
    current = storage.physics_digest()
    physics = f"physics      {m.physics_digest}"
    if m.physics_digest != current:
        physics += f" (this undulate's physics is {current}: the results predate a change)"
    lines.append(physics)
    for item in m.inputs:
        where = f" {display_path(Path(item.path))}" if item.path else ""
        lines.append(f"input        {item.role}{where} (sha256 {item.sha256[:12]})")
    return lines


def _addition_lines(run: Path, m: Any) -> list[str]:
    """What ``reach`` and ``animate`` added to the folder."""
    lines = []
    for name, add in sorted(m.additions.items()):
        present = [f for f in add.files if (run / f).is_file()]
        lines.append(f"added        by {name} ({add.updated}): {', '.join(present) or 'removed'}")
        if name == "reach" and (run / "reach.txt").is_file():
            first = _read_text(run / "reach.txt").strip().splitlines()[:1]
            lines += [f"reach        {line}" for line in first]
    return lines


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")[:100_000]
    except (OSError, UnicodeDecodeError) as exc:
        raise StorageError(f"{display_path(path)} cannot be read ({exc})") from None


def _describe_legacy(run: Path, names: set[str]) -> list[str]:
    """A folder written before manifests, described as before from its files."""
    kind = storage.legacy_kind(run)
    if kind is None:
        raise StorageError(
            f"{display_path(run)} is not an undulate run folder (it has no manifest.json and "
            "none of the files undulate writes)"
        )
    if kind == "characterize":
        return _describe_fit(run)
    if _family(kind.rstrip("?")) in ("simulate", "sweep", "points"):
        return _describe_run_folder(run, names)
    lines = [
        f"folder       {display_path(run)}",
        f"kind         {kind} (written before manifests: its status is not recorded)",
    ]
    return lines + _BODIES[kind](run, None)


def _result(run: Path, name: str, finished: bool | None) -> dict[str, Any] | None:
    """The JSON result file of a folder: required once it is finished (missing: damaged),
    None while it is not written yet."""
    path = run / name
    if path.is_file():
        return _read_json(path)
    if finished:
        raise StorageError(
            f"{display_path(run)} is damaged: its manifest says finished but {name} is missing"
        )
    return None


def _not_yet(what: str) -> list[str]:
    return [f"result       none yet ({what} is not written)"]


_Body = Callable[[Path, bool | None], list[str]]


def _reads(
    name: str,
    what: str,
    errors: tuple[type[Exception], ...],
    pending: Callable[[Path], list[str]] | None = None,
) -> Callable[[Callable[[Path, dict[str, Any]], list[str]]], _Body]:
    """A kind's body over its JSON result ``name``: none yet (``pending``'s lines, or
    :func:`_not_yet`) until it is written, else the decorated function's lines of it; a
    result that lacks what they read (``errors``) is not ``what``, a StorageError."""

    def wrap(lines_of: Callable[[Path, dict[str, Any]], list[str]]) -> _Body:
        @functools.wraps(lines_of)
        def body(run: Path, finished: bool | None) -> list[str]:
            doc = _result(run, name, finished)
            if doc is None:
                return pending(run) if pending else _not_yet(name)
            try:
                return lines_of(run, doc)
            except errors as exc:
                raise StorageError(
                    f"{display_path(run / name)} is not {what} (bad or missing {exc})"
                ) from None

        return body

    return wrap


def _body_simulate(run: Path, finished: bool | None) -> list[str]:
    if _result(run, "summary.json", finished) is None:
        return _not_yet("summary.json")
    prov = _read_json(run / "provenance.json") if (run / "provenance.json").is_file() else {}
    return _describe_simulation(run, prov)


def _body_sweep(run: Path, finished: bool | None) -> list[str]:
    if finished and not (run / "points.parquet").is_file():
        raise StorageError(
            f"{display_path(run)} is damaged: its manifest says finished but points.parquet "
            "is missing"
        )
    try:
        return _describe_sweep(run)
    except (OSError, ValueError, KeyError) as exc:  # pyarrow's errors are ValueErrors
        raise StorageError(
            f"{display_path(run / 'points.parquet')} cannot be read: "
            f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
        ) from None


def _body_characterize(run: Path, finished: bool | None) -> list[str]:
    if _result(run, "fit.json", finished) is None:
        return _not_yet("fit.json")
    lines = _describe_fit(run)
    return [lines[1], *lines[4:]]  # its folder, command and made lines are the manifest's


@_reads("fit.json", "a calibrate fit", (KeyError, IndexError, TypeError))
def _body_calibrate(run: Path, fit: dict[str, Any]) -> list[str]:
    alternatives = fit["alternatives"]
    best = alternatives[fit["best"]]
    lines = [
        f"calibrated   {best['label']} (best of {len(alternatives)} by {fit['best_by']}): "
        f"chi2 {_num(best['chi2'], '.4g')} over {best['n_residuals']} residuals, "
        f"{best['n_parameters']} parameters"
    ]
    for p in best["parameters"]:
        se = _num(p.get("standard_error"), ".2g")
        lines.append(
            f"parameter    {p['name']} = {_num(p['estimate'])}"
            + (f" ± {se}" if se != "n/a" else "")
            + f" ({p.get('label') or 'no label'})"
        )
    lines.append(
        f"runs         {fit['n_runs_requested']} requested, {fit['n_points_stored']} stored"
    )
    written = sorted(p.relative_to(run).as_posix() for p in run.glob("configs/*/*.yaml"))
    lines.append(f"wrote        {', '.join(written) if written else '(no calibrated file)'}")
    return lines


def _optimize_pending(run: Path) -> list[str]:
    trials = "trials.parquet" if (run / "trials.parquet").is_file() else "no trials yet"
    return [f"result       none yet (best.json is not written; {trials})"]


@_reads("best.json", "an optimize result", (KeyError, TypeError, AttributeError), _optimize_pending)
def _body_optimize(run: Path, best: dict[str, Any]) -> list[str]:
    lines = [
        f"optimize     {best['objective']}: {best['n_evaluations']} evaluations in "
        f"{best['n_generations']} generations (seed {best['seed']}, population "
        f"{best['popsize']})"
    ]
    items = [*best["optima"], *([best["snapped"]] if best.get("snapped") else [])]
    for item in items[:6]:
        values = ", ".join(
            f"{k}={_num(v) if isinstance(v, float) else v}" for k, v in item["values"].items()
        )
        lines.append(
            f"optimum      {item.get('name', 'snapped to materials')}: {values}; "
            f"{_num(item.get('speed_mm_s'), '.3f')} mm/s, cost of transport "
            f"{_num(item.get('cost_of_transport'), '.3g')}"
        )
    return lines


@_reads("sensitivity.json", "a sensitivity result", (KeyError, TypeError))
def _body_sensitivity(run: Path, doc: dict[str, Any]) -> list[str]:
    lines = [
        f"sensitivity  {doc['method']}: {doc['n_runs']} runs ({doc['samples']} samples, "
        f"seed {doc['seed']}) of {len(doc['variables'])} inputs"
    ]
    for output in doc["outputs"]:
        rows = sorted((r for r in doc["indices"] if r["output"] == output), key=lambda r: r["rank"])
        ranked = ", ".join(r["parameter"] for r in rows[:3])
        lines.append(
            f"ranking      {output}: {ranked or 'not computed (see notes)'}"
            + (" ..." if len(rows) > 3 else "")
        )
    lines += [f"note         {n}" for n in doc["notes"]]
    return lines


@_reads("robustness.json", "a robustness result", (KeyError, TypeError, ValueError))
def _body_robustness(run: Path, doc: dict[str, Any]) -> list[str]:
    lines = [
        f"robustness   {doc['n_samples']} samples ({doc['design']}, seed {doc['seed']}; "
        f"{doc['n_frequency_samples']} for the frequency studies), {doc['n_runs']} runs, "
        f"{len(doc['dimensions'])} parameters and choices",
        f"priors       {doc['priors']}",
    ]
    for c in doc["claims"]:
        if not c["n_samples"]:
            lines.append(f"claim        {c['claim']}: not judged (no sample ran its study)")
            continue
        lines.append(
            f"claim        {c['claim']}: holds in {100 * c['share_holds']:.0f} % "
            f"[{100 * c['share_low']:.0f}, {100 * c['share_high']:.0f}] of "
            f"{c['n_samples']}; decided by {c['decided_by'] or '-'}"
        )
    lines += [f"note         {n}" for n in doc["notes"]]
    return lines


@_reads(RECORD, "a reproduce record", (KeyError, TypeError, AttributeError))
def _body_reproduce(run: Path, doc: dict[str, Any]) -> list[str]:
    lines = [f"reproduce    {len(doc['studies'])} studies of {doc['paper']}"]
    for st in doc["studies"]:
        counts = ", ".join(f"{n} {k}" for k, n in st["statuses"].items() if n)
        lines.append(
            f"study        {st['id']} ({st['kind']}): {st['n_points']} points ({counts}); "
            f"computed {st['n_computed']}, reused {st['n_reused']}"
        )
    return lines


@_reads("claims.json", "a report's claims", (KeyError, TypeError, AttributeError))
def _body_report(run: Path, doc: dict[str, Any]) -> list[str]:
    s = doc["summary"]
    lines = [
        f"report       {doc['paper']}: {s['n_claims']} claims, {s['n_hold']} hold, "
        f"{s['n_fail']} fail, {s['n_no_data']} without data"
    ]
    lines += [
        f"fails        {c['id']}: {c.get('statement', '')}".rstrip(": ")
        for c in doc["claims"]
        if c.get("holds") is False
    ][:5]
    return lines


@_reads("summary.json", "a trial summary", (KeyError, TypeError))
def _body_trial(run: Path, summary: dict[str, Any]) -> list[str]:
    prov = _read_json(run / "provenance.json") if (run / "provenance.json").is_file() else {}
    c, m = summary["cleaning"], summary["metrics"]
    markers = ", ".join(f"{k['name']} ({k['place']})" for k in summary["markers"])
    amplitudes = ", ".join(
        f"{k} {_pm(m[f'amplitude_{k}_mm'], m[f'amplitude_{k}_se_mm'], '.3g')}"
        for k in m["marker_places"]
    )
    lines = [
        f"trial        {prov.get('source_file', 'unknown export')} ({c['format']} export, "
        f"sha256 {str(prov.get('source_sha256'))[:12]})",
        f"markers      {len(summary['markers'])} tail to head: {markers}",
        f"frames       {c['n_frames']} at {_num(c['frame_rate_hz'])} Hz "
        f"({c['frame_rate_source']}); {c['n_points_filled']} points filled",
        f"speed        {_pm(m['speed_mm_s'], m['speed_se_mm_s'])} mm/s over "
        f"{m['n_periods']} periods of {_num(m['period_s'])} s",
        f"stride       {_pm(m['stride_length_mm'], m['stride_length_se_mm'])} mm, Froude "
        f"{_pm(m['froude'], m['froude_se'])}",
        f"amplitudes   {amplitudes} mm",
    ]
    return lines


@_reads("compare.json", "a comparison", (KeyError, TypeError))
def _body_compare(run: Path, doc: dict[str, Any]) -> list[str]:
    rows = sorted(
        (r for r in doc["rows"] if isinstance(r["z"], (int, float))),
        key=lambda r: -abs(r["z"]),
    )
    lines = [f"compares     trial {doc['trial_dir']} with run {doc['run_dir']}"]
    lines += [
        f"largest |z|  {r['metric']}: trial {_pm(r['trial'], r['trial_se'])}, run "
        f"{_pm(r['run'], r['run_se'])}, z {_num(r['z'], '.1f')}"
        for r in rows[:3]
    ]
    lines += [f"note         {n}" for n in doc["notes"]]
    return lines


_BODIES = {
    "simulate": _body_simulate,
    "sweep": _body_sweep,
    "characterize": _body_characterize,
    "calibrate": _body_calibrate,
    "optimize": _body_optimize,
    "sensitivity": _body_sensitivity,
    "robustness": _body_robustness,
    "reproduce": _body_reproduce,
    "report": _body_report,
    "trial": _body_trial,
    "compare": _body_compare,
}


def _describe_run_folder(run: Path, names: set[str]) -> list[str]:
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
            lines += _describe_sweep(run)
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


def _run_text(path: Path, what: str, max_bytes: int) -> str:
    """A run folder's text file through the shared reader (a regular file, bounded, UTF-8);
    anything else is ``<file> is corrupt (<why>)``."""
    try:
        return read_text(path, what, max_bytes=max_bytes, error=StorageError)
    except StorageError as exc:
        why = str(exc).replace(f"{path}: ", "")
        raise StorageError(f"{display_path(path)} is corrupt ({why})") from None


def _read_json(path: Path) -> dict[str, Any]:
    """A JSON object from ``path``, or a one-line StorageError saying why not."""
    shown = display_path(path)
    try:
        data = json.loads(_run_text(path, "run file", MAX_RUN_FILE))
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


def _periods(protocol: dict) -> str:
    """The run length a resolved protocol asks for."""
    if protocol.get("stop") == "converged":
        return (
            f"until settled ({protocol['min_periods']}-{protocol['max_periods']} periods, "
            f"at most {protocol['max_time_s']:g} s)"
        )
    return f"{protocol['n_periods']} periods"


def _describe_experiment(cfg_path: Path) -> str:

    shown = display_path(cfg_path)
    try:
        c = parse_yaml(_run_text(cfg_path, "run config", MAX_DOCUMENT_BYTES))
    except yaml.YAMLError as exc:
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
            f"{_periods(c['protocol'])}"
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

    test = BENCH_TESTS.get(kind) if isinstance(kind, str) else None
    if test is None:
        raise StorageError(f"{display_path(run / 'fit.json')} is corrupt (unknown kind {kind!r})")
    lines.append(f"result       {test.result_line(fit)}")
    written = sorted(p.name for p in run.glob("*.yaml"))
    lines.append(f"wrote        {', '.join(written) if written else '(no YAML: removed?)'}")
    return lines


def _describe_sweep(run: Path) -> list[str]:

    out = []
    if (run / "points.parquet").is_file():
        t = pd.read_parquet(run / "points.parquet")
        counts = t["status"].value_counts().to_dict()
        out.append(
            f"sweep        {len(t)} points over {t['substrate'].nunique()} substrate(s): "
            + ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
        )
        n_nc = int((t["status"] == "not_converged").sum())
        if n_nc:
            out.append(f"best         uses {n_nc} not_converged points: {UNSETTLED_NOTE}")
        for substrate, sub in used_runs(t).groupby("substrate", sort=False):
            best, ahead = sub.iloc[0], lead(sub)
            omega = (
                f" at omega {best['omega_rad_s']:g} rad/s" if t["omega_rad_s"].nunique() > 1 else ""
            )
            open_ = (
                ""
                if ahead.decided
                else f" (not decided: {ahead.rival['combination']} may be as fast)"
            )
            out.append(
                f"best         {substrate}: {best['combination']}{omega} "
                f"{best['speed_mm_s']:.2f} mm/s{open_}"
            )
        failed = t[t["status"] == "failed"]
        for _, row in failed.head(5).iterrows():
            out.append(
                f"failed       point {row['point']} {row['substrate']} {row['combination']}: "
                f"{row['message']}"
            )
    else:
        n = RunCache(run / "points").count()
        out.append(f"sweep        unfinished: {n} points stored; re-run its command to resume")
    return out
