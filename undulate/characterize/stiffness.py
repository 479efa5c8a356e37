"""Equivalent bending stiffness of a joint specimen from a cantilever test (docs/model.md §4).

Force against tip deflection, least squares through the origin ``F = c v``; the equivalent
bending stiffness is ``k = c l^2 / 3``. A pure function of arrays: no files, no printing.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from undulate.characterize.numerics import numerical_failures, positive_option, r_squared
from undulate.config.limits import MAX_SPECIMENS
from undulate.errors import DataError


@dataclass(frozen=True)
class SpecimenStiffness:
    specimen: str
    n_points: int
    stiffness_N_m_per_rad: float
    stiffness_se_N_m_per_rad: float
    r2: float


@dataclass(frozen=True)
class StiffnessFit:
    """Cantilever fit ``F = c v`` (through the origin); ``k = c l^2 / 3``.

    ``slope_se`` is the regression standard error with ``n - 1`` degrees of freedom; ``r2`` is
    taken about the mean force (it can be low when the loads span a narrow range). With a
    ``specimen`` column each specimen is also fitted alone; the main fit uses every point.
    """

    length_m: float
    n_points: int
    slope_N_per_m: float
    slope_se_N_per_m: float
    stiffness_N_m_per_rad: float
    stiffness_se_N_m_per_rad: float
    r2: float
    specimens: tuple[SpecimenStiffness, ...] = ()
    specimen_spread_N_m_per_rad: float = math.nan
    notes: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _through_origin(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least-squares slope through the origin, its standard error and R^2."""
    sxx = float(np.sum(x * x))
    if not sxx > 0:
        raise DataError("deflections too small to fit (sum of squares is zero)")
    c = float(np.sum(x * y)) / sxx
    resid = y - c * x
    n = x.size
    se = math.sqrt(float(np.sum(resid**2)) / (n - 1) / sxx) if n > 1 else math.nan
    return c, se, r_squared(y, resid)


@numerical_failures("stiffness fit")
def fit_stiffness(
    force_N: np.ndarray,
    deflection_m: np.ndarray,
    *,
    length_m: float,
    specimen: np.ndarray | None = None,
    lines: Callable[[np.ndarray], str] | None = None,
) -> StiffnessFit:
    """Equivalent bending stiffness from a cantilever test (docs/model.md §4).

    Parameters
    ----------
    force_N, deflection_m : (n,) arrays
        Force at the free end and the deflection there, one row per sample.
    length_m : float
        Specimen (free) length ``l``.
    specimen : (n,) array of str, optional
        Specimen or repeat label; each label is also fitted on its own.
    lines : callable, optional
        Maps a boolean mask to file line numbers, for error messages.
    """
    length_m = positive_option("--length", length_m)
    f = np.asarray(force_N, dtype=np.float64)
    v = np.asarray(deflection_m, dtype=np.float64)
    where = lines or (
        lambda mask: ", ".join(str(int(i) + 1) for i in np.flatnonzero(mask)[:5]) + " (rows)"
    )
    if f.shape != v.shape or f.ndim != 1:
        raise DataError("force and deflection must be 1-D arrays of the same length")
    if f.size < 3:
        raise DataError(f"too few points for a stiffness fit: {f.size}, need at least 3")
    bad = ~(v > 0)
    if bad.any():
        raise DataError(
            f"non-positive deflection_m at line(s) {where(bad)}: deflections must be > 0 "
            "(measured from the unloaded position, in metres)"
        )
    if np.unique(v).size < 2:
        raise DataError(
            "too few distinct deflections for a stiffness fit: need at least 2 load levels"
        )
    c, c_se, r2 = _through_origin(v, f)
    if not c > 0:
        raise DataError(f"the force does not increase with deflection (fitted slope {c:.3g} N/m)")
    scale = length_m**2 / 3.0
    notes: list[str] = []
    specimens: list[SpecimenStiffness] = []
    spread = math.nan
    if specimen is not None:
        rows: dict[str, list[int]] = {}  # each specimen's rows, in file order (one pass)
        for i, label in enumerate(np.asarray(specimen, dtype=str).tolist()):
            rows.setdefault(label, []).append(i)
        if len(rows) > MAX_SPECIMENS:
            raise DataError(
                f"{len(rows)} specimens; at most {MAX_SPECIMENS} are fitted (is the specimen "
                "column a specimen label?)"
            )
        for label, where_rows in rows.items():
            sel = np.asarray(where_rows)
            if sel.size < 2 or np.unique(v[sel]).size < 2:
                notes.append(f"specimen {label!r}: fewer than 2 load levels, not fitted on its own")
                continue
            cs, cs_se, r2s = _through_origin(v[sel], f[sel])
            specimens.append(
                SpecimenStiffness(label, int(sel.size), cs * scale, cs_se * scale, r2s)
            )
        if len(specimens) >= 2:
            ks = np.array([s.stiffness_N_m_per_rad for s in specimens])
            spread = float(np.std(ks, ddof=1))
            notes.append(
                f"specimen-to-specimen spread {spread:.2g} N m/rad "
                f"({100 * spread / (c * scale):.1f} %); "
                "the standard error of k does not include it"
            )
    if math.isfinite(r2) and r2 < 0.95:
        notes.append(f"R^2 = {r2:.3f}: force-deflection is far from linear; check the data")
    if v.max() > 0.5:
        notes.append("deflections above 0.5 m: deflection_m must be in metres")
    return StiffnessFit(
        length_m=length_m,
        n_points=int(f.size),
        slope_N_per_m=c,
        slope_se_N_per_m=c_se,
        stiffness_N_m_per_rad=c * scale,
        stiffness_se_N_m_per_rad=c_se * scale,
        r2=r2,
        specimens=tuple(specimens),
        specimen_spread_N_m_per_rad=spread,
        notes=tuple(notes),
    )
