"""``undulate optimize``: the best design over config fields, by CMA-ES (one objective, the
``cma`` package) or NSGA-II (speed and cost of transport, ``pymoo``).

Every design variable is searched on the unit interval (log-spaced for a log variable; an
integer is rounded, a choice takes equal shares of the interval). Each generation is one batch
through :func:`undulate.sweeps.batch.evaluate` (the study folder's point store: parallel,
dask-capable, every point computed once). After every generation the optimiser's state and
the trials so far are checkpointed atomically (``checkpoint.json``: data only, the designs asked
for and the trials, used for resumption only; the results are ``trials.parquet`` and
``best.json``), so a killed optimisation resumes at the last finished generation and, with the
same seed, ends with the same result: the optimiser is re-created from the seed and told the
stored generations again (the random numbers come from one seeded generator it holds).

A design is feasible when its run converged (unless ``allow_unconverged``), its speed is
positive (for the cost of transport) and it keeps the bounds on servo torque, mean positive
power and drift. An infeasible design gets ``PENALTY`` plus its violation as objective value.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from undulate import config as cfg
from undulate import storage
from undulate.config.errors import not_one_of
from undulate.config.limits import MAX_POPSIZE, MAX_STUDY_RUNS, check_seed
from undulate.errors import ConfigError
from undulate.studies.design import (
    Choice,
    DesignVariable,
    bound_values,
    check_design,
    expand_all,
    experiment_at,
    integer_fields,
    largest_body,
    point_store_batch,
)
from undulate.studies.optima import TIGHT_RTOL, optimum_figures, report_optima
from undulate.studies.optimizers import (
    CHECKPOINT,
    CHECKPOINT_FORMAT,
    ask,
    load_checkpoint,
    new_optimizer,
    save_checkpoint,
    tell,
)
from undulate.studies.trials import Constraints as Constraints
from undulate.studies.trials import trial_record, trials_frame, write_trials
from undulate.sweeps.execution import ExecutionSettings, shared_workers

Objective = Literal["speed", "cost_of_transport", "pareto"]
OBJECTIVES: tuple[str, ...] = ("speed", "cost_of_transport", "pareto")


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
    """Every variable at its bounds (every option of a choice) makes a valid experiment, on
    the largest body a varied ``body.n_links`` reaches; a value the config refuses is one
    :class:`ConfigError` before anything runs."""
    body = largest_body(variables)
    for var in variables:
        for v in bound_values(var):
            try:
                experiment_at(base, {**body, var.path: v})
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
    execution: ExecutionSettings | None = None,
    stop_after_generations: int | None = None,
) -> OptimizationResult:
    """Run (or resume) an optimisation into ``out_dir``; see the module docstring.

    ``budget`` caps the evaluations: ``budget // popsize`` generations of ``popsize`` designs
    (CMA-ES default ``4 + 3 ln d`` for ``d`` variables, at least 6; NSGA-II default 20).
    ``stop_after_generations`` ends this call early (the checkpoint stays; tests use it).
    ``execution`` defaults to two local workers, no progress.
    """
    execution = execution or ExecutionSettings()

    if objective not in OBJECTIVES:
        raise ConfigError(not_one_of("--objective", objective, list(OBJECTIVES)))
    if not variables:
        raise ConfigError("--vary: give at least one design variable")
    d = len(variables)
    if popsize is None:
        popsize = 20 if objective == "pareto" else max(6, 4 + int(3 * math.log(d)))
    if not 2 <= popsize <= MAX_POPSIZE:
        raise ConfigError(f"--popsize: 2 to {MAX_POPSIZE} designs per generation (got {popsize})")
    if budget > MAX_STUDY_RUNS:
        raise ConfigError(f"--budget: at most {MAX_STUDY_RUNS} evaluations (got {budget})")
    check_seed(seed)
    if budget < popsize:
        raise ConfigError(f"--budget: {budget} is less than one generation ({popsize} designs)")
    check_bounds(base, variables)
    n_generations = budget // popsize
    key = study_hash(
        experiment=base.model_dump(mode="json"),
        variables=[_variable_doc(v) for v in variables],
        objective=objective,
        seed=seed,
        popsize=popsize,
        constraints=constraints.__dict__,
    )
    claim = storage.claim_folder(  # before study.yaml: a folder of another study is refused
        out_dir,
        kind="optimize",
        identity=key,
        other_identity="holds another optimisation (other variables, objective, seed, "
        "population or experiment); choose another --out",
        inputs=[storage.hash_input("experiment", cfg.config_hash(base))],
    )
    out_dir = claim.folder
    store_dir = out_dir / "points"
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
    state = load_checkpoint(
        out_dir / CHECKPOINT, key, objective=objective, d=d, popsize=popsize, seed=seed
    )
    if state is None:
        state = {
            "format": CHECKPOINT_FORMAT,
            "study_hash": key,
            "generation": 0,
            "optimizer": new_optimizer(objective, d, popsize, seed),
            "asked": [],
            "records": [],
            "wall_time_s": 0.0,
        }
    with shared_workers(execution.n_jobs):
        result = _run(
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
            execution=execution,
            stop_after_generations=stop_after_generations,
        )
    if not result.best:  # stopped before the last generation: resumable
        claim.stop("interrupted", "stopped after a number of generations; re-run to resume")
        return result
    owned = ["study.yaml", CHECKPOINT, "trials.parquet", "best.json", "best.yaml", "points"]
    claim.finish([*owned, *result.figures])  # the last file
    return result


def _generation_line(
    state: dict[str, Any], n_generations: int, objective: str, gen_wall: float
) -> str:
    """Optimize's progress line after a generation: the generation, the evaluations so far and
    the best feasible design's speed (and cost of transport)."""
    feasible = [r for r in state["records"] if r.get("feasible")]
    head = (
        f"generation {state['generation']}/{n_generations}: {len(state['records'])} evaluations"
        f" ({len(feasible)} feasible), {gen_wall:.1f} s"
    )
    if not feasible:
        return head + "; no feasible design yet"
    if objective == "cost_of_transport":
        best = min(feasible, key=lambda r: r.get("cost_of_transport") or math.inf)
        return head + f"; best so far: cost of transport {best['cost_of_transport']:.3g}"
    best = max(feasible, key=lambda r: r.get("speed_mm_s") or -math.inf)
    return head + f"; fastest so far: {best['speed_mm_s']:.2f} mm/s"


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
    execution: ExecutionSettings,
    stop_after_generations: int | None,
) -> OptimizationResult:
    """The generations still to run, then the optima (see :func:`optimize`)."""
    batch = point_store_batch(store_dir=store_dir, execution=execution)
    d = len(variables)
    t0 = time.perf_counter()
    done_this_call = 0
    while state["generation"] < n_generations:
        if stop_after_generations is not None and done_this_call >= stop_after_generations:
            break
        t_gen = time.perf_counter()
        gen = state["generation"]
        asked, unit = ask(state["optimizer"], objective)
        designs = [decode(variables, u[:d]) for u in unit]
        rows = _evaluate_designs(base, designs, batch)
        records = []
        for i, (values, row) in enumerate(zip(designs, rows)):
            violation, why = constraints.violation(row, objective)
            records.append(
                trial_record(gen, len(state["records"]) + i, values, row, violation, why, objective)
            )
        tell(state["optimizer"], objective, asked, records)
        gen_wall = time.perf_counter() - t_gen
        for r in records:
            r["generation_wall_s"] = gen_wall
        state["asked"].append(unit.tolist())
        state["records"] += records
        state["generation"] = gen + 1
        state["wall_time_s"] += gen_wall
        save_checkpoint(out_dir / CHECKPOINT, state)
        write_trials(out_dir, state["records"], key, variables)
        done_this_call += 1
        if execution.progress:
            print(_generation_line(state, n_generations, objective, gen_wall), file=sys.stderr)
    trials = trials_frame(state["records"], variables)
    # what the result and best.json say of the search
    counts = {"n_evaluations": len(trials), "n_generations": state["generation"]}
    if state["generation"] < n_generations:  # stopped early on purpose: no best yet
        return OptimizationResult(
            out_dir, objective, trials, {}, wall_time_s=time.perf_counter() - t0, **counts
        )
    t_close = time.perf_counter()

    best = report_optima(
        base=base,
        variables=variables,
        trials=trials,
        objective=objective,
        store_dir=store_dir,
        snap=snap_materials,
        compare=compare_materials,
        tight_check=tight_check,
        run=lambda exps: batch(exps, "optimum"),
    )
    best.update(
        objective=objective,
        seed=seed,
        budget=budget,
        popsize=popsize,
        **counts,
        search_wall_time_s=state["wall_time_s"],
        closing_wall_time_s=time.perf_counter() - t_close,
        n_jobs=execution.n_jobs,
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
        figs = optimum_figures(out_dir, trials, best, objective, best_exp)
    wall = time.perf_counter() - t0
    return OptimizationResult(
        out_dir=out_dir,
        objective=objective,
        trials=trials,
        best=best,
        **counts,
        wall_time_s=wall,
        figures=figs,
    )


def _evaluate_designs(
    base: cfg.Experiment,
    designs: list[dict[str, Any]],
    batch: Callable[[Sequence[cfg.Experiment], str], list[dict[str, Any]]],
) -> list[dict[str, Any]]:
    """The rows of one generation; a design the config refuses is a failed row."""
    exps: list[cfg.Experiment | None] = []
    refused: dict[int, str] = {}
    for i, values in enumerate(designs):
        try:
            exps.append(experiment_at(base, values))
        except ConfigError as exc:
            exps.append(None)
            refused[i] = str(exc).replace("\n", " ")
    valid = [e for e in exps if e is not None]
    rows = iter(batch(valid, "generation") if valid else [])
    out = []
    for i, exp in enumerate(exps):
        if exp is None:
            out.append({"status": "failed", "message": f"refused: {refused[i]}", "config_hash": ""})
        else:
            out.append({**next(rows), "config_hash": cfg.config_hash(exp)})
    return out


def load_base(config_path: str | Path, overrides: Sequence[str]) -> cfg.Experiment:
    return cfg.load_config(cfg.Experiment, Path(config_path), list(overrides))


def checked_design(
    *,
    config_path: str | Path,
    overrides: Sequence[str],
    vary: Sequence[str],
    parse: Callable[[str], DesignVariable],
) -> tuple[cfg.Experiment, list[DesignVariable]]:
    """The experiment of ``config_path`` with ``overrides``, and the ``--vary`` texts (read by
    ``parse``) expanded over it (``joints.*``), every one checked against it, at its bounds too;
    a linear variable over an integer field with whole-number bounds becomes an integer one.
    Optimize and sensitivity read their design variables through here (CLI and Python API)."""

    base = load_base(config_path, overrides)
    variables = expand_all([parse(text) for text in vary], base.model_dump(mode="json"))
    check_design(base, variables)
    variables = integer_fields(base, variables)
    check_bounds(base, variables)
    return base, variables


def default_study_dir(command: str, base: cfg.Experiment, **parts: object) -> Path:
    """The default study folder: results/<command>/<the study's hash, 12 digits>, so that the
    same study lands in the same folder and resumes."""
    key = study_hash(experiment=base.model_dump(mode="json"), **parts)
    return Path("results") / command / key[:12]
