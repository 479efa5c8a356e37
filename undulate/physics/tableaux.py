"""Butcher tableaux of the compiled integrator, read from scipy's solvers at import time.

The compiled integrator (:mod:`undulate.physics.integrator`) follows ``solve_ivp`` step for
step, so it takes its coefficients from the same place: the class attributes of
:class:`scipy.integrate.RK23`, :class:`~scipy.integrate.RK45` and
:class:`~scipy.integrate.DOP853` (``A``, ``B``, ``C``, ``E``, ``P``, ``n_stages``,
``error_estimator_order``; for DOP853 ``E3``, ``E5`` and the interpolant's ``A_EXTRA``,
``C_EXTRA`` and ``D``). Nothing is copied by hand, and the method order is read here once.

A tableau is stored in the form the core indexes it: ``a[s, j]`` and ``c[s]`` give stage ``s``
(``s >= 1``) from the stages ``j < s``. For the RK pairs these are scipy's arrays as they are;
DOP853's are extended to its 16 stages (12 of the step, the FSAL evaluation ``f(t + h, y_new)``
as stage 12 with weights ``b`` and node 1, and 3 of the interpolant), as in scipy's
``dop853_coefficients``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.integrate import DOP853, RK23, RK45


class Tableau(NamedTuple):
    """An explicit Runge-Kutta pair with its dense output (``S`` stages in ``a`` and ``c``).

    Attributes
    ----------
    a : (S, S) or (S, S - 1) stage weights, row ``s`` for stage ``s`` (row 0 unused).
    c : (S,) nodes.
    b : (n_stages,) weights of the propagated solution (local extrapolation).
    e : (n_stages + 1,) error weights over the stages and the FSAL evaluation
        (DOP853: the 5th-order estimate).
    e3 : (n_stages + 1,) DOP853's 3rd-order error weights; the RK pairs repeat ``e`` (unused).
    dense : dense-output matrix, RK: ``P`` (n_stages + 1, powers); DOP853: ``D`` (4, S).
    n_stages : stages of one step, without the FSAL evaluation.
    error_order : order of the error estimator (the step-size controller's exponent and the
        initial step depend on it).
    """

    a: np.ndarray
    c: np.ndarray
    b: np.ndarray
    e: np.ndarray
    e3: np.ndarray
    dense: np.ndarray
    n_stages: int
    error_order: int


def _f64(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64)


def _runge_kutta(solver: type[RK23] | type[RK45]) -> Tableau:
    """The tableau of one of scipy's ``RungeKutta`` pairs with a ``P`` interpolant."""
    return Tableau(
        a=_f64(solver.A),
        c=_f64(solver.C),
        b=_f64(solver.B),
        e=_f64(solver.E),
        e3=_f64(solver.E),
        dense=_f64(solver.P),
        n_stages=int(solver.n_stages),
        error_order=int(solver.error_estimator_order),
    )


def _dop853() -> Tableau:
    """DOP853's tableau extended by the FSAL stage and the interpolant's stages."""
    n_stages = int(DOP853.n_stages)
    extra = DOP853.A_EXTRA.shape[0]
    size = n_stages + 1 + extra
    a = np.zeros((size, size))
    a[:n_stages, :n_stages] = DOP853.A
    a[n_stages, :n_stages] = DOP853.B
    a[n_stages + 1 :, :] = DOP853.A_EXTRA
    return Tableau(
        a=a,
        c=_f64(np.concatenate([DOP853.C, [1.0], DOP853.C_EXTRA])),
        b=_f64(DOP853.B),
        e=_f64(DOP853.E5),
        e3=_f64(DOP853.E3),
        dense=_f64(DOP853.D),
        n_stages=n_stages,
        error_order=int(DOP853.error_estimator_order),
    )


TABLEAUX: dict[str, Tableau] = {
    "RK23": _runge_kutta(RK23),
    "RK45": _runge_kutta(RK45),
    "DOP853": _dop853(),
}
"""The compiled integrator's methods by scipy's names, in the order of their codes."""
