"""The fit: bounded least squares from several starts, an optional global stage, standard
errors and correlations from the Jacobian, profile likelihoods and identifiability labels.

Everything runs in unit coordinates ``u`` in [0, 1] per parameter (log-spaced for a log
parameter), so one finite-difference step and one tolerance fit every parameter. The fit is
deterministic: the starts are a seeded Latin hypercube, the finite-difference steps are fixed
(``fd_step`` in unit coordinates, forward, backward at the upper bound), and the solver is
deterministic; with the point store keyed by config hash, a killed calibration re-run finds
every run it had finished and repeats exactly the same steps.

Each call of the model is one batch: the residuals of one parameter vector (every
observation's runs), all the perturbations of one Jacobian, one generation of the global
stage.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from undulate.calibration.identifiability import (
    FLAT_FRACTION,
    IDENTIFIABLE,
    NULL_RTOL,
    PRACTICAL,
    PROFILE_THRESHOLD,
    STRUCTURAL,
    Profile,
    Uncertainty,
    label_profile,
    profile_grid,
    uncertainty,
)
from undulate.calibration.problem import Evaluator, Problem
from undulate.config.limits import (
    MAX_FIT_STARTS,
    MAX_PROFILE_POINTS,
    MAX_PROFILE_SE_MULTIPLE,
    check_seed,
)
from undulate.errors import ConfigError

TR_SOLVER = (
    "lsmr"  # copes with a singular Jacobian (a parameter without effect); "exact" crawls there
)


@dataclass(frozen=True)
class FitSettings:
    """How hard to search. Every number here is recorded in ``fit.json``."""

    n_starts: int = 4
    seed: int = 0
    fd_step: float = 1e-3
    max_nfev: int = 40
    ftol: float = 1e-8
    xtol: float = 1e-8
    gtol: float = 1e-8
    global_stage: bool = False
    global_maxiter: int = 8
    global_popsize: int = 6
    profiles: bool = True
    profile_points: int = 8
    profile_max_nfev: int = 15
    profile_se_multiples: tuple[float, ...] = (2.0, 4.0)
    # a profile point below the fit's chi^2 starts one more fit (then new profiles): at most
    # this many times
    refits: int = 1
    # ``than: grid`` orderings: after the starts, the whole grid is run at the optimum, the
    # violated orderings join the active set and the fit continues from there; at most this
    # many times (a last check activates without refitting, so the reported chi^2 is the
    # whole grid's)
    grid_rounds: int = 3

    def __post_init__(self) -> None:
        """Every count bounded and every multiple finite and positive, before any work (a
        ConfigError naming the option)."""
        check_seed(self.seed)
        for option, value, low, high in (
            ("--n-starts", self.n_starts, 1, MAX_FIT_STARTS),
            ("--profile-points", self.profile_points, 2, MAX_PROFILE_POINTS),
            ("--max-nfev", self.max_nfev, 1, 100_000),
            ("--profile-max-nfev", self.profile_max_nfev, 1, 100_000),
            ("--grid-rounds", self.grid_rounds, 0, 100),
        ):
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise ConfigError(f"{option}: a whole number from {low} to {high} (got {value!r})")
        multiples = self.profile_se_multiples
        if not multiples or not all(
            isinstance(k, (int, float)) and 0 < k <= MAX_PROFILE_SE_MULTIPLE for k in multiples
        ):
            raise ConfigError(
                f"--profile-se {','.join(map(str, multiples))!r}: give one or more multiples of "
                f"the standard error, each above 0 and at most {MAX_PROFILE_SE_MULTIPLE:g}"
            )


@dataclass
class Evaluation:
    """One evaluated parameter vector (a row of ``evaluations.parquet``)."""

    index: int
    purpose: str
    values: np.ndarray
    residuals: np.ndarray
    n_failed: int
    n_not_converged: int

    @property
    def chi2(self) -> float:
        return float(np.sum(self.residuals**2))


@dataclass
class Objective:
    """Residuals of unit vectors through the model, memoised, every evaluation logged."""

    problem: Problem
    evaluator: Evaluator
    fd_step: float = 1e-3
    evaluations: list[Evaluation] = field(default_factory=list)
    _memo: dict[tuple[float, ...], np.ndarray] = field(default_factory=dict)
    _rows: dict[tuple[float, ...], list[dict[str, Any]]] = field(default_factory=dict)
    purpose: str = "fit"
    # told of every new evaluation (progress: the phase is its ``purpose``)
    on_evaluation: Callable[[Evaluation], None] | None = None

    def _key(self, u: np.ndarray, inactive: frozenset[int]) -> tuple[Any, ...]:
        return (inactive, *(float(x) for x in np.clip(u, 0.0, 1.0)))

    def _inactive(self, every_spec: bool) -> frozenset[int]:
        """The specs an evaluation skips: the problem's inactive ones, or none."""
        return frozenset() if every_spec else frozenset(self.problem.inactive)

    def batch(self, units: Sequence[np.ndarray], *, every_spec: bool = False) -> list[np.ndarray]:
        """Residual vectors of several unit vectors: every run they need is one model call.
        Only the problem's active specs run (``every_spec``: all of them, the whole grid)."""
        inactive = self._inactive(every_spec)
        active = self.problem.active_specs(inactive)
        keys = [self._key(u, inactive) for u in units]
        todo = list(dict.fromkeys(k for k in keys if k not in self._memo))
        if todo:
            requests = []
            values = [self.problem.values(k[1:]) for k in todo]
            for v in values:
                requests += self.problem.requests(v, active)
            rows = self.evaluator(requests)
            n = len(active)
            for j, (key, v) in enumerate(zip(todo, values)):
                mine: list[dict[str, Any] | None] = [None] * len(self.problem.specs)
                for i, row in zip(active, rows[j * n : (j + 1) * n]):
                    mine[i] = row
                res = self.problem.residuals(mine)
                self._memo[key] = res
                self._rows[key] = mine
                ran = [r for r in mine if r is not None]
                self.evaluations.append(
                    Evaluation(
                        index=len(self.evaluations),
                        purpose=self.purpose,
                        values=v,
                        residuals=res,
                        n_failed=sum(r.get("status") == "failed" for r in ran),
                        n_not_converged=sum(r.get("status") == "not_converged" for r in ran),
                    )
                )
                if self.on_evaluation is not None:
                    self.on_evaluation(self.evaluations[-1])
        return [self._memo[k] for k in keys]

    def residuals(self, u: np.ndarray, *, every_spec: bool = False) -> np.ndarray:
        return self.batch([u], every_spec=every_spec)[0]

    def rows(self, u: np.ndarray, *, every_spec: bool = False) -> list[dict[str, Any] | None]:
        """The runs of one unit vector, one per spec (None for a spec not run)."""
        self.residuals(u, every_spec=every_spec)
        inactive = self._inactive(every_spec)
        return self._rows[self._key(u, inactive)]

    def activate_violated(self, u: np.ndarray) -> int:
        """Run every spec at ``u`` (the whole grid of ``than: grid`` orderings) and add the
        inactive specs of violated orderings to the active set; returns how many."""
        new = self.problem.violated_inactive(self.rows(u, every_spec=True))
        self.problem.inactive -= new
        return len(new)

    def jacobian(self, u: np.ndarray, free: Sequence[int] | None = None) -> np.ndarray:
        """Forward differences in unit coordinates (backward at the upper bound), for the
        parameters ``free`` (all by default): one batch."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        free = list(range(len(u))) if free is None else list(free)
        steps, points = [], []
        for i in free:
            h = self.fd_step if u[i] + self.fd_step <= 1.0 else -self.fd_step
            p = u.copy()
            p[i] += h
            steps.append(h)
            points.append(p)
        base, *perturbed = self.batch([u, *points])
        cols = [(r - base) / h for r, h in zip(perturbed, steps)]
        return np.column_stack(cols) if cols else np.zeros((len(base), 0))


@dataclass
class StartResult:
    start: int
    initial_unit: list[float]
    unit: list[float]
    chi2: float
    nfev: int
    status: int
    message: str


def _least_squares(
    objective: Objective,
    u0: np.ndarray,
    settings: FitSettings,
    *,
    free: Sequence[int] | None = None,
    max_nfev: int | None = None,
) -> tuple[np.ndarray, Any]:
    """trf least squares over the parameters ``free`` (the others held at ``u0``)."""
    from scipy.optimize import least_squares  # lazy: scipy, slow to import

    u0 = np.asarray(u0, dtype=float)
    free = list(range(len(u0))) if free is None else list(free)

    def full(x: np.ndarray) -> np.ndarray:
        u = u0.copy()
        u[free] = x
        return u

    result = least_squares(
        lambda x: objective.residuals(full(x)),
        np.clip(u0[free], 0.0, 1.0),
        jac=lambda x: objective.jacobian(full(x), free),
        bounds=(0.0, 1.0),
        method="trf",
        x_scale=1.0,
        tr_solver=TR_SOLVER if len(free) >= 2 else "exact",
        ftol=settings.ftol,
        xtol=settings.xtol,
        gtol=settings.gtol,
        max_nfev=max_nfev or settings.max_nfev,
    )
    return full(result.x), result


def starting_points(problem: Problem, settings: FitSettings) -> list[np.ndarray]:
    """The initial values, then ``n_starts - 1`` points of a seeded Latin hypercube."""
    from scipy.stats import qmc  # lazy: scipy, slow to import

    starts = [problem.initial_unit()]
    extra = settings.n_starts - 1
    if extra > 0 and problem.parameters:
        lhs = qmc.LatinHypercube(d=len(problem.parameters), seed=settings.seed)
        starts += list(lhs.random(extra))
    return starts


def global_stage(objective: Objective, settings: FitSettings) -> np.ndarray:
    """A short differential evolution over the unit box (one batch per generation)."""
    from scipy.optimize import differential_evolution  # lazy: scipy, slow to import

    p = len(objective.problem.parameters)

    def cost(x: np.ndarray) -> np.ndarray:
        units = [x[:, j] for j in range(x.shape[1])]
        return np.array([float(np.sum(r**2)) for r in objective.batch(units)])

    objective.purpose = "global"
    result = differential_evolution(
        cost,
        bounds=[(0.0, 1.0)] * p,
        seed=settings.seed,
        maxiter=settings.global_maxiter,
        popsize=settings.global_popsize,
        polish=False,
        init="latinhypercube",
        vectorized=True,
        updating="deferred",
        tol=0.0,
    )
    return np.asarray(result.x, dtype=float)


def profile(
    objective: Objective,
    best: np.ndarray,
    i: int,
    settings: FitSettings,
    chi2_min: float,
    se_unit: float = math.inf,
) -> tuple[list[float], list[float], list[list[float]]]:
    """The profile of parameter ``i``: chi^2 minimised over the others with parameter ``i``
    held at each value of :func:`profile_grid` (walking outwards from the optimum, each fit
    started from its neighbour's solution)."""
    grid = np.array(
        profile_grid(
            float(best[i]), se_unit, settings.profile_points, settings.profile_se_multiples
        )
    )
    others = [j for j in range(len(best)) if j != i]
    points: dict[float, float] = {float(best[i]): chi2_min}
    vectors: dict[float, list[float]] = {float(best[i]): [float(x) for x in best]}
    for side in (grid[grid < best[i]][::-1], grid[grid > best[i]]):
        u = best.copy()
        for x in side:
            u = u.copy()
            u[i] = x
            if others:
                u, _ = _least_squares(
                    objective, u, settings, free=others, max_nfev=settings.profile_max_nfev
                )
            points[float(x)] = float(np.sum(objective.residuals(u) ** 2))
            vectors[float(x)] = [float(y) for y in u]
    xs = sorted(points)
    return xs, [points[x] for x in xs], [vectors[x] for x in xs]


@dataclass
class FitResult:
    problem: Problem
    settings: FitSettings
    best_unit: np.ndarray
    values: np.ndarray
    initial_values: np.ndarray
    chi2_initial: float
    chi2: float
    starts: list[StartResult]
    uncertainty: Uncertainty
    profiles: list[Profile]
    labels: list[str]
    rows: list[dict[str, Any]]
    predictions: np.ndarray
    residuals: np.ndarray
    evaluations: list[Evaluation]
    objective: Objective

    @property
    def n_residuals(self) -> int:
        return len(self.problem.terms)

    @property
    def n_parameters(self) -> int:
        return len(self.problem.parameters)

    def information(self) -> dict[str, float]:
        """chi^2 (= -2 log L up to a constant, sigmas known), AICc and BIC."""
        n, k = self.n_residuals, self.n_parameters
        aic = self.chi2 + 2 * k
        aicc = aic + (2 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else math.inf)
        return {
            "chi2": self.chi2,
            "cost": 0.5 * self.chi2,
            "dof": float(n - k),
            "reduced_chi2": self.chi2 / (n - k) if n > k else math.nan,
            "aic": aic,
            "aicc": aicc,
            "bic": self.chi2 + k * math.log(n) if n > 0 else math.nan,
        }


def fit(
    problem: Problem,
    evaluator: Evaluator,
    settings: FitSettings,
    on_evaluation: Callable[[Evaluation], None] | None = None,
) -> FitResult:
    """Calibrate ``problem``: multi-start trf (plus the global stage's best, if asked), then
    uncertainty at the best optimum and, if ``settings.profiles``, a profile per parameter
    (:func:`add_profiles`). ``on_evaluation`` is told of every evaluation (progress)."""
    objective = Objective(problem, evaluator, fd_step=settings.fd_step, on_evaluation=on_evaluation)
    u_init = problem.initial_unit()
    objective.purpose = "initial"
    chi2_initial = float(np.sum(objective.residuals(u_init, every_spec=True) ** 2))
    objective.activate_violated(u_init)
    starts = starting_points(problem, settings)
    if settings.global_stage and problem.parameters:
        starts.append(global_stage(objective, settings))
    results: list[StartResult] = []
    best, best_chi2 = u_init, chi2_initial
    for n, u0 in enumerate(starts):
        objective.purpose = f"start {n}"
        if problem.parameters:
            u, res = _least_squares(objective, u0, settings)
            nfev, status, message = int(res.nfev), int(res.status), str(res.message)
        else:
            u, nfev, status, message = u0, 0, 0, "no free parameters"
        chi2 = float(np.sum(objective.residuals(u) ** 2))
        results.append(
            StartResult(
                n, [float(x) for x in u0], [float(x) for x in u], chi2, nfev, status, message
            )
        )
        if chi2 < best_chi2 or (n == 0 and chi2 <= best_chi2):
            best, best_chi2 = u, chi2
    best, best_chi2 = grid_rounds(objective, best, settings, results)
    objective.purpose = "uncertainty"
    values = problem.values(best)
    unc = uncertainty(problem, values, objective.jacobian(best))
    labels = [STRUCTURAL if math.isinf(se) else "not profiled" for se in unc.standard_errors]
    rows = objective.rows(best, every_spec=True)  # every spec: the whole grid
    result = FitResult(
        problem=problem,
        settings=settings,
        best_unit=best,
        values=values,
        initial_values=problem.values(u_init),
        chi2_initial=chi2_initial,
        chi2=best_chi2,
        starts=results,
        uncertainty=unc,
        profiles=[],
        labels=labels,
        rows=rows,
        predictions=problem.predictions(rows),
        residuals=objective.residuals(best),
        evaluations=objective.evaluations,
        objective=objective,
    )
    if settings.profiles:
        add_profiles(result)
    return result


def grid_rounds(
    objective: Objective, best: np.ndarray, settings: FitSettings, starts: list[StartResult]
) -> tuple[np.ndarray, float]:
    """The active set of ``than: grid`` orderings: run the whole grid at ``best``; if some
    ordering outside the active set is violated, activate it and fit again from ``best``
    (recorded as one more start); at most ``settings.grid_rounds`` refits. The last check
    activates without refitting, so the returned chi^2 is that of every term at ``best``."""
    problem = objective.problem
    for r in range(settings.grid_rounds + 1):
        if not problem.inactive or not problem.parameters:
            break
        objective.purpose = f"grid check {r + 1}"
        added = objective.activate_violated(best)
        if not added or r == settings.grid_rounds:
            break
        objective.purpose = f"grid round {r + 1}"
        chi2_before = float(np.sum(objective.residuals(best) ** 2))
        u, res = _least_squares(objective, best, settings)
        chi2 = float(np.sum(objective.residuals(u) ** 2))
        starts.append(
            StartResult(
                len(starts),
                [float(x) for x in best],
                [float(x) for x in u],
                chi2,
                int(res.nfev),
                int(res.status),
                f"grid round {r + 1} ({added} orderings activated): {res.message}",
            )
        )
        if chi2 <= chi2_before:
            best = u
    return best, float(np.sum(objective.residuals(best) ** 2))


def add_profiles(result: FitResult) -> None:
    """Profile every parameter of a fit and label it from its profile."""
    objective, best, problem = result.objective, result.best_unit, result.problem
    result.profiles, result.labels = [], []
    for i, par in enumerate(problem.parameters):
        objective.purpose = f"profile {par.name}"
        se = result.uncertainty.standard_errors[i]
        se_unit = se / par.d_value_d_unit(float(result.values[i]))
        xs, chi2s, units = profile(objective, best, i, result.settings, result.chi2, se_unit)
        lo, hi, label = label_profile(xs, chi2s, float(best[i]), result.chi2)
        result.profiles.append(
            Profile(
                name=par.name,
                values=[par.from_unit(x) for x in xs],
                chi2=chi2s,
                lower=par.from_unit(lo) if lo is not None else None,
                upper=par.from_unit(hi) if hi is not None else None,
                label=label,
                units=units,
            )
        )
        result.labels.append(label)


def lower_profile_point(result: FitResult) -> np.ndarray | None:
    """The unit vector of the lowest profile point, if it beats the fit's chi^2 (by more than
    1e-6 relative): the fit stopped at a local minimum or before converging."""
    best_chi2, best_u = result.chi2, None
    for prof in result.profiles:
        for c, u in zip(prof.chi2, prof.units):
            if c < best_chi2 - 1e-6 * max(1.0, abs(result.chi2)):
                best_chi2, best_u = c, np.array(u)
    return best_u


def refit_from(result: FitResult, u0: np.ndarray) -> bool:
    """One more start from ``u0`` (a profile point better than the fit); if it ends lower,
    it becomes the estimate and the uncertainty is recomputed (the profiles are stale: call
    :func:`add_profiles` again). Returns whether the estimate changed."""
    objective, problem, settings = result.objective, result.problem, result.settings
    objective.purpose = f"start {len(result.starts)} (refit from a profile point)"
    u, res = _least_squares(objective, u0, settings)
    chi2 = float(np.sum(objective.residuals(u) ** 2))
    result.starts.append(
        StartResult(
            len(result.starts),
            [float(x) for x in u0],
            [float(x) for x in u],
            chi2,
            int(res.nfev),
            int(res.status),
            "refit from a profile point: " + str(res.message),
        )
    )
    if problem.inactive:
        # the whole grid at the new point; activating raises chi^2 at the old optimum too
        u, chi2 = grid_rounds(objective, u, settings, result.starts)
        result.chi2 = float(np.sum(objective.residuals(result.best_unit) ** 2))
    if chi2 >= result.chi2:
        return False
    result.best_unit, result.chi2 = u, chi2
    result.values = problem.values(u)
    objective.purpose = "uncertainty"
    result.uncertainty = uncertainty(problem, result.values, objective.jacobian(u))
    result.labels = [
        STRUCTURAL if math.isinf(se) else "not profiled"
        for se in result.uncertainty.standard_errors
    ]
    result.profiles = []
    result.rows = objective.rows(u, every_spec=True)
    result.predictions = problem.predictions(result.rows)
    result.residuals = objective.residuals(u)
    return True


# the identifiability names stay importable from here, as before they moved
__all__ = [
    "FLAT_FRACTION",
    "IDENTIFIABLE",
    "NULL_RTOL",
    "PRACTICAL",
    "PROFILE_THRESHOLD",
    "STRUCTURAL",
    "TR_SOLVER",
    "Evaluation",
    "FitResult",
    "FitSettings",
    "Objective",
    "Profile",
    "StartResult",
    "Uncertainty",
    "add_profiles",
    "fit",
    "global_stage",
    "grid_rounds",
    "label_profile",
    "lower_profile_point",
    "profile",
    "profile_grid",
    "refit_from",
    "starting_points",
    "uncertainty",
]
