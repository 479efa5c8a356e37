"""Figures of sweeps, from their tables (``points.parquet``, ``peaks.parquet``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from undulate.plots.style import pyplot, save


def _levels(sub: pd.DataFrame, j: int) -> list:
    return sorted(sub[f"k{j}_stiffness_N_m_per_rad"].unique())


def _tick_labels(sub: pd.DataFrame, j: int) -> list[str]:
    """Stiffness label (or material name) of each level of joint ``j``, softest first."""
    names = {}
    for _, row in sub.drop_duplicates(f"k{j}_stiffness_N_m_per_rad").iterrows():
        label = row[f"k{j}_label"]
        names[row[f"k{j}_stiffness_N_m_per_rad"]] = (
            str(label) if pd.notna(label) else str(row[f"k{j}_material"])
        )
    return [names[k] for k in _levels(sub, j)]


def _best(sub: pd.DataFrame) -> pd.Series | None:
    valid = sub[sub["status"] != "failed"]
    return valid.loc[valid["speed_mm_s"].idxmax()] if len(valid) else None


def plot_stiffness_cube(sub: pd.DataFrame, path: Path, substrate: str) -> Path:
    """The combinations as a 3-D cube of points coloured by speed (the paper's figure 10)."""
    plt = pyplot()
    fig = plt.figure(figsize=(6.4, 5.4))
    ax = fig.add_subplot(projection="3d")
    idx = [
        np.searchsorted(_levels(sub, j), sub[f"k{j}_stiffness_N_m_per_rad"]) + 1 for j in (1, 2, 3)
    ]
    failed = (sub["status"] == "failed").to_numpy()
    sc = ax.scatter(
        idx[0][~failed],
        idx[1][~failed],
        idx[2][~failed],
        c=sub["speed_mm_s"].to_numpy()[~failed],
        cmap="viridis",
        s=60,
        depthshade=False,
        edgecolors="k",
        linewidths=0.3,
    )
    if failed.any():
        ax.scatter(
            idx[0][failed],
            idx[1][failed],
            idx[2][failed],
            marker="x",
            color="red",
            s=40,
            label="failed",
        )
    best = _best(sub)
    if best is not None:
        b = [
            int(np.searchsorted(_levels(sub, j), best[f"k{j}_stiffness_N_m_per_rad"]) + 1)
            for j in (1, 2, 3)
        ]
        ax.scatter(
            *b,
            s=260,
            facecolors="none",
            edgecolors="red",
            linewidths=2.0,
            label=f"optimum {best['combination']}: {best['speed_mm_s']:.1f} mm/s",
        )
        ax.legend(loc="upper left", fontsize=8)
    for axis, j in ((ax.xaxis, 1), (ax.yaxis, 2), (ax.zaxis, 3)):
        ticks = _tick_labels(sub, j)
        axis.set_ticks(range(1, len(ticks) + 1), ticks)
        axis.set_label_text(
            f"k{j} ({'tail side' if j == 1 else 'middle' if j == 2 else 'head side'})"
        )
    fig.colorbar(sc, ax=ax, shrink=0.6, pad=0.1, label="speed [mm/s]")
    ax.set_title(f"{substrate}: speed over the stiffness grid")
    return save(fig, path)


def plot_stiffness_heatmaps(sub: pd.DataFrame, path: Path, substrate: str) -> Path:
    """One k1 x k2 heat map of speed per k3 level, shared colour scale, optimum marked."""
    plt = pyplot()
    levels = [_levels(sub, j) for j in (1, 2, 3)]
    n3 = len(levels[2])
    fig, axes = plt.subplots(1, n3, figsize=(3.0 * n3 + 1.2, 3.6), squeeze=False)
    fig.subplots_adjust(left=0.05, right=0.9, bottom=0.16, top=0.82, wspace=0.25)
    valid = sub[sub["status"] != "failed"]
    vmin, vmax = (valid["speed_mm_s"].min(), valid["speed_mm_s"].max()) if len(valid) else (0, 1)
    best = _best(sub)
    label_of = {
        row[f"k{j}_stiffness_N_m_per_rad"]: row[f"k{j}_material"]
        for _, row in sub.iterrows()
        for j in (1, 2, 3)
    }
    im = None
    for c, k3 in enumerate(levels[2]):
        ax = axes[0, c]
        grid = np.full((len(levels[1]), len(levels[0])), np.nan)
        part = sub[sub["k3_stiffness_N_m_per_rad"] == k3]
        for _, row in part.iterrows():
            i = levels[1].index(row["k2_stiffness_N_m_per_rad"])
            j = levels[0].index(row["k1_stiffness_N_m_per_rad"])
            grid[i, j] = row["speed_mm_s"] if row["status"] != "failed" else np.nan
        im = ax.imshow(grid, origin="lower", cmap="viridis", vmin=vmin, vmax=vmax, aspect="equal")
        for i in range(grid.shape[0]):
            for j in range(grid.shape[1]):
                text = "fail" if np.isnan(grid[i, j]) else f"{grid[i, j]:.0f}"
                ax.text(
                    j,
                    i,
                    text,
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="w" if np.isnan(grid[i, j]) or grid[i, j] < 0.5 * (vmin + vmax) else "k",
                )
        if best is not None and best["k3_stiffness_N_m_per_rad"] == k3:
            ax.add_patch(
                plt.Rectangle(
                    (
                        levels[0].index(best["k1_stiffness_N_m_per_rad"]) - 0.5,
                        levels[1].index(best["k2_stiffness_N_m_per_rad"]) - 0.5,
                    ),
                    1,
                    1,
                    fill=False,
                    ec="red",
                    lw=2.5,
                )
            )
        ax.set_xticks(range(len(levels[0])), _tick_labels(sub, 1))
        ax.set_yticks(range(len(levels[1])), _tick_labels(sub, 2))
        ax.set_xlabel("k1 (tail side)")
        if c == 0:
            ax.set_ylabel("k2 (middle)")
        ax.set_title(f"k3 = {_tick_labels(sub, 3)[c]} ({label_of.get(k3, '')})", fontsize=9)
        ax.grid(False)
    fig.colorbar(im, cax=fig.add_axes((0.92, 0.2, 0.012, 0.58)), label="speed [mm/s]")
    title = f"{substrate}: speed [mm/s] by k1 x k2 for each k3"
    if best is not None:
        title += f"; optimum {best['combination']} = {best['speed_mm_s']:.1f} mm/s (red box)"
    fig.suptitle(title, fontsize=10)
    return save(fig, path, tight=False)


def plot_uniform(table: pd.DataFrame, path: Path) -> Path:
    """Speed against uniform stiffness, one curve per substrate (the paper's figure 8)."""
    plt = pyplot()
    stiff = [c for c in table.columns if c.endswith("_stiffness_N_m_per_rad")]
    uniform = table[(table[stiff].nunique(axis=1) == 1) & (table["status"] != "failed")]
    fig, ax = plt.subplots(figsize=(6, 3.8))
    for substrate, group in uniform.groupby("substrate", sort=False):
        sub = group.sort_values(stiff[0])
        ax.plot(sub[stiff[0]], sub["speed_mm_s"], "-o", label=substrate)
    ax.set_xscale("log")
    ax.set_xlabel("uniform joint stiffness k [N m/rad]")
    ax.set_ylabel("speed [mm/s]")
    ax.set_title("Uniform bodies: speed against joint stiffness (simulation)")
    if len(uniform):
        ax.legend()
    else:
        ax.text(
            0.5, 0.5, "no uniform body computed successfully", transform=ax.transAxes, ha="center"
        )
    return save(fig, path)


def plot_frequency(table: pd.DataFrame, peaks: pd.DataFrame, path: Path) -> Path:
    """Speed against drive frequency, a curve per stiffness distribution, a panel per substrate,
    local maxima marked (the paper's figures 12 and 13)."""
    plt = pyplot()
    substrates = list(dict.fromkeys(table["substrate"]))
    fig, axes = plt.subplots(
        1, len(substrates), figsize=(6.2 * len(substrates), 4.2), squeeze=False, sharey=True
    )
    combos = list(dict.fromkeys(table["combination"]))
    colors = plt.cm.tab10(np.linspace(0, 1, 10))
    for ax, substrate in zip(axes[0], substrates):
        for c, combo in enumerate(combos):
            curve = table[
                (table["substrate"] == substrate) & (table["combination"] == combo)
            ].sort_values("omega_rad_s")
            speed = curve["speed_mm_s"].where(curve["status"] != "failed")
            ax.plot(curve["omega_rad_s"], speed, "-", lw=1.4, color=colors[c % 10], label=combo)
            pk = peaks[(peaks["substrate"] == substrate) & (peaks["combination"] == combo)]
            ax.plot(
                pk["omega_rad_s"],
                pk["speed_mm_s"],
                "v",
                color=colors[c % 10],
                ms=6,
                mec="k",
                mew=0.5,
            )
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_xlabel("drive frequency omega [rad/s]")
        ax.set_title(substrate)
    axes[0, 0].set_ylabel("speed [mm/s]")
    axes[0, -1].legend(title="(k1,k2,k3)", loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.suptitle("Speed against drive frequency (triangles: local maxima)", fontsize=11)
    return save(fig, path)
