"""The animation of a simulate run folder: the library function behind ``undulate animate``
and ``simulate --animate``."""

from __future__ import annotations

import json
from pathlib import Path

from undulate.errors import StorageError
from undulate.paths import display_path

ANIMATION = "animation.gif"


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
    import pandas as pd

    from undulate.plots.animation import animate_trajectory

    run = Path(run_dir)
    shown = display_path(run)
    if not run.is_dir():
        raise StorageError(f"{shown} is not a folder")
    trajectory, summary = run / "trajectory.parquet", run / "summary.json"
    if not trajectory.is_file() or not summary.is_file():
        raise StorageError(
            f"{shown} is not a simulate run folder (it needs trajectory.parquet and summary.json)"
        )
    if n_frames < 2 or fps < 1 or width_px < 64 or height_px < 48:
        raise StorageError(
            "animation: at least 2 frames, 1 frame per second and 64 x 48 pixels "
            f"(got {n_frames} frames, {fps} fps, {width_px} x {height_px} px)"
        )
    if n_periods is not None and n_periods <= 0:
        raise StorageError(f"animation: the number of periods must be positive (got {n_periods})")
    from undulate import storage

    target = Path(out) if out else run / ANIMATION
    if target.suffix.lower() != ".gif":  # animate owns GIFs only, never a run's other files
        raise StorageError(f"--out {display_path(target)}: the animation is a .gif file")
    if target.parent.is_dir() and storage.folder_kind(target.parent) is not None:
        storage.check_addition(target.parent, "animate", "--out: folder")
    try:
        metrics = json.loads(summary.read_text())["metrics"]
        frame = pd.read_parquet(trajectory)
        period_s = float(metrics["period_s"])
        speed = float(metrics["speed_mm_s"])
    except Exception as exc:
        raise StorageError(f"{shown}: cannot read the run ({exc})") from None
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
