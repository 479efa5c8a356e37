"""``undulate sensitivity``: global sensitivity of run outputs to uncertain inputs (SALib).

Morris screening (elementary effects; ``mu_star`` with a bootstrap confidence interval, in the
output's units for a move across the whole range of the input) or Sobol first-order and total
indices (``S1``, ``ST`` with bootstrap intervals; Saltelli's scheme, ``N (d + 2)`` samples).

Inputs are :class:`~undulate.config.space.Variable` s: SALib samples the unit interval and each
value is mapped through the variable's scale (log-spaced for a log variable). The samples are
run by a *model*: a function from a list of ``{path: value}`` to a list of ``{output: value}``
(extra keys such as ``status`` go into the sample table). :func:`experiment_model` runs them as
experiments through the point store (:func:`undulate.sweeps.batch.evaluate`); a test passes an
analytic function through the same code path.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd

from undulate import config as cfg
from undulate import storage
from undulate.config.errors import not_one_of
from undulate.config.limits import MAX_STUDY_RUNS, check_seed
from undulate.config.space import Variable
from undulate.errors import ConfigError
from undulate.metrics import flat_columns
from undulate.plots.studies import plot_indices
from undulate.studies.design import experiment_at, point_store_batch
from undulate.sweeps.execution import ExecutionSettings

Method = Literal["morris", "sobol"]
METHODS: tuple[str, ...] = ("morris", "sobol")
Model = Callable[[list[dict[str, Any]]], list[dict[str, Any]]]
MORRIS_LEVELS = 4
RESAMPLES = 1000
CONF_LEVEL = 0.95


@dataclass
class SensitivityResult:
    out_dir: Path
    method: str
    indices: Any  # pandas.DataFrame
    samples: Any
    notes: list[str] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)

    def report(self) -> str:
        n = len(self.samples)
        lines = [f"sensitivity ({self.method}): {n} samples"]
        key, conf = ("mu_star", "mu_star_conf") if self.method == "morris" else ("ST", "ST_conf")
        for output, sub in self.indices.groupby("output", sort=False):
            lines.append(f"{output}: ranking by {key} (+- {CONF_LEVEL:.0%} interval)")
            for _, r in sub.sort_values("rank").iterrows():
                extra = (
                    f"  sigma {r['sigma']:.3g}"
                    if self.method == "morris"
                    else f"  S1 {r['S1']:.3f} +- {r['S1_conf']:.3f}"
                )
                lines.append(
                    f"  {int(r['rank']):>2}. {r['parameter']:<40} {r[key]:9.4g} +- "
                    f"{r[conf]:.3g}{extra}"
                )
        lines += [f"note: {n}" for n in self.notes]
        lines.append(f"files: {self.out_dir}")
        return "\n".join(lines)


def _problem(variables: Sequence[Variable]) -> dict[str, Any]:
    return {
        "num_vars": len(variables),
        "names": [v.path for v in variables],
        "bounds": [[0.0, 1.0]] * len(variables),
    }


def sample_unit(
    variables: Sequence[Variable], *, method: Method, samples: int, seed: int
) -> np.ndarray:
    """SALib's sample of the unit cube: Morris trajectories (``samples`` of them, ``d + 1``
    points each) or Saltelli's scheme (``samples`` base points, a power of 2)."""
    problem = _problem(variables)
    if method == "morris":
        from SALib.sample import morris  # lazy: SALib, only for sensitivity

        return morris.sample(problem, samples, num_levels=MORRIS_LEVELS, seed=seed)
    if samples < 2 or samples & (samples - 1):
        raise ConfigError(f"--samples: Sobol needs a power of 2 (got {samples})")
    from SALib.sample import sobol  # lazy: SALib, only for sensitivity

    return sobol.sample(problem, samples, calc_second_order=False, seed=seed)


