"""A calibration problem: the free parameters as one vector, the experiments the observations
need, the residuals, and the model that turns parameter values into rows.

The model is pluggable (:class:`Evaluator`): :class:`SimulationEvaluator` runs every batch of
experiments through :func:`undulate.sweeps.batch.evaluate` (point store keyed by config hash,
joblib/dask workers); tests may pass a cheap stand-in with the same interface, and the fit
code cannot tell them apart.

Residuals are in units of their standard deviation. A run that failed (or whose metric is not
a finite number) gives every residual that needs it the value ``FAILED_RESIDUAL`` (1000
standard deviations): a documented, finite penalty that steers the fit away without breaking
the least-squares solver. A run that did not converge (``not_converged``) is used as it is
and counted; the summary says how many of the optimum's runs had not converged.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from undulate import config as cfg
from undulate.calibration.targets import (
    MetricObservation,
    OrderObservation,
    Parameter,
    RatioObservation,
    SpeedObservation,
    Targets,
    observation_label,
)
from undulate.config.assign import Assignment, apply, expand_path, parse_value, value_text
from undulate.config.loading import experiment_at
from undulate.config.space import Variable, number_at
from undulate.errors import ConfigError
from undulate.sweeps.batch import evaluate
from undulate.sweeps.cache import RunCache, run_key
from undulate.sweeps.execution import ExecutionSettings

FAILED_RESIDUAL = 1000.0
# a batch whose new points would take less than this in one process runs there: starting a
# pool of workers costs seconds (imports, compiled kernels). Rows do not depend on where a
# point runs, so this changes the wall time only.
PARALLEL_MIN_SECONDS = 15.0


@dataclass(frozen=True)
class FreeParameter:
    """One entry of the parameter vector: a :class:`Parameter` of the targets file, for one
    substrate if it is fitted per substrate (``substrate`` is None when shared)."""

    name: str
    paths: tuple[str, ...]
    low: float
    high: float
    scale: str
    initial: float
    substrate: str | None = None
    specimen_inertia_kg_m2: float | None = None  # set: a damping ratio

    @property
    def variable(self) -> Variable:
        return Variable(self.name, self.low, self.high, self.scale)  # type: ignore[arg-type]

    def to_unit(self, value: float) -> float:
        return self.variable.to_unit(value)

    def from_unit(self, u: float) -> float:
        return float(self.variable.from_unit(min(max(u, 0.0), 1.0)))

    def d_value_d_unit(self, value: float) -> float:
        if self.scale == "log":
            return value * math.log(self.high / self.low)
        return self.high - self.low

    def applies_to(self, spec: Spec) -> bool:
        return self.substrate is None or self.substrate == spec.substrate

    def assigned_paths(self, doc: Mapping[str, Any]) -> list[str]:
        """The config paths it sets in an experiment (``doc``: its resolved dump), one per
        list index of a ``*`` path, in order (a path given twice is listed twice)."""
        if self.specimen_inertia_kg_m2 is None:
            return [x for path in self.paths for x in expand_path(path, doc)]
        return [f"joints.{i}.damping_N_m_s_per_rad" for i in range(len(doc["joints"]))]

    def overrides(self, value: float, doc: Mapping[str, Any]) -> dict[str, float]:
        """Config path -> value for an experiment (``doc``: its resolved dump); a ``*`` path
        sets every index (:func:`undulate.config.assign.apply`)."""
        if self.specimen_inertia_kg_m2 is None:
            return dict.fromkeys(self.paths, value)
        inertia = self.specimen_inertia_kg_m2
        return {
            f"joints.{i}.damping_N_m_s_per_rad": 2.0
            * value
            * math.sqrt(joint["stiffness_N_m_per_rad"] * inertia)
            for i, joint in enumerate(doc["joints"])
        }


@dataclass(frozen=True)
class Spec:
    """One experiment an observation needs: substrate, body and other overrides (path and
    value as YAML text, :func:`~undulate.config.assign.value_text`: hashable, and read back as
    the same value)."""

    substrate: str
    joints: tuple[Any, ...]
    overrides: tuple[tuple[str, str], ...] = ()

    @staticmethod
    def frozen(values: Mapping[str, Any]) -> tuple[tuple[str, str], ...]:
        """``overrides`` from config path -> value, in path order."""
        return tuple(sorted((path, value_text(v)) for path, v in values.items()))

    def assignments(self) -> list[Assignment]:
        where = f"({self.describe()})"
        return [Assignment(k, parse_value(v, where), f"{where} {k}={v}") for k, v in self.overrides]

    def describe(self) -> str:
        extra = "".join(f" {k}={v}" for k, v in self.overrides)
        return f"{self.substrate} {cfg.body_label(self.joints)}{extra}"


@dataclass(frozen=True)
class Term:
    """One residual: ``kind`` (speed, metric, order, ratio) over one or two specs."""

    label: str
    kind: str
    specs: tuple[int, ...]
    metric: str
    observed: float
    sigma: float
    margin: float = 0.0
    source: str = ""
    observation: int = 0
    relative: bool = False  # an order whose difference is relative to the two speeds

    @property
    def unit(self) -> str:
        """The unit of the term's prediction, for summaries and tables."""
        if self.kind == "order":
            return "fraction" if self.relative else "mm/s"
        return "mm/s" if self.metric == "speed_mm_s" and self.kind != "ratio" else ""


