"""Configuration: pydantic models of every YAML file, name resolution and dotted overrides.

Every number carries its unit in its field name (SI throughout). Models forbid unknown keys,
reject NaN/inf and do not coerce strings to numbers. A reference to a substrate, material,
actuation or body is either a shipped name (``configs/<kind>/<name>.yaml``) or a path to a
``.yaml`` file, so files written by ``undulate characterize`` plug in directly.

This module knows nothing about numpy kernels; :mod:`undulate.assemble` turns a validated
experiment into kernel arrays.
"""

from __future__ import annotations

import contextlib
import csv
import functools
import hashlib
import io
import json
import math
import os
import re
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from undulate.errors import ConfigError


def _shipped_config_root() -> Path:
    """The shipped configs: package data of ``undulate.configs`` (the top-level ``configs/`` of
    the source tree, mapped by ``pyproject.toml``), wherever undulate is installed."""
    root = resources.files("undulate.configs")
    if not isinstance(root, Path):  # a zip import; pip installs are always unpacked
        raise ConfigError(
            f"shipped configs are not on the file system ({root}); set UNDULATE_CONFIG_DIR"
        )
    return root


CONFIG_ROOT = Path(os.environ.get("UNDULATE_CONFIG_DIR") or _shipped_config_root())
SHIPPED_KINDS = ("substrates", "materials", "actuation", "body", "experiments")

Tag = Literal["published", "derived", "estimated", "measured", "fitted"]

# Limits that keep every accepted config cheap to check and bounded to run (README, Configuration).
OMEGA_MIN_RAD_S = 0.01  # one period is 628 s: slower drives are a typo, not an experiment
OMEGA_MAX_RAD_S = 1000.0
OMEGA_STEP_MIN_RAD_S = 1e-3  # a frequency grid step; the grid has at most 10000 values anyway
MIN_WAVE_SPAN_RAD = 1e-6  # a table waveform must move at least this much (it is normalised)
MAX_SAMPLES = 1_000_000  # output samples per run: the trajectory (~100 B each) stays in memory
MAX_DOCUMENT_BYTES = 262_144  # one YAML file, --set value or waveform CSV (256 KiB, ~5 s to parse)
MAX_NESTING = 100  # levels of lists/mappings in a YAML document (after alias expansion)
MAX_NODES = 100_000  # values in a YAML document after alias expansion (billion laughs)

# The pre-run cost estimate (check_run_cost). Lower bounds, so a refused run is hopeless: every
# integrator in undulate needs more than RHS_EVALS_PER_PERIOD_MIN right-hand-side evaluations per
# drive period (measured minimum 31, BDF at rtol = atol = 1e-2; 108 for the explicit methods), and
# each output sample costs at least one unit of work. WORK_PER_S_MAX is 10-30x the rate measured
# on a 2-core laptop (3e5-7e5 evaluations per second), so a fast machine is not refused either.
RHS_EVALS_PER_PERIOD_MIN = 20
WORK_PER_S_MAX = 1e7
COST_REFUSAL_FACTOR = 100.0


class Model(BaseModel):
    """Base of all config models: strict, immutable, no unknown keys, finite numbers only."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)

    @model_validator(mode="after")
    def _check_value_tags(self) -> Model:
        provenance = getattr(self, "provenance", None)
        if isinstance(provenance, Provenance):
            for key in provenance.values:
                _check_field_path(self, key)
        return self


# ---------------------------------------------------------------- provenance of every value
class Provenance(Model):
    """Where a set of values comes from.

    ``source`` summarises the file (the least certain of its values); ``values`` tags single
    values by their field path in the file (``waveform.beta``, ``link_masses_kg``), including
    values the model fills in when a field is left out (a uniform split, rod inertias). Values
    with their own ``*_source`` field (materials, ``eps_source``) or inside a friction law (its
    ``source``) are tagged there; :func:`value_sources` collects every tag of a config.
    """

    source: Tag = Field(
        "estimated", description="published | derived | estimated | measured | fitted"
    )
    note: str = ""
    values: dict[str, Tag] = Field(
        default_factory=dict, description="per-value tags: field path in this file -> tag"
    )
    data_file: str | None = None
    data_sha256: str | None = None
    created_by: str | None = None
    fit_statistics: dict[str, float] | None = None


def _check_field_path(model: BaseModel, key: str) -> bool:
    """Whether a tag's field path names a value of ``model``; False for a field of another
    variant of a waveform or friction law (a tag left by ``--set waveform={shape: sine}``);
    an error for a path that names no field at all."""
    current: Any = model
    parts = key.split(".")
    for i, part in enumerate(parts):
        fields = type(current).model_fields if isinstance(current, BaseModel) else {}
        if part not in fields or part == "provenance":
            variants: tuple[type[BaseModel], ...] = ()
            if "shape" in fields:  # a waveform: the field may belong to another shape
                variants = (TrapezoidWave, SineWave, TableWave)
            elif "law" in fields:  # a friction law
                variants = (ConstantLaw, LinearLaw, ExpPlateauLaw, TableLaw)
            if any(part in v.model_fields for v in variants):
                return False
            allowed = ", ".join(f for f in fields if f != "provenance") or "none"
            raise ValueError(
                f"provenance.values: {key!r} names no field of this file "
                f"({part!r} not among: {allowed})"
            )
        current = getattr(current, part)
        if i < len(parts) - 1 and not isinstance(current, BaseModel):
            raise ValueError(f"provenance.values: {key!r}: {part!r} has no fields")
    return True


def value_sources(model: BaseModel, prefix: str = "") -> dict[str, str]:
    """Every provenance tag of a config, keyed by dotted field path (list items by index):
    ``provenance.values`` entries, ``<name>_source`` fields (tagging ``<name>_*`` values) and a
    friction law's ``source`` (tagging its coefficients)."""
    tags: dict[str, str] = {}
    fields = type(model).model_fields
    provenance = getattr(model, "provenance", None)
    sources = {n[: -len("_source")]: getattr(model, n) for n in fields if n.endswith("_source")}
    own_source = getattr(model, "source", None) if "source" in fields else None
    for name in fields:
        if name == "provenance" or name == "source" or name.endswith("_source"):
            continue
        value = getattr(model, name)
        path = prefix + name
        if isinstance(value, BaseModel):
            tags.update(value_sources(value, path + "."))
        elif isinstance(value, list) and value and isinstance(value[0], BaseModel):
            for i, item in enumerate(value):
                tags.update(value_sources(item, f"{path}.{i}."))
        elif isinstance(value, list) and value and isinstance(value[0], list):
            for i, row in enumerate(value):
                for k, item in enumerate(row):
                    if isinstance(item, BaseModel):
                        tags.update(value_sources(item, f"{path}.{i}.{k}."))
        stem = name.split("_", 1)[0]
        if stem in sources:
            tags[path] = sources[stem]
        elif own_source is not None and value is not None and not isinstance(value, str):
            tags[path] = own_source
    if isinstance(provenance, Provenance):
        tags.update(
            {
                prefix + key: tag
                for key, tag in provenance.values.items()
                if _check_field_path(model, key)
            }
        )
    return tags


