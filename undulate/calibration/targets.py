"""The targets file of a calibration: what was observed, what is free, which modelling choices
compete (``configs/targets/*.yaml``; docs/calibration.md).

Observations name the experiment they refer to by ``substrate``, ``joints`` and ``set`` (any
other override, e.g. ``actuation.omega_rad_s``); every other field comes from the experiment
config. Kinds:

- ``speed``: a speed ``value_mm_s`` with its standard deviation ``sigma_mm_s``;
- ``metric``: any scalar row column (``tail_amplitude_mm``, ``froude``, ...): ``value`` and
  ``sigma`` in the metric's own unit (the unit is in the metric's name);
- ``order``: body ``faster`` is faster than each body of ``than`` by at least ``margin_mm_s``
  (one hinge residual per body of ``than``, in units of ``sigma_mm_s``: zero when satisfied,
  linear in the violation); or, with ``sigma_fraction`` (and ``margin_fraction``), by a margin
  relative to the two speeds (their difference over their mean magnitude), so that the
  residual does not shrink when every speed does; ``than: grid`` stands for every other body
  of the stiffness grid (every combination of the stiffness labels over the joints), whose runs
  the fit computes lazily (an active set, see :mod:`undulate.calibration.fit`);
- ``ratio``: ``metric`` of ``numerator`` over that of ``denominator`` (dimensionless) equals
  ``value`` with standard deviation ``sigma``;
- ``trial``: trial folders (``undulate track import``) of one body, given relative to the
  targets file; when the file loads, it expands into the ``speed`` and ``metric`` observations
  ``undulate track targets`` writes (the mean over the trials, sigma its standard error), so
  the fit sees only those.

Free parameters (``parameters:``, or ``--fit`` on the command line) set one or more config
paths to the same value (several paths tie them), or set every joint's damping through one
damping ratio; ``per_substrate: true`` fits one value per substrate of the observations (or
of ``substrates:``, so that one quantity may have different bounds on different substrates).
``alternatives:`` lists discrete choices (``actuation.mode: [absolute, relative]``), each
calibrated and compared.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator

from undulate.config import body_label
from undulate.config.assign import parse_path, repeated
from undulate.config.limits import MAX_ALTERNATIVES, MAX_TRIALS_PER_OBSERVATION
from undulate.config.loader import read_bytes, read_yaml
from undulate.config.loading import validate
from undulate.config.resolution import stiffness_labels
from undulate.config.schema.base import Model
from undulate.errors import ConfigError, UndulateError
from undulate.metrics import flat_columns
from undulate.tracks.compare import check_trial_metric, trial_observations

Body = list[int | str]
Scale = Literal["linear", "log"]
# Observed numbers and their standard deviations: wide enough for any metric in any unit, and
# narrow enough that a residual (value - model) / sigma, and its square, stays finite.
Value = Annotated[float, Field(ge=-1e9, le=1e9)]
Sigma = Annotated[float, Field(ge=1e-9, le=1e9)]
# fields an observation names itself: an override of them in set: or alternatives: would run
# another experiment than the one it names
OWN_FIELDS = ("substrate", "joints")
MAX_OBSERVATIONS = 10_000  # in a targets file, and once its trial observations expand


def check_assigned_paths(paths: list[str], where: str) -> None:
    """Every path one of :mod:`undulate.config.assign`'s grammar, and none an observation's
    own field (a ValueError naming it, for the model's validation error)."""
    for path in paths:
        try:
            parse_path(path, f"{where}.{path}")
        except ConfigError as exc:
            raise ValueError(str(exc)) from None
        if path in OWN_FIELDS:
            raise ValueError(
                f"{where}.{path}: give an observation's {path} as its own {path}: field; "
                f"{where}: takes the other config paths"
            )


class _Observation(Model):
    substrate: str = Field(min_length=1, description="substrate name or path")
    set: dict[str, Any] = Field(
        default_factory=dict, description="other overrides: config path -> value"
    )
    source: str = Field("", description="where the number comes from (figure, table, ...)")
    label: str = ""

    @field_validator("set")
    @classmethod
    def _check_set(cls, values: dict[str, Any]) -> dict[str, Any]:
        check_assigned_paths(list(values), "set")
        return values


def observation_label(obs: _Observation) -> str:
    """An observation's ``label``, or where and what it is when it has none ("cardboard (3,5,4)
    speed", "panel (3,5,4) faster"), never a bare number."""
    if obs.label:
        return obs.label

    kind = getattr(obs, "kind", "")
    body = getattr(obs, "joints", None) or getattr(obs, "faster", None)
    if kind == "ratio":
        shown = f"{body_label(obs.numerator)} / {body_label(obs.denominator)}"  # type: ignore[attr-defined]
        return f"{obs.substrate} ratio {shown}"
    if kind == "order":
        return f"{obs.substrate} {body_label(body)} faster"
    if kind == "metric":
        return f"{obs.substrate} {body_label(body)} {obs.metric}"  # type: ignore[attr-defined]
    return f"{obs.substrate} {body_label(body)} {kind}".strip()


class SpeedObservation(_Observation):
    """An observed speed of one body."""

    kind: Literal["speed"]
    joints: Body = Field(min_length=1)
    value_mm_s: Value
    sigma_mm_s: Sigma


class MetricObservation(_Observation):
    """An observed value of any scalar metric of a run (``value`` in the metric's unit)."""

    kind: Literal["metric"]
    joints: Body = Field(min_length=1)
    metric: str = Field(min_length=1)
    value: Value
    sigma: Sigma


class OrderObservation(_Observation):
    """``faster`` beats every body of ``than`` by at least a margin (hinge residuals);
    ``than: grid``: every other body of the stiffness grid.

    The margin is absolute (``margin_mm_s``, ``sigma_mm_s``) or relative (``margin_fraction``,
    ``sigma_fraction``: of the speed difference over the mean magnitude of the two speeds)."""

    kind: Literal["order"]
    faster: Body = Field(min_length=1)
    than: list[Body] | Literal["grid"] = Field(
        description="bodies, or grid: every other combination of the stiffness labels"
    )
    margin_mm_s: float | None = Field(
        None, ge=0.0, le=1e9, description="[mm/s] absolute margin, default 0"
    )
    sigma_mm_s: float | None = Field(
        None, ge=1e-9, le=1e9, description="[mm/s] speed difference of one unit of residual"
    )
    margin_fraction: float | None = Field(
        None, ge=0.0, lt=2.0, description="[-] relative margin, default 0"
    )
    sigma_fraction: float | None = Field(
        None, ge=1e-9, le=2.0, description="[-] relative difference of one unit of residual"
    )

    @model_validator(mode="after")
    def _check(self) -> OrderObservation:
        if self.than == []:
            raise ValueError("than: give at least one body, or grid")
        if self.than == "grid" and not all(isinstance(j, int) for j in self.faster):
            raise ValueError("than: grid needs faster as stiffness labels (integers)")
        absolute = self.sigma_mm_s is not None or self.margin_mm_s is not None
        relative = self.sigma_fraction is not None or self.margin_fraction is not None
        if absolute and relative:
            raise ValueError(
                "give an absolute margin (margin_mm_s, sigma_mm_s) or a relative one "
                "(margin_fraction, sigma_fraction), not both"
            )
        if relative and self.sigma_fraction is None:
            raise ValueError("sigma_fraction: required with margin_fraction")
        if not relative and self.sigma_mm_s is None:
            raise ValueError(
                "sigma_mm_s: required (or sigma_fraction, for a margin relative to the speeds)"
            )
        return self

    @property
    def relative(self) -> bool:
        """Whether the margin is relative to the speeds (``sigma_fraction``)."""
        return self.sigma_fraction is not None

    @property
    def margin(self) -> float:
        """The margin: mm/s, or a fraction when :attr:`relative`."""
        value = self.margin_fraction if self.relative else self.margin_mm_s
        return float(value or 0.0)

    @property
    def sigma(self) -> float:
        """The residual scale: mm/s, or a fraction when :attr:`relative`."""
        return float(self.sigma_fraction if self.relative else self.sigma_mm_s)  # type: ignore[arg-type]

    def others(self) -> list[Body]:
        """The bodies of ``than`` (``grid``: every other combination of the labels)."""
        if self.than != "grid":
            return list(self.than)

        combos = itertools.product(stiffness_labels(), repeat=len(self.faster))
        return [list(c) for c in combos if list(c) != list(self.faster)]


class RatioObservation(_Observation):
    """``metric(numerator) / metric(denominator) = value`` (dimensionless)."""

    kind: Literal["ratio"]
    numerator: Body = Field(min_length=1)
    denominator: Body = Field(min_length=1)
    metric: str = "speed_mm_s"
    value: Value
    sigma: Sigma


class TrialObservation(_Observation):
    """Trial folders of one body, expanded when the targets file loads (:func:`load_targets`)
    into the observations of :func:`undulate.tracks.compare.trial_observations`."""

    kind: Literal["trial"]
    joints: Body = Field(min_length=1)
    trials: list[str] = Field(
        min_length=1,
        max_length=MAX_TRIALS_PER_OBSERVATION,
        description="trial folders, relative to the targets file",
    )
    metrics: list[str] | None = Field(
        None,
        min_length=1,
        description="default speed_mm_s, stride_length_mm, froude, amplitudes",
    )

    @field_validator("trials")
    @classmethod
    def _check_trials(cls, trials: list[str]) -> list[str]:
        for t in trials:
            if not t.strip():
                raise ValueError("an empty trial folder name")
            if Path(t).is_absolute():
                raise ValueError(f"{t}: give a trial folder relative to the targets file")
        twice = repeated(trials)
        if twice:
            raise ValueError(f"a trial folder given twice: {', '.join(twice)}")
        return trials

    @field_validator("metrics")
    @classmethod
    def _check_metrics(cls, metrics: list[str] | None) -> list[str] | None:
        for m in metrics or []:
            check_trial_metric(m)
        twice = repeated(metrics or [])
        if twice:
            raise ValueError(f"a metric given twice: {', '.join(twice)}")
        return metrics


Observation = Annotated[
    SpeedObservation | MetricObservation | OrderObservation | RatioObservation | TrialObservation,
    Field(discriminator="kind"),
]


class DampingRatio(Model):
    """Every joint's damping from one ratio: ``b = 2 zeta sqrt(k I)`` (docs/model.md §4)."""

    specimen_inertia_kg_m2: float = Field(6.0e-7, gt=0.0, le=1.0)


class Parameter(Model):
    """A free parameter: its config paths (tied: all get the same value) or a damping ratio,
    bounds, scale and initial value (the experiment's value when left out)."""

    name: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_.*\-]+$")
    paths: list[str] = Field(default_factory=list)
    damping_ratio: DampingRatio | None = None
    low: float
    high: float
    scale: Scale = "linear"
    initial: float | None = None
    per_substrate: bool = False
    substrates: list[str] | None = Field(
        None,
        min_length=1,
        description="per_substrate only: fit it for these substrates of the observations "
        "(the others keep their value); default every substrate",
    )

    @field_validator("paths")
    @classmethod
    def _check_paths(cls, paths: list[str]) -> list[str]:
        for path in paths:
            try:
                parse_path(path, f"paths: {path!r}")
            except ConfigError as exc:
                raise ValueError(str(exc)) from None
        return paths

    @model_validator(mode="after")
    def _check(self) -> Parameter:
        if bool(self.paths) == (self.damping_ratio is not None):
            raise ValueError("give either paths or damping_ratio (exactly one)")
        if self.substrates is not None and not self.per_substrate:
            raise ValueError("substrates needs per_substrate: true")
        if not self.low < self.high:
            raise ValueError(f"low ({self.low:g}) must be below high ({self.high:g})")
        if self.scale == "log" and self.low <= 0.0:
            raise ValueError(f"a log scale needs low > 0 (got {self.low:g})")
        if self.initial is not None and not self.low <= self.initial <= self.high:
            raise ValueError(
                f"initial value {self.initial:g} is outside the bounds "
                f"[{self.low:g}, {self.high:g}]"
            )
        return self


