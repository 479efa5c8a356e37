"""Friction coefficient laws from constant-speed pulling tests (docs/model.md §5).

``mu`` per sample, averaged per speed; the ``constant``, ``linear`` and ``exp_plateau`` laws
fitted to the per-speed means, the best one by AIC. Each law's parameters, ``mu(v)``, bounds
and starts come from its definition in :mod:`undulate.friction_laws` (every law there
with fitted parameters is fitted here). Pure functions of arrays: no files, no printing.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from undulate.characterize.numerics import numerical_failures, r_squared
from undulate.characterize.reader import BenchData
from undulate.errors import DataError
from undulate.friction_laws import FITTED_LAWS, FRICTION_LAWS, parameters

LAWS: tuple[str, ...] = FITTED_LAWS
PARAMETERS: dict[str, tuple[str, ...]] = {
    name: FRICTION_LAWS[name].fitted_parameters for name in FITTED_LAWS
}


def law_mu(law: str, params: dict[str, float], speed_m_s: np.ndarray) -> np.ndarray:
    """``mu(v)`` of a fitted law (docs/model.md §5; the linear law unclipped)."""
    if law not in PARAMETERS:
        raise DataError(f"unknown friction law {law!r}; allowed: {', '.join(LAWS)}")
    formula = FRICTION_LAWS[law].formula
    assert formula is not None  # every fitted law has one
    return formula(params, np.asarray(speed_m_s, dtype=np.float64))


def _model(law: str) -> Callable[..., np.ndarray]:
    names = PARAMETERS[law]
    return lambda v, *p: law_mu(law, dict(zip(names, p)), v)


@dataclass(frozen=True)
class LawFit:
    """One law fitted to the per-speed means. ``fitted`` is False with a ``message`` if not.

    ``se`` are curve_fit's standard errors (covariance scaled by the residual variance); with
    few speeds they follow a t distribution with ``dof = n_speeds - n_params`` (e.g. 5 for an
    exp_plateau fit to 8 speeds: 95 % intervals are +-2.6 SE).
    """

    law: str
    fitted: bool
    params: dict[str, float] = field(default_factory=dict)
    se: dict[str, float] = field(default_factory=dict)
    rss: float = math.nan
    r2: float = math.nan
    aic: float = math.nan
    dof: int = 0
    message: str = ""

    @property
    def n_params(self) -> int:
        return len(PARAMETERS[self.law])


@dataclass(frozen=True)
class FrictionFit:
    """Friction coefficient against speed: samples, per-speed statistics, law fits, the choice.

    ``mu_std`` is the sample standard deviation per speed (NaN for a single sample). AIC is
    ``n ln(RSS/n) + 2p`` over the ``n`` per-speed means; ``best`` has the lowest AIC unless the
    law was forced (``forced``).
    """

    speed_m_s: np.ndarray
    mu: np.ndarray
    speeds_m_s: np.ndarray
    mu_mean: np.ndarray
    mu_std: np.ndarray
    counts: np.ndarray
    laws: dict[str, LawFit]
    best: str
    forced: bool
    notes: tuple[str, ...] = ()

    @property
    def best_fit(self) -> LawFit:
        return self.laws[self.best]

    def to_dict(self) -> dict[str, Any]:
        return {
            "per_speed": [
                {"speed_m_s": float(v), "mu_mean": float(mm), "mu_std": float(sd), "count": int(c)}
                for v, mm, sd, c in zip(self.speeds_m_s, self.mu_mean, self.mu_std, self.counts)
            ],
            "laws": {name: asdict(f) for name, f in self.laws.items()},
            "best": self.best,
            "forced": self.forced,
            "notes": list(self.notes),
        }


def _fit_law(law: str, v: np.ndarray, mu: np.ndarray) -> LawFit:
    """curve_fit with bounds (mu >= 0, v_c > 0) from several starts; failure is data."""
    from scipy.optimize import OptimizeWarning, curve_fit  # lazy: scipy, slow to import

    names = PARAMETERS[law]
    p = len(names)
    n = v.size
    if n <= p:
        return LawFit(law, False, message=f"needs at least {p + 1} speeds, the data has {n}")
    fit_starts = FRICTION_LAWS[law].fit_starts
    assert fit_starts is not None  # every fitted law has them
    lower_list, upper_list, starts = fit_starts(v, mu)
    bounds = (lower_list, upper_list)
    lower, upper = np.array(bounds[0]), np.array(bounds[1])
    best: tuple[float, np.ndarray, np.ndarray] | None = None
    message = ""
    for p0 in starts:
        x0 = np.clip(np.asarray(p0, dtype=np.float64), lower, upper)
        x0 = np.where(x0 <= lower, lower + 1e-9 * np.maximum(1.0, np.abs(lower)), x0)
        x0 = np.where(x0 >= upper, upper - 1e-9 * np.maximum(1.0, np.abs(upper)), x0)
        try:
            with warnings.catch_warnings(), np.errstate(all="ignore"):
                warnings.simplefilter("error", OptimizeWarning)
                warnings.simplefilter("error", RuntimeWarning)
                popt, pcov = curve_fit(_model(law), v, mu, p0=x0, bounds=bounds, maxfev=2000)
        except (
            RuntimeError,
            ValueError,
            OptimizeWarning,
            RuntimeWarning,
            FloatingPointError,
            np.linalg.LinAlgError,
        ) as exc:
            message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            continue
        with np.errstate(all="ignore"):
            rss = float(np.sum((mu - _model(law)(v, *popt)) ** 2))
        if not (np.all(np.isfinite(popt)) and math.isfinite(rss)):
            message = "non-finite parameters"
            continue
        if best is None or rss < best[0]:
            best = (rss, popt, pcov)
    if best is None:
        return LawFit(law, False, message=f"fit failed ({message})")
    rss, popt, pcov = best
    se = (
        np.sqrt(np.diag(pcov))
        if np.all(np.isfinite(np.diag(pcov))) and np.all(np.diag(pcov) >= 0)
        else None
    )
    if se is None or not np.all(np.isfinite(se)):
        return LawFit(
            law,
            False,
            message="parameters not identifiable from these speeds (singular covariance)",
        )
    r2 = r_squared(mu, mu - _model(law)(v, *popt))
    rss_floor = max(rss, n * 1e-24)  # a perfect fit must not give AIC = -inf
    aic = n * math.log(rss_floor / n) + 2 * p
    at_bound = [
        nm
        for nm, val, lo, hi in zip(names, popt, lower, upper)
        if nm != "mu0" and (val <= lo * (1 + 1e-6) or val >= hi * (1 - 1e-6))
    ]
    msg = f"{', '.join(at_bound)} at its bound" if at_bound else ""
    return LawFit(
        law,
        True,
        params={nm: float(val) for nm, val in zip(names, popt)},
        se={nm: float(s) for nm, s in zip(names, se)},
        rss=rss,
        r2=r2,
        aic=aic,
        dof=n - p,
        message=msg,
    )


def friction_samples(data: BenchData) -> np.ndarray:
    """``mu`` per sample: the ``mu`` column, or ``force_N / weight_N`` (checked: 0 <= mu <= 10)."""
    cols = data.columns
    if "mu" in cols:
        mu = cols["mu"]
        what = "mu"
    else:
        force, weight = cols["force_N"], cols["weight_N"]
        bad = ~(weight > 0)
        if bad.any():
            raise DataError(f"{data.path}: non-positive weight_N at line(s) {data.lines(bad)}")
        bad = force < 0
        if bad.any():
            raise DataError(
                f"{data.path}: negative force_N at line(s) {data.lines(bad)} (give the magnitude "
                "of the pulling force)"
            )
        with np.errstate(all="ignore"):
            mu = force / weight
        what = "force_N / weight_N"
    bad = mu < 0
    if bad.any():
        raise DataError(f"{data.path}: negative {what} at line(s) {data.lines(bad)}")
    bad = ~(mu <= 10.0)
    if bad.any():
        raise DataError(
            f"{data.path}: friction coefficient {what} above 10 at line(s) {data.lines(bad)}; "
            "check the units"
        )
    return mu


@numerical_failures("friction fit")
def fit_friction(speed_m_s: np.ndarray, mu: np.ndarray, *, law: str | None = None) -> FrictionFit:
    """Friction coefficient laws from constant-speed pulling tests (docs/model.md §5).

    Rows with the same ``speed_m_s`` value form one speed; each law is fitted (unweighted) to
    the per-speed means. ``law`` forces the choice; otherwise the lowest AIC wins (ties go to
    the law with fewer parameters).
    """
    v = np.asarray(speed_m_s, dtype=np.float64)
    m = np.asarray(mu, dtype=np.float64)
    if v.shape != m.shape or v.ndim != 1:
        raise DataError("speed and mu must be 1-D arrays of the same length")
    if law is not None and law not in LAWS:
        raise DataError(f"--law {law!r}: allowed: {', '.join(LAWS)}")
    if np.any(v < 0):
        raise DataError("negative speed_m_s: give the magnitude of the pulling speed")
    if np.any(m < 0):
        raise DataError("negative friction coefficient")
    speeds, inverse, counts = np.unique(v, return_inverse=True, return_counts=True)
    if speeds.size < 3:
        raise DataError(
            f"too few speeds for a friction fit: {speeds.size} distinct speed_m_s value(s), need "
            "at least 3"
        )
    sums = np.bincount(inverse, weights=m)
    means = sums / counts
    sq = np.bincount(inverse, weights=(m - means[inverse]) ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        stds = np.where(counts > 1, np.sqrt(sq / np.maximum(counts - 1, 1)), math.nan)
    fits = {name: _fit_law(name, speeds, means) for name in LAWS}
    if law is not None:
        if not fits[law].fitted:
            raise DataError(f"cannot fit the {law} law to this data: {fits[law].message}")
        best = law
    else:
        candidates = [f for f in fits.values() if f.fitted]
        if not candidates:
            raise DataError("no friction law could be fitted to this data")
        best = min(candidates, key=lambda f: (f.aic, f.n_params)).law
    notes = []
    for f in fits.values():
        if not f.fitted:
            notes.append(f"{f.law}: not fitted ({f.message})")
        elif f.message:
            notes.append(f"{f.law}: {f.message}")
    if speeds.max() > 5:
        notes.append(
            f"speeds up to {speeds.max():.3g} m/s: unusually fast; speed_m_s must be in m/s"
        )
    bf = fits[best]
    if best == "linear" and bf.params["mu0"] + bf.params["slope_s_per_m"] * speeds.max() < 0:
        notes.append(
            "the linear law goes below zero within the data; the simulator clips it at zero"
        )
    return FrictionFit(v, m, speeds, means, stds, counts, fits, best, law is not None, tuple(notes))


def _law_value(law: Any, speed: float) -> float | None:
    """``mu`` at ``speed`` of a validated config law; None for a law with no fit parameters."""
    if getattr(law, "law", None) in PARAMETERS:
        return float(law_mu(law.law, parameters(law), np.array([speed]))[0])
    return None
