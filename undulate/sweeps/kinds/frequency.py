"""Frequency sweeps: drive frequencies x joint sets x substrates; the summary is every peak of
forward speed against omega, one curve per substrate and body."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from undulate import config as cfg
from undulate.config import FrequencySweep
from undulate.sweeps.kinds.base import SweepKind

if TYPE_CHECKING:
    import pandas as pd

    from undulate.sweeps.grid import Point


class FrequencyKind(SweepKind):
    command = "sweep-frequency"
    default_config = "sweep_frequency.yaml"
    help = "Drive-frequency grid x stiffness distributions x substrates; speed peaks per curve."
    summary_file = "peaks.parquet"
    summary_users = "ranks and peaks"

    def config_model(self) -> type[cfg.Model]:
        return FrequencySweep

    def points(self, sweep: cfg.FrequencySweep) -> list[Point]:
        from undulate.sweeps.grid import frequency_points  # lazy: CLI start-up

        return frequency_points(sweep)

    def summarise(self, table: pd.DataFrame) -> pd.DataFrame:
        return frequency_peaks(table)

    def figures(self, table: pd.DataFrame, summary: pd.DataFrame, out_dir: Path) -> list[Path]:
        """Speed against omega, one curve per substrate and body, peaks marked."""
        from undulate.plots import sweep as plots  # lazy: CLI start-up

        path = out_dir / "speed_vs_omega.png"
        return [plots.plot_frequency(table, summary, path, shipped_default_omega())]

    def report_lines(self, table: pd.DataFrame, summary: pd.DataFrame) -> list[str]:
        """Per curve (every substrate and body of the table), its highest forward-speed peak,
        or that it has none; a peak below the curve's highest used point says so."""
        if not len(table):
            return []
        lines = ["highest forward-speed peak per curve (omega rad/s: speed mm/s):"]
        key = "body_hash" if "body_hash" in table else "combination"
        for (substrate, body), rows in table.groupby(["substrate", key], sort=False):
            peaks = summary[(summary["substrate"] == substrate) & (summary[key] == body)]
            name = f"  {substrate:<10} {rows['combination'].iloc[0]:>10}  "
            if not len(peaks):
                lines.append(name + "no forward-speed peak among its used points")
                continue
            best = peaks.loc[peaks["speed_mm_s"].idxmax()]
            note = "" if best["is_curve_maximum"] else "  (the curve is higher at an end)"
            if best["is_curve_maximum"] and not best.get("maximum_decided", True):
                note += "  (not decided: another point may be as fast within the error bounds)"
            lines.append(name + f"{best['omega_rad_s']:6.2f}: {best['speed_mm_s']:.2f}{note}")
        return lines


PEAK_COLUMNS = [
    "substrate",
    "combination",
    "body_hash",
    "omega_rad_s",
    "speed_mm_s",
    "error_mm_s",
    "prominence_mm_s",
    "is_curve_maximum",
    "decided",
    "maximum_decided",
    "neighbours_adjacent",
    "n_curve_points",
    "n_unsettled",
    "n_left_out",
]


def frequency_peaks(table: pd.DataFrame) -> pd.DataFrame:
    """Every local maximum of forward speed against omega, one curve per substrate and body.

    A curve is one body (``body_hash``, its content: never a label or name) on one substrate,
    through its finished points (:func:`~undulate.sweeps.tables.used_runs`), each with the
    bound of its speed's remaining error (``error_mm_s``); ``n_unsettled`` counts the curve's
    ``not_converged`` points. A local maximum at a speed <= 0 is not listed: it is the slowest
    backward motion, not a peak of forward speed. ``decided`` says whether it is a local
    maximum for every speed inside the bounds (faster than both neighbours by more than the
    two bounds); ``is_curve_maximum`` marks the peak at the curve's highest point and
    ``maximum_decided`` whether that point is faster than every other of the curve by more
    than the bounds; ``neighbours_adjacent`` is False when points left out of the curve
    (failed) lie between the peak and a neighbour it was compared with; ``n_left_out`` counts
    them.
    """
    import numpy as np  # lazy: CLI start-up
    import pandas as pd  # lazy: CLI start-up
    from scipy.signal import find_peaks  # lazy: scipy, slow to import

    from undulate.sweeps.tables import BOUND_COLUMN, USED, lead, used_runs  # lazy: CLI start-up

    key = "body_hash" if "body_hash" in table else "combination"
    out = []
    for (substrate, _), group in table.groupby(["substrate", key], sort=False):
        grid = group.sort_values("omega_rad_s").reset_index(drop=True)
        keep = grid["status"].isin(USED).to_numpy()
        curve = used_runs(grid).sort_values("omega_rad_s")
        speed = curve["speed_mm_s"].to_numpy()
        if speed.size < 3:
            continue
        err = curve[BOUND_COLUMN].to_numpy()
        lo, hi = speed - err, speed + err
        idx, props = find_peaks(speed, prominence=0.0)
        top = int(np.argmax(speed))
        top_decided = lead(used_runs(curve)).decided
        at = curve.index.to_numpy()  # positions on the full grid
        for i, prom in zip(idx, props["prominences"]):
            if speed[i] <= 0.0:
                continue
            out.append(
                {
                    "substrate": substrate,
                    "combination": curve["combination"].iloc[i],
                    "body_hash": curve[key].iloc[i],
                    "omega_rad_s": float(curve["omega_rad_s"].iloc[i]),
                    "speed_mm_s": float(speed[i]),
                    "error_mm_s": float(err[i]),
                    "prominence_mm_s": float(prom),
                    "is_curve_maximum": bool(i == top),
                    "decided": bool(lo[i] > hi[i - 1] and lo[i] > hi[i + 1]),
                    "maximum_decided": bool(i == top and top_decided),
                    "neighbours_adjacent": bool(at[i + 1] - at[i - 1] == 2),
                    "n_curve_points": int(speed.size),
                    "n_unsettled": int((curve["status"] == "not_converged").sum()),
                    "n_left_out": int((~keep).sum()),
                }
            )
    return pd.DataFrame(out, columns=PEAK_COLUMNS)


def shipped_default_omega() -> float | None:
    """The drive frequency of the shipped default actuation (``configs/actuation/default``),
    which the frequency figure marks; None without shipped configs (a custom
    ``UNDULATE_CONFIG_DIR``): the figure then marks none."""
    try:
        return float(cfg.resolve_reference("actuation", "default", None)["omega_rad_s"])
    except Exception:
        return None
