"""The trials of ``undulate optimize``: feasibility (:class:`Constraints`), one record per
evaluated design with its objective values (``PENALTY`` plus the violation for an infeasible
design), the trials table (``trials.parquet``) and its Pareto front.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from undulate import storage
from undulate.errors import ConfigError
from undulate.studies.design import Choice, DesignVariable

PENALTY = 1e6  # objective value of an infeasible design (plus its violation), to be minimised


def check_bounds(bounds: dict[str, float | None]) -> None:
    """ConfigError for the first of ``bounds`` (the caller's name of each: ``--max-torque``,
    ``max_torque_N_m``) that is given and not positive."""
    for name, bound in bounds.items():
        if bound is not None and not bound > 0:
            raise ConfigError(f"{name}: must be positive (got {bound:g})")


@dataclass(frozen=True)
class Constraints:
    """What a feasible design must keep (None: no bound)."""

    converged_only: bool = True
    max_torque_N_m: float | None = None
    max_power_W: float | None = None
    max_drift_rad: float | None = None

    def violation(self, row: dict[str, Any], objective: str) -> tuple[float, str]:
        """How far ``row`` is outside the constraints (0 when feasible), and why."""
        status = row.get("status")
        if status in ("failed", "metric_error"):  # no metrics to judge it by
            return 1.0, status.replace("_", " ")
        if status == "not_converged" and self.converged_only:
            return 1.0, "not converged"
        total, why = 0.0, []
        for bound, column, name in (
            (self.max_torque_N_m, "tau_max_abs_N_m", "servo torque"),
            (self.max_power_W, "power_mean_positive_W", "power"),
            (self.max_drift_rad, "drift_rad", "drift"),
        ):
            value = row.get(column)
            if bound is not None and (value is None or abs(value) > bound):
                total += 1.0 if value is None else abs(value) / bound - 1.0
                why.append(f"{name} above {bound:g}")
        if objective != "speed":
            cot = row.get("cost_of_transport")
            if cot is None or not math.isfinite(cot):
                total += 1.0
                why.append("no cost of transport (speed <= 0)")
        return total, "; ".join(why)


RECORD_METRICS = (
    "speed_mm_s",
    "cost_of_transport",
    "power_mean_positive_W",
    "tau_max_abs_N_m",
    "drift_rad",
    "convergence_rel_change",
    "integration_wall_s",
    "wall_time_s",
)


def trial_record(
    gen: int,
    evaluation: int,
    values: dict[str, Any],
    row: dict[str, Any],
    violation: float,
    why: str,
    objective: str,
) -> dict[str, Any]:
    speed = row.get("speed_mm_s")
    cot = row.get("cost_of_transport")
    feasible = violation == 0.0
    if objective == "speed":
        f1 = -float(speed) if feasible else PENALTY + violation
        f2 = math.nan
    elif objective == "cost_of_transport":
        f1 = float(cot) if feasible else PENALTY + violation
        f2 = math.nan
    else:
        f1 = -float(speed) if feasible else PENALTY + violation
        f2 = float(cot) if feasible else PENALTY + violation
    rec: dict[str, Any] = {
        "generation": gen,
        "evaluation": evaluation,
        **{f"value:{k}": v for k, v in values.items()},
        "status": row.get("status"),
        "feasible": feasible,
        "violation": violation,
        "infeasible_why": why,
        "f1": f1,
        "f2": f2,
        "config_hash": row.get("config_hash", ""),
        "message": row.get("message", ""),
    }
    for m in RECORD_METRICS:
        v = row.get(m)
        rec[m] = math.nan if v is None else float(v)
    return rec


def trials_frame(records: list[dict[str, Any]], variables: Sequence[DesignVariable]) -> Any:
    """The trials table: one row per evaluation; a variable's column is its config path."""
    frame = pd.DataFrame.from_records(records)
    if not len(frame):
        return frame
    frame = frame.rename(columns={f"value:{v.path}": v.path for v in variables})
    return frame


def write_trials(
    out_dir: Path, records: list[dict[str, Any]], key: str, variables: Sequence[DesignVariable]
) -> None:
    frame = trials_frame(records, variables)
    for v in variables:  # a choice of mixed names and labels is stored as text
        if isinstance(v, Choice) and frame[v.path].map(type).nunique() > 1:
            frame[v.path] = frame[v.path].astype(str)
    storage.write_parquet(
        out_dir / "trials.parquet",
        frame,
        {"study_hash": key, "units": storage.column_units(list(frame))},
    )


def pareto_front(trials: Any) -> Any:
    """The feasible trials no other feasible trial beats in both speed (higher) and cost of
    transport (lower), one per design, fastest first."""
    feasible = trials[trials["feasible"]].drop_duplicates("config_hash")
    s = feasible["speed_mm_s"].to_numpy()
    c = feasible["cost_of_transport"].to_numpy()
    keep = [
        not np.any((s >= s[i]) & (c <= c[i]) & ((s > s[i]) | (c < c[i])))
        for i in range(len(feasible))
    ]
    return feasible[np.array(keep, dtype=bool)].sort_values("speed_mm_s", ascending=False)
