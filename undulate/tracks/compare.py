"""A trial against a simulated run, and trial sets: the library behind ``undulate compare`` and
``undulate track metrics``.

Both sides go through :func:`undulate.tracks.metrics.measure`: the run is measured at the
trial's marker places (its own trajectory columns at the same places), over its averaging
window (the last ``n_avg`` periods) at its drive period; the trial over its whole periods. Each
difference ``trial - run`` carries the standard error ``sqrt(se_trial^2 + se_run^2)``.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from undulate import config as cfg
from undulate import storage
from undulate.config.limits import MAX_TRIALS_PER_OBSERVATION
from undulate.config.loading import load_config
from undulate.errors import DataError
from undulate.paths import display_path
from undulate.plots.tracks import plot_compare
from undulate.provenance import describe, now_iso
from undulate.tracks.metrics import (
    MarkerSet,
    TrackMetrics,
    combine,
    marker_set_from_frame,
    measure,
    substrate_mu_n_max,
    window,
)
from undulate.tracks.schema import TrackSpec, key_arc_length_m

RESULTS_ROOT = Path("results")


@dataclass(frozen=True)
class Trial:
    folder: Path
    markers: MarkerSet
    spec: Any  # TrackSpec
    summary: dict[str, Any]


def _read_json(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise DataError(f"cannot read {display_path(path)}: {exc}") from None


def _read_frame(path: Path) -> pd.DataFrame:
    try:
        return pd.read_parquet(path)
    except Exception as exc:  # pyarrow raises several kinds for a damaged file
        raise DataError(f"cannot read {display_path(path)}: {exc}") from None


def load_trial(folder: Path) -> Trial:
    """A finished trial folder (``provenance.json`` of kind ``trial``)."""
    folder = Path(folder)
    manifest = storage.read_manifest(folder)  # damaged: one line
    if manifest is not None and manifest.kind != "trial":
        article = "an" if manifest.kind[0] in "aeiou" else "a"
        raise DataError(
            f"{display_path(folder)} is {article} {manifest.kind} folder, not a trial folder "
            "(make one with undulate track import)"
        )
    if manifest is not None and manifest.status != "finished":
        raise DataError(
            f"{display_path(folder)} is not a finished trial folder (its manifest says "
            f"{manifest.status}); import the trial again"
        )
    prov = folder / "provenance.json"
    if not prov.is_file() or _read_json(prov).get("kind") != "trial":
        raise DataError(
            f"{display_path(folder)} is not a trial folder (no provenance.json of kind trial; "
            "make one with undulate track import)"
        )
    summary = _read_json(folder / "summary.json")
    spec = load_config(TrackSpec, folder / "trial.yaml")
    places = summary.get("markers", [])
    keys = tuple(m["place"] for m in places)
    arcs = tuple(float(m["arc_length_m"]) for m in places)
    markers = marker_set_from_frame(
        _read_frame(folder / "trajectory.parquet"),
        keys,
        arcs,
        spec.body.masses_kg(),
        float(sum(spec.body.lengths_m())),
    )
    return Trial(folder=folder, markers=markers, spec=spec, summary=summary)


def measure_loaded_trial(trial: Trial, mu_n_max: float | None = None) -> TrackMetrics:
    spec = trial.spec
    if spec.substrate is not None:
        mu_n_max = substrate_mu_n_max(spec.substrate, trial.markers)
    return measure(
        trial.markers,
        period_s=spec.drive_period_s,
        skip_periods=spec.skip_periods,
        mu_n_max=mu_n_max,
        gravity_m_s2=spec.gravity_m_s2,
    )


def trial_set_report(folders: list[Path]) -> str:
    """Every trial's metrics, then their mean and standard error across trials."""
    measured = [(f, measure_loaded_trial(load_trial(f))) for f in folders]
    lines: list[str] = []
    for folder, m in measured:
        lines += [f"trial            {display_path(folder)}", *m.report_lines(), ""]
    if len(measured) > 1:
        keys = {m.keys for _, m in measured}
        if len(keys) > 1:
            raise DataError("the trials have markers at different places; they are not one set")
        mean = combine([m.flat() for _, m in measured])
        lines.append(f"mean of {len(measured)} trials (standard error across trials)")
        for name in ("speed_mm_s", "stride_length_mm", "froude", "phase_lag_rad"):
            if name in mean:
                e = mean[name]
                lines.append(f"  {name:<22} {e.value:10.4g} +- {e.se:.2g}")
        amps = [mean[k] for k in mean if k.startswith("amplitude_")]
        lines.append(
            "  amplitudes_mm          " + ", ".join(f"{a.value:.2f} +- {a.se:.2g}" for a in amps)
        )
    return "\n".join(lines).rstrip()