# --------------------------------------------------------------------------- friction laws
Mu = Annotated[float, Field(ge=0.0, le=10.0, description="friction coefficient [-]")]


class ConstantLaw(Model):
    """``mu(v) = mu0``."""

    law: Literal["constant"]
    mu0: Mu
    source: Tag = "estimated"
    uncertainty: dict[str, float] | None = None


class LinearLaw(Model):
    """``mu(v) = mu0 + slope v`` (clipped at zero), v in m/s."""

    law: Literal["linear"]
    mu0: Mu
    slope_s_per_m: float = Field(ge=-1e3, le=1e3, description="d mu / d v [s/m]")
    source: Tag = "estimated"
    uncertainty: dict[str, float] | None = None


class ExpPlateauLaw(Model):
    """``mu(v) = mu_inf - (mu_inf - mu0) exp(-v / v_c)``."""

    law: Literal["exp_plateau"]
    mu0: Mu
    mu_inf: Mu
    v_c_m_s: float = Field(ge=1e-9, le=100.0, description="characteristic speed [m/s]")
    source: Tag = "estimated"
    uncertainty: dict[str, float] | None = None


class TableLaw(Model):
    """PCHIP interpolation of measured ``(speed, mu)`` points, held constant outside the data."""

    law: Literal["table"]
    speed_m_s: list[Annotated[float, Field(ge=0.0, le=100.0)]] = Field(
        min_length=2, max_length=1000
    )
    mu: list[Mu] = Field(min_length=2, max_length=1000)
    source: Tag = "measured"
    uncertainty: dict[str, float] | None = None

    @model_validator(mode="after")
    def _check_table(self) -> TableLaw:
        if len(self.speed_m_s) != len(self.mu):
            raise ValueError(
                "speed_m_s and mu must have the same length "
                f"(got {len(self.speed_m_s)} and {len(self.mu)})"
            )
        if any(b <= a for a, b in zip(self.speed_m_s, self.speed_m_s[1:])):
            raise ValueError("speed_m_s must be strictly increasing")
        return self


FrictionLaw = Annotated[
    ConstantLaw | LinearLaw | ExpPlateauLaw | TableLaw, Field(discriminator="law")
]


def mu_max(law: FrictionLaw, speed_max_m_s: float = 0.0) -> float:
    """Largest friction coefficient of a law (docs/model.md §7, the Froude number's ``mu_n,max``).

    For a ``linear`` law the value at ``speed_max_m_s`` (the largest speed reached) is used.
    """
    if isinstance(law, ConstantLaw):
        return law.mu0
    if isinstance(law, LinearLaw):
        return max(law.mu0, law.mu0 + law.slope_s_per_m * speed_max_m_s, 0.0)
    if isinstance(law, ExpPlateauLaw):
        return max(law.mu0, law.mu_inf)
    return max(law.mu)


class Substrate(Model):
    """A substrate: anisotropic, speed-dependent dry friction (docs/model.md §5)."""

    name: str = Field(min_length=1)
    description: str = ""
    normal: FrictionLaw
    tangential: FrictionLaw
    eps_m2_s2: float = Field(1e-3, ge=1e-12, le=1.0, description="sign regularisation [(m/s)^2]")
    eps_source: Tag = "published"
    provenance: Provenance = Provenance()


