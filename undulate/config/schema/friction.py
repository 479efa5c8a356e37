"""Friction laws (``mu(v)``, one model per law) and the substrate that pairs two of them.

A substrate gives anisotropic, speed-dependent dry friction (docs/model.md §5): one law across
the link (``normal``) and one along it (``tangential``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any, ClassVar, Literal, get_args

import numpy as np
from pydantic import Field, model_validator

from undulate.config.schema.base import Model, Provenance, Tag

Mu = Annotated[float, Field(ge=0.0, le=10.0, description="friction coefficient [-]")]
MU_BOUNDS = (0.0, 10.0)  # the bounds of Mu, also the bounds of a fitted friction coefficient


class FrictionLawBase(Model):
    """What every friction law is, in one place per law (the subclasses below).

    A law holds its config fields (with units and bounds), ``formula`` (its ``mu(v)`` as a
    numpy function of its parameters, the model ``characterize`` fits), ``mu_at`` (what the
    simulator evaluates: the formula held at or above zero), ``maximum`` (for the Froude
    number) and ``kernel_fields`` (its block of the packed parameter vector; the block's law
    code comes from ``undulate.physics.layout.LAW_CODES`` under the law's name, and the compiled
    evaluation is the branch of that code in ``undulate.physics.friction``). A law with
    ``fitted_parameters`` is fitted by ``undulate characterize`` from the starts and bounds of
    ``fit_starts``. The registry :data:`FRICTION_LAWS` and the union :data:`FrictionLaw` list
    every law; tests/unit/test_friction_laws.py checks that the compiled and numpy evaluations
    agree for each of them.
    """

    law: str
    source: Tag = "estimated"
    uncertainty: dict[str, float] | None = None

    fitted_parameters: ClassVar[tuple[str, ...]] = ()  # () = not fitted by characterize

    @classmethod
    def formula(cls, params: Mapping[str, float], speed_m_s: np.ndarray) -> np.ndarray:
        """``mu(v)`` of the parameters ``params`` (by field name) at speeds >= 0 [m/s]."""
        raise NotImplementedError

    @classmethod
    def fit_starts(
        cls, v: np.ndarray, mu: np.ndarray
    ) -> tuple[list[float], list[float], list[list[float]]]:
        """Lower and upper bounds of ``fitted_parameters`` and the starts of a fit to the
        per-speed means ``mu`` at speeds ``v`` (in the order of ``fitted_parameters``)."""
        raise NotImplementedError

    def parameters(self) -> dict[str, float]:
        return {name: getattr(self, name) for name in self.fitted_parameters}

    def mu_at(self, speed_m_s: Any) -> np.ndarray:
        """The friction coefficient the simulator uses at speeds ``v >= 0`` [m/s]."""
        v = np.asarray(speed_m_s, dtype=np.float64)
        return np.maximum(self.formula(self.parameters(), v), 0.0)

    def maximum(self, speed_max_m_s: float = 0.0) -> float:
        """The largest ``mu`` over speeds ``0 <= v <= speed_max_m_s``."""
        raise NotImplementedError

    def kernel_fields(self) -> dict[str, Any]:
        """Fields of the law's kernel block (``undulate.physics.layout.FRICTION``), but the code."""
        raise NotImplementedError


def _inside(x: list[float], lower: list[float], upper: list[float]) -> list[float]:
    return [float(np.clip(xi, lo, hi)) for xi, lo, hi in zip(x, lower, upper)]


class ConstantLaw(FrictionLawBase):
    """``mu(v) = mu0``."""

    law: Literal["constant"]
    mu0: Mu

    fitted_parameters: ClassVar[tuple[str, ...]] = ("mu0",)

    @classmethod
    def formula(cls, params: Mapping[str, float], speed_m_s: np.ndarray) -> np.ndarray:
        return np.full_like(np.asarray(speed_m_s, dtype=np.float64), params["mu0"])

    @classmethod
    def fit_starts(
        cls, v: np.ndarray, mu: np.ndarray
    ) -> tuple[list[float], list[float], list[list[float]]]:
        lower, upper = [MU_BOUNDS[0]], [MU_BOUNDS[1]]
        return lower, upper, [_inside([float(mu.mean())], lower, upper)]

    def maximum(self, speed_max_m_s: float = 0.0) -> float:
        return self.mu0

    def kernel_fields(self) -> dict[str, Any]:
        return {"a": self.mu0}


SLOPE_BOUNDS = (-1e3, 1e3)


class LinearLaw(FrictionLawBase):
    """``mu(v) = mu0 + slope v`` (clipped at zero), v in m/s."""

    law: Literal["linear"]
    mu0: Mu
    slope_s_per_m: float = Field(
        ge=SLOPE_BOUNDS[0], le=SLOPE_BOUNDS[1], description="d mu / d v [s/m]"
    )

    fitted_parameters: ClassVar[tuple[str, ...]] = ("mu0", "slope_s_per_m")

    @classmethod
    def formula(cls, params: Mapping[str, float], speed_m_s: np.ndarray) -> np.ndarray:
        return params["mu0"] + params["slope_s_per_m"] * np.asarray(speed_m_s, dtype=np.float64)

    @classmethod
    def fit_starts(
        cls, v: np.ndarray, mu: np.ndarray
    ) -> tuple[list[float], list[float], list[list[float]]]:
        lower, upper = [MU_BOUNDS[0], SLOPE_BOUNDS[0]], [MU_BOUNDS[1], SLOPE_BOUNDS[1]]
        vmin, vmax = float(v.min()), float(v.max())
        lo_mu, hi_mu = float(mu[np.argmin(v)]), float(mu[np.argmax(v)])
        slope = (hi_mu - lo_mu) / (vmax - vmin) if vmax > vmin else 0.0
        return lower, upper, [_inside([lo_mu - slope * vmin, slope], lower, upper)]

    def maximum(self, speed_max_m_s: float = 0.0) -> float:
        return max(self.mu0, self.mu0 + self.slope_s_per_m * speed_max_m_s, 0.0)

    def kernel_fields(self) -> dict[str, Any]:
        return {"a": self.mu0, "b": self.slope_s_per_m}


