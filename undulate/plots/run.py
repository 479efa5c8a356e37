"""Figures of one run, from its trajectory table (``trajectory.parquet`` columns)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from undulate.plots.style import pyplot, save


def _n_links(frame: pd.DataFrame) -> int:
    return sum(1 for c in frame.columns if re.fullmatch(r"x_c\d+_m", c))


def plot_paths(frame: pd.DataFrame, path: Path, title: str = "") -> Path:
    """Link-centre paths in the plane, with the body drawn at the start and the end."""
    plt = pyplot()
    n = _n_links(frame)
    fig, ax = plt.subplots(figsize=(8, 3.6))
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, n))
    for i in range(n):
        label = (
            "tail (link 1)" if i == 0 else (f"head (link {n})" if i == n - 1 else f"link {i + 1}")
        )
        ax.plot(
            1e3 * frame[f"x_c{i + 1}_m"],
            1e3 * frame[f"y_c{i + 1}_m"],
            lw=0.9,
            color=colors[i],
            label=label,
        )
    ax.plot(1e3 * frame["x_com_m"], 1e3 * frame["y_com_m"], "k--", lw=1.2, label="centre of mass")
    for row, style in ((0, "0.6"), (len(frame) - 1, "k")):
        xs = [1e3 * frame[f"x_p{j}_m"].iloc[row] for j in range(n + 1)]
        ys = [1e3 * frame[f"y_p{j}_m"].iloc[row] for j in range(n + 1)]
        ax.plot(xs, ys, "-o", color=style, lw=2.5, ms=3)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(title or "Link-centre paths (grey: start, black: end)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return save(fig, path)


def plot_snapshots(frame: pd.DataFrame, path: Path, period_s: float, n_snapshots: int = 10) -> Path:
    """Centreline over the last drive period, in the frame moving with the centre of mass
    (the paper's figure 11), coloured by phase."""
    plt = pyplot()
    n = _n_links(frame)
    t = frame["time_s"].to_numpy()
    last = np.nonzero(t >= t[-1] - period_s - 1e-12)[0]
    picks = np.linspace(last[0], last[-1], n_snapshots, endpoint=False).round().astype(int)
    fig, ax = plt.subplots(figsize=(7, 3.4))
    cmap = plt.cm.plasma
    for k, row in enumerate(picks):
        xs = (
            np.array([frame[f"x_p{j}_m"].iloc[row] for j in range(n + 1)])
            - frame["x_com_m"].iloc[row]
        )
        ys = (
            np.array([frame[f"y_p{j}_m"].iloc[row] for j in range(n + 1)])
            - frame["y_com_m"].iloc[row]
        )
        ax.plot(
            1e3 * xs,
            1e3 * ys,
            "-o",
            ms=2.5,
            lw=1.5,
            color=cmap(k / n_snapshots),
            label=f"t = T_end - {t[-1] - t[row]:.3f} s",
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x - x_com [mm]")
    ax.set_ylabel("y - y_com [mm]")
    ax.set_title("Centreline over the last period (tail left, head right)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    return save(fig, path)


def plot_joints_and_torque(frame: pd.DataFrame, path: Path) -> Path:
    """Relative joint angles and the actuator couple over time."""
    plt = pyplot()
    n = _n_links(frame)
    t = frame["time_s"].to_numpy()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, n - 1))
    for j in range(1, n):
        rel = frame[f"theta{j + 1}_rad"] - frame[f"theta{j}_rad"]
        kind = "servo" if j == n - 1 else "passive"
        a1.plot(t, np.degrees(rel), lw=0.9, color=colors[j - 1], label=f"joint {j} ({kind})")
    a1.set_ylabel("joint angle [deg]")
    a1.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    a1.set_title("Joint angles theta_{j+1} - theta_j and actuator couple")
    a2.plot(t, 1e3 * frame["tau_N_m"], color="tab:red", lw=0.9)
    a2.set_ylabel("servo couple [mN m]")
    a2.set_xlabel("time [s]")
    return save(fig, path)
