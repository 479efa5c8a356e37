"""Frequency sweeps with each servo model side by side (``make freq-servo``, docs/model.md §3.1).

Reads the ``points.parquet`` of one frequency sweep per servo model and writes, to one folder,
``speed_vs_omega_servo.png`` (speed against drive frequency per substrate, one column per servo
model, and the achieved servo amplitude against frequency below) and ``servo_peaks.parquet`` /
``servo_peaks.csv``: per model, substrate and body, the frequency of the fastest converged point
and its speed and achieved amplitude (``at_grid_edge`` when that is the first or last frequency,
so no peak inside the grid).

``python -m undulate.servo_compare --out FOLDER NAME=SWEEP_FOLDER ...``
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from undulate.plots.style import pyplot, save
from undulate.storage import atomic_path
from undulate.sweeps.tables import USED_DEFAULT


def load_sweeps(folders: Mapping[str, Path]) -> pd.DataFrame:
    """Every point of each model's sweep, with a ``servo`` column; missing sweeps are skipped."""
    frames = []
    for name, folder in folders.items():
        path = Path(folder) / "points.parquet"
        if path.is_file():
            frames.append(pd.read_parquet(path).assign(servo=name))
    if not frames:
        raise FileNotFoundError("no points.parquet in any of the sweep folders")
    return pd.concat(frames, ignore_index=True)


def peak_table(points: pd.DataFrame) -> pd.DataFrame:
    """Fastest converged point per servo model, substrate and body (see the module docstring)."""
    used = points[points["status"].isin(USED_DEFAULT)]
    rows = []
    for (servo, substrate, combo), group in used.groupby(
        ["servo", "substrate", "combination"], sort=False
    ):
        best = group.loc[group["speed_mm_s"].idxmax()]
        omegas = points[
            (points["servo"] == servo)
            & (points["substrate"] == substrate)
            & (points["combination"] == combo)
        ]["omega_rad_s"]
        rows.append(
            {
                "servo": servo,
                "substrate": substrate,
                "combination": combo,
                "peak_omega_rad_s": float(best["omega_rad_s"]),
                "peak_speed_mm_s": float(best["speed_mm_s"]),
                "servo_amplitude_rad": float(best["servo_amplitude_rad"]),
                "servo_saturated_pct": float(best["servo_saturated_pct"]),
                "at_grid_edge": bool(best["omega_rad_s"] in (omegas.min(), omegas.max())),
                "n_used": len(group),
                "n_points": len(omegas),
            }
        )
    return pd.DataFrame(rows)


def figure_servo_frequency(points: pd.DataFrame) -> tuple[Any, dict[str, Any]]:
    """Speed against omega per substrate (rows) and servo model (columns), converged points
    only, one line per body; the last row the achieved servo amplitude [deg]."""
    plt = pyplot()
    servos = list(dict.fromkeys(points["servo"]))
    substrates = list(dict.fromkeys(points["substrate"]))
    combos = list(dict.fromkeys(points["combination"]))
    colors = dict(zip(combos, plt.cm.viridis(np.linspace(0.0, 0.9, len(combos))), strict=True))
    styles = dict(zip(substrates, ("-", "--", ":", "-."), strict=False))
    n_rows = len(substrates) + 1
    fig, axes = plt.subplots(
        n_rows, len(servos), figsize=(4.2 * len(servos), 2.9 * n_rows), sharex=True, squeeze=False
    )
    used = points[points["status"].isin(USED_DEFAULT)].sort_values("omega_rad_s")
    limits = (used["speed_mm_s"].min(), used["speed_mm_s"].max())
    for c, servo in enumerate(servos):
        for r, substrate in enumerate(substrates):
            ax = axes[r, c]
            sub = used[(used["servo"] == servo) & (used["substrate"] == substrate)]
            for combo in combos:
                curve = sub[sub["combination"] == combo]
                ax.plot(
                    curve["omega_rad_s"],
                    curve["speed_mm_s"],
                    color=colors[combo],
                    lw=1.2,
                    label=combo,
                )
            ax.set_title(f"{servo}, {substrate}", fontsize=9)
            ax.set_ylim(min(0.0, limits[0]), 1.05 * limits[1])
            if c == 0:
                ax.set_ylabel("speed [mm/s]")
        ax = axes[-1, c]
        sub = used[used["servo"] == servo]
        for (substrate, combo), curve in sub.groupby(["substrate", "combination"], sort=False):
            ax.plot(
                curve["omega_rad_s"],
                np.degrees(curve["servo_amplitude_rad"]),
                styles.get(substrate, "-"),
                color=colors[combo],
                lw=1.0,
            )
        ax.set_ylim(bottom=0.0)
        ax.set_title(
            f"{servo}: achieved amplitude ({', '.join(f'{s} {styles[s]}' for s in substrates)})",
            fontsize=8,
        )
        ax.set_xlabel("omega [rad/s]")
        if c == 0:
            ax.set_ylabel("servo amplitude [deg]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(combos), 6), fontsize=8)
    fig.suptitle(
        "Speed and achieved servo amplitude against drive frequency, per servo model", fontsize=11
    )
    fig.tight_layout(rect=(0.0, 0.05, 1.0, 0.97))
    return fig, {"servos": servos, "substrates": substrates, "combinations": combos}


def write_comparison(folders: Mapping[str, Path], out: Path) -> pd.DataFrame:
    """The figure and the peak table of the given sweeps under ``out``; returns the table."""
    out.mkdir(parents=True, exist_ok=True)
    points = load_sweeps(folders)
    peaks = peak_table(points)
    with atomic_path(out / "servo_peaks.parquet") as tmp:
        peaks.to_parquet(tmp, index=False)
    with atomic_path(out / "servo_peaks.csv") as tmp:
        peaks.to_csv(tmp, index=False, float_format="%.6g")
    fig, _ = figure_servo_frequency(points)
    save(fig, out / "speed_vs_omega_servo.png")
    return peaks


if __name__ == "__main__":  # make freq-servo
    import argparse
    import sys

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("sweeps", nargs="+", help="NAME=FOLDER, one per servo model")
    args = parser.parse_args()
    folders = dict(item.split("=", 1) for item in args.sweeps)
    table = write_comparison({k: Path(v) for k, v in folders.items()}, args.out)
    for row in table.itertuples():
        edge = " (grid edge)" if row.at_grid_edge else ""
        sys.stdout.write(
            f"{row.servo:13s} {row.substrate:10s} {row.combination:8s} peak "
            f"{row.peak_omega_rad_s:6.2f} rad/s: {row.peak_speed_mm_s:7.2f} mm/s, amplitude "
            f"{math.degrees(row.servo_amplitude_rad):5.1f} deg{edge}\n"
        )
    sys.stdout.write(f"files {args.out}\n")
