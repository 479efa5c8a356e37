"""Figures of the bench-test fits: arrays in, PNG out (written atomically).

matplotlib is imported inside the functions on the Agg backend; every figure is closed after
saving. The functions know nothing of the fitting: they draw the numbers they are given.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from undulate.plots.style import STYLE, pyplot
from undulate.storage import atomic_path


@contextmanager
def _figure(path: str | Path, **subplots: Any) -> Iterator[tuple[Any, Any]]:
    """A figure in the house style, saved atomically to ``path`` and closed on exit."""
    plt = pyplot()
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(**subplots)
        try:
            yield fig, axes
            fig.tight_layout()
            with atomic_path(path) as tmp:
                fig.savefig(tmp, format="png")
        finally:
            plt.close(fig)


def plot_stiffness(
    path: str | Path,
    *,
    deflection_m: np.ndarray,
    force_N: np.ndarray,
    specimen: np.ndarray | None,
    slope_N_per_m: float,
    specimen_slopes: dict[str, float] | None = None,
    label: str = "fit",
    title: str = "",
) -> Path:
    """Force against tip deflection, one marker colour per specimen, the fitted line ``F = c v``."""
    v_mm = np.asarray(deflection_m) * 1e3
    f = np.asarray(force_N)
    with _figure(path, figsize=(6.4, 4.6)) as (_fig, ax):
        groups = (
            [("data", np.ones(v_mm.size, dtype=bool))]
            if specimen is None
            else [
                (f"specimen {s}", np.asarray(specimen) == s)
                for s in dict.fromkeys(np.asarray(specimen).tolist())
            ]
        )
        colours = [f"C{i % 10}" for i in range(len(groups))]
        for (name, sel), colour in zip(groups, colours):
            ax.plot(v_mm[sel], f[sel], "o", ms=5, color=colour, alpha=0.8, label=name)
        grid = np.linspace(0.0, float(v_mm.max()) * 1.05, 50)
        for (name, _), colour in zip(groups, colours):
            slope = (specimen_slopes or {}).get(name.removeprefix("specimen "))
            if slope is not None and specimen is not None:
                ax.plot(grid, slope * grid * 1e-3, "-", lw=0.8, color=colour, alpha=0.5)
        ax.plot(grid, slope_N_per_m * grid * 1e-3, "k-", lw=2, label=label)
        ax.set_xlabel("tip deflection v(l) [mm]")
        ax.set_ylabel("tip force F [N]")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=min(0.0, float(f.min()) * 1.05))
        ax.set_title(title)
        ax.legend(loc="upper left", fontsize=9)
    return Path(path)


def plot_damping(
    path: str | Path,
    *,
    time_s: np.ndarray,
    signal: np.ndarray,
    signal_column: str,
    peak_times_s: np.ndarray,
    peak_values: np.ndarray,
    trough_times_s: np.ndarray,
    trough_values: np.ndarray,
    amplitudes: np.ndarray,
    log_fit_intercept: float,
    log_fit_slope: float,
    log_decrement: float,
    title: str = "",
) -> Path:
    """Decay trace with the peaks and troughs used; ``ln`` of peak-to-peak amplitude per cycle."""
    is_angle = signal_column == "angle_rad"
    scale, unit = (1.0, "rad") if is_angle else (1e3, "mm")
    quantity = "angle" if is_angle else "tip displacement"
    with _figure(path, nrows=2, figsize=(7.0, 6.4), gridspec_kw={"height_ratios": [3, 2]}) as (
        _fig,
        axes,
    ):
        ax, bx = axes
        ax.plot(
            time_s,
            np.asarray(signal) * scale,
            "-",
            color="0.35",
            lw=1,
            label="trace (rest offset removed)",
        )
        ax.plot(
            peak_times_s, np.asarray(peak_values) * scale, "v", color="C3", ms=6, label="peaks used"
        )
        ax.plot(
            trough_times_s,
            np.asarray(trough_values) * scale,
            "^",
            color="C0",
            ms=6,
            label="troughs used",
        )
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_xlabel("time t [s]")
        ax.set_ylabel(f"{quantity} [{unit}]")
        ax.set_title(title)
        ax.legend(loc="upper right", fontsize=9)
        cycle = np.arange(len(amplitudes))
        bx.plot(
            cycle,
            np.log(np.asarray(amplitudes) * scale),
            "o",
            color="C3",
            label="ln(peak-to-peak amplitude)",
        )
        bx.plot(
            cycle,
            log_fit_intercept + np.log(scale) + log_fit_slope * cycle,
            "k-",
            lw=1.5,
            label=f"log fit: slope {log_fit_slope:.4g} per cycle",
        )
        bx.plot(
            [cycle[0], cycle[-1]],
            np.log(np.asarray(amplitudes)[[0, -1]] * scale),
            "--",
            color="C2",
            lw=1.2,
            label=f"two-point decrement δ = {log_decrement:.4g}",
        )
        bx.set_xlabel("cycle number i [-]")
        bx.set_ylabel(f"ln(a_i / 1 {unit}) [-]")
        bx.legend(loc="upper right", fontsize=9)
    return Path(path)


def plot_friction(
    path: str | Path,
    *,
    speed_m_s: np.ndarray,
    mu: np.ndarray,
    speeds_m_s: np.ndarray,
    mu_mean: np.ndarray,
    mu_std: np.ndarray,
    curves: Sequence[tuple[str, np.ndarray, np.ndarray, bool]],
    ylabel: str = "friction coefficient μ [-]",
    title: str = "",
) -> Path:
    """mu against speed: samples, per-speed mean ± std, fitted laws (the chosen one bold)."""
    with _figure(path, figsize=(6.4, 4.6)) as (_fig, ax):
        ax.plot(np.asarray(speed_m_s) * 1e3, mu, ".", color="0.6", ms=4, label="samples")
        err = np.where(np.isfinite(mu_std), mu_std, 0.0)
        ax.errorbar(
            np.asarray(speeds_m_s) * 1e3,
            mu_mean,
            yerr=err,
            fmt="o",
            color="k",
            ms=5,
            capsize=3,
            label="mean ± std per speed",
        )
        styles = iter(["--", ":", "-."])
        for i, (label, v, curve, best) in enumerate(curves):
            ax.plot(
                np.asarray(v) * 1e3,
                curve,
                "-" if best else next(styles),
                lw=2.2 if best else 1.2,
                color=f"C{i}",
                label=label + (" ← chosen" if best else ""),
            )
        ax.set_xlabel("pulling speed v [mm/s]")
        ax.set_ylabel(ylabel)
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        ax.set_title(title)
        ax.legend(loc="best", fontsize=8.5)
    return Path(path)
