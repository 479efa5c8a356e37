"""Figures of sweeps, from their tables (``points.parquet``, ``peaks.parquet``).

Each figure has a ``figure_*`` function returning the figure and a
:class:`~undulate.plots.style.FigureInfo` (the data drawn, the limits chosen, the legend
entries, the notes written into the figure), and a ``plot_*`` function that saves it. Points
whose status is ``not_converged`` are drawn hollow (or hatched, dashed) with a legend entry;
``failed`` points have no speed and are said to be left out.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from undulate.plots.style import FigureInfo, legend_entries, pyplot, save

NOT_CONVERGED = "not converged (hollow)"
"""Legend entry of points whose last two per-period displacements differ by more than the
tolerance (status ``not_converged``)."""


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
    """The fastest finished point (``ok`` or ``not_converged``: the summary's optimum), if any."""
    valid = sub[sub["status"].isin(("ok", "not_converged"))]
    return valid.loc[valid["speed_mm_s"].idxmax()] if len(valid) else None


def _not_converged(frame: pd.DataFrame) -> np.ndarray:
    return (frame["status"] == "not_converged").to_numpy()


def figure_stiffness_ranking(
    sub: pd.DataFrame, substrate: str, top: int = 15
) -> tuple[Any, FigureInfo]:
    """The ``top`` fastest combinations of one substrate as ranked bars, each marked by
    whether it obeys the law ``k1 <= k2 > k3`` (the paper's figure 10 read as a list)."""
    plt = pyplot()
    valid = sub[sub["status"] != "failed"].sort_values(
        ["speed_mm_s", "point"], ascending=[False, True]
    )
    ranked = valid.head(top).reset_index(drop=True)
    law = (
        ranked["law_k1_le_k2_gt_k3"].to_numpy(dtype=bool)
        if "law_k1_le_k2_gt_k3" in ranked
        else np.zeros(len(ranked), dtype=bool)
    )
    hollow = _not_converged(ranked)
    fig, ax = plt.subplots(figsize=(6.6, 0.32 * max(len(ranked), 3) + 1.6))
    y = np.arange(len(ranked))
    colors = np.where(law, "tab:blue", "tab:orange")
    for k in range(len(ranked)):
        ax.barh(
            y[k],
            ranked["speed_mm_s"].iloc[k],
            color="white" if hollow[k] else colors[k],
            edgecolor=colors[k],
            hatch="//" if hollow[k] else None,
            lw=1.2,
        )
        ax.text(
            ranked["speed_mm_s"].iloc[k],
            y[k],
            f" {ranked['speed_mm_s'].iloc[k]:.1f}",
            va="center",
            fontsize=7,
        )
    ax.set_yticks(y, [f"{i + 1}. {c}" for i, c in enumerate(ranked["combination"])])
    ax.invert_yaxis()
    ax.grid(axis="y", visible=False)
    ax.set_xlabel("speed [mm/s]")
    handles = [
        plt.Rectangle((0, 0), 1, 1, color="tab:blue", label="obeys k1 <= k2 > k3"),
        plt.Rectangle((0, 0), 1, 1, color="tab:orange", label="breaks k1 <= k2 > k3"),
    ]
    if hollow.any():
        handles.append(
            plt.Rectangle((0, 0), 1, 1, fc="white", ec="0.3", hatch="//", label=NOT_CONVERGED)
        )
    ax.legend(handles=handles, loc="lower right", fontsize=8, frameon=True)
    n_failed = int((sub["status"] == "failed").sum())
    notes = [f"{int(law.sum())} of the top {len(ranked)} obey k1 <= k2 > k3"]
    if n_failed:
        notes.append(f"{n_failed} failed points left out")
    ax.set_title(
        f"{substrate}: the {len(ranked)} fastest of {len(sub)} combinations (k1,k2,k3)\n"
        + "; ".join(notes),
        fontsize=10,
    )
    fastest = float(ranked["speed_mm_s"].max()) if len(ranked) else 0.0
    ax.set_xlim(0.0, 1.12 * fastest if fastest > 0 else 1.0)
    if not len(ranked):
        ax.text(
            0.5, 0.5, "no combination computed successfully", transform=ax.transAxes, ha="center"
        )
    info = FigureInfo(
        data={"ranked": ranked.assign(obeys_law=law, hollow=hollow)},
        limits={"x": ax.get_xlim()},
        legend=legend_entries(fig),
        notes=notes,
    )
    return fig, info


def plot_stiffness_ranking(sub: pd.DataFrame, path: Path, substrate: str, top: int = 15) -> Path:
    """Save :func:`figure_stiffness_ranking`."""
    fig, _ = figure_stiffness_ranking(sub, substrate, top)
    return save(fig, path)


def figure_stiffness_heatmaps(sub: pd.DataFrame, substrate: str) -> tuple[Any, FigureInfo]:
    """One k1 x k2 heat map of speed per k3 level, shared colour scale, the optimum
    boxed, non-converged cells hatched."""
    plt = pyplot()
    levels = [_levels(sub, j) for j in (1, 2, 3)]
    n3 = len(levels[2])
    fig, axes = plt.subplots(1, n3, figsize=(3.0 * n3 + 1.2, 3.9), squeeze=False)
    fig.subplots_adjust(left=0.05, right=0.9, bottom=0.24, top=0.82, wspace=0.25)
    valid = sub[sub["status"] != "failed"]
    vmin, vmax = (valid["speed_mm_s"].min(), valid["speed_mm_s"].max()) if len(valid) else (0, 1)
    best = _best(sub)
    label_of = {
        row[f"k{j}_stiffness_N_m_per_rad"]: row[f"k{j}_material"]
        for _, row in sub.iterrows()
        for j in (1, 2, 3)
    }
    im = None
    grids = {}
    n_hatched = 0
    for c, k3 in enumerate(levels[2]):
        ax = axes[0, c]
        grid = np.full((len(levels[1]), len(levels[0])), np.nan)
        part = sub[sub["k3_stiffness_N_m_per_rad"] == k3]
        hatched = []
        for _, row in part.iterrows():
            i = levels[1].index(row["k2_stiffness_N_m_per_rad"])
            j = levels[0].index(row["k1_stiffness_N_m_per_rad"])
            grid[i, j] = row["speed_mm_s"] if row["status"] != "failed" else np.nan
            if row["status"] == "not_converged":
                hatched.append((i, j))
        im = ax.imshow(grid, origin="lower", cmap="viridis", vmin=vmin, vmax=vmax, aspect="equal")
        for i, j in hatched:
            ax.add_patch(
                plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="///", ec="w", lw=0)
            )
        n_hatched += len(hatched)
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
                    color="k" if np.isnan(grid[i, j]) or grid[i, j] >= 0.5 * (vmin + vmax) else "w",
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
        grids[_tick_labels(sub, 3)[c]] = grid
    fig.colorbar(im, cax=fig.add_axes((0.92, 0.24, 0.012, 0.58)), label="speed [mm/s]")
    title = f"{substrate}: speed [mm/s] by k1 x k2 for each k3"
    handles = []
    if best is not None:
        title += f"; optimum {best['combination']} = {best['speed_mm_s']:.1f} mm/s"
        handles.append(plt.Rectangle((0, 0), 1, 1, fill=False, ec="red", lw=2.5, label="optimum"))
    if n_hatched:
        handles.append(
            plt.Rectangle(
                (0, 0), 1, 1, fc="0.5", hatch="///", ec="w", label="not converged (hatched)"
            )
        )
    if handles:
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8)
    fig.suptitle(title, fontsize=10)
    info = FigureInfo(
        data={"grids": grids},
        limits={"colour": (float(vmin), float(vmax))},
        legend=legend_entries(fig),
    )
    return fig, info


