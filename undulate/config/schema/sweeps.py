"""Sweep configs: a stiffness grid and a frequency grid over shared run settings, per substrate."""

from __future__ import annotations

import json
import math
from typing import Annotated, Any

from pydantic import BaseModel, Field, field_validator, model_validator

from undulate.config.limits import (
    MAX_GRID_AXIS_VALUES,
    MAX_STUDY_RUNS,
    OMEGA_MAX_RAD_S,
    OMEGA_MIN_RAD_S,
    OMEGA_STEP_MIN_RAD_S,
)
from undulate.config.resolution import shipped_names
from undulate.config.schema.base import Model
from undulate.config.schema.friction import Substrate
from undulate.config.schema.material import Material
from undulate.config.schema.run import Experiment, MaterialRef, RunSettings, SubstrateRef
from undulate.errors import ConfigError, did_you_mean


class OmegaGrid(Model):
    """Drive-frequency grid ``start, start + step, ... <= stop`` [rad/s]."""

    start_rad_s: float = Field(1.0, ge=OMEGA_MIN_RAD_S, le=OMEGA_MAX_RAD_S)
    stop_rad_s: float = Field(50.0, ge=OMEGA_MIN_RAD_S, le=OMEGA_MAX_RAD_S)
    step_rad_s: float = Field(0.66, ge=OMEGA_STEP_MIN_RAD_S, le=OMEGA_MAX_RAD_S)

    @model_validator(mode="after")
    def _check_grid(self) -> OmegaGrid:
        if self.stop_rad_s < self.start_rad_s:
            raise ValueError("stop_rad_s must be >= start_rad_s")
        if self.count() > MAX_GRID_AXIS_VALUES:
            raise ValueError(
                f"the grid has {self.count()} frequencies; at most {MAX_GRID_AXIS_VALUES} are "
                "allowed"
            )
        return self

    def count(self) -> int:
        return math.floor((self.stop_rad_s - self.start_rad_s) / self.step_rad_s + 1e-9) + 1

    def values(self) -> list[float]:
        # rounded to 12 digits for clean values, but never outside [start, stop] by a rounding
        # error (and so never past the omega bounds)
        return [
            min(
                max(round(self.start_rad_s + i * self.step_rad_s, 12), self.start_rad_s),
                self.stop_rad_s,
            )
            for i in range(self.count())
        ]


def _first_repeat(items: list[Any]) -> tuple[int, int] | None:
    """Indices ``(first, again)`` of the first item given twice (models compare by content)."""
    seen: dict[str, int] = {}
    for i, item in enumerate(items):
        key = json.dumps(_dumped(item), sort_keys=True)
        if key in seen:
            return seen[key], i
        seen[key] = i
    return None


def _dumped(item: Any) -> Any:
    if isinstance(item, BaseModel):
        return item.model_dump(mode="json")
    if isinstance(item, (list, tuple)):
        return [_dumped(x) for x in item]
    return item


def _unique_substrates(substrates: list[Substrate]) -> list[Substrate]:
    # rows, curves and summaries are per substrate name: one name twice would merge them
    repeat = _first_repeat([s.name for s in substrates])
    if repeat:
        raise ValueError(
            f"substrate {substrates[repeat[1]].name!r} is given twice "
            f"(items {repeat[0]} and {repeat[1]}); give each substrate once"
        )
    return substrates


def _substrate_hint(name: str, here: list[str]) -> str:
    """How to sweep a substrate the sweep does not list: add it to its ``substrates`` (a
    shipped one by name, another by its file), or the closest names when it is a typo."""
    shipped = shipped_names("substrates")
    listed = ",".join([*here, name])
    if name in shipped:
        return (
            f". {name!r} is a shipped substrate: add it to the sweep config's substrates list, "
            f"or --set 'substrates=[{listed}]'"
        )
    close = did_you_mean(name, sorted({*here, *shipped}))
    if close:
        return f"; did you mean {' or '.join(close)}?"
    return (
        f". A substrate of your own: add its file to the substrates list "
        f"(--set 'substrates=[{','.join(here)},path/to/{name}.yaml]'); shipped: "
        f"{', '.join(shipped)}"
    )


