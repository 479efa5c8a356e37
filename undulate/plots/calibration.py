"""Figures of a calibration: observed against predicted (with error bars), the parameter
profiles, the correlation matrix. matplotlib is imported inside the functions."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from undulate.plots.style import pyplot, save

# The panels of the observed-predicted figure: terms of one unit share an axis. Each panel:
# its key (see _panel_of), axis label, factor from the term's unit to the axis's, and whether
# zero is a reference (an ordering holds to the right of it).
_PANELS = (
    ("speed", "speed [mm/s]", 1.0, False),
    ("order mm/s", "speed difference, faster - other [mm/s] (observed: the margin)", 1.0, True),
    ("order fraction", "relative speed difference, faster - other [% of their mean]", 100.0, True),
    ("ratio", "ratio [-]", 1.0, False),
    ("metric", "metric value (unit in the metric's name)", 1.0, False),
)


def _panel_of(term: Any) -> str:
    return f"order {term.unit}" if term.kind == "order" else term.kind


def figure_observed_predicted(result: Any, shown: list[tuple[int, str]], title: str = "") -> Any:
    """Each residual term: the observation (with its sigma) and the model's value, one panel
    per kind of quantity (speeds, absolute or relative speed differences, ratios, metrics), so
    that each is drawn on its own scale. An order's observation is its margin (the bar: one
    sigma); an ordering against many bodies (``than: grid``) is shown by its closest
    challenger only: ``shown`` lists the terms drawn with their labels, as
    :func:`undulate.calibration.outputs.shown_terms` gives them."""
    plt = pyplot()
    groups = []
    for key, xlabel, factor, zero in _PANELS:
        items = [(i, lab) for i, lab in shown if _panel_of(result.problem.terms[i]) == key]
        if items:
            groups.append((xlabel, factor, zero, items))
    heights = [len(items) + 1.6 for *_, items in groups]
    fig, axes = plt.subplots(
        len(groups),
        1,
        figsize=(8.5, 0.26 * sum(heights) + 0.6),
        squeeze=False,
        gridspec_kw={"height_ratios": heights},
    )
    for ax, (xlabel, factor, zero, items) in zip(axes[:, 0], groups):
        terms = [result.problem.terms[i] for i, _ in items]
        y = np.arange(len(terms))
        obs = factor * np.array([t.observed for t in terms])
        sig = factor * np.array([t.sigma for t in terms])
        pred = factor * np.array([float(result.predictions[i]) for i, _ in items])
        ax.errorbar(obs, y, xerr=sig, fmt="o", color="0.3", label="observed ± sigma")
        ax.plot(pred, y, "x", color="C3", mew=1.5, label="predicted")
        ax.set_yticks(y, [label[:80] for _, label in items], fontsize=6)
        ax.set_ylim(len(terms) - 0.5, -0.5)
        ax.set_xlabel(xlabel, fontsize=8)
        if zero:
            ax.axvline(0.0, color="0.6", lw=0.8)
    axes[0, 0].legend(loc="best", fontsize=7)
    axes[0, 0].set_title(title or "observed vs predicted")
    fig.tight_layout()
    return fig


def figure_profiles(result: Any, threshold: float) -> Any:
    """Profile chi^2 of each parameter (others re-fitted), with the 95 % ``threshold`` of
    Δχ² (dashed); values above five times the threshold are drawn at that height as
    triangles."""
    plt = pyplot()
    profiles = result.profiles
    n = max(len(profiles), 1)
    cols = min(n, 4)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    floor = min([result.chi2] + [min(p.chi2) for p in profiles]) if profiles else 0.0
    top = 5 * threshold  # the interval's neighbourhood; higher points are clipped
    for ax, prof, par, val in zip(axes.flat, profiles, result.problem.parameters, result.values):
        delta = np.array(prof.chi2) - floor
        ax.plot(prof.values, np.minimum(delta, top), "o-", ms=3)
        clipped = delta > top
        if clipped.any():
            ax.plot(np.array(prof.values)[clipped], np.full(clipped.sum(), top), "^", color="C0")
        ax.axhline(threshold, color="C3", lw=0.8, ls="--")
        ax.axvline(val, color="0.5", lw=0.8)
        ax.set_ylim(-0.05 * top, 1.08 * top)
        _bounds_axis(ax, par.low, par.high, par.scale == "log")
        ax.set_title(f"{par.name}\n{prof.label}", fontsize=7)
        ax.set_ylabel("Δχ²")
    for ax in list(axes.flat)[len(profiles) :]:
        ax.axis("off")
    fig.tight_layout()
    return fig


def _bounds_axis(ax: Any, low: float, high: float, log: bool) -> None:
    """The x axis over the parameter's bounds (a little beyond, so that points on a bound
    show whole), with plain-number ticks: decades on a wide log axis, 1-2-5 on a narrower one,
    or the bounds and their geometric middle when the range is too narrow for those."""
    from matplotlib.ticker import (  # lazy: matplotlib at the first figure
        FuncFormatter,
        LogLocator,
        NullLocator,
    )

    if not log:
        pad = 0.04 * (high - low)
        ax.set_xlim(low - pad, high + pad)
        return
    ax.set_xscale("log")
    pad = (high / low) ** 0.04
    ax.set_xlim(low / pad, high * pad)
    ax.xaxis.set_minor_locator(NullLocator())
    subs = (1.0, 2.0, 5.0) if math.log10(high / low) <= 1.5 else (1.0,)
    ticks = [t for t in LogLocator(subs=subs).tick_values(low, high) if low <= t <= high]
    if len(ticks) < 2:
        ax.set_xticks(np.geomspace(low, high, 3))
    else:
        ax.xaxis.set_major_locator(LogLocator(subs=subs))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.3g}"))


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
    ax.set_title("parameter correlations\n(from the Jacobian)", fontsize=9)
    return fig


def plot_calibration(
    run_dir: Path,
    result: Any,
    *,
    shown: list[tuple[int, str]],
    profile_threshold: float,
    title: str = "",
) -> list[Path]:
    """Save the three figures into ``run_dir`` (``shown``: see
    :func:`figure_observed_predicted`; ``profile_threshold``: see :func:`figure_profiles`)."""
    observed = figure_observed_predicted(result, shown, title)
    out = [save(observed, run_dir / "observed_predicted.png")]
    if result.profiles:
        out.append(save(figure_profiles(result, profile_threshold), run_dir / "profiles.png"))
    if len(result.problem.parameters) > 1:  # one parameter has no correlations to draw
        out.append(save(figure_correlations(result), run_dir / "correlations.png"))
    return out


def plot_reach(result: Any, path: Path, axis_labels: dict[str, str]) -> Path:
    """One panel per ordering: over the scan's first two parameters (the best over any
    further ones), the rank of the ordering's faster body among its bodies (colour; 1 =
    the ordering holds, outlined) and the fastest body there (text). ``axis_labels`` names
    each parameter's axis."""
    from matplotlib.colors import LogNorm  # lazy: matplotlib at the first figure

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
        ax.set_xlabel(axis_labels[px], fontsize=7)
        if py:
            ax.set_ylabel(axis_labels[py], fontsize=7)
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
