"""An animated GIF of a run: the body crawling, from its trajectory table.

Links are drawn through the joint points ``p_0 .. p_N``, the passive joints as dots, the head
servo (joint ``N-1``) as a red square, the centre-of-mass trail so far, a time stamp and a scale
bar. Frames are evenly spaced from ``t = 0`` (the straight initial body) over the first
``n_periods`` drive periods (the whole run by default), written with matplotlib's Pillow writer.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from undulate.plots.style import pyplot
from undulate.storage import atomic_path

if TYPE_CHECKING:
    import pandas as pd

LINK_COLOUR = "#1f5fa8"
SERVO_COLOUR = "#d62728"
TRAIL_COLOUR = "#ff9f1c"
DPI = 80


def _gif_writer(fps: int) -> Any:
    """matplotlib's Pillow writer, saving as GIF whatever the file name (the atomic write's
    temporary name does not end in ``.gif``)."""
    from matplotlib.animation import PillowWriter  # lazy: matplotlib at the first figure

    class GifWriter(PillowWriter):
        def finish(self) -> None:
            self._frames[0].save(
                self.outfile,
                format="GIF",
                save_all=True,
                append_images=self._frames[1:],
                duration=int(1000 / self.fps),
                loop=0,
            )

    return GifWriter(fps=fps)


def _scale_bar_mm(span_mm: float) -> float:
    """A round length near a fifth of the view: 10, 20, 50, 100 mm ..."""
    target = span_mm / 5.0
    for length in (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000):
        if length >= target:
            return float(length)
    return 1000.0


def frame_rows(
    times_s: np.ndarray, period_s: float, n_frames: int, n_periods: float | None
) -> list[int]:
    """The samples shown: ``n_frames`` evenly spaced from the first sample."""
    t_end = times_s[-1] if n_periods is None else min(times_s[-1], n_periods * period_s)
    wanted = np.linspace(times_s[0], t_end, n_frames)
    return [int(np.argmin(np.abs(times_s - t))) for t in wanted]


def animate_trajectory(
    frame: pd.DataFrame,
    path: str | Path,
    *,
    period_s: float,
    n_frames: int = 60,
    n_periods: float | None = None,
    fps: int = 10,
    width_px: int = 640,
    height_px: int = 280,
    title: str = "",
) -> Path:
    """Write the GIF of a trajectory table (``trajectory.parquet``'s columns); return its path."""
    plt = pyplot()
    n = sum(1 for c in frame.columns if re.fullmatch(r"x_c\d+_m", c))
    t = frame["time_s"].to_numpy()
    rows = frame_rows(t, period_s, n_frames, n_periods)
    xs = 1e3 * frame[[f"x_p{j}_m" for j in range(n + 1)]].to_numpy()
    ys = 1e3 * frame[[f"y_p{j}_m" for j in range(n + 1)]].to_numpy()
    com = 1e3 * frame[["x_com_m", "y_com_m"]].to_numpy()
    shown = slice(rows[0], rows[-1] + 1)
    x0, x1 = float(xs[shown].min()), float(xs[shown].max())
    y0, y1 = float(ys[shown].min()), float(ys[shown].max())
    margin = 0.06 * (x1 - x0)
    fig = plt.figure(figsize=(width_px / DPI, height_px / DPI), dpi=DPI)
    box = (0.02, 0.02, 0.96, 0.86)
    ax = fig.add_axes(box)
    ratio = (box[3] * height_px) / (box[2] * width_px)  # height over width of the axes box
    span_x = max(x1 - x0 + 2 * margin, (y1 - y0 + 2 * margin) / ratio)
    span_y = span_x * ratio  # equal scale both ways
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    ax.set_xlim(cx - span_x / 2, cx + span_x / 2)
    ax.set_ylim(cy - span_y / 2, cy + span_y / 2)
    ax.set_axis_off()
    if title:
        fig.suptitle(title, fontsize=9, y=0.99)
    (trail,) = ax.plot([], [], "-", color=TRAIL_COLOUR, lw=1.5, label="centre of mass")
    (body,) = ax.plot([], [], "-", color=LINK_COLOUR, lw=3.0, solid_capstyle="round")
    (joints,) = ax.plot([], [], "o", color="black", ms=3.5)
    (servo,) = ax.plot([], [], "s", color=SERVO_COLOUR, ms=5.5, label="head servo")
    stamp = ax.text(0.01, 0.98, "", transform=ax.transAxes, va="top", fontsize=9)
    # the scale bar, bottom right, in data units (equal aspect: one length both ways)
    bar = _scale_bar_mm(span_x)
    bx = cx + span_x / 2 - 0.03 * span_x - bar
    by = cy - span_y / 2 + 0.08 * span_y
    ax.plot([bx, bx + bar], [by, by], "-", color="black", lw=2.0)
    ax.text(bx + bar / 2, by, f"{bar:g} mm", ha="center", va="bottom", fontsize=8)
    ax.legend(loc="upper right", fontsize=7, handlelength=1.2)
    path = Path(path)
    writer = _gif_writer(fps)
    with atomic_path(path) as tmp, writer.saving(fig, tmp, DPI):
        for row in rows:
            trail.set_data(com[: row + 1, 0], com[: row + 1, 1])
            body.set_data(xs[row], ys[row])
            joints.set_data(xs[row, 1 : n - 1], ys[row, 1 : n - 1])
            servo.set_data([xs[row, n - 1]], [ys[row, n - 1]])
            stamp.set_text(f"t = {t[row]:5.2f} s")
            writer.grab_frame()
    plt.close(fig)
    return path
