"""``undulate optimize``: the best design over config fields, by CMA-ES (one objective, the
``cma`` package) or NSGA-II (speed and cost of transport, ``pymoo``).

Every design variable is searched on the unit interval (log-spaced for a log variable; an
integer is rounded, a choice takes equal shares of the interval). Each generation is one batch
through :func:`undulate.sweeps.batch.evaluate` (the study folder's point store: parallel,
dask-capable, every point computed once). After every generation the optimiser's state and
the trials so far are checkpointed atomically (``checkpoint.pkl``: a pickle of the optimiser,
used for resumption only; the results are ``trials.parquet`` and ``best.json``), so a killed
optimisation resumes at the last finished generation and, with the same seed, ends with the
same result. The random numbers come from one seeded generator held in that state.

A design is feasible when its run converged (unless ``allow_unconverged``), its speed is
positive (for the cost of transport) and it keeps the bounds on servo torque, mean positive
power and drift. An infeasible design gets ``PENALTY`` plus its violation as objective value.
"""

from __future__ import annotations

import math
import pickle
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from undulate import config as cfg
from undulate import storage
from undulate.config.space import Variable
from undulate.errors import ConfigError, StorageError
from undulate.studies.design import Choice, DesignVariable, experiment_at

Objective = Literal["speed", "cost_of_transport", "pareto"]
OBJECTIVES: tuple[str, ...] = ("speed", "cost_of_transport", "pareto")
PENALTY = 1e6  # objective value of an infeasible design (plus its violation), to be minimised
CHECKPOINT = "checkpoint.pkl"
CHECKPOINT_FORMAT = "undulate-optimize/1"
TIGHT_RTOL = 1e-10
TIGHT_ATOL = 1e-12
TIGHT_FLAG_PCT = 0.5  # a re-simulated optimum whose speed moves by more than this is flagged
SIGMA0 = 0.3  # CMA-ES initial step, in units of each variable's range
STIFFNESS = "stiffness_N_m_per_rad"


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
        if status == "failed":
            return 1.0, "failed"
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