# --------------------------------------------------------------------------- joints
class Material(Model):
    """A joint material: torsional spring-damper (docs/model.md §4)."""

    name: str = Field(min_length=1)
    label: int | None = Field(None, ge=1, le=5, description="stiffness rank 1 (softest) .. 5")
    stiffness_N_m_per_rad: float = Field(ge=1e-9, le=1e3)
    damping_N_m_s_per_rad: float = Field(ge=0.0, le=1e2)
    stiffness_source: Tag = "published"
    damping_source: Tag = "estimated"
    uncertainty: dict[str, float] | None = None
    provenance: Provenance = Provenance()


# --------------------------------------------------------------------------- actuation
class TrapezoidWave(Model):
    """``w(s) = tanh(beta sin s) / tanh(beta)``."""

    shape: Literal["trapezoid"]
    beta: float = Field(3.0, ge=1e-3, le=50.0, description="sharpness [-]")


class SineWave(Model):
    """``w(s) = sin s``."""

    shape: Literal["sine"]


Phases = Annotated[list[Annotated[float, Field(ge=0.0, lt=2 * math.pi)]], Field(max_length=100_000)]
Angles = Annotated[
    list[Annotated[float, Field(ge=-2 * math.pi, le=2 * math.pi)]], Field(max_length=100_000)
]


class TableWave(Model):
    """A measured waveform: one period of uniformly spaced samples.

    Give either ``file`` (CSV with columns ``phase_rad,angle_rad``, resolved relative to the
    config file) or the two lists inline. The resolved config always holds the samples inline.
    """

    shape: Literal["table"]
    file: str | None = None
    phase_rad: Phases | None = None
    angle_rad: Angles | None = None

    @model_validator(mode="before")
    @classmethod
    def _load_file(cls, data: Any, info: ValidationInfo) -> Any:
        if (
            isinstance(data, dict)
            and data.get("file") is not None
            and data.get("angle_rad") is None
        ):
            base = Path((info.context or {}).get("base_dir", "."))
            path = Path(data["file"])
            path = path if path.is_absolute() else base / path
            phase, angle = _read_waveform_csv(path)
            data = {**data, "file": None, "phase_rad": phase, "angle_rad": angle}
        return data

    @model_validator(mode="after")
    def _check_samples(self) -> TableWave:
        if self.phase_rad is None or self.angle_rad is None:
            raise ValueError("a table waveform needs 'file' or both 'phase_rad' and 'angle_rad'")
        if len(self.phase_rad) != len(self.angle_rad) or len(self.angle_rad) < 8:
            raise ValueError("phase_rad and angle_rad need the same length, at least 8 samples")
        if any(b <= a for a, b in zip(self.phase_rad, self.phase_rad[1:])):
            raise ValueError("phase_rad must be strictly increasing")
        span = self.phase_rad[-1] - self.phase_rad[0]
        if not (0.5 * 2 * math.pi < span < 2 * math.pi):
            raise ValueError("phase_rad must cover one period [0, 2 pi) (last sample before 2 pi)")
        if max(self.angle_rad) - min(self.angle_rad) < MIN_WAVE_SPAN_RAD:
            raise ValueError(
                f"angle_rad varies by less than {MIN_WAVE_SPAN_RAD:g} rad: "
                "a waveform needs an oscillation"
            )
        return self


def _read_waveform_csv(path: Path) -> tuple[list[float], list[float]]:
    if not path.is_file():
        raise ValueError(f"waveform file not found: {path}")
    try:
        text = read_text(path, "waveform CSV")
    except ConfigError as exc:
        raise ValueError(str(exc)) from None
    rows = list(csv.DictReader(io.StringIO(text, newline="")))
    if not rows or not {"phase_rad", "angle_rad"} <= set(rows[0]):
        raise ValueError(f"{path}: needs columns phase_rad,angle_rad")
    try:
        return [float(r["phase_rad"]) for r in rows], [float(r["angle_rad"]) for r in rows]
    except ValueError as exc:
        raise ValueError(f"{path}: non-numeric value ({exc})") from None


Waveform = Annotated[TrapezoidWave | SineWave | TableWave, Field(discriminator="shape")]


class Actuation(Model):
    """Head servo: ``phi(t) = A w(omega t)`` (docs/model.md §3)."""

    mode: Literal["absolute", "relative"] = "absolute"
    amplitude_rad: float = Field(ge=-math.pi / 2, le=math.pi / 2, description="A [rad]")
    omega_rad_s: float = Field(
        ge=OMEGA_MIN_RAD_S, le=OMEGA_MAX_RAD_S, description="drive angular frequency [rad/s]"
    )
    waveform: Waveform = TrapezoidWave(shape="trapezoid", beta=3.0)
    provenance: Provenance = Provenance()


# --------------------------------------------------------------------------- body
Length = Annotated[float, Field(ge=1e-4, le=1e3, description="[m]")]
Mass = Annotated[float, Field(ge=1e-6, le=1e3, description="[kg]")]
Inertia = Annotated[float, Field(ge=1e-15, le=1e3, description="[kg m^2]")]


