"""Model against experiment in one figure (``undulate compare``): marker paths and body
snapshots in the centre-of-mass frame, phase-aligned, the lateral amplitude profile along the
body, and every metric's difference with its uncertainty."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from undulate.plots.style import FigureInfo, legend_entries, pyplot, save

RUN_STYLE = {"color": "tab:blue", "label": "model (run)"}
TRIAL_STYLE = {"color": "tab:orange", "label": "experiment (trial)"}
N_SNAPSHOTS = 4


def _body_frame(xy: np.ndarray, com: np.ndarray) -> np.ndarray:
    """Markers relative to the centre of mass, x along the window's displacement [mm]."""
    disp = com[-1] - com[0]
    along = disp / max(float(np.hypot(*disp)), 1e-12)
    rot = np.array([along, [-along[1], along[0]]])  # rows: along, lateral
    return 1e3 * ((xy - com[:, None, :]) @ rot.T)


def _phase_mean(rel: np.ndarray, t: np.ndarray, spp: int, period: float, psi: float) -> np.ndarray:
    """The mean period of ``rel`` (over the window's periods), starting at drive phase 0 of
    the head's lateral motion (``cos(w t + psi)`` peaks at phase 0): (spp, K, 2)."""
    n = (t.size - 1) // spp
    periods = rel[: n * spp].reshape(n, spp, *rel.shape[1:]).mean(axis=0)
    # the sample whose phase w t + psi is a multiple of 2 pi comes first
    phase0 = ((-psi / (2.0 * math.pi / period) - t[0]) % period) / period
    return np.roll(periods, -round(phase0 * spp) % spp, axis=0)