V_C_BOUNDS = (1e-9, 100.0)


class ExpPlateauLaw(FrictionLawBase):
    """``mu(v) = mu_inf - (mu_inf - mu0) exp(-v / v_c)``."""

    law: Literal["exp_plateau"]
    mu0: Mu
    mu_inf: Mu
    v_c_m_s: float = Field(
        ge=V_C_BOUNDS[0], le=V_C_BOUNDS[1], description="characteristic speed [m/s]"
    )

    fitted_parameters: ClassVar[tuple[str, ...]] = ("mu0", "mu_inf", "v_c_m_s")

    @classmethod
    def formula(cls, params: Mapping[str, float], speed_m_s: np.ndarray) -> np.ndarray:
        v = np.asarray(speed_m_s, dtype=np.float64)
        with np.errstate(under="ignore"):
            return params["mu_inf"] - (params["mu_inf"] - params["mu0"]) * np.exp(
                -v / params["v_c_m_s"]
            )

    @classmethod
    def fit_starts(
        cls, v: np.ndarray, mu: np.ndarray
    ) -> tuple[list[float], list[float], list[list[float]]]:
        """``v_c`` is bounded to 1e-3 of the slowest and 100 times the fastest speed (within
        its config bounds), and started from six values across the speeds."""
        vmax = float(v.max())
        vpos = v[v > 0]
        vmin = float(vpos.min()) if vpos.size else vmax
        vc_lo, vc_hi = max(1e-3 * vmin, V_C_BOUNDS[0]), min(V_C_BOUNDS[1], 100.0 * vmax)
        lower, upper = [MU_BOUNDS[0], MU_BOUNDS[0], vc_lo], [MU_BOUNDS[1], MU_BOUNDS[1], vc_hi]
        lo_mu, hi_mu = float(mu[np.argmin(v)]), float(mu[np.argmax(v)])
        guesses = (
            np.geomspace(max(0.2 * vmin, vc_lo), min(2.0 * vmax, vc_hi), 6) if vmax > 0 else [1.0]
        )
        starts = [[*_inside([lo_mu, hi_mu], lower[:2], upper[:2]), float(g)] for g in guesses]
        return lower, upper, starts

    def maximum(self, speed_max_m_s: float = 0.0) -> float:
        return max(self.mu0, self.mu_inf)

    def kernel_fields(self) -> dict[str, Any]:
        return {"a": self.mu0, "b": self.mu_inf, "c": self.v_c_m_s}


class TableLaw(FrictionLawBase):
    """PCHIP interpolation of measured ``(speed, mu)`` points, held constant outside the data."""

    law: Literal["table"]
    speed_m_s: list[Annotated[float, Field(ge=0.0, le=100.0)]] = Field(
        min_length=2, max_length=1000
    )
    mu: list[Mu] = Field(min_length=2, max_length=1000)
    source: Tag = "measured"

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

    def _interpolator(self) -> Any:
        from scipy.interpolate import PchipInterpolator

        return PchipInterpolator(np.asarray(self.speed_m_s), np.asarray(self.mu))

    def mu_at(self, speed_m_s: Any) -> np.ndarray:
        x = np.asarray(self.speed_m_s, dtype=np.float64)
        v = np.clip(np.asarray(speed_m_s, dtype=np.float64), x[0], x[-1])
        return np.maximum(self._interpolator()(v), 0.0)

    def maximum(self, speed_max_m_s: float = 0.0) -> float:
        return max(self.mu)  # PCHIP never overshoots its data

    def kernel_fields(self) -> dict[str, Any]:
        x = np.asarray(self.speed_m_s, dtype=np.float64)
        y = np.asarray(self.mu, dtype=np.float64)
        return {"x": x, "y": y, "d": self._interpolator().derivative()(x)}


FrictionLaw = Annotated[
    ConstantLaw | LinearLaw | ExpPlateauLaw | TableLaw, Field(discriminator="law")
]
# every law by name, in the order of the union
FRICTION_LAWS: dict[str, type[FrictionLawBase]] = {
    get_args(cls.model_fields["law"].annotation)[0]: cls
    for cls in get_args(get_args(FrictionLaw)[0])
}
FITTED_LAWS: tuple[str, ...] = tuple(n for n, c in FRICTION_LAWS.items() if c.fitted_parameters)


class Substrate(Model):
    """A substrate: anisotropic, speed-dependent dry friction (docs/model.md §5)."""

    name: str = Field(min_length=1)
    description: str = ""
    normal: FrictionLaw
    tangential: FrictionLaw
    eps_m2_s2: float = Field(1e-3, ge=1e-12, le=1.0, description="sign regularisation [(m/s)^2]")
    eps_source: Tag = "published"
    provenance: Provenance = Provenance()
