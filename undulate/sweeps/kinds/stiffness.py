"""Stiffness sweeps: every combination of joint materials over the passive joints, per
substrate; the summary is each substrate's optimum against its best uniform body."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from undulate.config import StiffnessSweep
from undulate.sweeps.kinds.base import SweepKind

if TYPE_CHECKING:
    import pandas as pd

    from undulate import config as cfg
    from undulate.sweeps.grid import Point


class StiffnessKind(SweepKind):
    command = "sweep-stiffness"
    default_config = "sweep_stiffness.yaml"
    help = "Every combination of joint materials over the passive joints, per substrate."
    summary_file = "summary.parquet"
    summary_users = "ranks and summary"

    def config_model(self) -> type[cfg.Model]:
        return StiffnessSweep

    def points(self, sweep: cfg.StiffnessSweep) -> list[Point]:
        from undulate.sweeps.grid import stiffness_points  # lazy: CLI start-up

        return stiffness_points(sweep)

    def own_columns(self, table: pd.DataFrame) -> pd.DataFrame:
        """The paper's law column (bodies of three passive joints)."""
        return with_law_columns(table)

    def summarise(self, table: pd.DataFrame) -> pd.DataFrame:
        return stiffness_summary(table)

    def figures(self, table: pd.DataFrame, summary: pd.DataFrame, out_dir: Path) -> list[Path]:
        """Per substrate a ranking and heatmaps (three joints only), and the uniform bodies."""
        from undulate.plots import sweep as plots  # lazy: CLI start-up

        figs: list[Path] = []
        for substrate, sub in table.groupby("substrate", sort=False):
            if LAW_COLUMN in sub:
                figs.append(
                    plots.plot_stiffness_ranking(
                        sub, out_dir / f"ranking_{substrate}.png", substrate
                    )
                )
                figs.append(
                    plots.plot_stiffness_heatmaps(
                        sub, out_dir / f"heatmaps_{substrate}.png", substrate
                    )
                )
        figs.append(plots.plot_uniform(table, out_dir / "uniform.png"))
        return figs

    def report_lines(self, table: pd.DataFrame, summary: pd.DataFrame) -> list[str]:
        if not len(summary):
            return []
        lines = [
            f"{'substrate':<10} {'optimum':>10} {'speed':>8}  {'best uniform':>12} "
            f"{'speed':>8} {'gain':>7}  law top5/top10"
        ]
        for _, r in summary.iterrows():
            law = f"{r.get('law_top5', '-')}/{r.get('law_top10', '-')}"
            lines.append(
                f"{r['substrate']:<10} {r['optimum']!s:>10} {r['optimum_speed_mm_s']:8.2f}  "
                f"{r['best_uniform']!s:>12} {r['best_uniform_speed_mm_s']:8.2f} "
                f"{r['gain_over_uniform_pct']:6.1f}%  {law}"
            )
        lines.append("(speeds in mm/s)")
        lines += undecided_lines(summary)
        return lines


def undecided_lines(summary: pd.DataFrame) -> list[str]:
    """A line per optimum or best uniform body of ``summary`` that its error bounds leave
    undecided, naming its closest rival (summaries from before the columns: none)."""
    lines = []
    for _, r in summary.iterrows():
        for name, shown in (("optimum", "optimum"), ("best_uniform", "best uniform")):
            if r.get(f"{name}_decided", True) or r.get(name) is None:
                continue
            lines.append(
                f"{r['substrate']}: {shown} {r[name]} not decided: {r[f'{name}_rival']} may be "
                f"as fast within their estimated remaining errors "
                f"(unsettled runs ranked: {r['n_unsettled_used']})"
            )
    return lines


LAW_COLUMN = "law_k1_le_k2_gt_k3"
"""Whether a body of three passive joints obeys the paper's law ``k1 <= k2 > k3`` (joint
stiffnesses tail to head; Yaqoob et al. 2023, section 3)."""


def with_law_columns(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` with :data:`LAW_COLUMN` when its bodies have three passive joints (the law is
    the paper's, for 5-link bodies); unchanged otherwise."""
    from undulate.sweeps.tables import n_joints_of  # lazy: CLI start-up

    if n_joints_of(table) != 3:
        return table
    k = [table[f"k{j}_stiffness_N_m_per_rad"] for j in (1, 2, 3)]
    return table.assign(**{LAW_COLUMN: (k[0] <= k[1]) & (k[1] > k[2])})


def stiffness_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per substrate: optimum, best uniform body, gain, how the top 5/10 obey ``k1 <= k2 > k3``.

    Every finished point is ranked by its speed (:func:`~undulate.sweeps.tables.used_runs`);
    ``n_unsettled_used`` counts the ``not_converged`` ones among them, ``n_left_out`` the
    points that take no part (failed, metric error). ``optimum_decided`` says whether the
    optimum is faster than every other point by more than the two error bounds; if not,
    ``optimum_rival`` names the fastest point that may be as fast (the same for the best
    uniform body among the uniform ones). A uniform body has the same material (by content
    hash) on every joint.
    """
    import pandas as pd  # lazy: CLI start-up

    from undulate.sweeps.tables import (  # lazy: CLI start-up
        BOUND_COLUMN,
        lead,
        n_joints_of,
        point_counts,
        shared_names_note,
        used_runs,
    )

    out = []
    n_joints = n_joints_of(table)
    note = shared_names_note(table)
    for substrate, sub in table.groupby("substrate", sort=False):
        valid = used_runs(sub)
        same = [f"k{j}_material_hash" for j in range(1, n_joints + 1)]
        if not all(c in valid for c in same):  # a table from before material hashes
            same = [f"k{j}_stiffness_N_m_per_rad" for j in range(1, n_joints + 1)]
        uniform = valid[valid[same].nunique(axis=1) == 1]
        rec: dict[str, Any] = {
            "substrate": substrate,
            **point_counts(sub, valid),
            "n_left_out": len(sub) - len(valid),
        }
        for name, rows in (("optimum", valid), ("best_uniform", uniform)):
            best = rows.iloc[0] if len(rows) else None
            ahead = lead(rows)
            rec[name] = best["combination"] if best is not None else None
            rec[f"{name}_speed_mm_s"] = float(best["speed_mm_s"]) if best is not None else math.nan
            rec[f"{name}_error_mm_s"] = float(best[BOUND_COLUMN]) if best is not None else math.nan
            rec[f"{name}_decided"] = ahead.decided
            rec[f"{name}_rival"] = ahead.rival["combination"] if ahead.rival is not None else None
        rec["gain_over_uniform_pct"] = 100.0 * (
            rec["optimum_speed_mm_s"] / rec["best_uniform_speed_mm_s"] - 1.0
        )
        if LAW_COLUMN in valid:
            rec["law_top5"] = int(valid[LAW_COLUMN].head(5).sum())
            rec["law_top10"] = int(valid[LAW_COLUMN].head(10).sum())
            rec["law_all"] = int(valid[LAW_COLUMN].sum())
        rec["shared_material_names"] = note
        out.append(rec)
    return pd.DataFrame(out)