class Body(Model):
    """The chain of links (docs/model.md §1). Give totals (uniform split) or per-link lists."""

    n_links: int = Field(5, ge=3, le=50)
    total_length_m: Length | None = None
    total_mass_kg: Mass | None = None
    link_lengths_m: list[Length] | None = None
    link_masses_kg: list[Mass] | None = None
    link_inertias_kg_m2: list[Inertia] | None = Field(
        None, description="centroidal inertias; default uniform rod m l^2 / 12"
    )
    provenance: Provenance = Provenance()

    @model_validator(mode="after")
    def _check_body(self) -> Body:
        for name, total, per_link in (
            ("length", self.total_length_m, self.link_lengths_m),
            ("mass", self.total_mass_kg, self.link_masses_kg),
        ):
            if (total is None) == (per_link is None):
                raise ValueError(
                    f"give exactly one of total_{name}_* or link_{name}*s_* (per-link list)"
                )
        for name in ("link_lengths_m", "link_masses_kg", "link_inertias_kg_m2"):
            values = getattr(self, name)
            if values is not None and len(values) != self.n_links:
                raise ValueError(f"{name} has {len(values)} entries; n_links is {self.n_links}")
        return self

    def lengths_m(self) -> list[float]:
        if self.link_lengths_m is not None:
            return list(self.link_lengths_m)
        return [self.total_length_m / self.n_links] * self.n_links  # type: ignore[operator]

    def masses_kg(self) -> list[float]:
        if self.link_masses_kg is not None:
            return list(self.link_masses_kg)
        return [self.total_mass_kg / self.n_links] * self.n_links  # type: ignore[operator]

    def inertias_kg_m2(self) -> list[float]:
        if self.link_inertias_kg_m2 is not None:
            return list(self.link_inertias_kg_m2)
        return [m * length * length / 12.0 for m, length in zip(self.masses_kg(), self.lengths_m())]


# --------------------------------------------------------------------------- run settings
class Protocol(Model):
    """How long to run and what window to average (docs/parameters.md §6, run protocol)."""

    n_periods: int = Field(20, ge=2, le=100_000, description="drive periods to integrate")
    n_avg: int = Field(5, ge=2, le=100_000, description="periods in the averaging window")
    samples_per_period: int = Field(100, ge=8, le=100_000, description="output samples per period")
    convergence_tol: float = Field(
        0.01, ge=1e-9, le=1.0, description="max relative change of per-period displacement [-]"
    )

    @model_validator(mode="after")
    def _check_window(self) -> Protocol:
        if self.n_avg > self.n_periods:
            raise ValueError(f"n_avg ({self.n_avg}) must not exceed n_periods ({self.n_periods})")
        if self.n_samples() > MAX_SAMPLES:
            raise ValueError(
                f"n_periods x samples_per_period + 1 = {self.n_samples()} output samples per run; "
                f"at most {MAX_SAMPLES} are allowed (the trajectory is kept in memory): "
                "lower protocol.n_periods or protocol.samples_per_period"
            )
        return self

    def n_samples(self) -> int:
        """Output samples of one run (both ends included)."""
        return self.n_periods * self.samples_per_period + 1


class Solver(Model):
    """Integrator settings. ``rtol``/``atol`` have solve_ivp's meaning on the SI state.

    ``compiled`` (the default) is a numba Runge-Kutta loop that follows solve_ivp's explicit
    methods step for step, about 15x faster per run than solve_ivp around the same jitted kernel
    at the same accuracy; ``solve_ivp`` stays as the reference and for the implicit methods.
    """

    # methods of the compiled integrator (undulate.physics.integrator.METHODS)
    compiled_methods: ClassVar[tuple[str, ...]] = ("RK23", "RK45", "DOP853")

    integrator: Literal["solve_ivp", "compiled"] = "compiled"
    method: Literal["RK45", "DOP853", "RK23", "LSODA", "Radau", "BDF"] = "DOP853"
    rtol: float = Field(1e-8, ge=1e-13, le=1e-2)
    atol: float = Field(1e-10, ge=1e-16, le=1e-2)
    max_wall_s: float = Field(120.0, gt=0.0, le=1e6, description="time limit per run [s]")

    @model_validator(mode="after")
    def _check_method(self) -> Solver:
        if self.integrator == "compiled" and self.method not in self.compiled_methods:
            raise ValueError(
                f"method {self.method} is not available with integrator: compiled (it has "
                f"{', '.join(self.compiled_methods)}); use integrator: solve_ivp for {self.method}"
            )
        return self


def estimate_run_cost(protocol: Protocol) -> tuple[float, float]:
    """Lower bounds on one run's work ``(right-hand-side evaluations + output samples)`` and on
    its wall time [s] on the fastest machine undulate expects (``WORK_PER_S_MAX``)."""
    work = RHS_EVALS_PER_PERIOD_MIN * protocol.n_periods + protocol.n_samples()
    return float(work), work / WORK_PER_S_MAX