@dataclass(frozen=True)
class RunMarkers:
    folder: Path
    markers: MarkerSet
    experiment: Any
    period_s: float


def load_run(folder: Path, keys: tuple[str, ...], arcs_from_body: bool = True) -> RunMarkers:
    """A simulate run folder's paths at the places ``keys``."""
    folder = Path(folder)
    if not (folder / "provenance.json").is_file() or not (folder / "trajectory.parquet").is_file():
        raise DataError(
            f"{display_path(folder)} is not a finished simulate run folder (no provenance.json "
            "or trajectory.parquet)"
        )
    experiment = cfg.load_config(cfg.Experiment, folder / "config.resolved.yaml")
    lengths = experiment.body.lengths_m()
    bad = [k for k in keys if int(k[1:]) > len(lengths)]  # c1..cN, p0..pN
    if bad:
        raise DataError(
            f"the run's body has {len(lengths)} links; the trial has a marker at {bad[0]}"
        )
    markers = marker_set_from_frame(
        _read_frame(folder / "trajectory.parquet"),
        keys,
        tuple(key_arc_length_m(k, lengths) for k in keys),
        experiment.body.masses_kg(),
        float(sum(lengths)),
    )
    return RunMarkers(folder, markers, experiment, 2.0 * math.pi / experiment.actuation.omega_rad_s)


def measure_run(run: RunMarkers) -> TrackMetrics:
    proto = run.experiment.protocol
    return measure(
        run.markers,
        period_s=run.period_s,
        last_periods=proto.n_avg,
        samples_per_period=proto.samples_per_period,
        mu_n_max=substrate_mu_n_max(run.experiment.substrate, run.markers),
        gravity_m_s2=run.experiment.gravity_m_s2,
    )


@dataclass(frozen=True)
class Comparison:
    out_dir: Path
    rows: pd.DataFrame
    trial: TrackMetrics
    run: TrackMetrics
    figure: Path
    notes: list[str]

    def report(self) -> str:
        lines = [f"{'metric':<24} {'trial':>18} {'run':>18} {'trial - run':>20} {'z':>6}"]
        for r in self.rows.itertuples():
            lines.append(
                f"{r.metric:<24} {r.trial:>9.4g} +- {r.trial_se:<6.2g}{r.run:>9.4g} +- "
                f"{r.run_se:<6.2g}{r.difference:>10.3g} +- {r.difference_se:<7.2g}{r.z:>6.1f}"
            )
        lines += [f"note             {n}" for n in self.notes]
        lines += [
            f"figure           {display_path(self.figure)}",
            f"files            {display_path(self.out_dir)}",
        ]
        return "\n".join(lines)


COMPARED = (
    "speed_mm_s",
    "net_speed_mm_s",
    "stride_length_mm",
    "froude",
    "phase_lag_rad",
    "body_wavelength_mm",
    "waves_on_body",
)


def difference_rows(trial: TrackMetrics, run: TrackMetrics) -> pd.DataFrame:
    """One row per compared metric: values, standard errors, difference and z = diff / se."""
    ft, fr = trial.flat(), run.flat()
    names = [*COMPARED, *(f"amplitude_{k}_mm" for k in trial.keys)]
    rows = []
    for name in names:
        base = name.replace("_mm_s", "").replace("_mm", "").replace("_rad", "")
        unit = name[len(base) :]
        t, r = ft[name], fr[name]
        t_se = ft.get(f"{base}_se{unit}", math.nan)
        r_se = fr.get(f"{base}_se{unit}", math.nan)
        se = math.hypot(t_se if math.isfinite(t_se) else 0.0, r_se if math.isfinite(r_se) else 0.0)
        diff = t - r
        rows.append(
            {
                "metric": name,
                "trial": t,
                "trial_se": t_se,
                "run": r,
                "run_se": r_se,
                "difference": diff,
                "difference_se": se,
                "relative_difference_pct": 100.0 * diff / r if r else math.nan,
                "z": diff / se if se > 0 else math.nan,
            }
        )
    return pd.DataFrame(rows)