class Targets(Model):
    """A targets file (``configs/targets/paper_fig10.yaml``)."""

    description: str = ""
    source: str = Field("", description="the publication or data set the numbers come from")
    observations: list[Observation] = Field(min_length=1, max_length=MAX_OBSERVATIONS)
    parameters: list[Parameter] = Field(default_factory=list, max_length=200)
    alternatives: dict[str, list[Any]] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _check(self) -> Targets:
        twice = repeated(p.name for p in self.parameters)
        if twice:
            raise ValueError(f"parameter names must be unique: {', '.join(twice)}")
        check_assigned_paths(list(self.alternatives), "alternatives")
        combinations = 1
        for path, options in self.alternatives.items():
            if len(options) < 1:
                raise ValueError(f"alternatives.{path}: give at least one value")
            combinations *= len(options)
        if combinations > MAX_ALTERNATIVES:
            raise ValueError(
                f"alternatives: {combinations} combinations (a whole fit each); "
                f"at most {MAX_ALTERNATIVES} are allowed"
            )
        _check_orderings(self.observations)
        return self


def _check_orderings(observations: list[Any]) -> None:
    """Refuse orderings that contradict each other: a body faster than itself, or a cycle of
    orderings (A > B and B > A, or longer) among the bodies of one substrate and settings."""
    edges: dict[tuple[str, str], dict[str, set[str]]] = {}
    shown: dict[str, str] = {}
    for n, obs in enumerate(observations):
        if not isinstance(obs, OrderObservation):
            continue
        where = obs.label or f"observation {n + 1}"
        group = (obs.substrate, json.dumps(obs.set, sort_keys=True, default=str))
        faster = json.dumps(obs.faster)
        shown[faster] = str(obs.faster)
        if obs.than != "grid" and any(json.dumps(o) == faster for o in obs.than):
            raise ValueError(f"{where}: {obs.faster} cannot be faster than itself")
        graph = edges.setdefault(group, {})
        for other in obs.others():
            key = json.dumps(other)
            shown[key] = str(other)
            graph.setdefault(faster, set()).add(key)
    for (substrate, _), graph in edges.items():
        cycle = _cycle(graph)
        if cycle:
            chain = " > ".join(shown[b] for b in cycle)
            raise ValueError(
                f"orderings on {substrate} contradict each other ({chain}): "
                "every body of a cycle cannot be faster than the next; drop one of them"
            )


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of the directed graph ``graph`` (its nodes, the first repeated last), or
    None; iterative depth-first search."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    for start in graph:
        if state.get(start):
            continue
        path = [start]
        stack = [iter(sorted(graph.get(start, ())))]
        state[start] = 1
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                state[path.pop()] = 2
                stack.pop()
            elif state.get(nxt) == 1:
                return [*path[path.index(nxt) :], nxt]
            elif not state.get(nxt):
                state[nxt] = 1
                path.append(nxt)
                stack.append(iter(sorted(graph.get(nxt, ()))))
    return None