def term_prediction(term: Term, rows: Sequence[Mapping[str, Any]]) -> float:
    """The model's value of a term: the metric, the difference (order; relative: over the mean
    magnitude of the two values) or the ratio; NaN when a run it needs failed."""
    values = []
    for row in rows:
        if row.get("status") == "failed":
            return math.nan
        v = row.get(term.metric)
        if not isinstance(v, (int, float)) or not math.isfinite(v):
            return math.nan
        values.append(float(v))
    if term.kind in ("speed", "metric"):
        return values[0]
    if term.kind == "order":
        if not term.relative:
            return values[0] - values[1]
        scale = 0.5 * (abs(values[0]) + abs(values[1]))
        return (values[0] - values[1]) / scale if scale > 0.0 else 0.0
    if values[1] == 0.0:
        return math.nan
    return values[0] / values[1]


def term_residual(term: Term, prediction: float) -> float:
    """The residual in standard deviations: (predicted - observed) / sigma for speed, metric
    and ratio; for an order, ``max(0, margin - d) / sigma`` with ``d = v_faster - v_slower``, or
    that difference over the mean of ``|v_faster|`` and ``|v_slower|`` (zero when satisfied,
    linear in the violation). ``FAILED_RESIDUAL`` when the prediction is NaN."""
    if not math.isfinite(prediction):
        return FAILED_RESIDUAL
    if term.kind == "order":
        return max(0.0, term.margin - prediction) / term.sigma
    return (prediction - term.observed) / term.sigma


@dataclass(frozen=True)
class Request:
    """One model run: a spec and the free-parameter values that apply to it."""

    spec: Spec
    assignments: tuple[tuple[FreeParameter, float], ...]


class Evaluator(Protocol):
    """The model: rows (``status`` and metric columns) of a batch of requests, in order."""

    def __call__(self, requests: Sequence[Request]) -> list[dict[str, Any]]: ...


