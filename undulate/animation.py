"""The animation of a simulate run folder: the library function behind ``undulate animate``
and ``simulate --animate``."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pandas as pd

from undulate import storage
from undulate.config.limits import MAX_ANIMATION_FRAMES, MAX_ANIMATION_PX
from undulate.config.loader import read_text
from undulate.errors import ConfigError, StorageError
from undulate.paths import display_path
from undulate.plots.animation import animate_trajectory

ANIMATION = "animation.gif"
MAX_SUMMARY_BYTES = 16 * 1024 * 1024  # a summary.json is a few KB


def _check_trajectory(frame: Any, shown: str) -> None:
    """The columns the animation draws are there, numeric and of some rows (a StorageError
    naming the first one missing otherwise): time, centre of mass and every link end."""
    n = sum(1 for c in frame.columns if re.fullmatch(r"x_c\d+_m", str(c)))
    needed = ["time_s", "x_com_m", "y_com_m"]
    needed += [f"{a}_p{j}_m" for j in range(n + 1) for a in ("x", "y")]
    missing = [c for c in needed if c not in frame.columns]
    if n < 2 or missing or len(frame) < 2:
        what = f"column {missing[0]}" if missing else "links or rows"
        raise StorageError(f"{shown}: trajectory.parquet lacks {what}; is it a simulate run?")
    bad = [c for c in needed if frame[c].dtype.kind not in "fiu"]
    if bad:
        raise StorageError(f"{shown}: trajectory.parquet column {bad[0]} is not numeric")


def animate_run(
    *,
    run_dir: str | Path,
    out: str | Path | None = None,
    n_frames: int = 60,
    n_periods: float | None = None,
    fps: int = 10,
    width_px: int = 640,
    height_px: int = 280,
) -> Path:
    """Write the GIF of a simulate run folder (default ``RUN_DIR/animation.gif``): frames evenly
    spaced from the start over the first ``n_periods`` drive periods (default: the whole run)."""
    run = Path(run_dir)
    shown = display_path(run)
    if not run.is_dir():
        raise StorageError(f"{shown} is not a folder")
    trajectory, summary = run / "trajectory.parquet", run / "summary.json"
    if not trajectory.is_file() or not summary.is_file():
        raise StorageError(
            f"{shown} is not a simulate run folder (it needs trajectory.parquet and summary.json)"
        )
    if not (
        2 <= n_frames <= MAX_ANIMATION_FRAMES
        and 1 <= fps <= 100
        and 64 <= width_px <= MAX_ANIMATION_PX
        and 48 <= height_px <= MAX_ANIMATION_PX
    ):
        raise ConfigError(
            f"animation: 2 to {MAX_ANIMATION_FRAMES} frames, 1 to 100 frames per second and "
            f"64 x 48 to {MAX_ANIMATION_PX} x {MAX_ANIMATION_PX} pixels "
            f"(got {n_frames} frames, {fps} fps, {width_px} x {height_px} px)"
        )
    if n_periods is not None and n_periods <= 0:
        raise StorageError(f"animation: the number of periods must be positive (got {n_periods})")

    target = Path(out) if out else run / ANIMATION
    if target.suffix.lower() != ".gif":  # animate owns GIFs only, never a run's other files
        raise StorageError(f"--out {display_path(target)}: the animation is a .gif file")
    if target.parent.is_dir() and storage.folder_kind(target.parent) is not None:
        storage.check_addition(target.parent, "animate", "--out: folder")
    try:
        text = read_text(summary, "run summary", max_bytes=MAX_SUMMARY_BYTES, error=StorageError)
        metrics = json.loads(text)["metrics"]
        frame = pd.read_parquet(trajectory)
        period_s = float(metrics["period_s"])
        speed = float(metrics["speed_mm_s"])
    except StorageError:
        raise
    except Exception as exc:
        raise StorageError(f"{shown}: cannot read the run ({exc})") from None
    _check_trajectory(frame, shown)
    title = f"{run.name}: {speed:.2f} mm/s"
    path = animate_trajectory(
        frame,
        target,
        period_s=period_s,
        n_frames=n_frames,
        n_periods=n_periods,
        fps=fps,
        width_px=width_px,
        height_px=height_px,
        title=title,
    )
    if storage.folder_kind(target.parent) == "simulate":  # listed in the run's manifest
        storage.add_to_manifest(
            target.parent,
            addition="animate",
            files=[target.name],
            inputs=[storage.file_input("trajectory", trajectory)],
        )
    return path
