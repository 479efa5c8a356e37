"""Numeric variables over config fields: what a calibration fits, an optimisation varies and a
sensitivity study samples.

A variable is a dotted config path (as for ``--set``) with bounds and a scale. It is given on
the command line as ``PATH=LOW:HIGH[:log|:int]``; a ``*`` in the path stands for every index of
a list (``joints.*.stiffness_N_m_per_rad`` is one variable per passive joint). Values reach an
experiment through :mod:`undulate.config.assign`, as ``--set`` values do, so every value is
validated by the same models as a YAML file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from undulate.config.assign import expand_path, node_at, number_at, split_path
from undulate.config.schema.base import Model
from undulate.errors import ConfigError

__all__ = [
    "SCALES",
    "Variable",
    "check_paths",
    "expand",
    "node_at",
    "number_at",
    "parse_variable",
]

Scale = Literal["linear", "log", "int"]
SCALES: tuple[Scale, ...] = ("linear", "log", "int")


@dataclass(frozen=True)
class Variable:
    """One number of a config: ``low <= value <= high`` on a linear, log or integer scale."""

    path: str
    low: float
    high: float
    scale: Scale = "linear"

    def __post_init__(self) -> None:
        where = f"{self.path}={self.low:g}:{self.high:g}"
        if not (math.isfinite(self.low) and math.isfinite(self.high)):
            raise ConfigError(f"{where}: bounds must be finite numbers")
        if not self.low < self.high:
            raise ConfigError(f"{where}: the lower bound must be below the upper bound")
        if self.scale == "log" and self.low <= 0.0:
            raise ConfigError(f"{where}:log: a log range needs positive bounds (> 0)")
        if self.scale == "int" and (self.low != int(self.low) or self.high != int(self.high)):
            raise ConfigError(f"{where}:int: an integer range needs integer bounds")
        if self.scale not in SCALES:
            raise ConfigError(f"{where}: scale {self.scale!r} is not one of {', '.join(SCALES)}")

    def to_unit(self, value: float) -> float:
        """The value as a position in [0, 1] (log-spaced for a log variable)."""
        if self.scale == "log":
            return math.log(value / self.low) / math.log(self.high / self.low)
        return (value - self.low) / (self.high - self.low)

    def from_unit(self, u: float) -> float | int:
        """The value at position ``u`` in [0, 1] (an int for an integer variable)."""
        if self.scale == "log":
            return self.low * (self.high / self.low) ** u
        value = self.low + u * (self.high - self.low)
        return round(value) if self.scale == "int" else value

    def contains(self, value: float) -> bool:
        return self.low <= value <= self.high


def parse_variable(text: str, option: str = "--vary") -> Variable:
    """``"joints.0.stiffness_N_m_per_rad=1e-3:1:log"`` -> a :class:`Variable`."""
    path, spec = split_path(text, f"{option} {text!r}", "PATH=LOW:HIGH[:log|:int]")
    parts = spec.split(":")
    scale = "linear"
    if len(parts) == 3:
        scale = parts.pop()
    if len(parts) != 2 or scale not in SCALES:
        raise ConfigError(
            f"{option} {text!r}: expected PATH=LOW:HIGH with an optional :log or :int scale"
        )
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise ConfigError(f"{option} {text!r}: bounds {spec!r} are not numbers") from None
    try:
        return Variable(path, low, high, scale)  # type: ignore[arg-type]
    except ConfigError as exc:
        raise ConfigError(f"{option} {exc}") from None


def expand(variable: Variable, doc: Mapping[str, Any]) -> list[Variable]:
    """One variable per list index for each ``*`` in the path (``joints.*.x`` over the joints
    of ``doc``, a resolved config dump); the variable itself if its path has no ``*``."""
    return [
        Variable(path, variable.low, variable.high, variable.scale)
        for path in expand_path(variable.path, doc)
    ]


def check_paths(base: Model, variables: Sequence[Variable]) -> None:
    """Refuse, with the path named, a variable whose path is not a numeric field of ``base``."""
    doc = base.model_dump(mode="json")
    for var in variables:
        number_at(doc, var.path)