def check_metrics(targets: Targets, n_links: int) -> None:
    """Every ``metric`` of an observation is a numeric run metric of its body (a column of
    the points table; not ``converged``, nor timings such as ``wall_time_s``): an unknown
    name would make every residual the failure penalty."""
    for n, obs in enumerate(targets.observations):
        metric = getattr(obs, "metric", None)
        if metric is None:
            continue
        links = obs.set.get("body.n_links", n_links)
        allowed = [c for c in flat_columns(links if isinstance(links, int) else n_links)]
        allowed.remove("converged")
        if metric not in allowed:
            raise ConfigError(
                f"observations.{n}.metric: {metric!r} is not a numeric run metric of a "
                f"{links}-link body; allowed: {', '.join(allowed)}"
            )


def expand_trials(targets: Targets, base_dir: Path, where: str) -> tuple[Targets, list[Any]]:
    """``targets`` with every ``kind: trial`` observation replaced by the observations of its
    trial folders (resolved relative to ``base_dir``; each must be a finished trial folder),
    and the expanded observations (plain data, for the file's hash). A missing or damaged
    folder is one error naming the observation and the folder."""
    if not any(isinstance(o, TrialObservation) for o in targets.observations):
        return targets, []

    observations: list[Any] = []
    expanded: list[Any] = []
    for n, obs in enumerate(targets.observations):
        if not isinstance(obs, TrialObservation):
            observations.append(obs)
            continue
        here = f"{where}: observations.{n} (kind: trial)"
        folders = [base_dir / t for t in obs.trials]
        for folder, name in zip(folders, obs.trials, strict=True):
            if not folder.is_dir():
                raise ConfigError(f"{here}: trial folder not found: {name}")
        try:
            made = trial_observations(
                folders, substrate=obs.substrate, joints=obs.joints, metrics=obs.metrics
            )
        except UndulateError as exc:
            raise type(exc)(f"{here}: {exc}") from None
        for doc in made:
            doc["set"] = dict(obs.set)
            doc["source"] = obs.source or doc["source"]
            if obs.label:
                doc["label"] = f"{obs.label} {doc.get('metric', 'speed_mm_s')}"
            model = SpeedObservation if doc["kind"] == "speed" else MetricObservation
            observations.append(validate(model, doc, source=f"({here})", base_dir=base_dir))
            expanded.append(doc)
    if len(observations) > MAX_OBSERVATIONS:
        raise ConfigError(
            f"{where}: {len(observations)} observations once the trials expand; "
            f"at most {MAX_OBSERVATIONS} are allowed"
        )
    return targets.model_copy(update={"observations": observations}), expanded


def load_targets(path: str | Path) -> tuple[Targets, str]:
    """The validated targets file, its ``kind: trial`` observations expanded
    (:func:`expand_trials`), and its sha256: of the file's bytes, and when it has trial
    observations, of the observations they expanded into too (so that re-imported trials
    are another problem). An empty file, an unknown key, a bad value or a missing trial
    folder is one :class:`ConfigError` (or :class:`DataError`) naming the field."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"targets file not found: {path}")
    doc = read_yaml(path)
    if not doc:
        raise ConfigError(f"{path}: the targets file is empty (it needs observations:)")
    targets = validate(Targets, doc, source=f"({path})", base_dir=path.parent)
    targets, expanded = expand_trials(targets, path.parent, str(path))
    digest = hashlib.sha256(read_bytes(path, "targets file"))
    if expanded:
        digest.update(json.dumps(expanded, sort_keys=True).encode())
    return targets, digest.hexdigest()
