"""What the data determine about a fit's parameters: standard errors and correlations from the
Jacobian at the optimum (null directions included), the grid and the 95 % interval of a
profile likelihood, and the identifiability label of each parameter.

Positions are unit coordinates ``u`` in [0, 1] per parameter, as in :mod:`undulate.calibration.fit`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from undulate.calibration.problem import Problem

# Delta chi^2 of a 95 % profile-likelihood interval for one parameter (chi^2 quantile, 1 dof)
PROFILE_THRESHOLD = 3.841458820694124
# a profile that rises by less than this fraction of the threshold anywhere within the bounds
# is flat: the parameter is structurally non-identifiable
FLAT_FRACTION = 1e-3
# relative singular value below which a direction of the Jacobian is a null direction
NULL_RTOL = 1e-7

IDENTIFIABLE = "identifiable"
PRACTICAL = "practically non-identifiable"
STRUCTURAL = "structurally non-identifiable"


@dataclass
class Uncertainty:
    standard_errors: list[float]
    correlations: list[list[float]]
    null_directions: list[list[float]]
    singular_values: list[float]


def uncertainty(problem: Problem, values: np.ndarray, jac_unit: np.ndarray) -> Uncertainty:
    """Standard errors and correlations from the Jacobian at the optimum (residuals are in
    standard deviations, so the covariance is ``(J^T J)^-1`` with J in parameter units).

    A null direction of J (relative singular value below ``NULL_RTOL``) leaves every
    parameter with weight in it undetermined: its standard error is infinite, and the
    correlations are the limit of a vanishing ridge, so parameters that trade off exactly
    (entering only as a product) come out perfectly correlated."""
    scale = np.array([p.d_value_d_unit(float(v)) for p, v in zip(problem.parameters, values)])
    jac = jac_unit / scale
    if jac.size == 0:
        return Uncertainty([], [], [], [])
    _, s, vt = np.linalg.svd(jac, full_matrices=True)
    k = jac.shape[1]
    sv = np.zeros(k)
    sv[: len(s)] = s
    smax = float(sv.max()) if sv.size else 0.0
    null = sv <= NULL_RTOL * smax if smax > 0 else np.ones(k, bool)
    v = vt.T
    inv = np.where(null, 0.0, 1.0 / np.where(null, 1.0, sv) ** 2)
    cov = (v * inv) @ v.T
    weight_null = (v[:, null] ** 2).sum(axis=1)
    se = [
        math.inf if weight_null[i] > 1e-12 else float(math.sqrt(max(cov[i, i], 0.0)))
        for i in range(k)
    ]
    # correlations: the ridge limit (null directions dominate where present)
    ridge = (NULL_RTOL * smax) ** 2 * 1e-6 if smax > 0 else 1.0
    reg = (v / (sv**2 + ridge)) @ v.T
    d = np.sqrt(np.diag(reg))
    corr = reg / np.outer(d, d)
    np.fill_diagonal(corr, 1.0)
    return Uncertainty(
        standard_errors=se,
        correlations=[[float(x) for x in row] for row in np.clip(corr, -1.0, 1.0)],
        null_directions=[[float(x) for x in v[:, j]] for j in np.flatnonzero(null)],
        singular_values=[float(x) for x in sv],
    )


@dataclass
class Profile:
    name: str
    values: list[float]
    chi2: list[float]
    lower: float | None  # None: the threshold is not crossed below the optimum
    upper: float | None
    label: str
    units: list[list[float]] = field(default_factory=list)  # the full unit vector per point


def profile_grid(
    best: float, se_unit: float, n_points: int, multiples: Sequence[float] = (2.0, 4.0)
) -> list[float]:
    """Unit positions of one profile: ``n_points`` across the bounds, plus ``multiples`` of
    the standard error either side of the optimum (where it is finite), so that the 95 %
    crossing (at 1.96 SE for a quadratic profile) is bracketed closely."""
    xs = set(np.linspace(0.0, 1.0, n_points).tolist())
    if math.isfinite(se_unit) and se_unit > 0:
        for k in multiples:
            for x in (best - k * se_unit, best + k * se_unit):
                if 0.0 < x < 1.0:
                    xs.add(float(x))
    xs.discard(best)
    return sorted(xs)


def _crossing(xs: list[float], d: list[float], start: int, step: int) -> float | None:
    j = start
    while 0 <= j + step < len(xs):
        a, b = d[j], d[j + step]
        if b >= PROFILE_THRESHOLD:
            t = min(max((PROFILE_THRESHOLD - a) / (b - a), 0.0), 1.0) if b != a else 0.0
            return xs[j] + t * (xs[j + step] - xs[j])
        j += step
    return None


def label_profile(
    xs_unit: list[float], chi2: list[float], best_unit: float, chi2_min: float
) -> tuple[float | None, float | None, str]:
    """Profile interval (unit coordinates) and the identifiability label:
    identifiable (the 95 % threshold is crossed on both sides within the bounds),
    practically non-identifiable (not crossed on one side or both, yet not flat),
    structurally non-identifiable (flat: never rises by ``FLAT_FRACTION`` of the threshold)."""
    floor = min(*chi2, chi2_min)
    d = [c - floor for c in chi2]
    if max(d) < FLAT_FRACTION * PROFILE_THRESHOLD:
        return None, None, STRUCTURAL
    # walk out from the profile's lowest point (the optimum, unless the profile found a lower
    # chi^2 than the fit: then the fit is refitted from there, see refit_from_profiles)
    k = min(range(len(xs_unit)), key=lambda j: (d[j], abs(xs_unit[j] - best_unit)))
    lower, upper = _crossing(xs_unit, d, k, -1), _crossing(xs_unit, d, k, +1)
    label = IDENTIFIABLE if lower is not None and upper is not None else PRACTICAL
    return lower, upper, label