def compare_trial_run(
    *, trial_dir: Path, run_dir: Path, out_dir: Path | None = None, command: list[str] | None = None
) -> Comparison:
    """Measure a trial and a run alike, write ``compare.json``, ``compare.csv`` and
    ``compare.png``, then the folder's manifest last. The folder is checked before any work (a
    new or empty folder, or a compare folder, whose files a re-run replaces)."""
    started = now_iso()
    if out_dir is not None:  # before any work
        storage.check_folder(out_dir, kind="compare", what="compare folder")
    trial = load_trial(trial_dir)
    run = load_run(run_dir, trial.markers.keys)
    notes: list[str] = []
    mu_run = substrate_mu_n_max(run.experiment.substrate, run.markers)
    if trial.spec.substrate is None:
        notes.append("the trial names no substrate: its Froude number uses the run's mu_n,max")
    if trial.spec.body.lengths_m() != run.experiment.body.lengths_m():
        notes.append("the trial's body lengths differ from the run's")
    m_trial = measure_loaded_trial(trial, mu_n_max=mu_run)
    m_run = measure_run(run)
    rows = difference_rows(m_trial, m_run)

    out = (
        Path(out_dir)
        if out_dir
        else storage.new_run_dir(
            RESULTS_ROOT, "compare", storage.content_sha256([str(trial_dir), str(run_dir)])
        )
    )
    claim = storage.claim_folder(
        out,
        kind="compare",
        what="compare folder",
        command=command,
        inputs=[
            storage.file_input("trial trajectory", Path(trial_dir) / "trajectory.parquet"),
            storage.file_input("run trajectory", Path(run_dir) / "trajectory.parquet"),
        ],
    )
    windows = {}
    for name, markers, m in (("run", run.markers, m_run), ("trial", trial.markers, m_trial)):
        t, xy, com = window(
            markers,
            m.period_s,
            last_periods=m.n_periods,
            samples_per_period=m.samples_per_period,
        )
        windows[name] = (t, xy, com, head_phase(t, xy, com, m.period_s))
    plot_compare(
        out / "compare.png",
        windows=windows,
        keys=trial.markers.keys,
        trial_metrics=m_trial,
        run_metrics=m_run,
        rows=rows,
        title=(
            f"experiment {m_trial.scalars['speed_mm_s'].value:.2f} mm/s (period "
            f"{m_trial.period_s:.3f} s, {m_trial.n_periods} periods) vs model "
            f"{m_run.scalars['speed_mm_s'].value:.2f} mm/s on {run.experiment.substrate.name}"
        ),
    )
    written = [
        out / "compare.png",
        storage.write_text(out / "compare.csv", rows.to_csv(index=False)),
        storage.write_json(
            out / "compare.json",
            {
                "trial_dir": str(trial_dir),
                "run_dir": str(run_dir),
                "rows": rows.to_dict(orient="records"),
                "trial_metrics": m_trial.as_dict(),
                "run_metrics": m_run.as_dict(),
                "notes": notes,
            },
        ),
        storage.write_json(
            out / "provenance.json",
            describe(command=list(command or []), started=started, kind="compare"),
        ),
    ]
    claim.finish(written)  # the last file
    return Comparison(out, rows, m_trial, m_run, out / "compare.png", notes)


def head_phase(t: np.ndarray, xy: np.ndarray, com: np.ndarray, period_s: float) -> float:
    """Phase ``psi`` of the head's lateral motion about the centre of mass, ~ cos(w t + psi)."""
    disp = com[-1] - com[0]
    along = disp / max(float(np.hypot(*disp)), 1e-12)  # a body at rest: any axis
    lateral = (xy[:, -1] - com) @ np.array([-along[1], along[0]])
    c = np.sum((lateral - lateral.mean()) * np.exp(-1j * 2.0 * math.pi / period_s * t))
    return float(np.angle(c))


# Metrics of a trial set that mean the same as a run's summary column (docs/model.md §7): the
# observations a targets file may use. Body-wave lags are left out: a trial measures them on
# marker chords, a run's summary on its joint angles.
OBSERVABLE = {"stride_length_mm": "stride_length_mm", "froude": "froude"}
# The metrics a set of trials gives as observations (kind: trial's metrics:), by their run
# column; "amplitudes" stands for the amplitude of every link-centre marker.
TRIAL_METRICS = ("speed_mm_s", "stride_length_mm", "froude", "amplitudes")
AMPLITUDE_METRIC = re.compile(r"^amplitude_link([1-9][0-9]{0,3})_mm$")


