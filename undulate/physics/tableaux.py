"""Butcher tableaux of the compiled integrator: scipy's coefficients, in one data file.

The compiled integrator (:mod:`undulate.physics.integrator`) follows ``solve_ivp`` step for
step, so its coefficients are scipy's: :func:`from_scipy` reads the class attributes of
:class:`scipy.integrate.RK23`, :class:`~scipy.integrate.RK45` and
:class:`~scipy.integrate.DOP853` (``A``, ``B``, ``C``, ``E``, ``P``, ``n_stages``,
``error_estimator_order``; for DOP853 ``E3``, ``E5`` and the interpolant's ``A_EXTRA``,
``C_EXTRA`` and ``D``). Importing ``scipy.integrate`` takes about 0.6 s and 40 MB, paid by every
run and sweep worker, so runs read the same numbers from ``tableaux.json`` (``repr`` floats,
which JSON reads back exactly), written by ``python -m undulate.physics.tableaux``;
``tests/unit/test_integrator.py`` checks that the integrator's arrays are scipy's, bit for bit.

A tableau is stored in the form the core indexes it: ``a[s, j]`` and ``c[s]`` give stage ``s``
(``s >= 1``) from the stages ``j < s``. For the RK pairs these are scipy's arrays as they are;
DOP853's are extended to its 16 stages (12 of the step, the FSAL evaluation ``f(t + h, y_new)``
as stage 12 with weights ``b`` and node 1, and 3 of the interpolant), as in scipy's
``dop853_coefficients``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

DATA_FILE = Path(__file__).with_name("tableaux.json")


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


def _f64(x: Any) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64)


def _runge_kutta(solver: Any) -> Tableau:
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


def _dop853(solver: Any) -> Tableau:
    """DOP853's tableau extended by the FSAL stage and the interpolant's stages."""
    n_stages = int(solver.n_stages)
    size = n_stages + 1 + solver.A_EXTRA.shape[0]
    a = np.zeros((size, size))
    a[:n_stages, :n_stages] = solver.A
    a[n_stages, :n_stages] = solver.B
    a[n_stages + 1 :, :] = solver.A_EXTRA
    return Tableau(
        a=a,
        c=_f64(np.concatenate([solver.C, [1.0], solver.C_EXTRA])),
        b=_f64(solver.B),
        e=_f64(solver.E5),
        e3=_f64(solver.E3),
        dense=_f64(solver.D),
        n_stages=n_stages,
        error_order=int(solver.error_estimator_order),
    )


def from_scipy() -> dict[str, Tableau]:
    """The tableaux read from scipy's solver classes (imports ``scipy.integrate``)."""
    from scipy.integrate import DOP853, RK23, RK45  # lazy: scipy, slow to import

    return {"RK23": _runge_kutta(RK23), "RK45": _runge_kutta(RK45), "DOP853": _dop853(DOP853)}


def load(path: Path = DATA_FILE) -> dict[str, Tableau]:
    """The tableaux of the data file, by method name in the order of their codes."""
    raw = json.loads(path.read_text())
    return {
        name: Tableau(
            **{f: _f64(v) for f, v in fields.items() if f not in ("n_stages", "error_order")},
            n_stages=int(fields["n_stages"]),
            error_order=int(fields["error_order"]),
        )
        for name, fields in raw["methods"].items()
    }


def write(path: Path = DATA_FILE) -> None:
    """Write the data file from scipy (``python -m undulate.physics.tableaux``)."""
    import scipy  # lazy: scipy, slow to import

    methods = {
        name: {f: v.tolist() if isinstance(v, np.ndarray) else v for f, v in tab._asdict().items()}
        for name, tab in from_scipy().items()
    }
    doc = {"source": f"scipy {scipy.__version__}, undulate.physics.tableaux.from_scipy()"}
    path.write_text(json.dumps({**doc, "methods": methods}, indent=1) + "\n")


if __name__ == "__main__":  # before reading the file, which may be missing or stale
    write()

TABLEAUX: dict[str, Tableau] = load()
"""The compiled integrator's methods by scipy's names, in the order of their codes."""
