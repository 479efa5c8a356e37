"""``undulate calibrate`` as a library call: targets in, a run folder out.

The run folder holds ``evaluations.parquet`` (every evaluated parameter vector: values,
residuals, chi^2), ``fit.json`` (per alternative: estimates, standard errors, correlations,
profile intervals, labels, cost, degrees of freedom, information criteria; provenance),
``configs/`` (the calibrated substrate, material and actuation files of the best
alternative, each with a provenance block naming the targets file, its sha256 and the
command), figures, and ``points/`` (the point store: a re-run of the same command reuses
every finished run, so a killed calibration resumes).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import pandas as pd

from undulate import config as cfg
from undulate import storage
from undulate.calibration.choice import (
    ClaimChange,
    Counter,
    Effort,
    HeldOut,
    HeldOutJudge,
    Search,
    choice_notes,
    choose,
    compare,
)
from undulate.calibration.fit import (
    FitResult,
    FitSettings,
    add_profiles,
    fit,
    lower_profile_point,
    refit_from,
)
from undulate.calibration.identifiability import PROFILE_THRESHOLD
from undulate.calibration.outputs import (
    check_calibrated_files,
    choice_label,
    format_summary,
    profiles_below_fit,
    shown_terms,
    write_calibrated_configs,
)
from undulate.calibration.problem import (
    FreeParameter,
    Problem,
    SimulationEvaluator,
    build_problem,
    check_problem,
    value_in_experiment,
)
from undulate.calibration.targets import Parameter, Targets, check_metrics, load_targets
from undulate.config.assign import repeated
from undulate.config.loading import validate
from undulate.config.space import parse_variable
from undulate.errors import ConfigError
from undulate.plots.calibration import plot_calibration
from undulate.provenance import describe, now_iso
from undulate.sweeps.cache import RunCache
from undulate.sweeps.execution import ExecutionSettings, sharing_workers

RESULTS_ROOT = Path("results")


def parse_fit_option(text: str) -> Parameter:
    """``--fit PATH=LO:HI[:log]`` -> a shared :class:`Parameter` (initial value: the
    experiment's)."""
    var = parse_variable(text, option="--fit")
    if var.scale == "int":
        raise ConfigError(f"--fit {text!r}: an integer scale cannot be fitted (use linear or log)")
    doc = {"name": var.path, "paths": [var.path], "low": var.low, "high": var.high}
    return validate(Parameter, {**doc, "scale": var.scale}, source=f"(--fit {text!r})")


def alternatives(targets: Targets) -> list[dict[str, Any]]:
    """Every combination of the discrete alternatives (one empty choice if there are none)."""
    paths = list(targets.alternatives)
    return [
        dict(zip(paths, combo))
        for combo in itertools.product(*(targets.alternatives[p] for p in paths))
    ]


@dataclass
class CalibrationResult:
    out_dir: Path
    fits: list[tuple[dict[str, Any], FitResult]]
    best: int
    wall_s: float
    n_runs_requested: int
    n_points_stored: int
    summary: str
    searches: list[Search] | None = None
    held_out: list[HeldOut] | None = None

    def report(self) -> str:
        return self.summary


def problem_identity(
    targets_sha256: str, parameters: Sequence[Parameter], config_hash: str, settings: FitSettings
) -> str:
    doc = {
        "targets_sha256": targets_sha256,
        "parameters": [p.model_dump(mode="json") for p in parameters],
        "config_hash": config_hash,
        "settings": settings.__dict__,
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


@sharing_workers  # one worker pool for every batch of evaluations
def run_calibration(
    *,
    targets_path: str | Path,
    fit_options: Sequence[str] = (),
    config_path: str | Path,
    overrides: Sequence[str] = (),
    settings: FitSettings | None = None,
    out_dir: str | Path | None = None,
    store_dir: str | Path | None = None,
    execution: ExecutionSettings | None = None,
    command: Sequence[str] = (),
    figures: bool = True,
    log: Callable[[str], None] | None = None,
    held_out: HeldOutJudge | None = None,
) -> CalibrationResult:
    """Calibrate the free parameters of ``targets_path`` (and ``fit_options``) against its
    observations, for each discrete alternative; write the run folder. ``execution``
    defaults to two local workers, no progress.

    Every alternative gets the same search (starts, evaluation budget, grid rounds); what
    each used is recorded. ``held_out`` (e.g. :class:`undulate.report.heldout.ClaimJudge`)
    judges the claims the targets do not encode, before and after each fit; the chosen
    alternative is then the best by AICc among those that lose none
    (:func:`undulate.calibration.choice.choose`)."""
    execution = execution or ExecutionSettings()

    settings = settings or FitSettings()
    started = now_iso()
    t0 = time.perf_counter()
    targets, sha = load_targets(targets_path)
    parameters = list(targets.parameters) + [parse_fit_option(t) for t in fit_options]
    twice = repeated(p.name for p in parameters)
    if twice:
        raise ConfigError(f"parameter fitted twice: {', '.join(twice)}")
    if not parameters:
        raise ConfigError(
            f"{targets_path}: nothing to fit: give parameters: in the targets file or --fit"
        )
    base = cfg.load_config(cfg.Experiment, config_path, list(overrides))
    check_metrics(targets, base.body.n_links)
    digest = cfg.config_hash(base)
    ident = problem_identity(sha, parameters, digest, settings)
    run_dir = (
        Path(out_dir)
        if out_dir
        else (RESULTS_ROOT / "calibrate" / f"{Path(targets_path).stem}-{ident[:8]}")
    )
    claim = storage.check_folder(  # a new folder, or a calibrate folder (a re-run resumes)
        run_dir,
        kind="calibrate",
        identity=ident,
        command=list(command),
        inputs=[
            storage.hash_input("targets", sha, targets_path),
            storage.file_input("config", config_path),
            storage.hash_input("config", digest),
        ],
    )
    store = Path(store_dir) if store_dir else run_dir / "points"
    base_dir = Path(config_path).parent
    evaluator = SimulationEvaluator(
        base=base,
        store_dir=store,
        execution=execution,
        base_dir=base_dir,
    )
    problems = []
    for choice in alternatives(targets):
        problem = build_problem(
            targets,
            parameters=parameters,
            choice=choice,
            initial_from=value_in_experiment(evaluator),
        )
        check_problem(problem, evaluator)
        check_calibrated_files(problem, choice)
        problems.append((choice, problem))
    claim.start()
    storage.write_json(run_dir / "problem.json", {"identity": ident, "targets_sha256": sha})
    fits = []
    searches: list[Search] = []
    tell = _Progress(log) if log else None
    counter = Counter(evaluator)
    for choice, problem in problems:
        if log:
            log(
                f"calibrating {choice_label(choice)}: {len(problem.parameters)} parameters, "
                f"{len(problem.terms)} residuals, {len(problem.specs)} runs per evaluation"
                + (
                    f" ({len(problem.active_specs())} at first: the other "
                    "bodies of grid orderings run at the whole-grid checks)"
                    if problem.inactive
                    else ""
                )
            )
        if tell is not None:
            tell.start(choice_label(choice))
        counter.start()
        result = fit(problem, evaluator, replace(settings, profiles=False), on_evaluation=tell)
        fits.append((choice, result))
        searches.append(
            Search(result.information(), counter.stop(result.evaluations), len(result.starts))
        )
    judged = _judge_held_out(held_out, fits, store, log) if held_out is not None else None
    best, rule = choose(
        [s.criterion for s in searches], [h.lost for h in judged] if judged else None
    )
    extra = Effort()
    if settings.profiles:  # the chosen alternative only: profiles cost the most runs
        if log:
            log(f"profiling {choice_label(fits[best][0])}")
        result = fits[best][1]
        counter.start(result.evaluations)
        moved = False
        add_profiles(result)
        for _ in range(settings.refits):
            lower = lower_profile_point(result)
            if lower is None:
                break
            if log:
                log("a profile point is below the fit: one more start from it, then new profiles")
            if not refit_from(result, lower):
                break
            moved = True
            add_profiles(result)
        extra = counter.stop(result.evaluations)
        if moved and held_out is not None and judged is not None:
            # the estimate moved: the chosen alternative's held-out claims at the new one
            before = held_out(result.problem, result.initial_values, store_dir=store)
            after = held_out(result.problem, result.values, store_dir=store)
            judged[best] = _held(before, after)
    wall = time.perf_counter() - t0
    n_points = RunCache(store).count()
    prov = describe(
        command=list(command),
        config_hash=digest,
        integrator=base.solver.integrator,
        started=started,
        targets_file=str(targets_path),
        targets_sha256=sha,
        problem_identity=ident,
        n_jobs=execution.n_jobs,
        backend=execution.backend,
    )
    _write_evaluations(run_dir, fits)
    document = _fit_document(fits, best, settings, prov, wall, evaluator.n_runs_requested, n_points)
    notes = (
        choice_notes(
            [choice_label(c) for c, _ in fits], [s.criterion for s in searches], judged, best
        )
        if judged
        else []
    )
    for i, alt in enumerate(document["alternatives"]):
        alt["search"] = searches[i].as_dict()
        alt["profiles_and_refits"] = extra.as_dict() if i == best else None
        alt["held_out"] = _held_document(judged[i]) if judged else None
    storage.write_json(
        run_dir / "fit.json",
        {
            **document,
            "best_by": rule,
            "choice_notes": notes,
            "equal_search": _equal_search(settings),
            "held_out_mode": held_out.mode if held_out is not None else "none",
            "held_out_claims": held_out.held_out() if held_out is not None else [],
            "targeted_claims": held_out.targeted() if held_out is not None else [],
            "n_runs_computed": evaluator.n_runs_computed,
        },
    )
    cmd = " ".join(command) if command else "(library call)"
    written = write_calibrated_configs(
        run_dir / "configs",
        fits[best][1],
        evaluator,
        targets_path=str(targets_path),
        sha256=sha,
        command=cmd,
        choice=fits[best][0],
    )
    figs = []
    if figures:
        result = fits[best][1]
        figs = plot_calibration(
            run_dir,
            result,
            shown=shown_terms(result),
            profile_threshold=PROFILE_THRESHOLD,
            title=choice_label(fits[best][0]),
        )
    summary = format_summary(
        fits,
        best,
        wall,
        evaluator.n_runs_requested,
        n_points,
        run_dir,
        written,
        n_computed=evaluator.n_runs_computed,
        searches=searches,
        extra=extra,
        equal_search=_equal_search(settings),
        held_out=judged,
        held_out_mode=held_out.mode if held_out is not None else "none",
        notes=notes,
        rule=rule if len(fits) > 1 else "",
    )
    storage.write_text(run_dir / "summary.txt", summary + "\n")
    owned = ["problem.json", "evaluations.parquet", "fit.json", "summary.txt"]
    if store == run_dir / "points":
        owned.append("points")
    claim.finish([*owned, *written, *figs])  # last; removes an earlier fit's calibrated files
    return CalibrationResult(
        run_dir, fits, best, wall, evaluator.n_runs_requested, n_points, summary, searches, judged
    )


def _equal_search(settings: FitSettings) -> str:
    """The search every alternative gets, in words (summary.txt, fit.json)."""
    return (
        f"{settings.n_starts} start(s) (the initial values, then a Latin hypercube, seed "
        f"{settings.seed}){', a global stage' if settings.global_stage else ''}, at most "
        f"{settings.max_nfev} residual evaluations per start (each with its Jacobian), "
        f"at most {settings.grid_rounds} whole-grid round(s)"
    )


def _held(before: Any, after: Any) -> HeldOut:
    effort = Effort(
        n_runs_requested=before.n_runs_requested + after.n_runs_requested,
        n_runs_computed=before.n_runs_computed + after.n_runs_computed,
    )
    return HeldOut(compare(before, after), effort)


def _judge_held_out(
    judge: HeldOutJudge,
    fits: list[tuple[dict[str, Any], FitResult]],
    store: Path,
    log: Callable[[str], None] | None,
) -> list[HeldOut]:
    """Each alternative's held-out claims at its initial values and at its fit."""
    out = []
    for choice, result in fits:
        if log:
            log(f"held-out claims ({judge.mode}) of {choice_label(choice)}: before and after")
        t0 = time.perf_counter()
        held = _held(
            judge(result.problem, result.initial_values, store_dir=store),
            judge(result.problem, result.values, store_dir=store),
        )
        held.effort.wall_s = time.perf_counter() - t0
        out.append(held)
    return out


def _held_document(held: HeldOut) -> dict[str, Any]:
    before, after, n = held.counts()
    return {
        "n_claims": n,
        "n_holding_before": before,
        "n_holding_after": after,
        "lost": held.lost,
        "gained": held.gained,
        "claims": [c.as_dict() for c in held.changes],
        **held.effort.as_dict(),
    }


class _Progress:
    """Calibrate's progress lines: one when a phase (a start, a grid check, a profile) begins,
    then at most one every ``every_s`` seconds: the evaluation count, this evaluation's cost
    and the lowest so far (costs of the runs active in that evaluation), the elapsed time."""

    def __init__(self, log: Any, every_s: float = 15.0) -> None:
        self.log, self.every_s = log, every_s
        self.t0 = time.perf_counter()
        self.last = -math.inf
        self.phase = ""
        self.alternative = ""
        self.n = 0
        self.lowest = math.inf

    def start(self, alternative: str) -> None:
        self.alternative, self.lowest, self.phase = alternative, math.inf, ""

    def __call__(self, evaluation: Any) -> None:
        self.n += 1
        cost = evaluation.chi2 / 2.0
        self.lowest = min(self.lowest, cost)
        now = time.perf_counter()
        new_phase = evaluation.purpose != self.phase
        if new_phase or now - self.last >= self.every_s:
            self.phase, self.last = evaluation.purpose, now
            self.log(
                f"  {self.alternative}, {evaluation.purpose}: evaluation {self.n}, cost "
                f"{cost:.4g}, lowest so far {self.lowest:.4g}; {now - self.t0:.0f} s"
            )


def _write_evaluations(run_dir: Path, fits: list[tuple[dict[str, Any], FitResult]]) -> None:
    records = []
    for choice, result in fits:
        label = choice_label(choice)
        for ev in result.evaluations:
            rec: dict[str, Any] = {
                "alternative": label,
                "evaluation": ev.index,
                "purpose": ev.purpose,
                "chi2": ev.chi2,
                "n_failed": ev.n_failed,
                "n_not_converged": ev.n_not_converged,
            }
            for p, v in zip(result.problem.parameters, ev.values):
                rec[f"param:{p.name}"] = float(v)
            for n, r in enumerate(ev.residuals):
                rec[f"residual_{n}"] = float(r)
            records.append(rec)
    frame = pd.DataFrame.from_records(records)
    meta = {
        "units": {c: "" for c in frame.columns},
        "note": "param:<name> columns in the parameter's config units; residual_<n> in "
        "standard deviations of term n (fit.json lists the terms); chi2 = sum of "
        "squared residuals",
    }
    storage.write_parquet(run_dir / "evaluations.parquet", frame, meta)


def _fit_document(
    fits: list[tuple[dict[str, Any], FitResult]],
    best: int,
    settings: FitSettings,
    provenance: dict[str, Any],
    wall: float,
    n_runs: int,
    n_points: int,
) -> dict[str, Any]:
    out = []
    for choice, r in fits:
        params = []
        for i, p in enumerate(r.problem.parameters):
            prof = r.profiles[i] if r.profiles else None
            params.append(
                {
                    "name": p.name,
                    "paths": list(p.paths),
                    "damping_ratio": p.specimen_inertia_kg_m2 is not None,
                    "substrate": p.substrate,
                    "low": p.low,
                    "high": p.high,
                    "scale": p.scale,
                    "initial": p.initial,
                    "estimate": float(r.values[i]),
                    "standard_error": r.uncertainty.standard_errors[i],
                    "profile_interval_95": [prof.lower, prof.upper] if prof else None,
                    "profile": {"values": prof.values, "chi2": prof.chi2} if prof else None,
                    "label": r.labels[i],
                }
            )
        terms = [
            {
                "label": t.label,
                "kind": t.kind,
                "metric": t.metric,
                "observed": t.observed,
                "sigma": t.sigma,
                "margin": t.margin,
                "unit": t.unit,
                "source": t.source,
                "predicted": float(pr),
                "residual": float(res),
                "runs": [r.problem.specs[j].describe() for j in t.specs],
            }
            for t, pr, res in zip(r.problem.terms, r.predictions, r.residuals)
        ]
        out.append(
            {
                "alternative": choice,
                "label": choice_label(choice),
                "parameters": params,
                "correlations": r.uncertainty.correlations,
                "null_directions": r.uncertainty.null_directions,
                "singular_values": r.uncertainty.singular_values,
                "chi2_initial": r.chi2_initial,
                "cost_initial": 0.5 * r.chi2_initial,
                **r.information(),
                "n_residuals": r.n_residuals,
                "n_parameters": r.n_parameters,
                "n_runs_per_evaluation": len(r.problem.specs),
                "n_runs_active_at_optimum": len(r.problem.active_specs()),
                "profiles_below_fit": [
                    {"parameter": n, "value": v, "chi2": c} for n, v, c in profiles_below_fit(r)
                ],
                "n_evaluations": len(r.evaluations),
                "n_not_converged_at_optimum": sum(
                    x.get("status") == "not_converged" for x in r.rows
                ),
                "n_failed_at_optimum": sum(x.get("status") == "failed" for x in r.rows),
                "starts": [s.__dict__ for s in r.starts],
                "terms": terms,
            }
        )
    return {
        "alternatives": out,
        "best": best,
        "settings": settings.__dict__,
        "wall_time_s": wall,
        "n_runs_requested": n_runs,
        "n_points_stored": n_points,
        "cost_definition": "cost = chi2 / 2, chi2 = sum of squared residuals in standard "
        "deviations; a failed run gives the residuals that need it 1000",
        "provenance": provenance,
    }


__all__ = [
    "CalibrationResult",
    "ClaimChange",
    "FreeParameter",
    "HeldOutJudge",
    "Problem",
    "run_calibration",
]
