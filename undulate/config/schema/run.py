"""What a run needs besides the body and its materials: protocol, solver, the pre-run cost
check, and the experiment (one simulation) that names its parts by reference."""

from __future__ import annotations

import math
from typing import Annotated, Any, ClassVar, Literal

from pydantic import (
    BeforeValidator,
    Field,
    SerializerFunctionWrapHandler,
    ValidationInfo,
    field_validator,
    model_serializer,
    model_validator,
)

from undulate.config.limits import (
    COST_REFUSAL_FACTOR,
    MAX_SAMPLES,
    MIN_ESTIMATE_PERIODS,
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
    """How long to run and what window to average (docs/parameters.md §6, run protocol).

    ``stop: fixed`` integrates ``n_periods``; ``stop: converged`` integrates period by period and
    stops after at least ``min_periods`` once the estimated remaining error of the window speed
    is inside the budget (:mod:`undulate.steady`), or unsettled after ``max_periods`` or
    ``max_time_s`` of simulated time, whichever comes first (never before ``min_periods``). In
    both modes a run is ``converged`` when that estimate is inside the budget ``max(steady_rtol
    |v|, steady_atol_mm_s)``. ``convergence_tol`` no longer decides it (docs/model.md §7).
    """

    stop_fields: ClassVar[tuple[str, ...]] = (
        "stop",
        "min_periods",
        "max_periods",
        "max_time_s",
        "jump_periods",
        "max_jumps",
        "settle_periods",
    )
    budget_fields: ClassVar[tuple[str, ...]] = ("steady_rtol", "steady_atol_mm_s")

    n_periods: int = Field(
        20, ge=2, le=100_000, description="drive periods to integrate (stop: fixed)"
    )
    n_avg: int = Field(5, ge=2, le=100_000, description="periods in the averaging window")
    samples_per_period: int = Field(100, ge=8, le=100_000, description="output samples per period")
    convergence_tol: float = Field(
        0.01,
        ge=1e-9,
        le=1.0,
        description="unused, kept so that configs that set it load and hash as before [-]",
    )
    stop: Literal["fixed", "converged"] = Field(
        "fixed", description="fixed: n_periods; converged: stop once inside the budget"
    )
    min_periods: int = Field(
        20,
        ge=MIN_ESTIMATE_PERIODS,
        le=100_000,
        description="stop: converged: periods integrated before the first check",
    )
    max_periods: int = Field(
        400,
        ge=MIN_ESTIMATE_PERIODS,
        le=100_000,
        description="stop: converged: periods after which an unsettled run stops",
    )
    max_time_s: float = Field(
        120.0,
        ge=0.1,
        le=1e6,
        description="stop: converged: simulated time after which an unsettled run stops [s]",
    )
    jump_periods: int = Field(
        12,
        ge=0,
        le=100_000,
        description=(
            "stop: converged: periods of a segment after which the run continues from the "
            "extrapolated periodic state (0: never extrapolate)"
        ),
    )
    max_jumps: int = Field(
        4,
        ge=0,
        le=10_000,
        description=(
            "stop: converged: extrapolations per run at most (a run with no periodic state to "
            "find integrates on plainly after them)"
        ),
    )
    settle_periods: int = Field(
        8,
        ge=MIN_ESTIMATE_PERIODS,
        le=100_000,
        description="stop: converged: periods after an extrapolation before the run is checked",
    )
    steady_rtol: float = Field(
        1e-4, ge=1e-9, le=1.0, description="budget on the window speed, relative [-]"
    )
    steady_atol_mm_s: float = Field(
        0.005, ge=1e-6, le=1e3, description="budget on the window speed, absolute [mm/s]"
    )

    @model_validator(mode="after")
    def _check_window(self) -> Protocol:
        if self.stop == "fixed":
            if self.n_avg > self.n_periods:
                raise ValueError(
                    f"n_avg ({self.n_avg}) must not exceed n_periods ({self.n_periods})"
                )
        else:
            if "n_periods" in self.model_fields_set:
                raise ValueError(
                    f"n_periods ({self.n_periods}) does nothing with stop: converged: set "
                    "protocol.stop=fixed to integrate n_periods, or bound the converged stop "
                    "with protocol.min_periods and protocol.max_periods"
                )
            if self.n_avg > self.min_periods:
                raise ValueError(
                    f"n_avg ({self.n_avg}) must not exceed min_periods ({self.min_periods})"
                )
            if self.n_avg > self.settle_periods:
                raise ValueError(
                    f"n_avg ({self.n_avg}) must not exceed settle_periods ({self.settle_periods}):"
                    " the averaging window must lie after the last extrapolation"
                )
            if 0 < self.jump_periods <= self.settle_periods:
                raise ValueError(
                    f"jump_periods ({self.jump_periods}) must exceed settle_periods "
                    f"({self.settle_periods}), or be 0: a run is checked between extrapolations"
                )
            if self.min_periods > self.max_periods:
                raise ValueError(
                    f"min_periods ({self.min_periods}) must not exceed max_periods "
                    f"({self.max_periods})"
                )
        if self.n_samples() > MAX_SAMPLES:
            what = "n_periods" if self.stop == "fixed" else "max_periods"
            raise ValueError(
                f"{what} x samples_per_period + 1 = {self.n_samples()} output samples per run; "
                f"at most {MAX_SAMPLES} are allowed (the trajectory is kept in memory): "
                f"lower protocol.{what} or protocol.samples_per_period"
            )
        return self

    @model_serializer(mode="wrap")
    def _leave_out_the_fixed_stop(self, handler: SerializerFunctionWrapHandler) -> Any:
        # stop: fixed does not write its stop fields (they do nothing) nor a budget at its
        # default, so that every resolved config, hash and stored run of a fixed run stays
        # what it was before the steady-state stop existed
        # (a dump without ``stop`` is a fixed run's); stop: converged does not write n_periods
        data = handler(self)
        if isinstance(data, dict) and self.stop == "fixed":
            for name in self.stop_fields:
                data.pop(name, None)
            for name in self.budget_fields:
                if getattr(self, name) == type(self).model_fields[name].default:
                    data.pop(name, None)
        elif isinstance(data, dict):
            data.pop("n_periods", None)
        return data

    def period_bound(self) -> int:
        """The most periods a run integrates (fixed: ``n_periods``; converged: ``max_periods``)."""
        return self.n_periods if self.stop == "fixed" else self.max_periods

    def periods_at_least(self) -> int:
        """The fewest periods a run integrates (``n_periods``; converged: ``min_periods``)."""
        return self.n_periods if self.stop == "fixed" else self.min_periods

    def max_periods_at(self, omega_rad_s: float) -> int:
        """The most periods a run at drive frequency ``omega_rad_s`` integrates: ``n_periods``
        (fixed), or the fewer of ``max_periods`` and the whole periods in ``max_time_s``, but
        never fewer than ``min_periods`` (converged)."""
        if self.stop == "fixed":
            return self.n_periods
        in_time = math.floor(self.max_time_s * omega_rad_s / (2.0 * math.pi) + 1e-9)
        return max(self.min_periods, min(self.max_periods, in_time))

    def n_samples(self) -> int:
        """Output samples of one run at most (both ends included)."""
        return self.period_bound() * self.samples_per_period + 1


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
    periods = protocol.periods_at_least()
    samples = periods * protocol.samples_per_period + 1
    work = RHS_EVALS_PER_PERIOD_MIN * periods + samples
    return float(work), work / WORK_PER_S_MAX


def check_run_cost(protocol: Protocol, solver: Solver) -> None:
    """Refuse a run that cannot finish within ``solver.max_wall_s`` by a factor of 100 or more.

    Pure arithmetic on validated integers and floats: it runs before any work or compilation.
    """
    work, wall_s = estimate_run_cost(protocol)
    periods = protocol.periods_at_least()
    if wall_s > COST_REFUSAL_FACTOR * solver.max_wall_s:
        raise ValueError(
            f"this run needs at least {work:.3g} right-hand-side evaluations and output samples "
            f"({periods} periods x {RHS_EVALS_PER_PERIOD_MIN} + "
            f"{periods * protocol.samples_per_period + 1} samples), at least {wall_s:.3g} s at "
            f"{WORK_PER_S_MAX:.0e} per second: over {COST_REFUSAL_FACTOR:g}x solver.max_wall_s "
            f"({solver.max_wall_s:g} s); raise solver.max_wall_s or lower protocol."
            f"{'n_periods' if protocol.stop == 'fixed' else 'min_periods'} "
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
