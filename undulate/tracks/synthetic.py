"""Synthetic marker exports made from a simulated run: the shipped example data and the
round-trip tests (docs/experiments.md).

A camera films the link centres: the paths are sampled at the camera's frame rate (cubic
interpolation of the run's samples), turned into image pixels (a scale, a tilted camera, an
offset, the image y axis of the format), given Gaussian marker noise, and frames are dropped.
Kinovea and plain exports lose whole rows or single points; a DeepLabCut export keeps every
frame but marks lost points with a low likelihood and a wrong position, as a network does.
Nothing here is a measurement: every file written says it is synthetic.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from undulate import storage


@dataclass(frozen=True)
class Camera:
    """How the synthetic camera sees the body."""

    frame_rate_hz: float = 100.0
    metres_per_pixel: float = 4e-4
    tilt_rad: float = math.radians(12.0)
    offset_px: tuple[float, float] = (240.0, 300.0)
    noise_px: float = 0.15
    drop_fraction: float = 0.05  # frames (Kinovea, plain) or points (DeepLabCut) lost
    seed: int = 0


def marker_names(n_links: int) -> list[str]:
    """The synthetic markers, one per link centre, tail to head: ``m1`` .. ``mN``."""
    return [f"m{i}" for i in range(1, n_links + 1)]


def film(
    frame: pd.DataFrame, camera: Camera, *, t_start_s: float, duration_s: float, y_down: bool
) -> tuple[np.ndarray, np.ndarray, np.random.Generator]:
    """Camera times (from 0) and the link centres in pixels, (F, N, 2), with noise."""
    from scipy.interpolate import CubicSpline  # lazy: scipy, slow to import

    n = sum(1 for c in frame.columns if re.fullmatch(r"x_c\d+_m", c))
    t_run = frame["time_s"].to_numpy()
    xy = np.stack([frame[[f"x_c{i}_m", f"y_c{i}_m"]].to_numpy() for i in range(1, n + 1)], axis=1)
    t_cam = np.arange(0.0, duration_s, 1.0 / camera.frame_rate_hz)
    world = CubicSpline(t_run, xy, axis=0)(t_start_s + t_cam)
    c, s = math.cos(camera.tilt_rad), math.sin(camera.tilt_rad)
    px = world @ np.array([[c, -s], [s, c]]).T / camera.metres_per_pixel
    px = px + np.asarray(camera.offset_px)
    if y_down:
        px[..., 1] = 1000.0 - px[..., 1]
    rng = np.random.default_rng(camera.seed)
    return t_cam, px + rng.normal(0.0, camera.noise_px, px.shape), rng


HEADER = "synthetic data made by undulate.tracks.synthetic from a simulated run; not a measurement"


def write_kinovea(path: Path, frame: pd.DataFrame, camera: Camera, **window: float) -> Path:
    """A Kinovea-style export: ``Time (ms)`` then ``<point> X (px)``, ``<point> Y (px)``;
    semicolons, decimal commas, dropped frames left out, a dropped point an empty cell."""
    t, px, rng = film(frame, camera, y_down=False, **window)
    names = marker_names(px.shape[1])
    lines = [
        f"# {HEADER}",
        ";".join(["Time (ms)"] + [f"{m} {a} (px)" for m in names for a in "XY"]),
    ]
    for f in range(t.size):
        if rng.random() < camera.drop_fraction:
            continue  # the frame is lost
        cells = [f"{1e3 * t[f]:.1f}"]
        for k in range(px.shape[1]):
            if rng.random() < camera.drop_fraction / 4:
                cells += ["", ""]
            else:
                cells += [f"{px[f, k, 0]:.2f}", f"{px[f, k, 1]:.2f}"]
        lines.append(";".join(cells).replace(".", ","))
    return storage.write_text(path, "\n".join(lines) + "\n")


def write_plain(path: Path, frame: pd.DataFrame, camera: Camera, **window: float) -> Path:
    """The plain long format ``time_s,marker,x_px,y_px``, lost points left out."""
    t, px, rng = film(frame, camera, y_down=False, **window)
    names = marker_names(px.shape[1])
    lines = [f"# {HEADER}", "time_s,marker,x_px,y_px"]
    for f in range(t.size):
        lost_frame = rng.random() < camera.drop_fraction
        for k, name in enumerate(names):
            if lost_frame or rng.random() < camera.drop_fraction / 4:
                continue
            lines.append(f"{t[f]:.4f},{name},{px[f, k, 0]:.2f},{px[f, k, 1]:.2f}")
    return storage.write_text(path, "\n".join(lines) + "\n")


def write_deeplabcut(path: Path, frame: pd.DataFrame, camera: Camera, **window: float) -> Path:
    """A DeepLabCut CSV (scorer / bodyparts / coords rows; x, y, likelihood per body part; image
    y down). A lost point has a likelihood below 0.2 and a position tens of pixels off."""
    t, px, rng = film(frame, camera, y_down=True, **window)
    names = marker_names(px.shape[1])
    scorer = "DLC_synthetic_undulate"
    lines = [
        ",".join(["scorer"] + [scorer] * 3 * len(names)),
        ",".join(["bodyparts"] + [m for m in names for _ in range(3)]),
        ",".join(["coords"] + ["x", "y", "likelihood"] * len(names)),
    ]
    for f in range(t.size):
        cells = [str(f)]
        for k in range(px.shape[1]):
            x, y = px[f, k]
            if rng.random() < camera.drop_fraction:
                x, y = x + rng.normal(0, 40.0), y + rng.normal(0, 40.0)
                p = rng.uniform(0.01, 0.2)
            else:
                p = rng.uniform(0.9, 1.0)
            cells += [f"{x:.2f}", f"{y:.2f}", f"{p:.3f}"]
        lines.append(",".join(cells))
    return storage.write_text(path, "\n".join(lines) + "\n")


def track_yaml(
    *, body: str, n_links: int, camera: Camera, substrate: str | None, extra: dict[str, object]
) -> str:
    """The track-import YAML of a synthetic export (markers at the link centres)."""
    lines = [
        f"# {HEADER}",
        f"body: {body}",
        "markers:",
        *[f"  - {{name: m{i}, link: {i}, at: centre}}" for i in range(1, n_links + 1)],
        f"scale: {{metres_per_pixel: {camera.metres_per_pixel:g}}}",
    ]
    if substrate:
        lines.append(f"substrate: {substrate}")
    lines += [f"{k}: {v}" for k, v in extra.items()]
    return "\n".join(lines) + "\n"


# The shipped example set (examples/tracks/): which trials, in which format, seen how.
EXAMPLE_TRIALS = (
    ("kinovea_trial1.csv", "kinovea", Camera(seed=1, tilt_rad=math.radians(12.0))),
    ("kinovea_trial2.csv", "kinovea", Camera(seed=2, tilt_rad=math.radians(-7.0))),
    ("kinovea_trial3.csv", "kinovea", Camera(seed=3, tilt_rad=math.radians(21.0))),
    ("deeplabcut_trial1.csv", "deeplabcut", Camera(seed=4, tilt_rad=math.radians(5.0))),
    ("plain_trial1.csv", "plain", Camera(seed=5, tilt_rad=math.radians(-15.0))),
)
WRITERS = {"kinovea": write_kinovea, "plain": write_plain, "deeplabcut": write_deeplabcut}


def write_example_set(
    out_dir: Path, frame: pd.DataFrame, period_s: float, *, n_periods: float = 5.2
) -> list[Path]:
    """The example trials and their track YAMLs from a run's trajectory table: the last
    ``n_periods`` drive periods of the run, filmed by each trial's camera."""
    out_dir = Path(out_dir)
    t_end = float(frame["time_s"].iloc[-1])
    window = {"t_start_s": t_end - n_periods * period_s, "duration_s": n_periods * period_s}
    n_links = sum(1 for c in frame.columns if re.fullmatch(r"x_c\d+_m", c))
    written = []
    for name, fmt, camera in EXAMPLE_TRIALS:
        written.append(WRITERS[fmt](out_dir / name, frame, camera, **window))
    camera = Camera()
    for fmt, extra in (("kinovea", {}), ("plain", {}), ("deeplabcut", {"frame_rate_hz": 100.0})):
        text = track_yaml(
            body="default", n_links=n_links, camera=camera, substrate="cardboard", extra=extra
        )
        written.append(storage.write_text(out_dir / f"{fmt}.yaml", text))
    return written
