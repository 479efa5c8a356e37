"""Figures of a calibration: observed against predicted (with error bars), the parameter
profiles, the correlation matrix. matplotlib is imported inside the functions."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from undulate.plots.style import pyplot, save


def figure_observed_predicted(result: Any, title: str = "") -> Any:
    """Each residual term: the observation (with its sigma) and the model's value. Orders
    are drawn as the speed difference (absolute or relative) against the margin; an
    ordering against many bodies (``than: grid``) as its closest challenger only."""
    from undulate.calibration.outputs import shown_terms

    plt = pyplot()
    shown = shown_terms(result)
    terms = [result.problem.terms[i] for i, _ in shown]
    fig, ax = plt.subplots(figsize=(7.5, 0.28 * len(terms) + 1.6))
    y = np.arange(len(terms))
    obs = np.array([t.observed for t in terms])
    sig = np.array([t.sigma for t in terms])
    pred = np.array([float(result.predictions[i]) for i, _ in shown])
    # put each term on its own scale: (value - observed) / sigma would hide the sizes, so
    # draw values and annotate the kind
    ax.errorbar(obs, y, xerr=sig, fmt="o", color="0.3", label="observed ± sigma (order: margin)")
    ax.plot(pred, y, "x", color="C3", label="predicted")
    kinds = [f"{t.kind} (relative)" if t.relative else t.kind for t in terms]
    ax.set_yticks(y, [f"{k}: {label}"[:70] for k, (_, label) in zip(kinds, shown)], fontsize=6)
    ax.invert_yaxis()
    ax.set_xlabel("speed [mm/s], speed difference [mm/s or relative], ratio or metric value")
    ax.set_title(title or "observed vs predicted")
    ax.legend(loc="best", fontsize=7)
    return fig


def figure_profiles(result: Any) -> Any:
    """Profile chi^2 of each parameter (others re-fitted), with the 95 % threshold (dashed);
    values above five times the threshold are drawn at that height as triangles."""
    from undulate.calibration.identifiability import PROFILE_THRESHOLD

    plt = pyplot()
    profiles = result.profiles
    n = max(len(profiles), 1)
    cols = min(n, 4)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    floor = min([result.chi2] + [min(p.chi2) for p in profiles]) if profiles else 0.0
    from matplotlib.ticker import NullFormatter

    top = 5 * PROFILE_THRESHOLD  # the interval's neighbourhood; higher points are clipped
    for ax, prof, par, val in zip(axes.flat, profiles, result.problem.parameters, result.values):
        delta = np.array(prof.chi2) - floor
        ax.plot(prof.values, np.minimum(delta, top), "o-", ms=3)
        clipped = delta > top
        if clipped.any():
            ax.plot(np.array(prof.values)[clipped], np.full(clipped.sum(), top), "^", color="C0")
        ax.axhline(PROFILE_THRESHOLD, color="C3", lw=0.8, ls="--")
        ax.axvline(val, color="0.5", lw=0.8)
        ax.set_ylim(-0.05 * top, 1.08 * top)
        if par.scale == "log":
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title(f"{par.name}\n{prof.label}", fontsize=7)
        ax.set_ylabel("Δχ²")
    for ax in list(axes.flat)[len(profiles) :]:
        ax.axis("off")
    return fig


def figure_correlations(result: Any) -> Any:
    plt = pyplot()
    corr = np.array(result.uncertainty.correlations)
    names = [p.name for p in result.problem.parameters]
    fig, ax = plt.subplots(figsize=(0.5 * len(names) + 3, 0.5 * len(names) + 2.5))
    im = ax.imshow(corr, vmin=-1, vmax=1, cmap="RdBu_r")
    ax.set_xticks(range(len(names)), names, rotation=90, fontsize=6)
    ax.set_yticks(range(len(names)), names, fontsize=6)
    ax.grid(False)
    fig.colorbar(im, ax=ax, label="correlation")
    ax.set_title("parameter correlations (from the Jacobian)")
    return fig


def plot_calibration(run_dir: Path, result: Any, title: str = "") -> list[Path]:
    """Save the three figures into ``run_dir``."""
    out = [save(figure_observed_predicted(result, title), run_dir / "observed_predicted.png")]
    if result.profiles:
        out.append(save(figure_profiles(result), run_dir / "profiles.png"))
    if len(result.problem.parameters) > 0:
        out.append(save(figure_correlations(result), run_dir / "correlations.png"))
    return out


def plot_reach(result: Any, path: Path) -> Path:
    """One panel per ordering: over the scan's first two parameters (the best over any
    further ones), the rank of the ordering's faster body among its bodies (colour; 1 =
    the ordering holds, outlined) and the fastest body there (text)."""
    from matplotlib.colors import LogNorm

    from undulate.calibration.reach import short_path

    plt = pyplot()
    frame, params = result.table, result.parameters
    labels = list(dict.fromkeys(frame["observation"]))
    cols = min(len(labels), 4)
    rows = math.ceil(len(labels) / cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(3.7 * cols + 1.2, 3.3 * rows + 0.6), squeeze=False,
        constrained_layout=True,
    )  # fmt: skip
    px = params[0]
    py = params[1] if len(params) > 1 else None
    norm = LogNorm(1, max(float(frame["n_bodies"].max()), 2.0))
    cmap = plt.get_cmap("viridis_r")
    image = None
    for ax, label in zip(axes.flat, labels):
        g = frame[frame["observation"] == label]
        xs = sorted(g[px].unique())
        ys = sorted(g[py].unique()) if py else [0.0]
        rank = np.full((len(ys), len(xs)), np.nan)
        text = [["" for _ in xs] for _ in ys]
        for (ix, x), (iy, y) in ((a, b) for a in enumerate(xs) for b in enumerate(ys)):
            cell = g[(g[px] == x) & ((g[py] == y) if py else True)]
            if not len(cell):
                continue
            best = cell.sort_values(["rank", "gap_mm_s"]).iloc[0]
            rank[iy, ix] = best["rank"]
            text[iy][ix] = f"{best['fastest']}\n#{best['rank']:.0f}"
        image = ax.imshow(rank, origin="lower", cmap=cmap, norm=norm, aspect="auto")
        for iy in range(len(ys)):
            for ix in range(len(xs)):
                if rank[iy, ix] == 1:
                    ax.add_patch(
                        plt.Rectangle((ix - 0.5, iy - 0.5), 1, 1, fill=False, ec="C3", lw=2.2)
                    )
                light = math.isfinite(rank[iy, ix]) and norm(rank[iy, ix]) < 0.45
                ax.text(
                    ix, iy, text[iy][ix], ha="center", va="center", fontsize=6,
                    color="black" if light else "white",
                )  # fmt: skip
        ax.set_xticks(range(len(xs)), [f"{x:.3g}" for x in xs], fontsize=6)
        ax.set_yticks(range(len(ys)), [f"{y:.3g}" for y in ys] if py else [""], fontsize=6)
        ax.set_xlabel(short_path(px), fontsize=7)
        if py:
            ax.set_ylabel(short_path(py), fontsize=7)
        ax.grid(False)
        n = int(g["n_bodies"].iloc[0])
        ax.set_title(f"{label}\n{g['faster'].iloc[0]} among {n} bodies", fontsize=7.5)
    for ax in list(axes.flat)[len(labels) :]:
        ax.axis("off")
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.7, label="rank of the target body (1: it holds)")
    fig.suptitle(
        "Where each ordering holds (outlined); text: the fastest of its bodies there, and the "
        "target's rank",
        fontsize=9,
    )
    return save(fig, path, tight=False)