class _SweepBase(RunSettings):
    substrates: list[SubstrateRef] = Field(min_length=1)

    @field_validator("substrates")
    @classmethod
    def _check_substrates(cls, substrates: list[Substrate]) -> list[Substrate]:
        return _unique_substrates(substrates)

    def substrate(self, name: str) -> Substrate:
        for s in self.substrates:
            if s.name == name:
                return s
        here = [s.name for s in self.substrates]
        raise ConfigError(
            f"substrate: {name!r} is not in this sweep; allowed: {', '.join(here)}"
            + _substrate_hint(name, here)
        )

    def select_substrates(self, names: list[str]) -> Any:
        """This sweep on the named substrates only (``--substrate``, repeatable, each once)."""
        repeat = _first_repeat(list(names))
        if repeat:
            raise ConfigError(
                f"substrate: {names[repeat[1]]!r} is selected twice; give each --substrate once"
            )
        chosen = [self.substrate(name) for name in names]
        return self.model_validate(
            {
                **self.model_dump(mode="json"),
                "substrates": [s.model_dump(mode="json") for s in chosen],
            }
        )


class StiffnessSweep(_SweepBase):
    """Every combination of ``materials`` over the passive joints, per substrate."""

    materials: list[MaterialRef] = Field(min_length=1, max_length=20)

    @field_validator("materials")
    @classmethod
    def _check_materials(cls, materials: list[Material]) -> list[Material]:
        repeat = _first_repeat(list(materials))
        if repeat:
            raise ValueError(
                f"item {repeat[1]} repeats item {repeat[0]} ({materials[repeat[1]].name}): "
                "every combination would run twice; give each material once"
            )
        return materials

    @model_validator(mode="after")
    def _check_size(self) -> StiffnessSweep:
        n = len(self.materials) ** (self.body.n_links - 2)
        if n > MAX_STUDY_RUNS:
            raise ValueError(
                f"the grid has {n} points per substrate; at most {MAX_STUDY_RUNS} are allowed"
            )
        return self


class FrequencySweep(_SweepBase):
    """Drive frequencies x stiffness distributions x substrates."""

    omega: OmegaGrid = OmegaGrid()
    joint_sets: list[list[MaterialRef]] = Field(min_length=1)

    @model_validator(mode="after")
    def _check_sets(self) -> FrequencySweep:
        for i, js in enumerate(self.joint_sets):
            if len(js) != self.body.n_links - 2:
                raise ValueError(
                    f"joint_sets[{i}] has {len(js)} materials; "
                    f"the body needs {self.body.n_links - 2}"
                )
        return self

    @field_validator("joint_sets")
    @classmethod
    def _check_repeats(cls, joint_sets: list[list[Material]]) -> list[list[Material]]:
        repeat = _first_repeat([list(js) for js in joint_sets])
        if repeat:
            names = ", ".join(m.name for m in joint_sets[repeat[1]])
            raise ValueError(
                f"item {repeat[1]} repeats item {repeat[0]} ({names}): its curve would run "
                "twice; give each stiffness distribution once"
            )
        return joint_sets


# An axis value: a number or a name. Each is validated again by the field it sets; the bounds
# here only keep a value inside the widest range of any config number.
AxisNumber = Annotated[float, Field(ge=-1e6, le=1e6)]


class FieldAxis(Model):
    """One axis of a grid over config fields: a dotted config path and its values."""

    path: str = Field(min_length=1)
    values: list[int | AxisNumber | str] = Field(min_length=1, max_length=MAX_GRID_AXIS_VALUES)


class FieldSweep(Model):
    """A grid over any config fields (``undulate sweep``): the experiment, the substrates it
    runs on and the axes; every point is the experiment with one value of each axis set."""

    experiment: Experiment
    substrates: list[SubstrateRef] = Field(min_length=1)
    grid: list[FieldAxis] = Field(min_length=1, max_length=8)

    @property
    def solver(self) -> Any:
        return self.experiment.solver

    @field_validator("substrates")
    @classmethod
    def _check_substrates(cls, substrates: list[Substrate]) -> list[Substrate]:
        return _unique_substrates(substrates)

    @model_validator(mode="after")
    def _check_axes(self) -> FieldSweep:
        paths = [a.path for a in self.grid]
        for p in paths:
            if paths.count(p) > 1:
                raise ValueError(f"grid: {p} is given twice; give each path once")
        n = len(self.substrates) * math.prod(len(a.values) for a in self.grid)
        if n > MAX_STUDY_RUNS:
            raise ValueError(f"the grid has {n} points; at most {MAX_STUDY_RUNS} are allowed")
        return self
