"""The closing of ``undulate optimize``: the optima (the best design, or the Pareto front),
each re-simulated at a tight tolerance (flagged when its speed moves), the best design snapped
to the nearest shipped materials, the material grid beside them, and the figures.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from undulate import config as cfg
from undulate.config.space import Variable
from undulate.errors import ConfigError
from undulate.metrics import compute_metrics
from undulate.plots import studies as plots
from undulate.plots.run import plot_snapshots, run_title
from undulate.runs import trajectory_frame
from undulate.simulation import simulate
from undulate.studies.design import DesignVariable, experiment_at
from undulate.studies.trials import pareto_front

TIGHT_RTOL = 1e-10
TIGHT_ATOL = 1e-12
TIGHT_FLAG_PCT = 0.5  # a re-simulated optimum whose speed moves by more than this is flagged
STIFFNESS = "stiffness_N_m_per_rad"


def _values_of(trial: Any, variables: Sequence[DesignVariable]) -> dict[str, Any]:
    out = {}
    for v in variables:
        value = trial[v.path]
        if (isinstance(v, Variable) and v.scale == "int") or isinstance(value, np.integer):
            out[v.path] = int(value)
        elif isinstance(value, np.floating):
            out[v.path] = float(value)
        else:
            out[v.path] = value
    return out


def shipped_materials() -> list[cfg.Material]:
    """The shipped joint materials (configs/materials), softest first."""
    names = cfg.shipped_names("materials")
    mats = [cfg.Material.model_validate(cfg.resolve_material(name, None)) for name in names]
    return sorted(mats, key=lambda m: m.stiffness_N_m_per_rad)


def nearest_material(stiffness: float, materials: Sequence[cfg.Material]) -> cfg.Material:
    """The material closest to ``stiffness`` in log stiffness."""
    return min(materials, key=lambda m: abs(math.log(m.stiffness_N_m_per_rad / stiffness)))


def _snapped(base: cfg.Experiment, values: dict[str, Any]) -> tuple[cfg.Experiment, dict] | None:
    """The design with every varied joint stiffness replaced by the nearest shipped material
    (its damping too); None when no joint stiffness is varied."""
    mats = shipped_materials()
    snapped = dict(values)
    chosen = {}
    for path, value in values.items():
        parts = path.split(".")
        if len(parts) == 3 and parts[0] == "joints" and parts[2] == STIFFNESS:
            mat = nearest_material(float(value), mats)
            del snapped[path]
            snapped[f"joints.{parts[1]}"] = mat.name
            chosen[f"joints.{parts[1]}"] = mat.name
    if not chosen:
        return None
    return experiment_at(base, snapped), snapped


def _tight(exp: cfg.Experiment) -> cfg.Experiment:
    doc = exp.model_dump(mode="json")
    doc["solver"].update(rtol=TIGHT_RTOL, atol=TIGHT_ATOL)
    return cfg.Experiment.model_validate(doc)


def _summary(row: dict[str, Any]) -> dict[str, Any]:
    return {
        "status": row["status"],
        "speed_mm_s": _num(row.get("speed_mm_s")),
        "cost_of_transport": _num(row.get("cost_of_transport")),
        "power_mean_positive_W": _num(row.get("power_mean_positive_W")),
        "tau_max_abs_N_m": _num(row.get("tau_max_abs_N_m")),
        "drift_rad": _num(row.get("drift_rad")),
    }


def _num(v: Any) -> float:
    return math.nan if v is None else float(v)


def _tight_entry(row: dict[str, Any], tight: dict[str, Any]) -> dict[str, Any]:
    s, t = _num(row.get("speed_mm_s")), _num(tight.get("speed_mm_s"))
    change = 100.0 * (t / s - 1.0) if s and math.isfinite(s) and math.isfinite(t) else math.nan
    return {
        "rtol": TIGHT_RTOL,
        "atol": TIGHT_ATOL,
        "status": tight["status"],
        "speed_mm_s": t,
        "cost_of_transport": _num(tight.get("cost_of_transport")),
        "speed_change_pct": change,
        "flagged": bool(not math.isfinite(change) or abs(change) > TIGHT_FLAG_PCT),
    }


def report_optima(
    *,
    base: cfg.Experiment,
    variables: Sequence[DesignVariable],
    trials: Any,
    objective: str,
    store_dir: Path,
    snap: bool,
    compare: bool,
    tight_check: bool,
    run: Callable[[list[cfg.Experiment]], list[dict[str, Any]]],
) -> dict[str, Any]:
    """The optima (the best design, or the Pareto front), each re-simulated at rtol 1e-10; the
    best design snapped to materials; the material grid beside them when asked."""
    feasible = trials[trials["feasible"]]
    if not len(feasible):
        raise ConfigError(
            "no feasible design among the evaluations: loosen the constraints, widen the bounds "
            "or raise --budget (see trials.parquet, column infeasible_why)"
        )
    if objective == "pareto":
        front = pareto_front(trials)
        picks = [(f"front {i + 1}", t) for i, (_, t) in enumerate(front.iterrows())]
    else:
        order = feasible.sort_values(["f1", "evaluation"])
        picks = [("best", order.iloc[0])]
    optima = []
    for name, t in picks:
        values = _values_of(t, variables)
        exp = experiment_at(base, values)
        optima.append(
            {
                "name": name,
                "values": values,
                "config_hash": t["config_hash"],
                "evaluation": int(t["evaluation"]),
                "generation": int(t["generation"]),
                **_summary({**t.to_dict(), "status": t["status"]}),
                "_exp": exp,
            }
        )
    extra: list[cfg.Experiment] = []
    snapped_info = None
    if snap:
        s = _snapped(base, optima[0]["values"])
        if s is not None:
            snapped_info = {"exp": s[0], "values": s[1]}
            extra.append(s[0])
    grid_exps: list[cfg.Experiment] = []
    if compare:
        mats = shipped_materials()
        n = len(base.joints)
        for combo in itertools.product(mats, repeat=n):
            grid_exps.append(
                experiment_at(base, {f"joints.{j}": m.name for j, m in enumerate(combo)})
            )
    tights = [_tight(o["_exp"]) for o in optima] if tight_check else []
    snapped_tight = [_tight(snapped_info["exp"])] if (snapped_info and tight_check) else []
    rows = run([*extra, *grid_exps, *tights, *snapped_tight])
    it = iter(rows)
    out: dict[str, Any] = {}
    if snapped_info:
        srow = next(it)
        snapped_info = {
            "values": snapped_info["values"],
            "config_hash": cfg.config_hash(snapped_info["exp"]),
            **_summary(srow),
        }
    grid_rows = [next(it) for _ in grid_exps]
    for o in optima:
        exp = o.pop("_exp")
        if tight_check:
            o["tight"] = _tight_entry(o, next(it))
        del exp
    if snapped_info and tight_check:
        snapped_info["tight"] = _tight_entry(snapped_info, next(it))
    out["optima"] = optima
    out["snapped"] = snapped_info
    if compare:
        mats = shipped_materials()
        labels = [
            cfg.body_label(m.label if m.label is not None else m.name for m in combo)
            for combo in itertools.product(mats, repeat=len(base.joints))
        ]
        ok = [(r["speed_mm_s"], lab, r) for r, lab in zip(grid_rows, labels) if r["status"] == "ok"]
        top = max(ok, key=lambda x: x[0]) if ok else (math.nan, None, None)
        out["material_grid"] = {
            "n_points": len(grid_rows),
            "n_ok": len(ok),
            "optimum": top[1],
            "optimum_speed_mm_s": top[0],
            # the fastest reported design (the best, or the front's fastest) against the grid's
            "continuous_at_least_grid": bool(optima[0]["speed_mm_s"] >= top[0])
            if objective != "cost_of_transport"
            else None,
            "points": [{"combination": lab, **_summary(r)} for r, lab in zip(grid_rows, labels)],
        }
    return out


def optimum_figures(
    out_dir: Path, trials: Any, best: dict[str, Any], objective: str, best_exp: cfg.Experiment
) -> list[Path]:

    figs = []
    grid = best.get("material_grid")
    grid_frame = pd.DataFrame(grid["points"]) if grid else None
    if objective == "pareto":
        figs.append(
            plots.plot_pareto(trials, pareto_front(trials), grid_frame, out_dir / "pareto.png")
        )
        figs.append(plots.plot_convergence(trials, "speed", out_dir / "convergence.png"))
    else:
        figs.append(plots.plot_convergence(trials, objective, out_dir / "convergence.png"))
        if grid_frame is not None:
            figs.append(
                plots.plot_pareto(trials, pareto_front(trials), grid_frame, out_dir / "pareto.png")
            )
    traj = simulate(best_exp)
    metrics = compute_metrics(traj, best_exp)

    title = "Best design: " + run_title(
        best_exp.substrate.name,
        [(j.label, j.name) for j in best_exp.joints],
        metrics.speed_mm_s,
    )
    figs.append(
        plot_snapshots(
            trajectory_frame(traj), out_dir / "best_gait.png", metrics.period_s, title=title
        )
    )
    return figs