@dataclass
class SimulationEvaluator:
    """The real model: every batch is one call of :func:`undulate.sweeps.batch.evaluate`."""

    base: cfg.Experiment
    store_dir: Path
    execution: ExecutionSettings = field(default_factory=ExecutionSettings)
    base_dir: Path | None = None
    n_runs_requested: int = 0
    n_runs_computed: int = 0
    _run_seconds: list[float] = field(default_factory=list)
    _specs: dict[Spec, cfg.Experiment] = field(default_factory=dict)
    _stored: set[str] | None = None  # run keys in the cache (listed once, then kept)

    def experiment(self, spec: Spec) -> cfg.Experiment:
        """The resolved experiment of a spec (before free-parameter values)."""
        if spec not in self._specs:
            doc = self.base.model_dump(mode="json")
            doc["substrate"] = spec.substrate
            doc["joints"] = list(spec.joints)
            doc = apply(doc, spec.assignments(), self.base_dir)
            self._specs[spec] = cfg.validate(
                cfg.Experiment, doc, source=f"({spec.describe()})", base_dir=self.base_dir
            )
        return self._specs[spec]

    def build(self, request: Request) -> cfg.Experiment:
        exp = self.experiment(request.spec)
        doc = exp.model_dump(mode="json")
        values: dict[str, float] = {}
        for param, value in request.assignments:
            values.update(param.overrides(value, doc))
        return experiment_at(exp, values, self.base_dir)

    def __call__(self, requests: Sequence[Request]) -> list[dict[str, Any]]:

        experiments = [self.build(r) for r in requests]
        self.n_runs_requested += len(experiments)
        # a fresh worker pool costs seconds: a batch with few new points runs in this process
        if self._stored is None:
            self._stored = RunCache(Path(self.store_dir)).stored_keys()
        keys = [run_key(e) for e in experiments]
        missing = set(keys) - self._stored
        per_run = float(np.median(self._run_seconds)) if self._run_seconds else math.inf
        n_jobs = self.execution.n_jobs if len(missing) * per_run >= PARALLEL_MIN_SECONDS else 1
        self.n_runs_computed += len(missing)
        rows = evaluate(
            experiments,
            self.execution.but(n_jobs=n_jobs),
            store_dir=self.store_dir,
            label="calibrate",
        )
        self._stored |= missing  # evaluate stored every row it computed
        seen = set()
        for key, row in zip(keys, rows):
            if key in missing and key not in seen and isinstance(row.get("wall_time_s"), float):
                self._run_seconds.append(row["wall_time_s"])
            seen.add(key)
        self._run_seconds = self._run_seconds[-200:]
        return rows


@dataclass
class Problem:
    """Parameters, specs and residual terms of one calibration (one discrete alternative)."""

    parameters: list[FreeParameter]
    specs: list[Spec]
    terms: list[Term]
    choice: dict[str, Any] = field(default_factory=dict)
    # specs not run in a fit's evaluations (bodies of ``than: grid`` orderings outside the
    # active set): a term that needs one counts as satisfied (residual 0) until the fit's
    # whole-grid check finds it violated and activates it (:func:`activate_violated`)
    inactive: set[int] = field(default_factory=set)

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parameters]

    def active_specs(self, inactive: set[int] | frozenset[int] | None = None) -> list[int]:
        """Indices of the specs an evaluation runs (all but ``inactive``, default the
        problem's)."""
        skip = self.inactive if inactive is None else inactive
        return [i for i in range(len(self.specs)) if i not in skip]

    def initial_unit(self) -> np.ndarray:
        return np.array([p.to_unit(p.initial) for p in self.parameters])

    def values(self, u: Sequence[float]) -> np.ndarray:
        return np.array([p.from_unit(float(x)) for p, x in zip(self.parameters, u)])

    def requests(
        self, values: Sequence[float], specs: Sequence[int] | None = None
    ) -> list[Request]:
        """The runs of one parameter vector: of ``specs`` (indices; default every spec)."""
        out = []
        for spec in (self.specs[i] for i in (range(len(self.specs)) if specs is None else specs)):
            assigned = tuple(
                (p, float(v)) for p, v in zip(self.parameters, values) if p.applies_to(spec)
            )
            out.append(Request(spec=spec, assignments=assigned))
        return out

    def predictions(self, rows: Sequence[Mapping[str, Any] | None]) -> np.ndarray:
        """Each term's model value; NaN for a term that needs a spec not run (row None)."""
        return np.array(
            [
                math.nan
                if any(rows[i] is None for i in t.specs)
                else term_prediction(t, [rows[i] for i in t.specs])  # type: ignore[misc]
                for t in self.terms
            ]
        )

    def residuals(self, rows: Sequence[Mapping[str, Any] | None]) -> np.ndarray:
        """Each term's residual; 0 for a term that needs a spec not run (an inactive
        ordering: assumed satisfied)."""
        preds = self.predictions(rows)
        return np.array(
            [
                0.0 if any(rows[i] is None for i in t.specs) else term_residual(t, p)
                for t, p in zip(self.terms, preds)
            ]
        )

    def violated_inactive(self, rows: Sequence[Mapping[str, Any] | None]) -> set[int]:
        """The inactive specs of terms that ``rows`` (every spec run) show violated."""
        preds = self.predictions(rows)
        return {
            i
            for t, p in zip(self.terms, preds)
            if term_residual(t, p) > 0.0
            for i in t.specs
            if i in self.inactive
        }


