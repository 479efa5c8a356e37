"""Priors over the estimated values (``configs/priors/*.yaml``, ``undulate robustness``).

A priors file gives, for each value the paper does not publish, a range and a distribution
(:class:`Parameter`) and, for each discrete modelling choice, its options and their weights
(:class:`Choice`), each with a one-line reason. Values reach an experiment as ``--set`` values
do (:mod:`undulate.config.assign`): ``set`` first (fixed assignments every sample shares), then
each choice's option, then the parameters in order. Three kinds of parameter are not one config
path but a rule over several:

- ``damping_ratio`` and ``damping_inertia``: every joint's damping recomputed as
  ``b = 2 zeta sqrt(k I)`` (docs/model.md §4) from the sampled ratio ``zeta`` and the inertia
  ``I`` it is defined with (the other one, if not a parameter, at :data:`DAMPING_DEFAULTS`);
- ``head_mass_share``: the head link carries this share of the body's mass, the other links the
  rest in equal parts.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from undulate.config.assign import parse_path
from undulate.config.schema.base import Model, SafeName, check_unique
from undulate.errors import ConfigError

Distribution = Literal["uniform", "log-uniform"]
Rule = Literal["paths", "damping_ratio", "damping_inertia", "head_mass_share"]
# the ratio and specimen inertia the shipped material files' damping constants are made from
DAMPING_DEFAULTS = {"damping_ratio": 0.1, "damping_inertia": 6.0e-7}
MAX_PRIOR_PARAMETERS = 200  # each is one dimension of the design (Sobol takes up to 21201)
MAX_CHOICES = 20
MAX_OPTIONS = 50
MAX_PATHS = 50


def _check_path(path: str) -> str:
    try:
        return parse_path(path, f"path {path!r}")
    except ConfigError as exc:
        raise ValueError(str(exc)) from None


def _check_set(values: dict[str, Any]) -> dict[str, Any]:
    for path in values:
        _check_path(path)
    return values


class Parameter(Model):
    """One estimated value: ``low`` to ``high`` (equal: a fixed value) on a distribution.

    ``rule`` ``paths``: the value is written at every path of ``paths``, times its entry of
    ``factors`` (default 1: a pair of mirrored wheels is one track with factors 0.5, -0.5);
    ``substrate``: only on the points of that substrate (a friction value of one substrate).
    """

    name: SafeName
    rule: Rule = "paths"
    paths: list[str] = Field(default_factory=list, max_length=MAX_PATHS)
    factors: list[float] | None = Field(None, max_length=MAX_PATHS)
    substrate: str | None = None
    distribution: Distribution = "uniform"
    low: float
    high: float
    reason: str = Field(min_length=1, max_length=500)

    @field_validator("paths")
    @classmethod
    def _check_paths(cls, paths: list[str]) -> list[str]:
        return [_check_path(p) for p in paths]

    @model_validator(mode="after")
    def _check(self) -> Parameter:
        if (self.rule == "paths") != bool(self.paths):
            raise ValueError(f"paths: give paths exactly when rule is 'paths' (rule {self.rule})")
        if self.factors is not None and len(self.factors) != len(self.paths):
            raise ValueError(
                f"factors: {len(self.factors)} factors for {len(self.paths)} paths; give one each"
            )
        if self.substrate is not None and self.rule != "paths":
            raise ValueError(f"substrate: only for rule 'paths' (rule {self.rule})")
        if not self.low <= self.high:
            raise ValueError(f"low: {self.low:g} is above high {self.high:g}; allowed: low <= high")
        if self.distribution == "log-uniform" and self.low <= 0.0:
            raise ValueError(f"low: {self.low:g}; a log-uniform range needs low > 0")
        if self.rule in ("damping_ratio", "damping_inertia") and self.low <= 0.0:
            raise ValueError(f"low: {self.low:g}; a damping ratio or inertia must be > 0")
        if self.rule == "head_mass_share" and not 0.0 < self.low <= self.high < 1.0:
            raise ValueError(
                f"low, high: {self.low:g}, {self.high:g}; a share of the mass lies in (0, 1)"
            )
        return self

    def value(self, u: float) -> float:
        """The value at the quantile ``u`` in [0, 1) of the distribution."""
        if self.low == self.high or u <= 0.0:
            return self.low
        if u >= 1.0:
            return self.high
        if self.distribution == "log-uniform":
            return float(self.low * (self.high / self.low) ** u)
        return float(self.low + u * (self.high - self.low))


class Option(Model):
    """One option of a discrete choice: its ``set`` (path -> value) and its weight."""

    name: SafeName
    weight: float = Field(gt=0.0, le=1e6)
    set: dict[str, Any] = Field(default_factory=dict, max_length=MAX_PATHS)

    @field_validator("set")
    @classmethod
    def _check_set_paths(cls, values: dict[str, Any]) -> dict[str, Any]:
        return _check_set(values)


class Choice(Model):
    """A discrete modelling choice (actuation mode, servo model) and its weighted options."""

    name: SafeName
    reason: str = Field(min_length=1, max_length=500)
    options: list[Option] = Field(min_length=1, max_length=MAX_OPTIONS)

    @model_validator(mode="after")
    def _check(self) -> Choice:
        check_unique([o.name for o in self.options], "options: {} given more than once")
        return self

    def option(self, u: float) -> Option:
        """The option at the quantile ``u`` in [0, 1): each takes its weight's share."""
        total = sum(o.weight for o in self.options)
        edge = 0.0
        for option in self.options:
            edge += option.weight / total
            if u < edge:
                return option
        return self.options[-1]


class Priors(Model):
    """A priors file: fixed assignments, the parameters and the discrete choices."""

    description: str = ""
    set: dict[str, Any] = Field(default_factory=dict, max_length=MAX_PATHS)
    parameters: list[Parameter] = Field(default_factory=list, max_length=MAX_PRIOR_PARAMETERS)
    choices: list[Choice] = Field(default_factory=list, max_length=MAX_CHOICES)

    @field_validator("set")
    @classmethod
    def _check_set_paths(cls, values: dict[str, Any]) -> dict[str, Any]:
        return _check_set(values)

    @model_validator(mode="after")
    def _check(self) -> Priors:
        names = [p.name for p in self.parameters] + [c.name for c in self.choices]
        check_unique(names, "names given more than once: {}")
        if not names:
            raise ValueError("parameters, choices: give at least one parameter or choice")
        for rule in ("damping_ratio", "damping_inertia", "head_mass_share"):
            if sum(p.rule == rule for p in self.parameters) > 1:
                raise ValueError(f"parameters: rule {rule!r} is given more than once")
        return self

    @property
    def dimensions(self) -> list[str]:
        """The names of the design's coordinates: the parameters, then the choices."""
        return [p.name for p in self.parameters] + [c.name for c in self.choices]