class _Normal:
    """Standard normal samples from one seeded generator (CMA-ES's ``randn``; picklable)."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


def _pymoo_problem(n_var: int) -> Any:
    from pymoo.core.problem import Problem

    return Problem(n_var=n_var, n_obj=2, n_ieq_constr=1, xl=0.0, xu=1.0)


@dataclass
class OptimizationResult:
    out_dir: Path
    objective: str
    trials: Any  # pandas.DataFrame
    best: dict[str, Any]
    n_evaluations: int
    n_generations: int
    wall_time_s: float
    figures: list[Path] = field(default_factory=list)

    def report(self) -> str:
        b = self.best
        lines = [
            f"optimize ({self.objective}): {self.n_evaluations} evaluations in "
            f"{self.n_generations} generations: search {b['search_wall_time_s']:.1f} s wall "
            f"(over all sessions), closing runs {b['closing_wall_time_s']:.1f} s (material grid, "
            f"snapping, re-simulations); this call {self.wall_time_s:.1f} s"
        ]
        for item in b["optima"]:
            lines.append(_optimum_line(item["name"], item))
        if b.get("snapped"):
            lines.append(_optimum_line("snapped to materials", b["snapped"]))
        grid = b.get("material_grid")
        if grid:
            verdict = {True: "at least as fast", False: "SLOWER", None: ""}
            line = (
                f"material grid ({grid['n_points']} points): fastest {grid['optimum']} at "
                f"{grid['optimum_speed_mm_s']:.2f} mm/s"
            )
            if grid["continuous_at_least_grid"] is not None:
                line += (
                    f"; the fastest continuous design {verdict[grid['continuous_at_least_grid']]}"
                )
            lines.append(line)
        lines.append(f"files: {self.out_dir}")
        return "\n".join(lines)


def _optimum_line(name: str, item: dict[str, Any]) -> str:
    values = ", ".join(f"{k}={_short(v)}" for k, v in item["values"].items())
    tight = item.get("tight") or {}
    flag = "  FLAGGED: differs by more than 0.5 %" if tight.get("flagged") else ""
    tight_text = (
        f"; at rtol {TIGHT_RTOL:g}: {tight['speed_mm_s']:.3f} mm/s "
        f"({tight['speed_change_pct']:+.3f} %){flag}"
        if tight
        else ""
    )
    return (
        f"{name}: {item['speed_mm_s']:.3f} mm/s, cost of transport "
        f"{item['cost_of_transport']:.3g}{tight_text}\n    {values}"
    )


def _short(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def decode(variables: Sequence[DesignVariable], u: Sequence[float]) -> dict[str, Any]:
    """The config values at unit positions ``u`` (one per variable; clipped to [0, 1])."""
    out: dict[str, Any] = {}
    for var, x in zip(variables, u):
        out[var.path] = var.from_unit(min(max(float(x), 0.0), 1.0))
    return out


def study_hash(**parts: Any) -> str:
    return storage.content_sha256(parts)


def _variable_doc(var: DesignVariable) -> dict[str, Any]:
    if isinstance(var, Choice):
        return {"path": var.path, "options": list(var.options)}
    return {"path": var.path, "low": var.low, "high": var.high, "scale": var.scale}


def check_bounds(base: cfg.Experiment, variables: Sequence[DesignVariable]) -> None:
    """Every variable at its bounds (every option of a choice) makes a valid experiment; a
    value the config refuses is one :class:`ConfigError` before anything runs."""
    for var in variables:
        values = (
            var.options if isinstance(var, Choice) else (var.from_unit(0.0), var.from_unit(1.0))
        )
        for v in values:
            try:
                experiment_at(base, {var.path: v})
            except ConfigError as exc:
                raise ConfigError(f"--vary {var.path}: the value {v!r} is refused: {exc}") from None


def optimize(
    *,
    base: cfg.Experiment,
    variables: Sequence[DesignVariable],
    objective: Objective = "speed",
    budget: int = 200,
    seed: int = 0,
    popsize: int | None = None,
    constraints: Constraints = Constraints(),
    out_dir: Path,
    snap_materials: bool = True,
    compare_materials: bool = False,
    tight_check: bool = True,
    figures: bool = True,
    n_jobs: int = 2,
    backend: str = "local",
    scheduler: str | None = None,
    progress: bool = False,
    stop_after_generations: int | None = None,
) -> OptimizationResult:
    """Run (or resume) an optimisation into ``out_dir``; see the module docstring.

    ``budget`` caps the evaluations: ``budget // popsize`` generations of ``popsize`` designs
    (CMA-ES default ``4 + 3 ln d`` for ``d`` variables, at least 6; NSGA-II default 20).
    ``stop_after_generations`` ends this call early (the checkpoint stays; tests use it).
    """

    if objective not in OBJECTIVES:
        raise ConfigError(f"--objective: {objective!r} is not one of {', '.join(OBJECTIVES)}")
    if not variables:
        raise ConfigError("--vary: give at least one design variable")
    if n_jobs < 1:
        raise ConfigError(f"--n-jobs: must be at least 1 (got {n_jobs})")
    d = len(variables)
    if popsize is None:
        popsize = 20 if objective == "pareto" else max(6, 4 + int(3 * math.log(d)))
    if popsize < 2:
        raise ConfigError(f"--popsize: must be at least 2 (got {popsize})")
    if budget < popsize:
        raise ConfigError(f"--budget: {budget} is less than one generation ({popsize} designs)")
    check_bounds(base, variables)
    n_generations = budget // popsize
    out_dir = storage.ensure_writable_dir(Path(out_dir))
    store_dir = out_dir / "points"
    key = study_hash(
        experiment=base.model_dump(mode="json"),
        variables=[_variable_doc(v) for v in variables],
        objective=objective,
        seed=seed,
        popsize=popsize,
        constraints=constraints.__dict__,
    )
    storage.write_yaml(
        out_dir / "study.yaml",
        {
            "objective": objective,
            "budget": budget,
            "seed": seed,
            "popsize": popsize,
            "variables": [_variable_doc(v) for v in variables],
            "constraints": constraints.__dict__,
            "experiment": base.model_dump(mode="json"),
        },
        header=f"optimize study. study_hash: {key}",
    )
    state = _load_checkpoint(out_dir / CHECKPOINT, key)
    if state is None:
        state = {
            "format": CHECKPOINT_FORMAT,
            "study_hash": key,
            "generation": 0,
            "optimizer": _new_optimizer(objective, d, popsize, seed),
            "records": [],
            "wall_time_s": 0.0,
        }
    from undulate.sweeps.execution import shared_workers

    with shared_workers(n_jobs):
        return _run(
            base=base,
            variables=variables,
            objective=objective,
            budget=budget,
            seed=seed,
            popsize=popsize,
            constraints=constraints,
            out_dir=out_dir,
            store_dir=store_dir,
            key=key,
            state=state,
            n_generations=n_generations,
            snap_materials=snap_materials,
            compare_materials=compare_materials,
            tight_check=tight_check,
            figures=figures,
            n_jobs=n_jobs,
            backend=backend,
            scheduler=scheduler,
            progress=progress,
            stop_after_generations=stop_after_generations,
        )


def _run(
    *,
    base: cfg.Experiment,
    variables: Sequence[DesignVariable],
    objective: str,
    budget: int,
    seed: int,
    popsize: int,
    constraints: Constraints,
    out_dir: Path,
    store_dir: Path,
    key: str,
    state: dict[str, Any],
    n_generations: int,
    snap_materials: bool,
    compare_materials: bool,
    tight_check: bool,
    figures: bool,
    n_jobs: int,
    backend: str,
    scheduler: str | None,
    progress: bool,
    stop_after_generations: int | None,
) -> OptimizationResult:
    """The generations still to run, then the optima (see :func:`optimize`)."""
    from undulate.sweeps.batch import evaluate

    d = len(variables)
    t0 = time.perf_counter()
    done_this_call = 0
    while state["generation"] < n_generations:
        if stop_after_generations is not None and done_this_call >= stop_after_generations:
            break
        t_gen = time.perf_counter()
        gen = state["generation"]
        opt = state["optimizer"]
        if objective == "pareto":
            pop = opt.ask()
            unit = np.asarray(pop.get("X"), dtype=float)
        else:
            asked = opt.ask()
            unit = np.asarray(asked, dtype=float)
        designs = [decode(variables, u[:d]) for u in unit]
        rows = _evaluate_designs(base, designs, store_dir, n_jobs, backend, scheduler, progress)
        records = []
        for i, (values, row) in enumerate(zip(designs, rows)):
            violation, why = constraints.violation(row, objective)
            records.append(
                _record(gen, len(state["records"]) + i, values, row, violation, why, objective)
            )
        if objective == "pareto":
            f = np.array([[r["f1"], r["f2"]] for r in records])
            g = np.array([[r["violation"] if r["violation"] > 0 else -1.0] for r in records])
            pop.set("F", f)
            pop.set("G", g)
            opt.tell(infills=pop)
        else:
            opt.tell(list(asked), [r["f1"] for r in records])
        gen_wall = time.perf_counter() - t_gen
        for r in records:
            r["generation_wall_s"] = gen_wall
        state["records"] += records
        state["generation"] = gen + 1
        state["wall_time_s"] += gen_wall
        _save_checkpoint(out_dir / CHECKPOINT, state)
        _write_trials(out_dir, state["records"], key, variables)
        done_this_call += 1
    trials = _trials_frame(state["records"], variables)
    if state["generation"] < n_generations:  # stopped early on purpose: no best yet
        return OptimizationResult(
            out_dir,
            objective,
            trials,
            {},
            len(trials),
            state["generation"],
            time.perf_counter() - t0,
        )
    t_close = time.perf_counter()

    best = _report_optima(
        base=base,
        variables=variables,
        trials=trials,
        objective=objective,
        store_dir=store_dir,
        snap=snap_materials,
        compare=compare_materials,
        tight_check=tight_check,
        run=lambda exps: evaluate(
            exps,
            store_dir=store_dir,
            n_jobs=n_jobs,
            backend=backend,
            scheduler=scheduler,
            progress=progress,
            label="optimum",
        ),
    )
    best.update(
        objective=objective,
        seed=seed,
        budget=budget,
        popsize=popsize,
        n_evaluations=len(trials),
        n_generations=state["generation"],
        search_wall_time_s=state["wall_time_s"],
        closing_wall_time_s=time.perf_counter() - t_close,
        n_jobs=n_jobs,
        study_hash=key,
    )
    storage.write_json(out_dir / "best.json", best)
    best_exp = experiment_at(base, best["optima"][0]["values"])
    storage.write_yaml(
        out_dir / "best.yaml",
        best_exp.model_dump(mode="json"),
        header=(
            f"The best design of an undulate optimize study ({objective}); run it with "
            f"`undulate simulate --config best.yaml`. config_hash: {cfg.config_hash(best_exp)}"
        ),
    )
    figs: list[Path] = []
    if figures:
        figs = _figures(out_dir, trials, best, objective, best_exp)
    wall = time.perf_counter() - t0
    return OptimizationResult(
        out_dir=out_dir,
        objective=objective,
        trials=trials,
        best=best,
        n_evaluations=len(trials),
        n_generations=state["generation"],
        wall_time_s=wall,
        figures=figs,
    )


def _new_optimizer(objective: str, d: int, popsize: int, seed: int) -> Any:
    if objective == "pareto":
        from pymoo.algorithms.moo.nsga2 import NSGA2

        alg = NSGA2(pop_size=popsize)
        alg.setup(_pymoo_problem(d), seed=seed, termination=("n_gen", 10**9))
        return alg
    import cma

    # CMA-ES needs two dimensions at least: a one-variable search carries an unused coordinate
    n = max(d, 2)
    options = {
        "bounds": [0.0, 1.0],
        "popsize": popsize,
        "seed": seed + 1,  # cma reads 0 as "from the clock"
        "randn": _Normal(seed),
        "verbose": -9,
        "verb_log": 0,
        "verb_disp": 0,
    }
    return cma.CMAEvolutionStrategy([0.5] * n, SIGMA0, options)


def _load_checkpoint(path: Path, key: str) -> dict[str, Any] | None:
    if not path.is_file():
        return None
    try:
        with path.open("rb") as fh:
            state = pickle.load(fh)  # our own file, written atomically by _save_checkpoint
    except Exception as exc:
        raise StorageError(
            f"{path} cannot be read ({type(exc).__name__}); remove it to start the study afresh"
        ) from None
    if state.get("format") != CHECKPOINT_FORMAT or state.get("study_hash") != key:
        raise StorageError(
            f"{path.parent} holds another optimisation (other variables, objective, seed, "
            "population or experiment); choose another --out"
        )
    return state


def _save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    with storage.atomic_path(path) as tmp, Path(tmp).open("wb") as fh:
        pickle.dump(state, fh, protocol=pickle.HIGHEST_PROTOCOL)


def _evaluate_designs(
    base: cfg.Experiment,
    designs: list[dict[str, Any]],
    store_dir: Path,
    n_jobs: int,
    backend: str,
    scheduler: str | None,
    progress: bool,
) -> list[dict[str, Any]]:
    """The rows of one generation; a design the config refuses is a failed row."""
    from undulate.sweeps.batch import evaluate

    exps: list[cfg.Experiment | None] = []
    refused: dict[int, str] = {}
    for i, values in enumerate(designs):
        try:
            exps.append(experiment_at(base, values))
        except ConfigError as exc:
            exps.append(None)
            refused[i] = str(exc).replace("\n", " ")
    valid = [e for e in exps if e is not None]
    rows = iter(
        evaluate(
            valid,
            store_dir=store_dir,
            n_jobs=n_jobs,
            backend=backend,
            scheduler=scheduler,
            progress=progress,
            label="generation",
        )
        if valid
        else []
    )
    out = []
    for i, exp in enumerate(exps):
        if exp is None:
            out.append({"status": "failed", "message": f"refused: {refused[i]}", "config_hash": ""})
        else:
            out.append({**next(rows), "config_hash": cfg.config_hash(exp)})
    return out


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


def _record(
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


def _trials_frame(records: list[dict[str, Any]], variables: Sequence[DesignVariable]) -> Any:
    """The trials table: one row per evaluation; a variable's column is its config path."""
    import pandas as pd

    frame = pd.DataFrame.from_records(records)
    if not len(frame):
        return frame
    frame = frame.rename(columns={f"value:{v.path}": v.path for v in variables})
    return frame


def _write_trials(
    out_dir: Path, records: list[dict[str, Any]], key: str, variables: Sequence[DesignVariable]
) -> None:
    frame = _trials_frame(records, variables)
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


def _report_optima(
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
        import itertools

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
            "(" + ",".join(str(m.label if m.label is not None else m.name) for m in combo) + ")"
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


def _figures(
    out_dir: Path, trials: Any, best: dict[str, Any], objective: str, best_exp: cfg.Experiment
) -> list[Path]:
    import pandas as pd

    from undulate.metrics import compute_metrics
    from undulate.plots import studies as plots
    from undulate.plots.run import plot_snapshots
    from undulate.runs import trajectory_frame
    from undulate.simulation import simulate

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
    figs.append(plot_snapshots(trajectory_frame(traj), out_dir / "best_gait.png", metrics.period_s))
    return figs


def load_base(config_path: str | Path, overrides: Sequence[str]) -> cfg.Experiment:
    return cfg.load_config(cfg.Experiment, Path(config_path), list(overrides))
