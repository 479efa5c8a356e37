"""A marker export cleaned into a trial folder, the library function behind ``undulate track
import``.

Cleaning, in order: likelihood threshold (points below it are dropped), the frame grid (the
frame rate given, or inferred from the time column, which must increase), dropped frames and
points filled by cubic interpolation when the gap is at most ``max_gap_frames`` (a longer gap is
refused, frames at either end where a marker is missing are cut), pixels to metres, the image y
axis, and the camera tilt: positions are rotated so that the mean heading (circular mean of the
tail-to-head marker chord) is +x, and shifted so the body's centre starts at the origin.

The folder holds ``trajectory.parquet`` (``time_s``, the columns a simulate run uses for the same
places: ``x_c{i}_m``/``y_c{i}_m`` link centres, ``x_p{j}_m``/``y_p{j}_m`` joint points,
``x_com_m``/``y_com_m`` when every link carries a centre marker, and ``n_filled`` points filled
per frame), ``trial.yaml`` (the resolved import settings), ``summary.json`` (what the cleaning
did and the trial's metrics), ``provenance.json`` with the source file's sha256 and, last, the
folder's ``manifest.json`` (kind ``trial``; it says ``finished`` only once every other file is
written, and only a finished trial folder is read).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from undulate import __version__, storage
from undulate.config.loading import load_config
from undulate.errors import DataError
from undulate.paths import display_path
from undulate.provenance import describe, now_iso
from undulate.tracks.metrics import com_from_markers, has_every_centre, measure_trial
from undulate.tracks.readers import MAX_ROWS, RawTracks, read_tracks
from undulate.tracks.schema import TrackSpec, key_arc_length_m, marker_key

RESULTS_ROOT = Path("results")
TRIAL_FILE = "trial.yaml"
PROVENANCE = "provenance.json"
MIN_FRAMES = 8
MAX_FRAMES = MAX_ROWS  # frames on the grid, dropped ones included
MAX_COORDINATE = 1e9  # [px or m]: beyond this a number is not a position
# a time stamp this far (in frames) from the frame grid is an irregular clock, not jitter
MAX_CLOCK_JITTER_FRAMES = 0.25


@dataclass(frozen=True)
class CleanTrial:
    """A trial after cleaning: uniform frames, metres, rotated to the mean heading."""

    frame: pd.DataFrame
    keys: tuple[str, ...]  # place of every marker, tail to head
    names: tuple[str, ...]  # its name in the export
    arc_length_m: tuple[float, ...]
    frame_rate_hz: float
    report: dict[str, Any]


def file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _check_frame_count(n_frames: float, path: Path) -> None:
    if not n_frames <= MAX_FRAMES:
        raise DataError(
            f"{path}: the record spans {n_frames:.3g} frames, more than {MAX_FRAMES}; "
            "check the time column and the frame rate"
        )


def _frame_grid(raw: RawTracks, spec: TrackSpec, path: Path) -> tuple[np.ndarray, float, str]:
    """Frame number of every row (from 0) and the frame rate, given or inferred."""
    if raw.frame is not None:
        if spec.frame_rate_hz is None:
            raise DataError(
                f"{path}: a DeepLabCut file has frame numbers, no times; give frame_rate_hz "
                "in the track YAML (or --fps)"
            )
        frames = raw.frame - raw.frame[0]
        _check_frame_count(float(frames[-1]) + 1, path)
        return frames, spec.frame_rate_hz, "given"
    assert raw.time_s is not None
    t = raw.time_s - raw.time_s[0]
    dt_inferred = float(np.median(np.diff(t)))
    span = float(t[-1])
    if dt_inferred <= 0 or span / max(dt_inferred, 1e-300) > MAX_FRAMES:
        _check_frame_count(math.inf, path)
    if spec.frame_rate_hz is not None:
        dt, source = 1.0 / spec.frame_rate_hz, "given"
        if abs(dt_inferred - dt) > 0.01 * dt:
            raise DataError(
                f"{path}: frame_rate_hz {spec.frame_rate_hz:g} but the time column steps by "
                f"{dt_inferred:.6g} s ({1 / dt_inferred:.4g} Hz)"
            )
    else:
        dt, source = dt_inferred, "inferred from the time column (median step)"
    _check_frame_count(span / dt + 1, path)
    index = t / dt
    frames = np.round(index).astype(np.int64)
    off = np.abs(index - frames)
    if off.max() > MAX_CLOCK_JITTER_FRAMES:
        i = int(np.argmax(off))
        raise DataError(
            f"{path}: time {raw.time_s[i]:g} s is {off[i]:.2f} frames off the {1 / dt:.4g} Hz "
            "frame grid; the time column is irregular (give frame_rate_hz, or resample it)"
        )
    if np.any(np.diff(frames) <= 0):
        raise DataError(f"{path}: two rows fall on the same frame at {1 / dt:.4g} Hz")
    return frames, 1.0 / dt, source


def _runs_of_nan(missing: np.ndarray) -> list[tuple[int, int]]:
    """(start, length) of every run of True."""
    edges = np.diff(np.concatenate([[0], missing.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(int(a), int(b - a)) for a, b in zip(starts, stops, strict=True)]


def clean(raw: RawTracks, spec: TrackSpec, path: Path) -> CleanTrial:
    """Apply the cleaning steps of the module docstring; every problem is one DataError."""
    from scipy.interpolate import CubicSpline  # lazy: scipy, slow to import

    lengths = spec.body.lengths_m()
    masses = spec.body.masses_kg()
    markers = sorted(
        spec.markers, key=lambda m: key_arc_length_m(marker_key(m.link, m.at), lengths)
    )
    absent = [m.name for m in markers if m.name not in raw.positions]
    if absent:
        have = ", ".join(sorted(raw.positions)[:12])
        raise DataError(
            f"{path}: marker {absent[0]!r} of the track YAML is not in the file (it has: {have})"
        )
    frames, rate, rate_source = _frame_grid(raw, spec, path)
    n_frames = int(frames[-1]) + 1
    xy = np.full((n_frames, len(markers), 2), math.nan)
    dropped_likelihood = 0
    for k, m in enumerate(markers):
        pos = raw.positions[m.name].copy()
        if np.nanmax(np.abs(pos), initial=0.0) > MAX_COORDINATE:
            raise DataError(
                f"{path}: marker {m.name!r} has a coordinate beyond {MAX_COORDINATE:g}; "
                "not a position"
            )
        if m.name in raw.likelihood:
            low = ~(raw.likelihood[m.name] >= spec.likelihood_min) & ~np.isnan(pos).any(axis=1)
            dropped_likelihood += int(low.sum())
            pos[low] = math.nan
        xy[frames, k] = pos
    missing = np.isnan(xy).any(axis=2)  # (F, K)
    for k, m in enumerate(markers):
        if missing[:, k].all():
            raise DataError(f"{path}: marker {m.name!r} is missing in every frame")
    complete = np.flatnonzero(~missing.any(axis=1))
    if complete.size == 0:
        raise DataError(f"{path}: no frame has every marker")
    first, last = int(complete[0]), int(complete[-1])
    xy, missing = xy[first : last + 1], missing[first : last + 1]
    if xy.shape[0] < MIN_FRAMES:
        raise DataError(f"{path}: {xy.shape[0]} frames with every marker; too short a trial")
    t = np.arange(xy.shape[0]) / rate
    for k, m in enumerate(markers):
        runs = _runs_of_nan(missing[:, k])
        if not runs:
            continue
        start, length = max(runs, key=lambda r: r[1])
        if length > spec.max_gap_frames:
            raise DataError(
                f"{path}: marker {m.name!r} is missing for {length} frames from t = "
                f"{t[start]:.3f} s; max_gap_frames is {spec.max_gap_frames}"
            )
        ok = ~missing[:, k]
        xy[~ok, k] = CubicSpline(t[ok], xy[ok, k], axis=0)(t[~ok])
    n_filled = missing.sum(axis=1)

    if raw.m_per_unit is None:
        if spec.scale is None:
            raise DataError(
                f"{path}: the coordinates are in pixels and the track YAML has no scale; give "
                "scale.metres_per_pixel or scale.calibration (length_m, length_px)"
            )
        m_per_unit, scale_source = spec.scale.m_per_px(), "track YAML"
    else:
        if spec.scale is not None:
            raise DataError(
                f"{path}: the coordinates are already in metres (or mm, cm); remove scale from "
                "the track YAML"
            )
        m_per_unit, scale_source = raw.m_per_unit, "the file's unit"
    xy = xy * m_per_unit
    y_down = spec.y_axis == "down" or (spec.y_axis == "auto" and raw.format == "deeplabcut")
    if y_down:
        xy[..., 1] *= -1.0

    keys = tuple(marker_key(m.link, m.at) for m in markers)
    com = com_from_markers(xy, keys, masses)
    chord = xy[:, -1] - xy[:, 0]
    angle = np.arctan2(chord[:, 1], chord[:, 0])
    tilt = math.atan2(float(np.mean(np.sin(angle))), float(np.mean(np.cos(angle))))
    c, s = math.cos(-tilt), math.sin(-tilt)
    rot = np.array([[c, -s], [s, c]])
    origin = com[0].copy()
    xy = (xy - origin) @ rot.T
    com = (com - origin) @ rot.T

    cols: dict[str, np.ndarray] = {"time_s": t}
    for k, key in enumerate(keys):
        cols[f"x_{key}_m"], cols[f"y_{key}_m"] = xy[:, k, 0], xy[:, k, 1]
    if has_every_centre(keys, len(lengths)):
        cols["x_com_m"], cols["y_com_m"] = com[:, 0], com[:, 1]
    cols["n_filled"] = n_filled.astype(np.int64)
    report = {
        "format": raw.format,
        "n_rows_read": raw.n_rows,
        "n_frames": int(xy.shape[0]),
        "frames_cut_at_ends": int(n_frames - xy.shape[0]),
        "n_points_filled": int(n_filled.sum()),
        "n_points_below_likelihood": dropped_likelihood,
        "frame_rate_hz": rate,
        "frame_rate_source": rate_source,
        "metres_per_unit": m_per_unit,
        "scale_source": scale_source,
        "y_axis_flipped": bool(y_down),
        "camera_tilt_rad": tilt,
        "markers_ignored": sorted(set(raw.positions) - {m.name for m in markers}),
    }
    return CleanTrial(
        frame=pd.DataFrame(cols),
        keys=keys,
        names=tuple(m.name for m in markers),
        arc_length_m=tuple(key_arc_length_m(k, lengths) for k in keys),
        frame_rate_hz=rate,
        report=report,
    )


@dataclass(frozen=True)
class ImportResult:
    trial_dir: Path
    clean: CleanTrial
    metrics: Any  # undulate.tracks.metrics.TrackMetrics

    def report(self) -> str:
        r = self.clean.report
        m = self.metrics
        return "\n".join(
            [
                f"read             {r['n_rows_read']} rows ({r['format']}), "
                f"{r['n_frames']} frames at {r['frame_rate_hz']:.4g} Hz "
                f"({r['frame_rate_source']})",
                f"cleaned          {r['n_points_filled']} points filled "
                f"({r['n_points_below_likelihood']} below the likelihood threshold), "
                f"{r['frames_cut_at_ends']} frames cut at the ends, camera tilt "
                f"{math.degrees(r['camera_tilt_rad']):+.2f} deg removed",
                *m.report_lines(),
                f"files            {display_path(self.trial_dir)}",
            ]
        )


TRIAL_FOLDER = "trial folder"
ANOTHER_EXPORT = "holds the trial of another export; choose another --out"


def import_trial(
    *,
    tracks_path: str | Path,
    spec_path: str | Path,
    out_dir: str | Path | None = None,
    overrides: list[str] | None = None,
    command: list[str] | None = None,
) -> ImportResult:
    """Read, clean, measure and write one trial folder (see the module docstring).

    The folder is checked before any work (:func:`undulate.storage.check_folder`: a new or
    empty folder, or a trial folder of the same export, which is imported again), and claimed
    only once everything is read, cleaned and measured, so a bad file writes nothing; its
    ``manifest.json`` is written last.
    """

    started = now_iso()
    tracks_path, spec_path = Path(tracks_path), Path(spec_path)
    if out_dir is not None:  # before the export is read
        storage.check_folder(out_dir, kind="trial", what=TRIAL_FOLDER)
    spec = load_config(TrackSpec, spec_path, overrides or [])
    raw = read_tracks(tracks_path, spec.format)
    sha = file_sha256(tracks_path)
    out = Path(out_dir) if out_dir else storage.new_run_dir(RESULTS_ROOT, "trials", sha)
    claim = storage.check_folder(  # before the cleaning: a trial of another export is refused
        out,
        kind="trial",
        what=TRIAL_FOLDER,
        identity=sha,
        other_identity=ANOTHER_EXPORT,
        command=command,
        inputs=[
            storage.hash_input("export", sha, tracks_path),
            storage.file_input("track yaml", spec_path),
        ],
    )
    trial = clean(raw, spec, tracks_path)
    metrics = measure_trial(trial, spec)
    claim.start()  # everything is read, cleaned and measured: a bad file wrote nothing
    meta = {
        "kind": "trial",
        "source_sha256": sha,
        "undulate_version": __version__,
        "markers": dict(zip(trial.names, trial.keys, strict=True)),
        "units": storage.column_units(list(trial.frame)),
    }
    written = [
        storage.write_parquet(out / "trajectory.parquet", trial.frame, meta),
        storage.write_yaml(
            out / TRIAL_FILE,
            spec.model_dump(mode="json"),
            header=f"Track import settings, resolved. Source: {tracks_path.name} sha256 {sha}",
        ),
        storage.write_json(
            out / "summary.json",
            {
                "kind": "trial",
                "cleaning": trial.report,
                "markers": [
                    {"name": n, "place": k, "arc_length_m": s}
                    for n, k, s in zip(trial.names, trial.keys, trial.arc_length_m, strict=True)
                ],
                "metrics": metrics.as_dict(),
                "units": metrics.units(),
            },
        ),
        storage.write_json(
            out / PROVENANCE,
            describe(
                command=list(command or []),
                started=started,
                kind="trial",
                source_file=tracks_path.name,
                source_sha256=sha,
                source_bytes=tracks_path.stat().st_size,
                track_yaml=spec_path.name,
                track_yaml_sha256=file_sha256(spec_path),
            ),
        ),
    ]
    claim.finish(written)  # the last file
    return ImportResult(trial_dir=out, clean=trial, metrics=metrics)
