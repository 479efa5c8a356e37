"""One definition per friction law: the registry that assemble, metrics, characterize and the
tests derive from (the same pattern as :mod:`undulate.waveforms`).

A law (docs/model.md §5) is, in one entry of :data:`FRICTION_LAWS`:

- its config model (units and bounds; a class of :mod:`undulate.config.schema.friction`, where
  every YAML model lives, so that the config package imports no numpy),
- its code in the packed parameter vector (:data:`undulate.physics.layout.LAW_CODES`) and the
  fields it fills in a ``FRICTION`` block (:attr:`FrictionLawDef.fields`),
- ``formula``: its ``mu(v)`` as a numpy function of its parameters (what ``characterize``
  fits); the simulator uses it held at or above zero (:func:`mu`), which
  ``tests/unit/test_friction_laws.py`` compares with the compiled kernel for every law,
- its largest value over a range of speeds (:attr:`FrictionLawDef.maximum`, the Froude number's
  ``mu_n,max``),
- the parameters ``undulate characterize`` fits, with their bounds and starts (none for a law
  that is not fitted, such as ``table``),
- the kernel branch that evaluates it (``kernel``:
  :func:`undulate.physics.friction.friction_coefficient`, keyed by the same code; an unknown
  code gives NaN there).

Adding a law: its model in ``config/schema/friction.py`` (and in the ``FrictionLaw`` union
there), its code in ``physics/layout.LAW_CODES``, its branch in ``physics/friction.py`` and its
entry here; the registry test fails until all agree.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from undulate import config as cfg
from undulate.config.schema.friction import MU_BOUNDS, SLOPE_BOUNDS_S_PER_M, V_C_BOUNDS_M_S
from undulate.physics import layout as L

Bounds = tuple[list[float], list[float], list[list[float]]]  # lower, upper, starts


@dataclass(frozen=True)
class FrictionLawDef:
    """The definition of one friction law (see the module docstring).

    The contract of a law, which every entry of :data:`FRICTION_LAWS` keeps and
    ``tests/unit/test_friction_laws.py`` checks for every entry:

    1. ``law`` is its tag: the key of its entry, the ``law`` literal of ``model`` and a key of
       ``physics/layout.LAW_CODES`` (one code per law), and ``model`` is a member of the
       ``FrictionLaw`` union of ``config/schema/friction.py``.
    2. ``model`` is a pydantic model of :mod:`undulate.config.schema.friction` whose fields
       carry their units and bounds; the law itself imports no config into the kernel.
    3. ``fields(law)`` gives the ``FRICTION`` block's fields for the kernel, as float64 values
       or arrays; ``code`` is added by :func:`kernel_fields`.
    4. The kernel branch of ``code`` (``kernel``) and :func:`mu` agree at every speed
       ``v >= 0`` (``rtol`` 1e-12): ``mu`` is ``formula`` held at or above zero, or, without a
       formula, the law's own numpy evaluation.
    5. ``maximum(law, v_max)`` bounds ``mu`` over ``0 <= v <= v_max`` and is reached where
       the law reaches its maximum (the Froude number's ``mu_n,max``).
    6. A fitted law names its ``fitted_parameters`` (fields of ``model``) and gives
       ``fit_starts(v, mu)``: bounds and starts that validate as a config; a law without them
       is not fitted by ``undulate characterize``.
    7. The law has examples in ``tests/unit/test_friction_laws.py`` (``EXAMPLES``).
    """

    law: str
    model: type[cfg.Model]
    fields: Callable[[Any], dict[str, Any]]
    formula: Callable[[Mapping[str, float], np.ndarray], np.ndarray] | None
    maximum: Callable[[Any, float], float]
    fitted_parameters: tuple[str, ...] = ()
    fit_starts: Callable[[np.ndarray, np.ndarray], Bounds] | None = None
    kernel: str = "undulate.physics.friction.friction_coefficient"

    @property
    def code(self) -> float:
        return L.LAW_CODES[self.law]


def _inside(x: list[float], lower: list[float], upper: list[float]) -> list[float]:
    return [float(np.clip(xi, lo, hi)) for xi, lo, hi in zip(x, lower, upper)]


# ------------------------------------------------------------------ constant
def _constant_formula(params: Mapping[str, float], v: np.ndarray) -> np.ndarray:
    return np.full_like(v, params["mu0"])


def _constant_starts(v: np.ndarray, mu: np.ndarray) -> Bounds:
    lower, upper = [MU_BOUNDS[0]], [MU_BOUNDS[1]]
    return lower, upper, [_inside([float(mu.mean())], lower, upper)]


# ------------------------------------------------------------------ linear
def _linear_formula(params: Mapping[str, float], v: np.ndarray) -> np.ndarray:
    return params["mu0"] + params["slope_s_per_m"] * v


def _linear_starts(v: np.ndarray, mu: np.ndarray) -> Bounds:
    lower = [MU_BOUNDS[0], SLOPE_BOUNDS_S_PER_M[0]]
    upper = [MU_BOUNDS[1], SLOPE_BOUNDS_S_PER_M[1]]
    vmin, vmax = float(v.min()), float(v.max())
    lo_mu, hi_mu = float(mu[np.argmin(v)]), float(mu[np.argmax(v)])
    slope = (hi_mu - lo_mu) / (vmax - vmin) if vmax > vmin else 0.0
    return lower, upper, [_inside([lo_mu - slope * vmin, slope], lower, upper)]


# ------------------------------------------------------------------ exp_plateau
def _exp_formula(params: Mapping[str, float], v: np.ndarray) -> np.ndarray:
    with np.errstate(under="ignore"):
        return params["mu_inf"] - (params["mu_inf"] - params["mu0"]) * np.exp(
            -v / params["v_c_m_s"]
        )


def _exp_starts(v: np.ndarray, mu: np.ndarray) -> Bounds:
    """``v_c`` is bounded to 1e-3 of the slowest and 100 times the fastest speed (within its
    config bounds), and started from six values across the speeds."""
    vmax = float(v.max())
    vpos = v[v > 0]
    vmin = float(vpos.min()) if vpos.size else vmax
    vc_lo, vc_hi = max(1e-3 * vmin, V_C_BOUNDS_M_S[0]), min(V_C_BOUNDS_M_S[1], 100.0 * vmax)
    lower, upper = [MU_BOUNDS[0], MU_BOUNDS[0], vc_lo], [MU_BOUNDS[1], MU_BOUNDS[1], vc_hi]
    lo_mu, hi_mu = float(mu[np.argmin(v)]), float(mu[np.argmax(v)])
    guesses = np.geomspace(max(0.2 * vmin, vc_lo), min(2.0 * vmax, vc_hi), 6) if vmax > 0 else [1.0]
    starts = [[*_inside([lo_mu, hi_mu], lower[:2], upper[:2]), float(g)] for g in guesses]
    return lower, upper, starts


# ------------------------------------------------------------------ table
def _table_interpolator(law: Any) -> Any:
    from scipy.interpolate import PchipInterpolator  # lazy: scipy, slow to import

    return PchipInterpolator(
        np.asarray(law.speed_m_s, dtype=float), np.asarray(law.mu, dtype=float)
    )


def _table_fields(law: Any) -> dict[str, Any]:
    x = np.asarray(law.speed_m_s, dtype=np.float64)
    y = np.asarray(law.mu, dtype=np.float64)
    return {"x": x, "y": y, "d": _table_interpolator(law).derivative()(x)}


# ------------------------------------------------------------------ the registry
FRICTION_LAWS: dict[str, FrictionLawDef] = {
    "constant": FrictionLawDef(
        "constant",
        cfg.ConstantLaw,
        fields=lambda law: {"a": law.mu0},
        formula=_constant_formula,
        maximum=lambda law, v_max: law.mu0,
        fitted_parameters=("mu0",),
        fit_starts=_constant_starts,
    ),
    "linear": FrictionLawDef(
        "linear",
        cfg.LinearLaw,
        fields=lambda law: {"a": law.mu0, "b": law.slope_s_per_m},
        formula=_linear_formula,
        maximum=lambda law, v_max: max(law.mu0, law.mu0 + law.slope_s_per_m * v_max, 0.0),
        fitted_parameters=("mu0", "slope_s_per_m"),
        fit_starts=_linear_starts,
    ),
    "exp_plateau": FrictionLawDef(
        "exp_plateau",
        cfg.ExpPlateauLaw,
        fields=lambda law: {"a": law.mu0, "b": law.mu_inf, "c": law.v_c_m_s},
        formula=_exp_formula,
        maximum=lambda law, v_max: max(law.mu0, law.mu_inf),
        fitted_parameters=("mu0", "mu_inf", "v_c_m_s"),
        fit_starts=_exp_starts,
    ),
    "table": FrictionLawDef(
        "table",
        cfg.TableLaw,
        fields=_table_fields,
        formula=None,  # not a formula of parameters: PCHIP through the data (see mu)
        maximum=lambda law, v_max: max(law.mu),  # PCHIP never overshoots its data
    ),
}
"""Every friction law by its ``law`` tag."""

FITTED_LAWS: tuple[str, ...] = tuple(n for n, d in FRICTION_LAWS.items() if d.fitted_parameters)
"""The laws ``undulate characterize`` fits, in the order it reports them."""


def definition(law: Any) -> FrictionLawDef:
    """The definition of a friction-law config object."""
    return FRICTION_LAWS[law.law]


def kernel_fields(law: Any) -> dict[str, Any]:
    """The ``FRICTION`` block fields of a law, its code included."""
    d = definition(law)
    return {"code": d.code, **d.fields(law)}


def parameters(law: Any) -> dict[str, float]:
    """The fitted parameters of a law config object by name (empty for a law with none)."""
    return {name: getattr(law, name) for name in definition(law).fitted_parameters}


def mu(law: Any, speed_m_s: Any) -> np.ndarray:
    """The friction coefficient the simulator uses at speeds ``v >= 0`` [m/s]: the formula held
    at or above zero; a table law held constant outside its data."""
    v = np.asarray(speed_m_s, dtype=np.float64)
    d = definition(law)
    if d.formula is None:
        x = np.asarray(law.speed_m_s, dtype=np.float64)
        return np.maximum(_table_interpolator(law)(np.clip(v, x[0], x[-1])), 0.0)
    return np.maximum(d.formula(parameters(law), v), 0.0)


def mu_max(law: Any, speed_max_m_s: float = 0.0) -> float:
    """The largest ``mu`` of a law over speeds ``0 <= v <= speed_max_m_s`` (docs/model.md §7)."""
    return definition(law).maximum(law, speed_max_m_s)
