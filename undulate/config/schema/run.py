"""What a run needs besides the body and its materials: protocol, solver, the pre-run cost
check, and the experiment (one simulation) that names its parts by reference."""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal

from pydantic import BeforeValidator, Field, ValidationInfo, field_validator, model_validator

from undulate.config.limits import (
    COST_REFUSAL_FACTOR,
    MAX_SAMPLES,
    RHS_EVALS_PER_PERIOD_MIN,
    WORK_PER_S_MAX,
)
from undulate.config.resolution import (
    DEFAULT_PARAMETER_SET,
    check_parameter_set,
    resolve_material,
    resolve_reference,
)
from undulate.config.schema.actuation import Actuation
from undulate.config.schema.base import Model, Provenance
from undulate.config.schema.body import Body
from undulate.config.schema.friction import Substrate
from undulate.config.schema.material import Material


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
# ... or, for a joint, a stiffness label
MaterialRef = Annotated[Material, BeforeValidator(resolve_material)]


class RunSettings(Model):
    """What every experiment shares: drive, body, gravity, protocol, solver.

    ``parameter_set`` (first, so that the references below see it) chooses where shipped names
    resolve: ``paper-estimate`` (the shipped configs) or a set under
    ``configs/parameter_sets/``. It is not part of the dump, so it leaves the config hash of
    paper-estimate experiments unchanged: the resolved values it selects are in the dump.
    """

    parameter_set: str = Field(
        DEFAULT_PARAMETER_SET,
        exclude=True,
        description="named parameter set: paper-estimate or one under configs/parameter_sets/",
    )
    actuation: ActuationRef
    body: BodyRef
    gravity_m_s2: float = Field(9.81, ge=0.01, le=100.0, description="[m/s^2]")
    protocol: Protocol = Protocol()
    solver: Solver = Field(Solver(), validate_default=True)
    provenance: Provenance = Provenance()  # tags of gravity, protocol and solver values

    @field_validator("parameter_set")
    @classmethod
    def _check_parameter_set(cls, name: str) -> str:
        return check_parameter_set(name)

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