def plot_stiffness_heatmaps(sub: pd.DataFrame, path: Path, substrate: str) -> Path:
    """Save :func:`figure_stiffness_heatmaps`."""
    fig, _ = figure_stiffness_heatmaps(sub, substrate)
    return save(fig, path, tight=False)


def figure_uniform(table: pd.DataFrame) -> tuple[Any, FigureInfo]:
    """Speed against uniform stiffness, one curve per substrate (the paper's figure 8);
    non-converged points hollow."""
    plt = pyplot()
    stiff = [c for c in table.columns if c.endswith("_stiffness_N_m_per_rad")]
    is_uniform = table[stiff].nunique(axis=1) == 1
    uniform = table[is_uniform & (table["status"] != "failed")]
    n_failed = int((is_uniform & (table["status"] == "failed")).sum())
    notes = [f"{n_failed} failed uniform bodies left out"] if n_failed else []
    fig, ax = plt.subplots(figsize=(6, 3.8))
    drawn = {}
    any_hollow = False
    for c, (substrate, group) in enumerate(uniform.groupby("substrate", sort=False)):
        sub = group.sort_values(stiff[0])
        color = f"C{c % 10}"
        hollow = _not_converged(sub)
        ax.plot(sub[stiff[0]], sub["speed_mm_s"], "-", color=color, label=substrate)
        x, v = sub[stiff[0]].to_numpy(), sub["speed_mm_s"].to_numpy()
        ax.plot(x[~hollow], v[~hollow], "o", color=color)
        ax.plot(x[hollow], v[hollow], "o", mfc="white", mec=color, mew=1.5)
        any_hollow |= bool(hollow.any())
        drawn[substrate] = sub[[stiff[0], "speed_mm_s", "status"]].reset_index(drop=True)
    if any_hollow:
        ax.plot([], [], "o", mfc="white", mec="0.3", mew=1.5, label=NOT_CONVERGED)
    ax.set_xscale("log")
    ax.set_xlabel("uniform joint stiffness k [N m/rad]")
    ax.set_ylabel("speed [mm/s]")
    ax.xaxis.set_minor_formatter(plt.NullFormatter())
    ax.set_title(
        "Uniform bodies: speed against joint stiffness (simulation)"
        + "".join(f"\n{n}" for n in notes)
    )
    if len(uniform):
        ax.legend()
    else:
        ax.text(
            0.5, 0.5, "no uniform body computed successfully", transform=ax.transAxes, ha="center"
        )
    info = FigureInfo(
        data=drawn,
        limits={"x": ax.get_xlim(), "y": ax.get_ylim()},
        legend=legend_entries(fig),
        notes=notes,
    )
    return fig, info


