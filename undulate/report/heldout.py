"""Held-out claims of a calibration: the report's claims its targets do not encode, judged at
a calibrated parameter vector on the report's own studies, by the report's own claim tests.

A :class:`ClaimJudge` is handed to :func:`undulate.calibration.run_calibration` (which cannot
import the report): for each alternative it is called at the initial values and at the fit.
It sets the alternative's choice and the parameter values on every point of the studies the
held-out claims need (as the fit sets them on its own experiments), runs the points through
the run cache of the calibration (:func:`undulate.sweeps.batch.evaluate`), builds each study's
table as :mod:`undulate.report.robustness` does and decides the claims with
:func:`undulate.report.claims.evaluate_claims`. Points the fit already ran (the whole
stiffness grid, at the initial values and at the optimum, for ``than: grid`` targets) are
found in the store and cost nothing.

Which claims the targets encode (:func:`targeted_claims`), per claim test, from the
observations without ``set:`` on the claim's substrate:

- ``optimum``: an ordering of the claim's body (any body, if it names none) ``than: grid``;
- ``speed``: a speed of the claim's body (any body, if it names none);
- ``best_uniform``: an ordering of a uniform body against uniform bodies only;
- ``factor``: a speed of the claim's body;
- ``gain_positive``: a ratio with the claim's body as numerator, or an ordering of it;
- ``false_law``: an ordering of the claim's ``against`` body ``than: grid``;
- ``law_top`` and the frequency tests: none (no observation kind states them).

Modes: ``grid`` judges the claims on studies of one drive frequency (the figure 8 and 10
grids, table 1, the false law: their points are figure 10's, 500 runs per parameter vector
and alternative, shared with the fit's); ``all`` adds the frequency sweeps (figures 12 and 13:
about 1,200 more runs per vector and alternative, none shared with the fit).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from undulate import config as cfg
from undulate.calibration.choice import Judgement
from undulate.calibration.problem import Problem
from undulate.calibration.targets import (
    OrderObservation,
    RatioObservation,
    SpeedObservation,
    Targets,
    load_targets,
)
from undulate.config.assign import Assignment, apply
from undulate.config.errors import not_one_of
from undulate.config.loading import experiment_at, validate
from undulate.errors import ConfigError
from undulate.report.claims import evaluate_claims
from undulate.report.robustness import ClaimStudy, claim_studies, study_tables
from undulate.report.spec import DEFAULT_MANIFEST, Claim, load_claims
from undulate.sweeps.batch import evaluate
from undulate.sweeps.cache import RunCache
from undulate.sweeps.execution import ExecutionSettings

MODES = ("none", "grid", "all")


def _same(a: Sequence[Any] | None, b: Sequence[Any] | None) -> bool:
    return a is not None and b is not None and [str(x) for x in a] == [str(x) for x in b]


def _uniform(body: Sequence[Any]) -> bool:
    return len({str(x) for x in body}) == 1


def targeted(claim: Claim, targets: Targets) -> bool:
    """Whether an observation of ``targets`` states ``claim`` (the module's rules)."""
    obs = [
        o
        for o in targets.observations
        if not getattr(o, "set", None) and (claim.substrate in (None, o.substrate))
    ]
    if claim.substrate is None:
        return False
    orders = [o for o in obs if isinstance(o, OrderObservation)]
    speeds = [o for o in obs if isinstance(o, SpeedObservation)]
    if claim.test == "optimum":
        return any(
            o.than == "grid" and (claim.body is None or _same(o.faster, claim.body)) for o in orders
        )
    if claim.test in ("speed", "factor"):
        return any(
            (claim.body is None and claim.test == "speed") or _same(o.joints, claim.body)
            for o in speeds
        )
    if claim.test == "best_uniform":
        return any(
            o.than != "grid" and _uniform(o.faster) and all(_uniform(b) for b in o.others())
            for o in orders
        )
    if claim.test == "gain_positive":
        ratios = [o for o in obs if isinstance(o, RatioObservation)]
        return any(_same(o.numerator, claim.body) for o in ratios) or any(
            _same(o.faster, claim.body) for o in orders
        )
    if claim.test == "false_law":
        return any(o.than == "grid" and _same(o.faster, claim.against) for o in orders)
    return False


def targeted_claims(claims: Sequence[Claim], targets: Targets) -> list[str]:
    return [c.id for c in claims if targeted(c, targets)]


class ClaimJudge:
    """Judges the held-out claims of ``targets`` at a parameter vector of one alternative
    (:class:`undulate.calibration.choice.HeldOutJudge`). Built before any run: the studies
    (the report's configs with the calibration's ``overrides``) are loaded and checked here."""

    def __init__(
        self,
        *,
        targets: Targets,
        mode: str = "grid",
        overrides: Sequence[str] = (),
        manifest_path: str | Path | None = None,
        execution: ExecutionSettings | None = None,
    ) -> None:
        if mode not in MODES or mode == "none":
            raise ConfigError(not_one_of("--held-out", mode, list(MODES)))
        self.mode = mode
        manifest = Path(manifest_path or DEFAULT_MANIFEST)
        claims = load_claims(manifest).claims
        self._targeted = targeted_claims(claims, targets)
        candidates = [c for c in claims if c.id not in self._targeted]
        studies = claim_studies(manifest, candidates, list(overrides))
        if mode == "grid":
            studies = [s for s in studies if not s.frequency]
        ids = {s.id for s in studies}
        self.claims = [c for c in candidates if c.study in ids]
        self.studies: list[ClaimStudy] = studies
        self.execution = execution or ExecutionSettings()

    def held_out(self) -> list[str]:
        return [c.id for c in self.claims]

    def targeted(self) -> list[str]:
        return list(self._targeted)

    def n_points(self) -> int:
        """Distinct runs per parameter vector (points shared by studies run once)."""
        return len({p.run_key for s in self.studies for p in s.points})

    def experiment(self, point: Any, problem: Problem, values: np.ndarray) -> cfg.Experiment:
        """A study point with the alternative's choice and the parameter values that apply
        to its substrate, set as the fit sets them (:class:`FreeParameter.overrides`)."""
        where = f"(held-out claims, {point.substrate})"
        items = [Assignment(k, v, f"alternative {k}") for k, v in problem.choice.items()]
        exp = validate(cfg.Experiment, apply(point.experiment, items), source=where)
        doc = exp.model_dump(mode="json")
        assigned: dict[str, float] = {}
        for par, value in zip(problem.parameters, values):
            if par.substrate in (None, point.substrate):
                assigned.update(par.overrides(float(value), doc))
        return experiment_at(exp, assigned)

    def __call__(self, problem: Problem, values: np.ndarray, *, store_dir: Path) -> Judgement:
        """The held-out claims at ``values``; runs in (and from) the point store
        ``store_dir``, the calibration's."""
        experiments = [self.experiment(p, problem, values) for s in self.studies for p in s.points]
        store = Path(store_dir)
        before = RunCache(store).count()
        rows = evaluate(experiments, self.execution, store_dir=store, label="held-out claims")
        computed = RunCache(store).count() - before
        records = evaluate_claims(
            claims=self.claims, tables=study_tables(self.studies, experiments, rows)
        )
        return Judgement(records, len(experiments), computed)


def claim_judge(
    *,
    targets_path: str | Path,
    mode: str,
    overrides: Sequence[str] = (),
    manifest_path: str | Path | None = None,
    execution: ExecutionSettings | None = None,
) -> ClaimJudge | None:
    """The judge of ``undulate calibrate --held-out MODE`` (None for ``none``)."""
    if mode not in MODES:
        raise ConfigError(not_one_of("--held-out", mode, list(MODES)))
    if mode == "none":
        return None
    targets, _ = load_targets(targets_path)
    return ClaimJudge(
        targets=targets,
        mode=mode,
        overrides=overrides,
        manifest_path=manifest_path,
        execution=execution,
    )


__all__ = ["MODES", "ClaimJudge", "claim_judge", "targeted", "targeted_claims"]
