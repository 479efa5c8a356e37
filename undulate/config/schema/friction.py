"""Friction laws (``mu(v)``, one model per law) and the substrate that pairs two of them.

A substrate gives anisotropic, speed-dependent dry friction (docs/model.md §5): one law across
the link (``normal``) and one along it (``tangential``).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from undulate.config.schema.base import Model, Provenance, SafeName, Tag

# bounds of the law parameters, shared with the fits of undulate.friction_laws
MU_BOUNDS = (0.0, 10.0)
SLOPE_BOUNDS_S_PER_M = (-1e3, 1e3)
V_C_BOUNDS_M_S = (1e-9, 100.0)

Mu = Annotated[
    float, Field(ge=MU_BOUNDS[0], le=MU_BOUNDS[1], description="friction coefficient [-]")
]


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
    slope_s_per_m: float = Field(
        ge=SLOPE_BOUNDS_S_PER_M[0], le=SLOPE_BOUNDS_S_PER_M[1], description="d mu / d v [s/m]"
    )
    source: Tag = "estimated"
    uncertainty: dict[str, float] | None = None


class ExpPlateauLaw(Model):
    """``mu(v) = mu_inf - (mu_inf - mu0) exp(-v / v_c)``."""

    law: Literal["exp_plateau"]
    mu0: Mu
    mu_inf: Mu
    v_c_m_s: float = Field(
        ge=V_C_BOUNDS_M_S[0], le=V_C_BOUNDS_M_S[1], description="characteristic speed [m/s]"
    )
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


# Every friction law: its numpy mu(v), maximum, kernel packing and fit are defined beside it in
# undulate.friction_laws (this package imports no numpy).
FrictionLaw = Annotated[
    ConstantLaw | LinearLaw | ExpPlateauLaw | TableLaw, Field(discriminator="law")
]
LAW_MODELS = (ConstantLaw, LinearLaw, ExpPlateauLaw, TableLaw)


class Substrate(Model):
    """A substrate: anisotropic, speed-dependent dry friction (docs/model.md §5)."""

    name: SafeName
    description: str = ""
    normal: FrictionLaw
    tangential: FrictionLaw
    eps_m2_s2: float = Field(1e-3, ge=1e-12, le=1.0, description="sign regularisation [(m/s)^2]")
    eps_source: Tag = "published"
    provenance: Provenance = Provenance()
