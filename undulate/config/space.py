"""Numeric variables over config fields: what a calibration fits, an optimisation varies and a
sensitivity study samples.

A variable is a dotted config path (as for ``--set``) with bounds and a scale. It is given on
the command line as ``PATH=LOW:HIGH[:log|:int]``; a ``*`` in the path stands for every index of
a list (``joints.*.stiffness_N_m_per_rad`` is one variable per passive joint). Values reach an
experiment as ``--set`` overrides, so every value is validated by the same models as a YAML file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from undulate.config.loading import validate
from undulate.config.overrides import apply_overrides
from undulate.config.schema.base import Model
from undulate.errors import ConfigError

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
    if "=" not in text:
        raise ConfigError(f"{option} {text!r}: expected PATH=LOW:HIGH[:log|:int]")
    path, spec = (part.strip() for part in text.split("=", 1))
    if not path or not all(path.split(".")):
        raise ConfigError(f"{option} {text!r}: empty part in config path {path!r}")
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
    parts = variable.path.split(".")
    if "*" not in parts:
        return [variable]
    star = parts.index("*")
    node: Any = doc
    for part in parts[:star]:
        node = node.get(part) if isinstance(node, Mapping) else None
    if not isinstance(node, list) or not node:
        raise ConfigError(f"{variable.path}: {'.'.join(parts[:star])!r} is not a list to expand")
    out = []
    for i in range(len(node)):
        path = ".".join([*parts[:star], str(i), *parts[star + 1 :]])
        out += expand(Variable(path, variable.low, variable.high, variable.scale), doc)
    return out


def with_values(
    model: type[Model],
    base: Model,
    values: Mapping[str, float | int],
    base_dir: Path | None = None,
) -> Any:
    """``base`` with each config path set to its value, validated again (a value the model
    refuses is a :class:`ConfigError` naming the field)."""
    overrides = [f"{path}={_yaml_number(v)}" for path, v in values.items()]
    doc = apply_overrides(base.model_dump(mode="json"), overrides, base_dir or Path.cwd())
    return validate(model, doc, source="(varied values)", base_dir=base_dir)


def _yaml_number(value: float | int) -> str:
    """An int stays an int (``body.n_links=7``); a float is written exactly (``repr``)."""
    return str(int(value)) if isinstance(value, int) else repr(float(value))


def node_at(doc: Mapping[str, Any], path: str, *, name: str | None = None) -> Any:
    """The value at a dotted config path of a resolved config dump, or a ConfigError naming
    (``name``, default the path) the first part that is not there."""
    node: Any = doc
    for part in path.split("."):
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, Mapping) and part in node:
            node = node[part]
        else:
            raise ConfigError(f"{name or path}: no such field in the experiment ({part!r})")
    return node


def number_at(doc: Mapping[str, Any], path: str, *, name: str | None = None) -> int | float:
    """:func:`node_at`, refused with a ConfigError unless it is a number."""
    node = node_at(doc, path, name=name)
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise ConfigError(f"{name or path}: not a number in the experiment (it is {node!r})")
    return node


def check_paths(base: Model, variables: Sequence[Variable]) -> None:
    """Refuse, with the path named, a variable whose path is not a numeric field of ``base``."""
    doc = base.model_dump(mode="json")
    for var in variables:
        number_at(doc, var.path)