def analyse(
    variables: Sequence[Variable],
    unit: np.ndarray,
    y: np.ndarray,
    *,
    method: Method,
    seed: int,
    resamples: int = RESAMPLES,
) -> dict[str, np.ndarray]:
    """The indices of one output ``y`` (one value per sample) with bootstrap intervals."""
    problem = _problem(variables)
    bootstrap = {"num_resamples": resamples, "conf_level": CONF_LEVEL, "seed": seed}
    if method == "morris":
        from SALib.analyze import morris  # lazy: SALib, only for sensitivity

        res = morris.analyze(problem, unit, y, num_levels=MORRIS_LEVELS, **bootstrap)
        keys = ("mu", "mu_star", "sigma", "mu_star_conf")
    else:
        from SALib.analyze import sobol  # lazy: SALib, only for sensitivity

        res = sobol.analyze(problem, y, calc_second_order=False, **bootstrap)
        keys = ("S1", "S1_conf", "ST", "ST_conf")
    return {k: np.asarray(res[k], dtype=float) for k in keys}


def sensitivity(
    *,
    variables: Sequence[Variable],
    outputs: Sequence[str],
    model: Model,
    method: Method = "morris",
    samples: int = 20,
    seed: int = 0,
    out_dir: Path,
    figures: bool = True,
    meta: dict[str, Any] | None = None,
    log: Callable[[str], None] | None = None,
) -> SensitivityResult:
    """Sample, run the samples through ``model``, analyse every output; write
    ``indices.parquet``, ``samples.parquet``, ``sensitivity.json`` and the bar chart.

    ``log`` receives a progress line as each phase starts (the runs, each output's analysis,
    the files) and when it ends, with the time it took; the runs' own progress (runs done of
    those to compute, ETA) is the model's (the run cache's progress bar or lines).

    An output with a missing value (a failed run, no cost of transport at a speed <= 0) in any
    sample is left out of the analysis with a note: the methods need every sample.
    """
    if method not in METHODS:
        raise ConfigError(not_one_of("--method", method, list(METHODS)))
    if not variables:
        raise ConfigError("--vary: give at least one uncertain input")
    if not outputs:
        raise ConfigError("--output: give at least one output")
    check_size(method, samples, len(variables), seed)
    experiment = (meta or {}).get("experiment_hash")
    claim = storage.claim_folder(  # before the samples run
        out_dir,
        kind="sensitivity",
        inputs=[storage.hash_input("experiment", experiment)] if experiment else [],
    )
    out_dir = claim.folder
    tell = _phases(log)
    unit = sample_unit(variables, method=method, samples=samples, seed=seed)
    values = [{v.path: v.from_unit(float(u)) for v, u in zip(variables, row)} for row in unit]
    design = (
        f"{samples} trajectories of {len(variables) + 1} runs"
        if method == "morris"
        else f"{samples} base samples x {len(variables) + 2} runs"
    )
    tell(f"running {len(values)} samples ({design}; stored runs are reused)")
    results = model(values)
    tell(f"{len(values)} samples run")
    if len(results) != len(values):
        raise ValueError(f"the model returned {len(results)} results for {len(values)} samples")
    frame = pd.DataFrame([{"sample": i, **v} for i, v in enumerate(values)])
    extra = pd.DataFrame(results)
    samples_frame = pd.concat([frame, extra], axis=1)
    rows, notes = [], []
    for output in outputs:
        if output not in extra:
            raise ConfigError(f"--output: {output!r} is not an output of the runs")
        try:
            y = extra[output].to_numpy(dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"--output: {output!r} is not a numeric output of the runs") from None
        missing = int((~np.isfinite(y)).sum())
        if missing:
            notes.append(
                f"{output}: {missing} of {len(y)} samples have no value; its indices are not "
                "computed"
            )
            continue
        tell(f"analysing {output} ({RESAMPLES} bootstrap resamples)")
        idx = analyse(variables, unit, y, method=method, seed=seed)
        key = "mu_star" if method == "morris" else "ST"
        order = np.argsort(-idx[key], kind="stable")
        rank = np.empty(len(variables), dtype=int)
        rank[order] = np.arange(1, len(variables) + 1)
        for i, var in enumerate(variables):
            rows.append(
                {
                    "method": method,
                    "output": output,
                    "parameter": var.path,
                    "low": var.low,
                    "high": var.high,
                    "scale": var.scale,
                    **{k: float(v[i]) for k, v in idx.items()},
                    "rank": int(rank[i]),
                    "n_samples": len(y),
                }
            )
    if "status" in extra:
        n_nc = int((extra["status"] == "not_converged").sum())
        if n_nc:
            notes.append(f"{n_nc} samples had not converged; their values are used")
    indices = pd.DataFrame(rows)
    tell("writing the tables" + (" and the bar chart" if figures and len(indices) else ""))
    storage.write_parquet(
        out_dir / "samples.parquet",
        samples_frame,
        {"method": method, "seed": seed, "units": storage.column_units(list(samples_frame))},
    )
    storage.write_parquet(
        out_dir / "indices.parquet",
        indices,
        {"method": method, "seed": seed, "units": storage.column_units(list(indices))},
    )
    storage.write_json(
        out_dir / "sensitivity.json",
        {
            "method": method,
            "samples": samples,
            "n_runs": len(values),
            "seed": seed,
            "conf_level": CONF_LEVEL,
            "resamples": RESAMPLES,
            "variables": [v.__dict__ for v in variables],
            "outputs": list(outputs),
            "notes": notes,
            "indices": rows,
            **(meta or {}),
        },
    )
    figs: list[Path] = []
    if figures and len(indices):
        figs.append(plot_indices(indices, out_dir / "indices.png"))
    owned = ["samples.parquet", "indices.parquet", "sensitivity.json", "points"]
    claim.finish([*owned, *figs])  # the last file
    return SensitivityResult(out_dir, method, indices, samples_frame, notes, figs)