def plot_uniform(table: pd.DataFrame, path: Path) -> Path:
    """Save :func:`figure_uniform`."""
    fig, _ = figure_uniform(table)
    return save(fig, path)


OUTLIER_FACTOR = 3.0
"""A curve whose converged maximum exceeds this many times the median of the curves' maxima
is drawn clipped, so the others stay readable."""


def speed_limits(table: pd.DataFrame) -> tuple[tuple[float, float], list[str]]:
    """y-limits of the frequency figure from the converged points and a note per curve or point
    that they leave out.

    The top is 10 % above the highest converged curve maximum, leaving out curves whose maximum
    exceeds ``OUTLIER_FACTOR`` times the median of all curves' maxima (clipped, with a note);
    non-converged points beyond the limits are noted too.
    """
    ok = table[table["status"] == "ok"]
    source = ok if len(ok) else table[table["status"] != "failed"]
    if not len(source):
        return (0.0, 1.0), []
    maxima = source.groupby(["substrate", "combination"], sort=False)["speed_mm_s"].max()
    reference = max(float(maxima.median()), 1e-9)
    kept = maxima[maxima <= OUTLIER_FACTOR * reference] if reference > 0 else maxima
    if not len(kept):
        kept = maxima
    top = float(kept.max())
    bottom = float(source["speed_mm_s"].min())
    span = max(top - min(bottom, 0.0), 1e-9)
    limits = (min(bottom, 0.0) - 0.05 * span, top + 0.1 * span)
    notes = []
    for (substrate, combo), peak in maxima.items():
        if peak > limits[1]:
            notes.append(
                f"{substrate} {combo} clipped: reaches {peak:.0f} mm/s "
                f"(more than {OUTLIER_FACTOR:g} x the median curve maximum)"
            )
    drawn = table[table["status"] == "not_converged"]
    outside = drawn[(drawn["speed_mm_s"] > limits[1]) | (drawn["speed_mm_s"] < limits[0])]
    if len(outside):
        notes.append(f"{len(outside)} non-converged points beyond the axis left out")
    return limits, notes