def _spec(obs: Any, joints: Sequence[Any], choice: Mapping[str, Any]) -> Spec:
    both = sorted(set(obs.set) & set(choice))
    if both:
        raise ConfigError(
            f"{obs.label or 'an observation'}: {both[0]} is assigned twice, by its set: and by "
            "alternatives:; give each config path once"
        )
    return Spec(obs.substrate, tuple(joints), Spec.frozen({**obs.set, **choice}))


def build_problem(
    targets: Targets,
    *,
    parameters: Sequence[Parameter],
    choice: Mapping[str, Any] | None = None,
    initial_from: Callable[[Parameter, Spec], float] | None = None,
) -> Problem:
    """The residual terms and parameter vector of ``targets`` with the discrete ``choice``
    (path -> value, added to every experiment's overrides). ``initial_from`` gives a
    parameter's value in an experiment when its ``initial`` is left out."""
    choice = dict(choice or {})
    specs: list[Spec] = []
    index: dict[Spec, int] = {}
    lazy: set[int] = set()  # specs only ``than: grid`` orderings need
    eager: set[int] = set()

    def spec_index(obs: Any, joints: Sequence[Any], *, lazily: bool = False) -> int:
        s = _spec(obs, joints, choice)
        if s not in index:
            index[s] = len(specs)
            specs.append(s)
        (lazy if lazily else eager).add(index[s])
        return index[s]

    terms: list[Term] = []
    for n, obs in enumerate(targets.observations):
        where = observation_label(obs)
        if isinstance(obs, (SpeedObservation, MetricObservation)):
            i = spec_index(obs, obs.joints)
            if isinstance(obs, SpeedObservation):
                kind, column, value, sigma = "speed", "speed_mm_s", obs.value_mm_s, obs.sigma_mm_s
            else:
                kind, column, value, sigma = "metric", obs.metric, obs.value, obs.sigma
            terms.append(
                Term(where, kind, (i,), column, value, sigma, source=obs.source, observation=n)
            )
        elif isinstance(obs, OrderObservation):
            i = spec_index(obs, obs.faster)
            for other in obs.others():
                j = spec_index(obs, other, lazily=obs.than == "grid")
                label = f"{where}: {cfg.body_label(obs.faster)} > {cfg.body_label(other)}"
                terms.append(
                    Term(
                        label,
                        "order",
                        (i, j),
                        "speed_mm_s",
                        obs.margin,
                        obs.sigma,
                        margin=obs.margin,
                        source=obs.source,
                        observation=n,
                        relative=obs.relative,
                    )
                )
        elif isinstance(obs, RatioObservation):
            i, j = spec_index(obs, obs.numerator), spec_index(obs, obs.denominator)
            terms.append(
                Term(
                    where,
                    "ratio",
                    (i, j),
                    obs.metric,
                    obs.value,
                    obs.sigma,
                    source=obs.source,
                    observation=n,
                )
            )
    substrates = list(dict.fromkeys(s.substrate for s in specs))
    free: list[FreeParameter] = []
    for par in parameters:
        scopes: list[str | None] = list(substrates) if par.per_substrate else [None]
        if par.substrates is not None:
            unknown = sorted(set(par.substrates) - set(substrates))
            if unknown:
                raise ConfigError(
                    f"parameter {par.name}: substrates {', '.join(unknown)} are not among the "
                    f"observations' ({', '.join(substrates)})"
                )
            scopes = [s for s in substrates if s in par.substrates]
        for scope in scopes:
            name = f"{par.name}[{scope}]" if scope is not None else par.name
            initial = par.initial
            if initial is None:
                first = next(s for s in specs if scope is None or s.substrate == scope)
                initial = initial_from(par, first) if initial_from else None
                if initial is None or not par.low <= initial <= par.high:
                    shown = "no value" if initial is None else f"{initial:g}"
                    raise ConfigError(
                        f"parameter {par.name}: the experiment's value ({shown}) is outside "
                        f"[{par.low:g}, {par.high:g}]; give an initial value inside the bounds"
                    )
            free.append(
                FreeParameter(
                    name=name,
                    paths=tuple(par.paths),
                    low=par.low,
                    high=par.high,
                    scale=par.scale,
                    initial=float(initial),
                    substrate=scope,
                    specimen_inertia_kg_m2=(
                        par.damping_ratio.specimen_inertia_kg_m2 if par.damping_ratio else None
                    ),
                )
            )
    return Problem(parameters=free, specs=specs, terms=terms, choice=choice, inactive=lazy - eager)


