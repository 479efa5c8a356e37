"""Figures of the reproduction report that no sweep draws: DataFrame in, PNG out."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from undulate.plots.style import pyplot, save

if TYPE_CHECKING:
    import pandas as pd


def _converged(table: pd.DataFrame) -> pd.DataFrame:
    return table[table["status"] == "ok"]


def plot_uniform_bars(table: pd.DataFrame, path: Path, marked: dict[str, list[str]]) -> Path:
    """Speed of every body of a one-frequency study, grouped by substrate; the bodies the paper
    names for a substrate (``marked``: substrate -> combinations) are hatched."""
    plt = pyplot()
    used = _converged(table)
    substrates = list(dict.fromkeys(table["substrate"]))
    bodies = list(dict.fromkeys(table["combination"]))
    fig, ax = plt.subplots(figsize=(7.5, 3.4))
    width = 0.8 / max(len(bodies), 1)
    cmap = plt.cm.viridis
    for b, body in enumerate(bodies):
        heights = []
        for s in substrates:
            row = used[(used["substrate"] == s) & (used["combination"] == body)]
            heights.append(float(row["speed_mm_s"].iloc[0]) if len(row) else np.nan)
        xs = np.arange(len(substrates)) + (b - (len(bodies) - 1) / 2) * width
        bars = ax.bar(
            xs, heights, width * 0.95, color=cmap(b / max(len(bodies) - 1, 1)), label=body
        )
        for bar, s in zip(bars, substrates):
            if body in marked.get(s, []):
                bar.set_hatch("///")
                bar.set_edgecolor("black")
    ax.set_xticks(range(len(substrates)), substrates)
    ax.set_ylabel("speed [mm/s]")
    ax.set_title("Uniform bodies (hatched: the paper's fastest uniform body)", fontsize=10)
    ax.legend(ncol=len(bodies), fontsize=8, loc="upper left", bbox_to_anchor=(0, -0.12))
    return save(fig, path)


def plot_against_paper(
    labels: list[str], ours: list[float], paper: list[float], path: Path, title: str
) -> Path:
    """Our speeds beside published ones, one pair of bars per label; the band of a factor of 2
    around each published speed is shaded."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 3.4))
    x = np.arange(len(labels))
    ax.bar(x - 0.2, paper, 0.4, color="0.6", label="paper (robot)")
    ax.bar(x + 0.2, ours, 0.4, color="#1f5fa8", label="undulate (simulated)")
    for xi, p in zip(x, paper):
        ax.fill_between([xi - 0.45, xi + 0.45], [p / 2] * 2, [2 * p] * 2, color="0.9", zorder=0)
    ax.set_xticks(x, labels, rotation=20, ha="right", fontsize=8)
    ax.set_ylabel("speed [mm/s]")
    ax.set_title(title + "\n(shaded: within a factor of 2 of the paper's speed)", fontsize=10)
    ax.legend(fontsize=8)
    return save(fig, path)


def plot_false_law(table: pd.DataFrame, path: Path, reference: str) -> Path:
    """Every body of the false-law study, fastest first, against the reference body."""
    plt = pyplot()
    used = _converged(table).sort_values("speed_mm_s", ascending=False)
    ref = used[used["combination"] == reference]
    others = used[used["combination"] != reference]
    fig, ax = plt.subplots(figsize=(7.5, 3.2))
    ax.bar(range(len(others)), others["speed_mm_s"], color="#999999", label="k1 > k2 <= k3")
    if len(ref):
        v = float(ref["speed_mm_s"].iloc[0])
        ax.axhline(v, color="#d62728", lw=1.5, label=f"{reference}: {v:.2f} mm/s")
    ax.set_xticks(range(len(others)), others["combination"], rotation=90, fontsize=6)
    ax.set_ylabel("speed [mm/s]")
    ax.set_title("The false law on the panel, fastest first", fontsize=10)
    ax.legend(fontsize=8)
    return save(fig, path)
