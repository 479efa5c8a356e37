"""The head servo's drive: waveform shapes (one model per shape) and the actuation around them."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationInfo, model_validator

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