def _phases(log: Callable[[str], None] | None) -> Callable[[str], None]:
    """Sensitivity's progress lines: ``sensitivity: <phase>; <s> s`` (elapsed since the
    start), or nothing without ``log``."""
    t0 = time.perf_counter()

    def tell(phase: str) -> None:
        if log is not None:
            log(f"sensitivity: {phase}; {time.perf_counter() - t0:.0f} s")

    return tell


def experiment_model(
    base: cfg.Experiment,
    *,
    store_dir: Path,
    execution: ExecutionSettings | None = None,
) -> Model:
    """Samples as experiments (``base`` with the values set), run through the run cache:
    every metric of a run is an output; ``status`` and ``config_hash`` go along. ``execution``
    defaults to two local workers, no progress."""
    batch = point_store_batch(store_dir=store_dir, execution=execution or ExecutionSettings())

    def run(values: list[dict[str, Any]]) -> list[dict[str, Any]]:
        exps = [experiment_at(base, v) for v in values]
        rows = batch(exps, "sensitivity")
        out = []
        for exp, row in zip(exps, rows):
            rec = {
                k: (math.nan if v is None else v)
                for k, v in row.items()
                if k not in ("message", "integrator")
            }
            rec["config_hash"] = cfg.config_hash(exp)
            out.append(rec)
        return out

    return run


def check_size(method: str, samples: int, d: int, seed: int) -> int:
    """The number of runs of a study of ``samples`` for ``d`` inputs, refused (one ConfigError)
    past ``MAX_STUDY_RUNS``, before anything is sampled; ``seed`` is checked too."""
    check_seed(seed)
    if samples < 2:
        raise ConfigError(f"--samples: at least 2 (got {samples})")
    runs = samples * (d + 1) if method == "morris" else samples * (d + 2)
    if runs > MAX_STUDY_RUNS:
        raise ConfigError(
            f"--samples {samples}: {runs} runs for {d} inputs ({method}); "
            f"at most {MAX_STUDY_RUNS} are allowed"
        )
    return runs


def check_outputs(base: cfg.Experiment, outputs: Sequence[str]) -> None:
    """Every ``--output`` is a numeric run metric (the points table's metric columns)."""
    allowed = [c for c in flat_columns(base.body.n_links) if c != "converged"]
    for output in outputs:
        if output not in allowed:
            raise ConfigError(
                f"--output: {output!r} is not a numeric run metric; allowed: {', '.join(allowed)}"
            )