def figure_frequency(
    table: pd.DataFrame, peaks: pd.DataFrame, default_omega_rad_s: float | None = None
) -> tuple[Any, FigureInfo]:
    """Speed against drive frequency, a curve per stiffness distribution, a panel per substrate
    (the paper's figures 12 and 13). Converged points solid, non-converged dashed and hollow;
    forward-speed maxima (upward triangles) at converged points; the default drive frequency
    marked at ``default_omega_rad_s`` (no marker if None); y-limits from the converged data
    (:func:`speed_limits`), with a note in the figure for what they leave out."""
    plt = pyplot()
    substrates = list(dict.fromkeys(table["substrate"]))
    fig, axes = plt.subplots(
        1, len(substrates), figsize=(6.2 * len(substrates), 4.6), squeeze=False, sharey=True
    )
    combos = list(dict.fromkeys(table["combination"]))
    colors = plt.cm.tab10(np.linspace(0, 1, 10))
    limits, notes = speed_limits(table)
    n_failed = int((table["status"] == "failed").sum())
    if n_failed:
        notes.append(f"{n_failed} failed points left out")
    status = table.set_index(["substrate", "combination", "omega_rad_s"])["status"]
    drawn_curves: dict[tuple[str, str], pd.DataFrame] = {}
    drawn_peaks = []
    any_hollow = False
    for ax, substrate in zip(axes[0], substrates):
        for c, combo in enumerate(combos):
            color = colors[c % 10]
            curve = table[
                (table["substrate"] == substrate) & (table["combination"] == combo)
            ].sort_values("omega_rad_s")
            if not len(curve):
                continue
            omega = curve["omega_rad_s"].to_numpy()
            speed = curve["speed_mm_s"].where(curve["status"] != "failed").to_numpy()
            ok = (curve["status"] == "ok").to_numpy()
            hollow = _not_converged(curve)
            ax.plot(omega, speed, "--", lw=1.0, color=color, alpha=0.8)  # through every point
            ax.plot(omega, np.where(ok, speed, np.nan), "-", lw=1.6, color=color, label=combo)
            ax.plot(omega[hollow], speed[hollow], "o", ms=4, mfc="white", mec=color, mew=1.0)
            ax.plot(omega[ok], speed[ok], "o", ms=2.5, color=color)  # isolated ones show too
            any_hollow |= bool(hollow.any())
            drawn_curves[(substrate, combo)] = curve[["omega_rad_s", "speed_mm_s", "status"]]
            pk = peaks[(peaks["substrate"] == substrate) & (peaks["combination"] == combo)]
            pk = pk[pk["speed_mm_s"] > 0.0]
            converged = [status.get((substrate, combo, w)) == "ok" for w in pk["omega_rad_s"]]
            pk = pk[np.array(converged, dtype=bool)]
            ax.plot(pk["omega_rad_s"], pk["speed_mm_s"], "^", color=color, ms=7, mec="k", mew=0.5)
            drawn_peaks.append(pk)
        ax.axhline(0.0, color="0.5", lw=0.8)
        if default_omega_rad_s is not None:
            ax.axvline(default_omega_rad_s, color="0.3", ls=":", lw=1.2)
        ax.set_ylim(*limits)
        ax.set_xlabel("drive frequency omega [rad/s]")
        ax.set_title(substrate)
    axes[0, 0].set_ylabel("speed [mm/s]")
    last = axes[0, -1]
    last.plot([], [], "^", color="0.6", mec="k", mew=0.5, label="local maximum (converged)")
    if any_hollow:
        last.plot(
            [],
            [],
            "--o",
            color="0.5",
            mfc="white",
            lw=1.0,
            ms=4,
            label="not converged (hollow, dashed)",
        )
    if default_omega_rad_s is not None:
        last.plot([], [], ":", color="0.3", label=f"default drive {default_omega_rad_s:g} rad/s")
    last.legend(title="(k1,k2,k3)", loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.suptitle("Speed against drive frequency", fontsize=11)
    if notes:
        fig.text(
            0.01, 0.01, "Left out: " + "; ".join(notes), fontsize=8, color="tab:red", va="bottom"
        )
    fig.tight_layout(rect=(0.0, 0.06 if notes else 0.0, 1.0, 1.0))
    info = FigureInfo(
        data={
            "curves": drawn_curves,
            "peaks": pd.concat(drawn_peaks) if drawn_peaks else peaks.iloc[:0],
        },
        limits={"y": axes[0, 0].get_ylim(), "x": axes[0, 0].get_xlim()},
        legend=legend_entries(fig),
        notes=notes,
    )
    return fig, info


def plot_frequency(
    table: pd.DataFrame, peaks: pd.DataFrame, path: Path, default_omega_rad_s: float | None = None
) -> Path:
    """Save :func:`figure_frequency`."""
    fig, _ = figure_frequency(table, peaks, default_omega_rad_s)
    return save(fig, path)