def figure_compare(
    *,
    windows: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, float]],
    keys: tuple[str, ...],
    trial_metrics: Any,
    run_metrics: Any,
    rows: pd.DataFrame,
    title: str = "",
) -> tuple[Any, FigureInfo]:
    """The four panels of the module docstring; trial and run drawn alike, run in blue.

    ``windows`` maps ``run`` and ``trial`` to the measured window of each: times (M,), markers
    (M, K, 2) and centre of mass (M, 2) [m], and the phase ``psi`` of the head's lateral motion
    (``cos(w t + psi)``); ``keys`` names the K marker places; the metrics are
    ``undulate.tracks.metrics.TrackMetrics``."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(12, 8.6))
    (ax_path, ax_snap), (ax_amp, ax_diff) = axes
    info = FigureInfo()
    means = {}
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, len(keys)))
    for name, m in (("run", run_metrics), ("trial", trial_metrics)):
        t, xy, com, psi = windows[name]
        rel = _body_frame(xy, com)
        mean = _phase_mean(rel, t, m.samples_per_period, m.period_s, psi)
        means[name] = mean
        phase = np.arange(mean.shape[0]) / mean.shape[0]
        if name == "trial":  # every period of the trial, thin, behind its mean
            n_per = (t.size - 1) // m.samples_per_period
            shift = round(
                ((-psi / (2.0 * math.pi / m.period_s) - t[0]) % m.period_s)
                / m.period_s
                * m.samples_per_period
            )
            for j in range(n_per):
                one = np.roll(
                    rel[j * m.samples_per_period : (j + 1) * m.samples_per_period], -shift, axis=0
                )
                for k in range(rel.shape[1]):
                    ax_path.plot(phase, one[:, k, 1], lw=0.5, alpha=0.3, color=colors[k])
        for k in range(rel.shape[1]):
            ax_path.plot(
                phase,
                mean[:, k, 1],
                "--" if name == "trial" else "-",
                lw=1.6,
                color=colors[k],
                label=keys[k] if name == "run" else None,
            )
    ax_path.set_xlabel("drive phase [fraction of the period; 0: head's lateral peak]")
    ax_path.set_ylabel("lateral offset from the centre of mass [mm]")
    ax_path.set_title(
        "Marker paths in the centre-of-mass frame, phase-aligned\n"
        "model solid, experiment dashed (its single periods thin)",
        fontsize=10,
    )
    ax_path.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7)

    # snapshots: the mean period's body at phases 0, 1/4, 1/2, 3/4, offset downwards
    span = max(float(np.ptp(means["run"][..., 1])), float(np.ptp(means["trial"][..., 1])), 1e-6)
    step = 1.3 * span
    ticks = []
    for j in range(N_SNAPSHOTS):
        base = -j * step
        ticks.append(base)
        for name, style, ls in (("run", RUN_STYLE, "-"), ("trial", TRIAL_STYLE, "--")):
            mean = means[name]
            row = mean[round(j * mean.shape[0] / N_SNAPSHOTS) % mean.shape[0]]
            ax_snap.plot(
                row[:, 0],
                row[:, 1] + base,
                ls,
                marker="o",
                ms=3,
                lw=1.6,
                color=style["color"],
                label=style["label"] if j == 0 else None,
            )
        ax_snap.axhline(base, color="0.85", lw=0.6, zorder=0)
    ax_snap.set_yticks(ticks, [f"{j / N_SNAPSHOTS:.2f} T" for j in range(N_SNAPSHOTS)])
    ax_snap.grid(False)
    ax_snap.set_xlabel("along the displacement, from the centre of mass [mm] (head at right)")
    ax_snap.set_ylabel("drive phase (head's lateral motion)")
    ax_snap.set_title(
        f"Mean body shape at four phases, aligned\noffset {step:.1f} mm each; lateral axis "
        "stretched",
        fontsize=10,
    )
    ax_snap.legend(loc="upper left", fontsize=8)

    arc_t = 1e3 * np.asarray(trial_metrics.arc_length_m)
    arc_r = 1e3 * np.asarray(run_metrics.arc_length_m)
    amp_r = [a.value for a in run_metrics.amplitudes_mm]
    amp_t = [a.value for a in trial_metrics.amplitudes_mm]
    se_t = [2.0 * (a.se if math.isfinite(a.se) else 0.0) for a in trial_metrics.amplitudes_mm]
    ax_amp.plot(arc_r, amp_r, "-o", ms=4, **RUN_STYLE)
    ax_amp.errorbar(
        arc_t,
        amp_t,
        yerr=se_t,
        fmt="s",
        ms=5,
        capsize=3,
        color=TRIAL_STYLE["color"],
        label=f"{TRIAL_STYLE['label']} +- 2 se",
    )
    ax_amp.set_xlabel("marker position along the body, from the tail tip [mm]")
    ax_amp.set_ylabel("lateral amplitude [mm]")
    ax_amp.set_ylim(0.0, 1.15 * max(*amp_r, *(a + e for a, e in zip(amp_t, se_t, strict=True))))
    ax_amp.set_title("Lateral amplitude profile along the body (tail left)")
    ax_amp.legend(loc="upper left", fontsize=8)

    shown = rows[np.isfinite(rows["relative_difference_pct"])].reset_index(drop=True)
    rel = shown["relative_difference_pct"].to_numpy()
    err = 2.0 * 100.0 * shown["difference_se"].to_numpy() / np.abs(shown["run"].to_numpy())
    y = np.arange(len(shown))[::-1]
    ax_diff.barh(y, rel, color=np.where(np.abs(rel) <= err, "0.6", "tab:red"), height=0.6)
    ax_diff.errorbar(rel, y, xerr=err, fmt="none", ecolor="k", capsize=3, lw=1)
    ax_diff.axvline(0.0, color="k", lw=0.8)
    ax_diff.set_yticks(y, shown["metric"])
    ax_diff.set_xlabel("(trial - run) / run [%], bars +- 2 se; red: outside 2 se")
    ax_diff.set_title("Differences, metric by metric")
    lim = max(5.0, 1.15 * float(np.nanmax(np.abs(rel) + err)) if len(rel) else 5.0)
    ax_diff.set_xlim(-lim, lim)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    info.data = {"rows": shown, "mean_period_mm": means, "snapshot_offset_mm": step}
    info.limits = {"diff x": ax_diff.get_xlim(), "amp y": ax_amp.get_ylim()}
    info.legend = legend_entries(fig)
    return fig, info


def plot_compare(path: Path, **kwargs: Any) -> Path:
    """Save :func:`figure_compare`."""
    fig, _ = figure_compare(**kwargs)
    return save(fig, path)