def check_problem(problem: Problem, evaluator: SimulationEvaluator) -> None:
    """Refuse, before any run, each with one readable :class:`ConfigError`: a spec that does
    not make an experiment (unknown substrate, unknown stiffness label, wrong joint count), a
    parameter path that is not a number of it, a config path assigned twice (by two
    parameters, or by a parameter and an observation's ``set:`` or an alternative), and a
    parameter whose initial value or either bound the config refuses."""
    for spec in problem.specs:
        try:
            exp = evaluator.experiment(spec)
        except ConfigError as exc:
            raise ConfigError(f"experiment {spec.describe()}: {exc}") from None
        doc = exp.model_dump(mode="json")
        claims = [
            (path, f"set:/alternatives: ({key}={text})")
            for key, text in spec.overrides
            for path in expand_path(key, doc)
        ]
        for p in problem.parameters:
            if not p.applies_to(spec):
                continue
            for path in p.assigned_paths(doc):
                if isinstance(number_at(doc, path), int):
                    raise ConfigError(
                        f"parameter {p.name}: {path} holds a whole number "
                        f"({number_at(doc, path)}); a fit varies real numbers"
                    )
                claims.append((path, f"parameter {p.name}"))
        owner: dict[str, str] = {}
        for path, by in claims:
            if path in owner:
                raise ConfigError(
                    f"{path} is assigned twice, by {owner[path]} and by {by} "
                    f"(experiment {spec.describe()}); give each config path once"
                )
            owner[path] = by
    # the initial value and each bound, on the first experiment of each substrate the
    # parameter applies to: a bound the config refuses would otherwise be found mid-fit
    initial = [p.initial for p in problem.parameters]
    first = {s.substrate: i for i, s in reversed(list(enumerate(problem.specs)))}
    for k, p in enumerate(problem.parameters):
        for i in (i for i in first.values() if p.applies_to(problem.specs[i])):
            for what, value in (("initial value", p.initial), ("bound", p.low), ("bound", p.high)):
                values = [value if j == k else v for j, v in enumerate(initial)]
                try:
                    evaluator.build(problem.requests(values, [i])[0])
                except ConfigError as exc:
                    problems = "; ".join(line.strip() for line in str(exc).splitlines()[1:])
                    raise ConfigError(
                        f"parameter {p.name} (bounds [{p.low:g}, {p.high:g}]): at its {what} "
                        f"{value:g} the config refuses it: {problems or exc}"
                    ) from None
    for req in problem.requests(initial):  # every experiment at the initial values
        evaluator.build(req)


def value_in_experiment(evaluator: SimulationEvaluator) -> Callable[[Parameter, Spec], float]:
    """A parameter's current value in a spec's experiment (the initial value when left out)."""

    def get(par: Parameter, spec: Spec) -> float:
        doc = evaluator.experiment(spec).model_dump(mode="json")
        if par.damping_ratio is not None:
            joint = doc["joints"][0]
            return joint["damping_N_m_s_per_rad"] / (
                2.0
                * math.sqrt(
                    joint["stiffness_N_m_per_rad"] * par.damping_ratio.specimen_inertia_kg_m2
                )
            )
        return float(number_at(doc, expand_path(par.paths[0], doc)[0], name=par.paths[0]))

    return get
