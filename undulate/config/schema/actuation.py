"""The head servo's drive: waveform shapes (one model per shape) and the actuation around them."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    Field,
    SerializerFunctionWrapHandler,
    ValidationInfo,
    model_serializer,
    model_validator,
)

from undulate.config.limits import MIN_WAVE_SPAN_RAD, OMEGA_MAX_RAD_S, OMEGA_MIN_RAD_S
from undulate.config.resolution import read_waveform_csv
from undulate.config.schema.base import Model, Provenance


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
            phase, angle = read_waveform_csv(path)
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


class SquareWave(Model):
    """A near-step command ``w(s) = tanh(beta sin s) / tanh(beta)`` with a large sharpness.

    The trapezoid's formula at ``beta >= 5``: a true square wave has a jump that no right-hand
    side can follow, this one switches within a phase of about ``2 / beta`` rad, smooth (all
    derivatives finite), so a rate-limited servo commanded with it gives a differentiable
    right-hand side. Only for a physical servo (``servo.model`` ``rate_limited`` or ``motor``):
    the ideal servo would have to turn at ``A omega beta / tanh(beta)`` (docs/model.md §3).
    """

    shape: Literal["square"]
    beta: float = Field(25.0, ge=5.0, le=1000.0, description="sharpness [-]")


WAVE_MODELS = (TrapezoidWave, SineWave, TableWave, SquareWave)
"""Every waveform shape's config model; :mod:`undulate.waveforms` defines each one's packing and
numpy evaluation, and a test checks the two name the same shapes."""

Waveform = Annotated[
    TrapezoidWave | SineWave | TableWave | SquareWave, Field(discriminator="shape")
]


class IdealServo(Model):
    """The head angle follows the command exactly, whatever torque and rate that takes."""

    model: Literal["ideal"]


class RateLimitedServo(Model):
    """A position servo with a first-order loop and a slew-rate limit (docs/model.md §3.1):
    ``phi' = r tanh((phi_cmd - phi) / (T r))``, ``T`` the time constant, ``r`` the maximum rate.
    Any torque is available."""

    model: Literal["rate_limited"]
    time_constant_s: float = Field(
        ge=1e-6, le=10.0, description="first-order time constant T of the position loop [s]"
    )
    max_rate_rad_s: float = Field(ge=1e-3, le=1e5, description="maximum slew rate r [rad/s]")


class MotorServo(Model):
    """The driven angle is a degree of freedom, driven by a PD loop whose torque is limited by
    the DC-motor envelope ``|tau| <= stall (1 - |phi'| / no_load)`` (0 beyond the no-load rate),
    with an optional reflected rotor inertia (docs/model.md §3.1)."""

    model: Literal["motor"]
    kp_N_m_per_rad: float = Field(ge=1e-6, le=1e6, description="proportional gain [N m/rad]")
    kd_N_m_s_per_rad: float = Field(0.0, ge=0.0, le=1e3, description="derivative gain [N m s/rad]")
    stall_torque_N_m: float = Field(ge=1e-6, le=1e4, description="stall torque [N m]")
    no_load_rate_rad_s: float = Field(ge=1e-3, le=1e5, description="no-load rate [rad/s]")
    rotor_inertia_kg_m2: float = Field(
        0.0, ge=0.0, le=1.0, description="rotor inertia reflected to the output [kg m^2]"
    )


Servo = Annotated[IdealServo | RateLimitedServo | MotorServo, Field(discriminator="model")]


class Actuation(Model):
    """Head servo: ``phi(t) = A w(omega t)`` (docs/model.md §3)."""

    mode: Literal["absolute", "relative"] = "absolute"
    amplitude_rad: float = Field(ge=-math.pi / 2, le=math.pi / 2, description="A [rad]")
    omega_rad_s: float = Field(
        ge=OMEGA_MIN_RAD_S, le=OMEGA_MAX_RAD_S, description="drive angular frequency [rad/s]"
    )
    waveform: Waveform = TrapezoidWave(shape="trapezoid", beta=3.0)
    servo: Servo = IdealServo(model="ideal")
    provenance: Provenance = Provenance()

    @model_validator(mode="after")
    def _square_needs_a_physical_servo(self) -> Actuation:
        if self.waveform.shape == "square" and self.servo.model == "ideal":
            raise ValueError(
                "waveform.shape: 'square' needs a physical servo (servo.model rate_limited or "
                "motor): the ideal servo would follow its switch at an unbounded rate"
            )
        return self

    @model_serializer(mode="wrap")
    def _leave_out_the_ideal_servo(self, handler: SerializerFunctionWrapHandler) -> Any:
        # the default servo is not written, so that every resolved config, hash and stored row
        # of an ideal run stays what it was before servo models existed
        data = handler(self)
        if isinstance(data, dict) and self.servo.model == "ideal":
            data.pop("servo", None)
        return data
