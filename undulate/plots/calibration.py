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
    are drawn as the speed difference against the margin (the bar: one sigma above it)."""
    plt = pyplot()
    terms = result.problem.terms
    fig, ax = plt.subplots(figsize=(7.5, 0.28 * len(terms) + 1.6))
    y = np.arange(len(terms))
    obs = np.array([t.observed for t in terms])
    sig = np.array([t.sigma for t in terms])
    pred = np.asarray(result.predictions, dtype=float)
    # put each term on its own scale: (value - observed) / sigma would hide the sizes, so
    # draw values and annotate the kind
    ax.errorbar(obs, y, xerr=sig, fmt="o", color="0.3", label="observed ± sigma (order: margin)")
    ax.plot(pred, y, "x", color="C3", label="predicted")
    ax.set_yticks(y, [f"{t.kind}: {t.label}"[:60] for t in terms], fontsize=6)
    ax.invert_yaxis()
    ax.set_xlabel("speed [mm/s], speed difference [mm/s], ratio or metric value")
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
