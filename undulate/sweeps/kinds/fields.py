"""Grids over any config fields (``undulate sweep``): the experiment of ``--config``/``--set``
with every combination of the ``--grid`` axes' values, per substrate; the summary is each
substrate's fastest point. The points table has one column per axis, named by its config path."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from undulate import config as cfg
from undulate.config import FieldSweep
from undulate.config.loading import experiment_at
from undulate.config.space import GRID_FORMS, check_design, parse_axis
from undulate.errors import ConfigError
from undulate.sweeps.kinds.base import KindOption, SweepKind

if TYPE_CHECKING:
    import pandas as pd

    from undulate.sweeps.grid import Point

GRID = KindOption(
    name="grid",
    flags=("--grid", "-g"),
    metavar="PATH=SPEC",
    help=f"An axis (repeatable): {GRID_FORMS} (numbers, or names and stiffness labels for a "
    "reference such as joints.1=1,3,5).",
    required=True,
)


class FieldsKind(SweepKind):
    command = "sweep"
    default_config = "simulate.yaml"  # an experiment: the grid's axes come from --grid
    help = (
        "A grid over any config fields of an experiment, per substrate (a line plot for one "
        "field, heat maps for two)."
    )
    summary_file = "summary.parquet"
    summary_users = "the summary"
    options = (GRID,)
    config_help = "Experiment YAML (as for simulate)."
    substrate_help = (
        "Run on this substrate (repeatable): a shipped name ({shipped}) or a .yaml path. "
        "Default: the experiment's."
    )
    out_help = "Study folder (default results/sweep/<config hash>; re-running resumes)."

    def config_model(self) -> type[cfg.Model]:
        return FieldSweep

    def load(
        self,
        *,
        config_path: str | Path,
        overrides: Sequence[str],
        substrates: Sequence[str] | None = None,
        grid: Sequence[str] = (),
    ) -> cfg.FieldSweep:
        return field_sweep_config(
            config_path=config_path, overrides=overrides, grid=grid, substrates=substrates
        )

    def points(self, sweep: cfg.FieldSweep) -> list[Point]:
        return field_points(sweep)

    def summarise(self, table: pd.DataFrame) -> pd.DataFrame:
        return fields_summary(table)

    def figures(self, table: pd.DataFrame, summary: pd.DataFrame, out_dir: Path) -> list[Path]:
        """Speed against the one varied field (a line per substrate), or heat maps of speed
        over the first two fields (one per substrate; the fastest over any further fields)."""
        from undulate.plots import studies as plots  # lazy: CLI start-up

        axes = grid_columns(table)
        if len(axes) == 1:
            return [plots.plot_field_line(table, axes[0], out_dir / "speed_vs_field.png")]
        return [
            plots.plot_field_heatmap(
                sub, axes, out_dir / f"heatmap_{substrate}.png", str(substrate)
            )
            for substrate, sub in table.groupby("substrate", sort=False)
        ]

    def report_lines(self, table: pd.DataFrame, summary: pd.DataFrame) -> list[str]:
        if not len(summary):
            return []
        axes = grid_columns(table)
        lines = ["fastest point per substrate (speed mm/s):"]
        for _, r in summary.iterrows():
            if r["n_used"] == 0:
                lines.append(f"  {r['substrate']:<10} no used points")
                continue
            at = ", ".join(f"{a}={r[a]}" for a in axes)
            open_ = (
                ""
                if r.get("best_decided", True)
                else f"  (not decided: point {r['best_rival_point']} may be as fast within the "
                "error bounds)"
            )
            lines.append(f"  {r['substrate']:<10} {r['best_speed_mm_s']:8.2f}  at {at}{open_}")
        return lines


def field_sweep_config(
    *,
    config_path: str | Path,
    overrides: Sequence[str],
    grid: Sequence[str],
    substrates: Sequence[str] | None = None,
) -> cfg.FieldSweep:
    """The validated grid: the experiment of ``config_path`` with ``overrides``, on
    ``substrates`` (shipped names or paths; default the experiment's own), over the ``--grid``
    axes. Every point is built and validated before anything runs (a bad value is one
    :class:`ConfigError`)."""
    if not grid:
        raise ConfigError("--grid: give at least one axis (PATH=START:STOP:STEP, ...)")
    axes = [parse_axis(text) for text in grid]
    path = Path(config_path)
    experiment = cfg.load_config(cfg.Experiment, path, list(overrides))
    check_design(experiment, axes)
    doc: dict[str, Any] = {
        "experiment": experiment.model_dump(mode="json"),
        "substrates": list(substrates or [experiment.substrate.model_dump(mode="json")]),
        "grid": [{"path": a.path, "values": list(a.values)} for a in axes],
    }
    return cfg.validate(cfg.FieldSweep, doc, source="(--grid)", base_dir=Path.cwd())


def grid_columns(table: pd.DataFrame) -> list[str]:
    """The axes of a field grid's points table: its columns named by a dotted config path."""
    return [c for c in table.columns if "." in c]


def field_points(sweep: cfg.FieldSweep) -> list[Point]:
    """Substrates x every combination of the axes' values (the first axis varies slowest)."""
    from undulate.sweeps.batch import point_of  # lazy: CLI start-up
    from undulate.sweeps.grid import check_grid_memory  # lazy: CLI start-up

    def point(index: int, substrate: cfg.Substrate, values: tuple[Any, ...]) -> Point:
        coords = {axis.path: v for axis, v in zip(sweep.grid, values)}
        base = sweep.experiment.model_copy(update={"substrate": substrate})
        return replace(point_of(index, experiment_at(base, coords)), coords=coords)

    combos = list(itertools.product(*(axis.values for axis in sweep.grid)))
    first = point(0, sweep.substrates[0], combos[0])
    check_grid_memory(len(sweep.substrates) * math.prod(len(a.values) for a in sweep.grid), first)
    grid = itertools.product(sweep.substrates, combos)
    return [point(i, s, combo) for i, (s, combo) in enumerate(grid)]


def fields_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per substrate: counts and the fastest finished point with its axis values, whether it
    is decided (faster than every other point by more than the two error bounds) and, if not,
    the fastest point that may be as fast (``best_rival_point``, -1 when decided)."""
    import pandas as pd  # lazy: CLI start-up

    from undulate.sweeps.tables import (  # lazy: CLI start-up
        BOUND_COLUMN,
        lead,
        point_counts,
        used_runs,
    )

    axes = grid_columns(table)
    out = []
    for substrate, sub in table.groupby("substrate", sort=False):
        valid = used_runs(sub)
        best = valid.iloc[0] if len(valid) else None
        ahead = lead(valid)
        rec: dict[str, Any] = {
            "substrate": substrate,
            **point_counts(sub, valid),
            "best_point": int(best["point"]) if best is not None else -1,
            "best_speed_mm_s": float(best["speed_mm_s"]) if best is not None else math.nan,
            "best_error_mm_s": float(best[BOUND_COLUMN]) if best is not None else math.nan,
            "best_decided": ahead.decided,
            "best_rival_point": int(ahead.rival["point"]) if ahead.rival is not None else -1,
            "best_cost_of_transport": float(best["cost_of_transport"])
            if best is not None
            else math.nan,
        }
        for a in axes:
            rec[a] = best[a] if best is not None else None
        out.append(rec)
    return pd.DataFrame(out)