def check_trial_metric(name: str) -> str:
    """``name`` if it is one of :data:`TRIAL_METRICS` or ``amplitude_link{i}_mm`` (a
    ValueError naming the allowed ones otherwise)."""
    if name in TRIAL_METRICS or AMPLITUDE_METRIC.match(name):
        return name
    raise ValueError(
        f"{name!r} is not a trial metric; allowed: {', '.join(TRIAL_METRICS)} (every "
        "link-centre amplitude), amplitude_link{i}_mm (one link's)"
    )


def trial_observations(
    folders: list[Path],
    *,
    substrate: str,
    joints: list[int | str],
    metrics: list[str] | None = None,
) -> list[dict[str, Any]]:
    """Observations for ``undulate calibrate`` from trials of one body: the mean over the
    trials of each metric, with its standard error as sigma (across trials; one trial: its
    own). ``undulate track targets`` writes them; a ``kind: trial`` observation of a targets
    file expands into them when the file loads.

    ``metrics`` (names of :func:`check_trial_metric`) defaults to :data:`TRIAL_METRICS`, of
    which a value the trials do not give (no Froude number without a substrate) is left out;
    a metric asked for by name must be there. The speed is a ``speed`` observation, the
    others ``metric`` observations of the run column of the same name."""
    if not folders:
        raise DataError("no trial folders given")
    if len(folders) > MAX_TRIALS_PER_OBSERVATION:
        raise DataError(
            f"{len(folders)} trial folders; at most {MAX_TRIALS_PER_OBSERVATION} are read for "
            "one set of observations"
        )
    asked = metrics is not None
    names = [check_trial_metric(m) for m in (metrics if asked else TRIAL_METRICS)]
    measured = [measure_loaded_trial(load_trial(f)) for f in folders]
    if len({m.keys for m in measured}) > 1:
        raise DataError("the trials have markers at different places; they are not one set")
    mean = combine([m.flat() for m in measured])
    source = f"{len(folders)} trial(s): " + ", ".join(Path(f).name for f in folders)
    base = {"substrate": substrate, "joints": list(joints), "source": source}
    centres = [k for k in measured[0].keys if k[0] == "c"]

    def sigma(name: str) -> float:
        s = mean[name].se
        if not (math.isfinite(s) and s > 0):
            raise DataError(f"{name}: no standard error (give two trials or more)")
        return float(s)

    columns: list[tuple[str, str]] = []  # (name in the trial metrics, run column)
    for name in names:
        if name == "amplitudes":
            columns += [(f"amplitude_{k}_mm", f"amplitude_link{k[1:]}_mm") for k in centres]
        elif AMPLITUDE_METRIC.match(name):
            key = f"c{AMPLITUDE_METRIC.match(name).group(1)}"  # type: ignore[union-attr]
            if key not in centres:
                raise DataError(
                    f"{name}: the trials have no marker at the centre of link {key[1:]} "
                    f"(they have {', '.join(measured[0].keys)})"
                )
            columns.append((f"amplitude_{key}_mm", name))
        else:
            columns.append((name, OBSERVABLE.get(name, name)))
    out: list[dict[str, Any]] = []
    for name, column in columns:
        if not math.isfinite(mean[name].value):
            if asked:
                raise DataError(
                    f"{name}: the trials give no value (the Froude number needs a substrate "
                    "in the track YAML)"
                )
            continue
        if name == "speed_mm_s":
            value = {"value_mm_s": mean[name].value, "sigma_mm_s": sigma(name)}
            out.append({"kind": "speed", **base, **value})
        else:
            value = {"value": mean[name].value, "sigma": sigma(name)}
            out.append({"kind": "metric", **base, "metric": column, **value})
    return out


def write_targets(
    path: Path, folders: list[Path], *, substrate: str, joints: list[int | str]
) -> list[dict[str, Any]]:
    """A targets file of :func:`trial_observations` (``parameters`` left to ``--fit``)."""
    observations = trial_observations(folders, substrate=substrate, joints=joints)
    storage.check_output_dir(Path(path).parent, "targets folder")
    storage.write_yaml(
        path,
        {"source": observations[0]["source"], "observations": observations},
        header="Observations from trial folders (undulate track targets): mean over the trials, "
        "sigma its standard error.\nAdd parameters: here or give them to undulate calibrate "
        "with --fit PATH=LO:HI[:log].",
    )
    return observations