def check_run_cost(protocol: Protocol, solver: Solver) -> None:
    """Refuse a run that cannot finish within ``solver.max_wall_s`` by a factor of 100 or more.

    Pure arithmetic on validated integers and floats: it runs before any work or compilation.
    """
    work, wall_s = estimate_run_cost(protocol)
    if wall_s > COST_REFUSAL_FACTOR * solver.max_wall_s:
        raise ValueError(
            f"this run needs at least {work:.3g} right-hand-side evaluations and output samples "
            f"({protocol.n_periods} periods x {RHS_EVALS_PER_PERIOD_MIN} + "
            f"{protocol.n_samples()} samples), at least {wall_s:.3g} s at "
            f"{WORK_PER_S_MAX:.0e} per second: over {COST_REFUSAL_FACTOR:g}x solver.max_wall_s "
            f"({solver.max_wall_s:g} s); raise solver.max_wall_s or lower protocol.n_periods "
            "or protocol.samples_per_period"
        )


def _reference(kind: str) -> BeforeValidator:
    return BeforeValidator(lambda value, info: resolve_reference(kind, value, info))


# Fields that take a shipped name, a path to a .yaml file, or the inline document.
SubstrateRef = Annotated[Substrate, _reference("substrates")]
ActuationRef = Annotated[Actuation, _reference("actuation")]
BodyRef = Annotated[Body, _reference("body")]


def _material_ref(value: Any, info: ValidationInfo) -> Any:
    return resolve_material(value, info)  # defined below, with the other resolvers


MaterialRef = Annotated[Material, BeforeValidator(_material_ref)]


class RunSettings(Model):
    """What every experiment shares: drive, body, gravity, protocol, solver."""

    actuation: ActuationRef
    body: BodyRef
    gravity_m_s2: float = Field(9.81, ge=0.01, le=100.0, description="[m/s^2]")
    protocol: Protocol = Protocol()
    solver: Solver = Field(Solver(), validate_default=True)
    provenance: Provenance = Provenance()  # tags of gravity, protocol and solver values

    @field_validator("solver")
    @classmethod
    def _check_cost(cls, solver: Solver, info: ValidationInfo) -> Solver:
        protocol = info.data.get("protocol")
        if isinstance(protocol, Protocol):
            check_run_cost(protocol, solver)
        return solver


class Experiment(RunSettings):
    """One simulation (``configs/experiments/simulate.yaml``)."""

    substrate: SubstrateRef
    joints: list[MaterialRef] = Field(
        min_length=1, description="passive joints from tail to head: labels, names or inline"
    )

    @model_validator(mode="after")
    def _check_joint_count(self) -> Experiment:
        if len(self.joints) != self.body.n_links - 2:
            raise ValueError(
                f"joints lists {len(self.joints)} materials; a body of {self.body.n_links} links "
                f"has {self.body.n_links - 2} passive joints"
            )
        return self


class OmegaGrid(Model):
    """Drive-frequency grid ``start, start + step, ... <= stop`` [rad/s]."""

    start_rad_s: float = Field(1.0, ge=OMEGA_MIN_RAD_S, le=OMEGA_MAX_RAD_S)
    stop_rad_s: float = Field(50.0, ge=OMEGA_MIN_RAD_S, le=OMEGA_MAX_RAD_S)
    step_rad_s: float = Field(0.66, ge=OMEGA_STEP_MIN_RAD_S, le=OMEGA_MAX_RAD_S)

    @model_validator(mode="after")
    def _check_grid(self) -> OmegaGrid:
        if self.stop_rad_s < self.start_rad_s:
            raise ValueError("stop_rad_s must be >= start_rad_s")
        if self.count() > 10_000:
            raise ValueError(f"the grid has {self.count()} frequencies; at most 10000 are allowed")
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


