"""The one parameterisation of config fields: numeric variables (what a calibration fits, an
optimisation varies and a sensitivity study samples), categorical choices and grid axes.

Each is a dotted config path (as for ``--set``) with what it takes. Command-line forms
(docs/studies.md):

- a grid axis (``undulate sweep --grid``, :func:`parse_axis`): ``PATH=START:STOP:STEP`` (both
  ends included when the step lands on them; integers if all three are), ``PATH=log:LOW:HIGH:N``
  (``N`` values spaced evenly in log between the bounds), or ``PATH=A,B,C`` (a list: numbers, or
  names and stiffness labels where the field takes a reference, e.g. ``joints.1=1,3,5``);
- a variable (``--vary``, :func:`parse_variable`): ``PATH=LOW:HIGH[:log|:int]``, or for
  ``optimize`` a categorical choice ``PATH=A,B,...`` (:func:`parse_design_variable`, at least
  two options). A ``*`` in the path stands for every index of a list
  (``joints.*.stiffness_N_m_per_rad`` is one variable per passive joint).

Values reach an experiment through :mod:`undulate.config.assign`, as ``--set`` values do, so
every value is validated by the same models as a YAML file; :func:`check_design` refuses a path
that is not a field of the base before anything is built.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from undulate.config.assign import (
    N_LINKS,
    REFERENCE_KINDS,
    apply,
    expand_path,
    node_at,
    number_at,
    parse_value,
    split_path,
)
from undulate.config.limits import MAX_GRID_AXIS_VALUES, MIN_MAGNITUDE
from undulate.config.schema.base import Model
from undulate.errors import ConfigError

__all__ = [
    "GRID_FORMS",
    "MAX_AXIS_VALUES",
    "SCALES",
    "Axis",
    "Choice",
    "DesignVariable",
    "Value",
    "Variable",
    "bound_values",
    "check_design",
    "check_paths",
    "expand",
    "largest_body",
    "node_at",
    "number_at",
    "parse_axis",
    "parse_design_variable",
    "parse_variable",
    "scalar",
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


MAX_AXIS_VALUES = MAX_GRID_AXIS_VALUES
GRID_FORMS = "PATH=START:STOP:STEP, PATH=log:LOW:HIGH:N or PATH=A,B,C"

Value = float | int | str


@dataclass(frozen=True)
class Axis:
    """One axis of a grid sweep: a config path and its values, in order."""

    path: str
    values: tuple[Value, ...]


@dataclass(frozen=True)
class Choice:
    """A categorical design variable: one of ``options`` (names, labels or numbers)."""

    path: str
    options: tuple[Value, ...]

    def from_unit(self, u: float) -> Value:
        """The option at position ``u`` in [0, 1] (equal shares of the interval)."""
        n = len(self.options)
        return self.options[min(math.floor(u * n), n - 1)]


DesignVariable = Variable | Choice


def _path_of(text: str, option: str, forms: str) -> tuple[str, str]:
    return split_path(text, f"{option} {text!r}", forms)


def _number(text: str, option: str, whole: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(f"{option} {whole!r}: {text.strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise ConfigError(f"{option} {whole!r}: {text.strip()!r} is not a finite number")
    if value != 0.0 and abs(value) < MIN_MAGNITUDE:
        raise ConfigError(
            f"{option} {whole!r}: {text.strip()!r} is too close to zero "
            f"(a nonzero value needs |value| >= {MIN_MAGNITUDE:g})"
        )
    return value


def _is_int(text: str) -> bool:
    return text.strip().lstrip("+-").isdigit()


def scalar(text: str) -> Value:
    """A list item, read as a ``--set`` value is: an int, a finite float, or text (a name, a
    path, or anything else, for the config to accept or refuse)."""
    value = parse_value(text, text)
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        return text.strip()
    return value if not isinstance(value, float) or math.isfinite(value) else text.strip()


def _list_items(path: str, spec: str, option: str, whole: str) -> tuple[Value, ...]:
    items = [item.strip() for item in spec.split(",")]
    if not spec or all(not item for item in items):
        raise ConfigError(f"{option} {whole!r}: the list of values for {path} is empty")
    if any(not item for item in items):
        raise ConfigError(f"{option} {whole!r}: empty item in the list of values for {path}")
    values = tuple(scalar(item) for item in items)
    seen: set[str] = set()
    for v in values:
        if repr(v) in seen:
            raise ConfigError(f"{option} {whole!r}: value {v!r} is given twice")
        seen.add(repr(v))
    return values


def parse_axis(text: str, option: str = "--grid") -> Axis:
    """``"actuation.omega_rad_s=5:30:1"`` (or ``log:...``, or a list) -> an :class:`Axis`."""
    path, spec = _path_of(text, option, GRID_FORMS)
    if spec.startswith("log:"):
        parts = spec[4:].split(":")
        if len(parts) != 3:
            raise ConfigError(f"{option} {text!r}: expected PATH=log:LOW:HIGH:N")
        low, high = (_number(p, option, text) for p in parts[:2])
        if not _is_int(parts[2]) or int(parts[2]) < 2:
            raise ConfigError(f"{option} {text!r}: N must be a whole number >= 2")
        n = int(parts[2])
        if n > MAX_AXIS_VALUES:
            raise ConfigError(f"{option} {text!r}: {n} values; at most {MAX_AXIS_VALUES}")
        if low <= 0.0 or high <= 0.0:
            raise ConfigError(
                f"{option} {text!r}: a log range needs positive bounds (> 0); it cannot "
                "reach or cross zero"
            )
        if not low < high:
            raise ConfigError(f"{option} {text!r}: the lower bound must be below the upper bound")
        if not math.isfinite(high / low):
            raise ConfigError(f"{option} {text!r}: the range spans too many decades")
        inner = [float(f"{low * (high / low) ** (i / (n - 1)):.12g}") for i in range(1, n - 1)]
        values: tuple[Value, ...] = (low, *inner, high)
    elif ":" in spec and "," not in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise ConfigError(f"{option} {text!r}: expected {GRID_FORMS}")
        start, stop, step = (_number(p, option, text) for p in parts)
        if step <= 0.0:
            raise ConfigError(f"{option} {text!r}: the step must be positive")
        if stop < start:
            raise ConfigError(f"{option} {text!r}: the stop value is below the start value")
        span = (stop - start) / step
        if not span < MAX_AXIS_VALUES:  # an overflow (inf) too: counted before it is built
            raise ConfigError(f"{option} {text!r}: more than {MAX_AXIS_VALUES} values")
        n = math.floor(span + 1e-9) + 1
        if n > MAX_AXIS_VALUES:
            raise ConfigError(f"{option} {text!r}: {n} values; at most {MAX_AXIS_VALUES}")
        if all(_is_int(p) for p in parts):
            values = tuple(int(start) + i * int(step) for i in range(n))
        else:
            values = tuple(min(round(start + i * step, 12), stop) for i in range(n))
    else:
        values = _list_items(path, spec, option, text)
    if len(values) > MAX_AXIS_VALUES:
        raise ConfigError(f"{option} {text!r}: {len(values)} values; at most {MAX_AXIS_VALUES}")
    return Axis(path, values)


def parse_design_variable(text: str, option: str = "--vary") -> DesignVariable:
    """``PATH=LOW:HIGH[:log|:int]`` -> a Variable; ``PATH=A,B[,...]`` -> a :class:`Choice`."""
    path, spec = _path_of(text, option, "PATH=LOW:HIGH[:log|:int] or PATH=A,B,...")
    if "," in spec or not spec:
        options = _list_items(path, spec, option, text)
        if len(options) < 2:
            raise ConfigError(f"{option} {text!r}: a choice needs at least two options")
        return Choice(path, options)
    return parse_variable(text, option=option)


def check_design(base: Model, variables: Sequence[DesignVariable | Axis]) -> None:
    """Refuse a path that is not a field of ``base``, and bounds on a field that is not a
    number (a choice or a list may replace a whole material, substrate or other reference).
    With ``body.n_links`` varied, the paths are those of the base at its largest link count
    (so ``joints.4`` of a 7-link body may be varied; a smaller design lacks it and is refused
    when it is built, as ``--set`` would refuse it)."""
    doc = apply(base.model_dump(mode="json"), largest_body(variables))
    for var in variables:
        numeric = isinstance(var, Variable) or (
            isinstance(var, Axis) and all(isinstance(v, (int, float)) for v in var.values)
        )
        reference = var.path.split(".")[0] in REFERENCE_KINDS and len(var.path.split(".")) <= 2
        for path in expand_path(var.path, doc):  # a grid axis over joints.* sets every joint
            node = node_at(doc, path)
            is_number = isinstance(node, (int, float)) and not isinstance(node, bool)
            if numeric and not is_number and not (isinstance(var, Axis) and reference):
                raise ConfigError(f"{var.path}: not a number in the experiment (it is {node!r})")


def bound_values(var: DesignVariable | Axis) -> tuple[Any, ...]:
    """The values that bound a variable: an axis's or a choice's values, or its two bounds."""
    if isinstance(var, Axis):
        return var.values
    if isinstance(var, Choice):
        return var.options
    return (var.from_unit(0.0), var.from_unit(1.0))


def largest_body(variables: Sequence[DesignVariable | Axis]) -> dict[str, int]:
    """``{"body.n_links": N}`` at the largest whole link count the variables reach (the body
    whose paths every other variable is checked on), or ``{}`` if the count is not varied."""
    counts = [n for var in variables if var.path == N_LINKS for n in bound_values(var)]
    whole = [int(n) for n in counts if isinstance(n, (int, float)) and n % 1 == 0]
    return {N_LINKS: max(whole)} if whole else {}