class _SweepBase(RunSettings):
    substrates: list[SubstrateRef] = Field(min_length=1)

    @field_validator("substrates")
    @classmethod
    def _check_substrates(cls, substrates: list[Substrate]) -> list[Substrate]:
        # rows, curves and summaries are per substrate name: one name twice would merge them
        repeat = _first_repeat([s.name for s in substrates])
        if repeat:
            raise ValueError(
                f"substrate {substrates[repeat[1]].name!r} is given twice "
                f"(items {repeat[0]} and {repeat[1]}); give each substrate once"
            )
        return substrates

    def substrate(self, name: str) -> Substrate:
        for s in self.substrates:
            if s.name == name:
                return s
        raise ConfigError(
            f"substrate: {name!r} is not in this sweep; "
            f"allowed: {', '.join(s.name for s in self.substrates)}"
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
        if n > 1_000_000:
            raise ValueError(f"the grid has {n} points per substrate; at most 1000000 are allowed")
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


# --------------------------------------------------------------------------- resolution
class YamlRefused(yaml.YAMLError):
    """A YAML document refused by a safety limit or a duplicate key (``problem`` says which)."""

    def __init__(self, problem: str, mark: Any = None) -> None:
        super().__init__(problem)
        self.problem = problem
        self.problem_mark = mark


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e-8`` (no dot) as a float, as users expect, and refuses
    duplicate keys, nesting deeper than ``MAX_NESTING`` and alias expansion past ``MAX_NODES``
    (a billion-laughs document is refused from its node graph, before anything is expanded)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        # the composer recurses once per level: refuse before Python's recursion limit does
        self._depth += 1
        try:
            if self._depth > MAX_NESTING:
                raise YamlRefused(
                    f"nested deeper than {MAX_NESTING} levels", self.peek_event().start_mark
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_document(self, node: Any) -> Any:
        _check_expansion(node)
        return super().construct_document(node)

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        if isinstance(node, yaml.MappingNode):
            first_line: dict[Any, int] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue  # '<<: *base' then explicit keys: explicit keys override, by design
                key = self.construct_object(key_node, deep=True)
                try:
                    seen = first_line.get(key)
                except TypeError:
                    continue  # an unhashable key: SafeConstructor reports it
                line = key_node.start_mark.line + 1
                if seen is not None:
                    raise YamlRefused(
                        f"duplicate key {_short(key)} at lines {seen} and {line} "
                        "(give each key once)",
                        key_node.start_mark,
                    )
                first_line[key] = line
        return super().construct_mapping(node, deep=deep)


def _check_expansion(root: Any) -> None:
    """Refuse a node graph that expands to more than ``MAX_NODES`` values or ``MAX_NESTING``
    levels, or that refers to itself; iterative, memoised per node, so aliases cost nothing."""
    done: dict[int, tuple[int, int]] = {}  # id(node) -> (expanded values, expanded depth)
    pending: set[int] = set()  # nodes on the current path (their children are being visited)
    stack: list[tuple[Any, bool]] = [(root, False)]
    while stack:
        node, children_done = stack.pop()
        children = _child_nodes(node)
        if children_done:
            sizes = [done[id(c)] for c in children]
            values = 1 + sum(v for v, _ in sizes)
            depth = 1 + max((d for _, d in sizes), default=0)
            if values > MAX_NODES:
                raise YamlRefused(
                    f"the document expands to more than {MAX_NODES} values "
                    "(through aliases '*'); write it out or make it smaller",
                    node.start_mark,
                )
            if depth > MAX_NESTING:
                raise YamlRefused(
                    f"nested deeper than {MAX_NESTING} levels (through aliases '*')",
                    node.start_mark,
                )
            pending.discard(id(node))
            done[id(node)] = (values, depth)
        elif id(node) in pending:
            raise YamlRefused(
                "an anchor refers to itself (self-referencing '&' and '*')", node.start_mark
            )
        elif id(node) not in done:
            pending.add(id(node))
            stack.append((node, True))
            stack.extend((c, False) for c in children)


def _child_nodes(node: Any) -> list[Any]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def parse_yaml(text: str) -> Any:
    """``yaml.safe_load`` with the float fix and the limits of :class:`_Loader`.

    Raises ``yaml.YAMLError`` (a :class:`YamlRefused` for a limit or a duplicate key).
    """
    if len(text) > MAX_DOCUMENT_BYTES:
        raise YamlRefused(f"longer than {MAX_DOCUMENT_BYTES} characters")
    return yaml.load(text, Loader=_Loader)


def read_text(path: Path, what: str = "config file") -> str:
    """A UTF-8 text file of at most ``MAX_DOCUMENT_BYTES``; anything else is a ConfigError."""
    try:
        with Path(path).open("rb") as fh:
            data = fh.read(MAX_DOCUMENT_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if len(data) > MAX_DOCUMENT_BYTES:
        raise ConfigError(f"{path}: larger than {MAX_DOCUMENT_BYTES} bytes; is it a {what}?")
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise ConfigError(f"{path}: the file is UTF-16; save it as UTF-8")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
            "save it as UTF-8"
        ) from None


def shipped_names(kind: str) -> list[str]:
    """Names of the shipped configs of one kind (``substrates``, ``materials``, ...)."""
    folder = CONFIG_ROOT / kind
    return sorted(p.stem for p in folder.glob("*.yaml")) if folder.is_dir() else []


def read_yaml(path: Path) -> dict[str, Any]:
    """Read one YAML mapping; a missing file or broken YAML raises :class:`ConfigError`."""
    text = read_text(path)
    try:
        doc = parse_yaml(text)
    except YamlRefused as exc:
        mark = exc.problem_mark
        where = f" line {mark.line + 1}:" if mark and "line" not in exc.problem else ""
        raise ConfigError(f"{path}:{where} {exc.problem}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{path}: broken YAML{where}: {problem}") from None
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise ConfigError(
            f"{path}: the top level must be a mapping of fields, got {type(doc).__name__}"
        )
    return _plain(doc, str(path))


def _plain(value: Any, where: str) -> Any:
    """Plain JSON-like data: dates become strings; self-referencing anchors are refused."""
    try:
        return json.loads(json.dumps(value, default=str))
    except (ValueError, RecursionError):
        raise ConfigError(f"{where}: self-referencing YAML anchors are not supported") from None


def _reference_path(kind: str, name: str, base_dir: Path) -> Path:
    if name.endswith((".yaml", ".yml")) or os.sep in name or "/" in name:
        path = Path(name).expanduser()
        candidates = [path] if path.is_absolute() else [Path.cwd() / path, base_dir / path]
        for c in candidates:
            if c.is_file():
                return c
        raise ValueError(f"{kind[:-1] if kind.endswith('s') else kind} file not found: {name}")
    path = CONFIG_ROOT / kind / f"{name}.yaml"
    if not path.is_file():
        allowed = ", ".join(shipped_names(kind)) or "(none shipped)"
        singular = {"substrates": "substrate", "materials": "material"}.get(kind, kind)
        raise ValueError(
            f"unknown {singular} {name!r}; allowed: {allowed}, or a path to a .yaml file"
        )
    return path


def _load_reference(kind: str, name: str, info: ValidationInfo | None) -> dict[str, Any]:
    base_dir = Path(((info.context if info else None) or {}).get("base_dir", "."))
    path = _reference_path(kind, name, base_dir)
    try:
        doc = read_yaml(path)
    except ConfigError as exc:
        raise ValueError(str(exc)) from None
    wave = doc.get("waveform")
    if kind == "actuation" and isinstance(wave, dict) and isinstance(wave.get("file"), str):
        # a waveform file is relative to the actuation file that names it
        wave["file"] = str((path.parent / wave["file"]).resolve())
    return doc


def resolve_reference(kind: str, value: Any, info: ValidationInfo | None) -> Any:
    """A shipped name or a path becomes the referenced document; anything else passes through."""
    if isinstance(value, str):
        return _load_reference(kind, value, info)
    return value


@functools.lru_cache(maxsize=4)
def _materials_by_label(root: Path = CONFIG_ROOT) -> dict[int, str]:
    labels: dict[int, str] = {}
    for name in shipped_names("materials"):
        label = read_yaml(root / "materials" / f"{name}.yaml").get("label")
        if isinstance(label, int):
            labels[label] = name
    return labels


def resolve_material(value: Any, info: ValidationInfo | None) -> Any:
    """A stiffness label (int), a material name or path, or an inline mapping."""
    if isinstance(value, bool):
        return value
    if isinstance(value, int):
        labels = _materials_by_label()
        if value not in labels:
            allowed = ", ".join(str(k) for k in sorted(labels))
            raise ValueError(f"unknown stiffness label {value}; allowed labels: {allowed}")
        return _load_reference("materials", labels[value], info)
    return resolve_reference("materials", value, info)


# --------------------------------------------------------------------------- overrides
REFERENCE_KINDS = {
    "substrate": "substrates",
    "substrates": "substrates",
    "actuation": "actuation",
    "body": "body",
    "joints": "materials",
    "materials": "materials",
    "joint_sets": "materials",
}


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"actuation.omega_rad_s=12"`` -> ``(["actuation", "omega_rad_s"], 12)``; value is YAML."""
    if "=" not in text:
        raise ConfigError(f"--set {text!r}: expected key.path=value")
    key, raw = text.split("=", 1)
    path = key.strip().split(".")
    if not all(path):
        raise ConfigError(f"--set {text!r}: empty part in key path {key!r}")
    try:
        value = parse_yaml(raw) if raw.strip() else ""
    except YamlRefused as exc:
        raise ConfigError(f"--set {_short(text)}: {exc.problem}") from None
    except yaml.YAMLError:
        raise ConfigError(f"--set {_short(text)}: value {_short(raw)} is not valid YAML") from None
    return path, _plain(value, f"--set {text!r}")


def apply_overrides(doc: dict[str, Any], overrides: list[str], base_dir: Path) -> dict[str, Any]:
    """Apply dotted ``key.path=value`` overrides to a raw document (returns a new document).

    A path that goes through a reference (``substrate.normal.mu0`` where ``substrate`` is a
    name, ``joints.0.damping_N_m_s_per_rad`` where the joint is a label) first inlines the
    referenced file, so any field of a resolved config can be set.
    """
    doc = json.loads(json.dumps(doc))  # deep copy of plain YAML data
    for text in overrides:
        path, value = parse_override(text)
        node: Any = doc
        for part in path[:-1]:
            child = _get_child(node, part, text)
            kind = REFERENCE_KINDS.get(path[0])
            if kind and isinstance(child, (str, int)) and not isinstance(child, bool):
                child = _inline_reference(kind, child, base_dir, text)
            elif child is None:
                child = {}
            _set_child(node, part, child, text)
            node = child
        _set_child(node, path[-1], value, text)
    return doc


class _Context:
    """Stands in for pydantic's ValidationInfo when resolving outside validation."""

    def __init__(self, base_dir: Path) -> None:
        self.context = {"base_dir": str(base_dir)}


def _inline_reference(kind: str, ref: str | int, base_dir: Path, text: str) -> Any:
    info: Any = _Context(base_dir)
    try:
        return (
            resolve_material(ref, info)
            if kind == "materials"
            else resolve_reference(kind, ref, info)
        )
    except ValueError as exc:
        raise ConfigError(f"--set {text!r}: {exc}") from None


def _get_child(node: Any, part: str, text: str) -> Any:
    if isinstance(node, dict):
        return node.get(part)
    if isinstance(node, list):
        index = _index(node, part, text)
        return node[index]
    raise ConfigError(
        f"--set {text!r}: cannot descend into {part!r} (its parent is a {type(node).__name__})"
    )


def _set_child(node: Any, part: str, value: Any, text: str) -> None:
    if isinstance(node, dict):
        node[part] = value
    elif isinstance(node, list):
        node[_index(node, part, text)] = value
    else:
        raise ConfigError(f"--set {text!r}: cannot set {part!r} on a {type(node).__name__}")


def _index(node: list[Any], part: str, text: str) -> int:
    if not part.lstrip("-").isdigit() or not -len(node) <= int(part) < len(node):
        raise ConfigError(
            f"--set {text!r}: {part!r} is not an index of a list of {len(node)} items"
        )
    return int(part)


# --------------------------------------------------------------------------- loading
_BOUND_ERRORS = {"greater_than", "greater_than_equal", "less_than", "less_than_equal"}


def _field_bounds(root: type[BaseModel], loc: tuple[Any, ...]) -> str:
    """``"allowed: 0 < value <= 1000"`` for the constrained number field at ``loc`` ('' if none)."""
    import annotated_types as at

    classes: list[Any] = [root]  # the model class(es) the next part belongs to (several: a union)
    info = None
    for part in loc:
        if isinstance(part, int):
            continue  # a list index: same item type
        owner = [c for c in classes if part in c.model_fields]
        if not owner:
            # a union tag ('exp_plateau', 'trapezoid'): keep the member class it names
            classes = [
                c
                for c in classes
                if any(
                    f"'{part}'" in repr(c.model_fields[t].annotation)
                    for t in ("law", "shape")
                    if t in c.model_fields
                )
            ]
            if not classes:
                return ""
            continue
        info = owner[0].model_fields[part]
        classes = _model_classes(info.annotation)
    if info is None:
        return ""
    nested = [m for a in _walk_types(info.annotation) for m in getattr(a, "__metadata__", ())]
    metadata = (
        list(info.metadata) + nested + [x for m in nested for x in getattr(m, "metadata", ())]
    )
    lo = next((f"{m.gt:g} < " for m in metadata if isinstance(m, at.Gt)), None) or next(
        (f"{m.ge:g} <= " for m in metadata if isinstance(m, at.Ge)), ""
    )
    hi = next((f" < {m.lt:g}" for m in metadata if isinstance(m, at.Lt)), None) or next(
        (f" <= {m.le:g}" for m in metadata if isinstance(m, at.Le)), ""
    )
    return f"; allowed: {lo}value{hi}" if lo or hi else ""


def _model_classes(annotation: Any) -> list[type[BaseModel]]:
    return [a for a in _walk_types(annotation) if isinstance(a, type) and issubclass(a, BaseModel)]


def _walk_types(annotation: Any) -> list[Any]:
    import typing

    out = [annotation]
    for arg in typing.get_args(annotation):
        out.extend(_walk_types(arg))
    return out


def format_validation_error(
    exc: ValidationError, source: str, model: type[BaseModel] | None = None
) -> str:
    """Flatten a pydantic error to ``field.path: message; allowed: ... (got value)`` lines."""
    lines = []
    for err in exc.errors(include_url=False):
        loc = ".".join(_loc_part(p) for p in err["loc"] if not _is_union_tag(p)) or "(top level)"
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] in _BOUND_ERRORS and model is not None:
            # the range is a courtesy; never let it hide the error
            with contextlib.suppress(Exception):
                msg += _field_bounds(model, tuple(err["loc"]))
        got = err.get("input")
        shown = (
            ""
            if isinstance(got, (dict, list)) or err["type"] == "missing"
            else f" (got {_short(got)})"
        )
        lines.append(f"  {loc}: {msg}{shown}")
    head = f"invalid configuration {source}" if source else "invalid configuration"
    return head + ":\n" + "\n".join(dict.fromkeys(lines))


def _loc_part(part: Any) -> str:
    text = str(part)
    return text if text.isprintable() and text.strip() == text and text else repr(text)


def _is_union_tag(part: Any) -> bool:
    return isinstance(part, str) and part in {
        "constant",
        "linear",
        "exp_plateau",
        "table",
        "trapezoid",
        "sine",
    }


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def validate(
    model: type[Model], doc: dict[str, Any], source: str = "", base_dir: Path | None = None
) -> Any:
    """Validate a raw document; any problem becomes one :class:`ConfigError`."""
    try:
        return model.model_validate(doc, context={"base_dir": str(base_dir or Path.cwd())})
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, source, model)) from None
    except RecursionError:
        raise ConfigError(f"invalid configuration {source}: document nested too deeply") from None


def load_config(model: type[Model], path: str | Path, overrides: list[str] | None = None) -> Any:
    """Read a YAML file, apply ``--set`` overrides, resolve references and validate."""
    path = Path(path)
    doc = read_yaml(path)
    doc = apply_overrides(doc, overrides or [], path.parent)
    return validate(model, doc, source=f"({path})", base_dir=path.parent)


def config_hash(config: BaseModel) -> str:
    """Content hash (sha256, hex) of a resolved config, independent of key order."""
    text = json.dumps(config.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()
