"""A compiled adaptive Runge-Kutta integrator around the kernel (the ``compiled`` integrator).

The numerical core follows ``scipy.integrate.solve_ivp`` step for step, so that ``rtol`` and
``atol`` mean the same thing on both paths and the two agree to well within the tolerance:

* methods ``RK23`` (Bogacki-Shampine 3(2)), ``RK45`` (Dormand-Prince 5(4)) and ``DOP853``
  (Dormand-Prince 8(5,3)) with scipy's own coefficients (:mod:`undulate.physics.tableaux`),
  local extrapolation and FSAL;
* error norm ``sqrt(mean((err / (atol + rtol max(|y|, |y_new|)))^2))`` (DOP853: scipy's blend
  of its 5th- and 3rd-order estimates), step accepted when it is below 1;
* step-size controller ``h *= min(10, 0.9 norm^(-1/(q+1)))`` on acceptance (no growth right
  after a rejection), ``h *= max(0.2, 0.9 norm^(-1/(q+1)))`` on rejection, ``q`` the order of
  the error estimator; a step below ``10 ulp(t)`` is an underflow;
* scipy's initial step (``select_initial_step``, Hairer, Norsett & Wanner II.4);
* samples at the requested times from each method's dense output, as ``t_eval`` does (the
  last sample is the state at ``t_eval[-1]``, where the integration ends exactly).

One step is made of small jitted pieces: :func:`_stages` (the trial step), :func:`_error_norm`,
:func:`_step_factor` (the controller) and, in :func:`_step`, the loop of trial steps until one
is accepted; then :func:`_samples` builds the dense output (:func:`_dense_coefficients`) when a
sample falls inside the step and evaluates it (:func:`_interpolate`). :func:`_advance` only
carries the state and the counters from step to step. The pieces that call the kernel (but
:func:`_stage`) are inlined (``inline="always"``), so that numba optimises the kernel's code into
``_stage``, ``_start`` and ``_advance`` only, as before the split: every separately compiled
caller of the kernel optimises it again (the split without inlining doubled the integrator's
compile time).

The kernel is called directly (:func:`undulate.physics.rhs.rhs_into`, no function objects),
so each jitted function has one signature and loads from numba's cache. Numba cannot read the
clock, so :func:`integrate_compiled` runs the core in chunks of ``STEPS_PER_CALL`` steps and
checks the wall-time limit between chunks; the whole integrator state (``t``, ``y``, ``f``,
step size, counters) is carried across chunks, so chunking does not change the result.
Failures are status codes of the core that the wrapper turns into
:class:`undulate.errors.IntegrationError`.

Numba's cache key is the source file of each cached function only, so a cached integrator
could keep an inlined copy of an edited kernel; :mod:`undulate.physics` therefore puts the cache
in a folder named by a hash of all physics sources (unless ``NUMBA_CACHE_DIR`` is set).
The tableaux are frozen into the cache as constants too (a regenerated ``tableaux.json`` does
not rename the folder). ``tests/unit/test_integrator.py`` checks that the integrator runs the
current kernel and scipy's current coefficients.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from undulate.errors import IntegrationError
from undulate.physics.rhs import rhs_into, state_size, work_size_for_parameters
from undulate.physics.tableaux import TABLEAUX, Tableau

METHODS = {name: code for code, name in enumerate(TABLEAUX)}
"""Method names of the compiled path and their codes in the core."""

STEPS_PER_CALL = 2000
"""Step attempts per jitted call between two wall-clock checks (about 10-40 ms)."""

# status codes of the core
RUNNING, FINISHED, TOO_SMALL_STEP, NON_FINITE, TOO_MANY_STEPS = 0, 1, -1, -2, -3
# layout of the carried scalar state
S_T, S_H, S_NFEV, S_STEPS, S_ACCEPTED, S_REJECTED, S_NEXT = range(7)
N_STATE = 7

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
EPS = float(np.finfo(float).eps)

# the tableaux as globals: numba freezes them into the compiled code
_RK23, _RK45, _DOP853 = TABLEAUX["RK23"], TABLEAUX["RK45"], TABLEAUX["DOP853"]
_CODE_RK23, _CODE_DOP853 = METHODS["RK23"], METHODS["DOP853"]


@njit(cache=True)
def _tableau(code: int) -> Tableau:
    """The tableau of method ``code`` (:data:`METHODS`)."""
    if code == _CODE_RK23:
        return _RK23
    if code == _CODE_DOP853:
        return _DOP853
    return _RK45


@njit(cache=True)
def _all_finite(x: np.ndarray) -> bool:
    # an explicit loop: numba compiles it without allocating, unlike all(<generator>)
    for i in range(x.shape[0]):  # noqa: SIM110
        if not math.isfinite(x[i]):
            return False
    return True


# --------------------------------------------------------------------------- start
@njit(cache=True, inline="always")
def _initial_step(
    p: np.ndarray,
    t0: float,
    y: np.ndarray,
    f: np.ndarray,
    interval: float,
    error_order: int,
    rtol: float,
    atol: float,
    work: np.ndarray,
) -> float:
    """scipy's ``select_initial_step`` (Hairer, Norsett & Wanner II.4; one evaluation of the
    right-hand side); NaN if that evaluation is not finite."""
    n = y.shape[0]
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol + abs(y[i]) * rtol
        d0 += (y[i] / sc) ** 2
        d1 += (f[i] / sc) ** 2
    d0 = math.sqrt(d0 / n)
    d1 = math.sqrt(d1 / n)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    y1 = np.empty(n)
    f1 = np.empty(n)
    for i in range(n):
        y1[i] = y[i] + h0 * f[i]
    rhs_into(t0 + h0, y1, p, f1, work)
    d2 = 0.0
    for i in range(n):
        d2 += ((f1[i] - f[i]) / (atol + abs(y[i]) * rtol)) ** 2
    d2 = math.sqrt(d2 / n) / h0
    if not math.isfinite(d2):
        return math.nan
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (error_order + 1.0))
    return min(100.0 * h0, h1, interval)


@njit(cache=True)
def _start(
    code: int,
    p: np.ndarray,
    t_eval: np.ndarray,
    y: np.ndarray,
    f: np.ndarray,
    state: np.ndarray,
    ys: np.ndarray,
    rtol: float,
    atol: float,
) -> int:
    """Evaluate ``f(t0, y0)``, store the sample at ``t0`` and select the initial step (two
    evaluations in all). Fills ``f`` and ``state``; returns a status."""
    n = y.shape[0]
    t0 = t_eval[0]
    t_bound = t_eval[t_eval.shape[0] - 1]
    work = np.empty(work_size_for_parameters(p))
    rhs_into(t0, y, p, f, work)
    state[S_T] = t0
    state[S_NFEV] = 1.0
    state[S_STEPS] = 0.0
    state[S_ACCEPTED] = 0.0
    state[S_REJECTED] = 0.0
    state[S_NEXT] = 1.0
    state[S_H] = 0.0
    for i in range(n):
        ys[0, i] = y[i]
    if not (_all_finite(y) and _all_finite(f)):
        return NON_FINITE
    interval = t_bound - t0
    if interval == 0.0:
        return FINISHED
    h = _initial_step(p, t0, y, f, interval, _tableau(code).error_order, rtol, atol, work)
    state[S_NFEV] = 2.0
    if math.isnan(h):
        return NON_FINITE
    state[S_H] = h
    return RUNNING


# --------------------------------------------------------------------------- one step
@njit(cache=True)
def _stage(
    p: np.ndarray,
    t: float,
    y: np.ndarray,
    h: float,
    a: np.ndarray,
    c: np.ndarray,
    s: int,
    k: np.ndarray,
    ytmp: np.ndarray,
    work: np.ndarray,
) -> None:
    """Stage ``s``: ``k[s] = f(t + c_s h, y + h sum_{j<s} a_sj k[j])``."""
    n = y.shape[0]
    for i in range(n):
        ytmp[i] = y[i]
    for j in range(s):
        w = h * a[s, j]
        if w != 0.0:
            for i in range(n):
                ytmp[i] += w * k[j, i]
    rhs_into(t + c[s] * h, ytmp, p, k[s], work)


@njit(cache=True, inline="always")
def _stages(
    p: np.ndarray,
    t: float,
    y: np.ndarray,
    f: np.ndarray,
    t_new: float,
    h: float,
    tab: Tableau,
    k: np.ndarray,
    ytmp: np.ndarray,
    ynew: np.ndarray,
    work: np.ndarray,
) -> None:
    """A trial step from ``(t, y)`` with ``f = f(t, y)`` (FSAL): the stages ``k[0 ..
    n_stages - 1]``, ``ynew = y + h sum_j b_j k[j]`` and ``k[n_stages] = f(t_new, ynew)``."""
    n = y.shape[0]
    for i in range(n):
        k[0, i] = f[i]
    for s in range(1, tab.n_stages):
        _stage(p, t, y, h, tab.a, tab.c, s, k, ytmp, work)
    for i in range(n):
        ynew[i] = y[i]
    for j in range(tab.n_stages):
        w = h * tab.b[j]
        if w != 0.0:
            for i in range(n):
                ynew[i] += w * k[j, i]
    rhs_into(t_new, ynew, p, k[tab.n_stages], work)


@njit(cache=True)
def _error_norm(
    y: np.ndarray,
    ynew: np.ndarray,
    k: np.ndarray,
    h: float,
    tab: Tableau,
    dop853: bool,
    rtol: float,
    atol: float,
) -> float:
    """scipy's ``_estimate_error_norm``: the RMS of ``h sum_j e_j k[j]`` in units of
    ``atol + rtol max(|y|, |y_new|)``; DOP853 blends its 5th- and 3rd-order estimates."""
    n = y.shape[0]
    n_weights = tab.e.shape[0]
    if not dop853:
        acc = 0.0
        for i in range(n):
            sc = atol + max(abs(y[i]), abs(ynew[i])) * rtol
            s1 = 0.0
            for j in range(n_weights):
                s1 += tab.e[j] * k[j, i]
            acc += (h * s1 / sc) ** 2
        return math.sqrt(acc / n)
    err5 = 0.0
    err3 = 0.0
    for i in range(n):
        sc = atol + max(abs(y[i]), abs(ynew[i])) * rtol
        s5 = 0.0
        s3 = 0.0
        for j in range(n_weights):
            s5 += tab.e[j] * k[j, i]
            s3 += tab.e3[j] * k[j, i]
        err5 += (s5 / sc) ** 2
        err3 += (s3 / sc) ** 2
    if err5 == 0.0 and err3 == 0.0:
        return 0.0
    return abs(h) * err5 / math.sqrt((err5 + 0.01 * err3) * n)


@njit(cache=True)
def _step_factor(error_norm: float, finite: bool, retry: bool, exponent: float) -> float:
    """The step-size controller: the factor on ``h`` after a trial step. Accepted
    (``error_norm < 1``): ``min(10, 0.9 norm^exponent)``, at most 1 on a ``retry`` after a
    rejection; rejected: ``max(0.2, 0.9 norm^exponent)``; not finite: 0.2."""
    if finite and error_norm < 1.0:
        if error_norm == 0.0:
            factor = MAX_FACTOR
        else:
            factor = min(MAX_FACTOR, SAFETY * error_norm**exponent)
        if retry:
            factor = min(1.0, factor)
        return factor
    if finite:
        return max(MIN_FACTOR, SAFETY * error_norm**exponent)
    return MIN_FACTOR  # a trial step left the finite numbers: shrink as hard as allowed


@njit(cache=True, inline="always")
def _step(
    p: np.ndarray,
    t: float,
    y: np.ndarray,
    f: np.ndarray,
    h_abs: float,
    t_bound: float,
    tab: Tableau,
    dop853: bool,
    rtol: float,
    atol: float,
    max_tries: int,
    k: np.ndarray,
    ytmp: np.ndarray,
    ynew: np.ndarray,
    work: np.ndarray,
) -> tuple[int, float, float, float, int]:
    """Trial steps from ``t`` with step ``h_abs``, shrunk by the controller, until one is
    accepted or ``max_tries`` have been made; a step below ``10 ulp(t)`` is an underflow.

    Returns ``(status, t_new, h, h_abs, tries)``: ``RUNNING`` with the accepted step ``t ->
    t_new = t + h`` (its stages in ``k``, its end state in ``ynew``) and the next step size
    ``h_abs``, or a failure status. Every try but an accepted last one was rejected.
    """
    exponent = -1.0 / (tab.error_order + 1.0)
    min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
    h_abs = max(h_abs, min_step)
    non_finite = False
    tries = 0
    while True:
        if h_abs < min_step:
            return (NON_FINITE if non_finite else TOO_SMALL_STEP), t, 0.0, h_abs, tries
        t_new = min(t + h_abs, t_bound)
        h = t_new - t
        h_abs = abs(h)
        _stages(p, t, y, f, t_new, h, tab, k, ytmp, ynew, work)
        tries += 1
        error_norm = _error_norm(y, ynew, k, h, tab, dop853, rtol, atol)
        finite = math.isfinite(error_norm) and _all_finite(ynew) and _all_finite(k[tab.n_stages])
        h_abs *= _step_factor(error_norm, finite, tries > 1, exponent)
        if finite and error_norm < 1.0:
            return RUNNING, t_new, h, h_abs, tries
        non_finite = not finite
        if tries >= max_tries:
            return TOO_MANY_STEPS, t_new, h, h_abs, tries


# --------------------------------------------------------------------------- dense output
@njit(cache=True, inline="always")
def _dense_coefficients(
    p: np.ndarray,
    t: float,
    y: np.ndarray,
    ynew: np.ndarray,
    h: float,
    tab: Tableau,
    dop853: bool,
    k: np.ndarray,
    dense: np.ndarray,
    ytmp: np.ndarray,
    work: np.ndarray,
) -> int:
    """Fill ``dense`` with the interpolant of the accepted step ``t -> t + h`` (RK: ``h k P``;
    DOP853: its 3 extra stages, then ``dy``, the Hermite terms and ``h D k``, as scipy's
    ``_dense_output_impl``). Returns the extra evaluations of the right-hand side."""
    n = y.shape[0]
    n_stages = tab.n_stages
    if not dop853:
        for r in range(tab.dense.shape[1]):
            for i in range(n):
                acc = 0.0
                for j in range(n_stages + 1):
                    acc += k[j, i] * tab.dense[j, r]
                dense[r, i] = h * acc
        return 0
    for s in range(n_stages + 1, tab.c.shape[0]):
        _stage(p, t, y, h, tab.a, tab.c, s, k, ytmp, work)
    for i in range(n):
        dy = ynew[i] - y[i]
        dense[0, i] = dy
        dense[1, i] = h * k[0, i] - dy
        dense[2, i] = 2.0 * dy - h * (k[n_stages, i] + k[0, i])
    for r in range(tab.dense.shape[0]):
        for i in range(n):
            acc = 0.0
            for j in range(tab.dense.shape[1]):
                acc += tab.dense[r, j] * k[j, i]
            dense[3 + r, i] = h * acc
    return tab.c.shape[0] - n_stages - 1


@njit(cache=True)
def _n_dense(tab: Tableau, dop853: bool) -> int:
    """Rows of the interpolant of one step (RK: the powers of ``P``; DOP853: 7)."""
    return 3 + tab.dense.shape[0] if dop853 else tab.dense.shape[1]


@njit(cache=True)
def _interpolate(
    y: np.ndarray, dense: np.ndarray, n_dense: int, x: float, dop853: bool, out: np.ndarray
) -> None:
    """``out = y(t + x h)`` from the step's ``n_dense`` interpolant rows, ``0 < x < 1`` (RK: a
    polynomial in ``x``; DOP853: nested in ``x`` and ``1 - x``)."""
    n = y.shape[0]
    for i in range(n):
        v = 0.0
        if dop853:
            for r in range(n_dense):
                v += dense[n_dense - 1 - r, i]
                v *= x if r % 2 == 0 else 1.0 - x
        else:
            for r in range(n_dense - 1, -1, -1):
                v = (v + dense[r, i]) * x
        out[i] = y[i] + v


@njit(cache=True, inline="always")
def _samples(
    p: np.ndarray,
    t: float,
    y: np.ndarray,
    t_new: float,
    ynew: np.ndarray,
    h: float,
    tab: Tableau,
    dop853: bool,
    k: np.ndarray,
    dense: np.ndarray,
    ytmp: np.ndarray,
    work: np.ndarray,
    t_eval: np.ndarray,
    nxt: int,
    ys: np.ndarray,
) -> tuple[int, int]:
    """Fill the samples ``ys[nxt:]`` whose times lie in ``(t, t_new]`` of the accepted step; the
    interpolant is built once, when a sample falls inside the step. Returns the next sample's
    index and the extra evaluations of the right-hand side."""
    n = y.shape[0]
    n_dense = _n_dense(tab, dop853)
    extra = 0
    have_dense = False
    while nxt < t_eval.shape[0] and t_eval[nxt] <= t_new:
        ts = t_eval[nxt]
        if ts == t_new:
            for i in range(n):
                ys[nxt, i] = ynew[i]
        else:
            if not have_dense:
                have_dense = True
                extra += _dense_coefficients(p, t, y, ynew, h, tab, dop853, k, dense, ytmp, work)
            _interpolate(y, dense, n_dense, (ts - t) / h, dop853, ys[nxt])
        nxt += 1
    return nxt, extra


# --------------------------------------------------------------------------- the core
@njit(cache=True)
def _advance(
    code: int,
    p: np.ndarray,
    t_eval: np.ndarray,
    y: np.ndarray,
    f: np.ndarray,
    state: np.ndarray,
    ys: np.ndarray,
    rtol: float,
    atol: float,
    max_attempts: int,
    max_steps: int,
) -> int:
    """Take steps from ``state[S_T]`` until the integration ends or ``max_attempts`` step
    attempts have been made in this call; fill the samples ``ys`` passed on the way.

    ``y``, ``f`` (the state and its derivative, FSAL) and ``state`` are updated in place, so the
    next call continues exactly where this one stopped. Returns a status code.
    """
    tab = _tableau(code)
    dop853 = code == _CODE_DOP853
    n = y.shape[0]
    t_bound = t_eval[t_eval.shape[0] - 1]
    # stages, then the FSAL row k[n_stages] (DOP853: then its interpolant's stages)
    k = np.empty((max(tab.n_stages + 1, tab.c.shape[0]), n))
    dense = np.empty((_n_dense(tab, dop853), n))
    ytmp = np.empty(n)
    ynew = np.empty(n)
    work = np.empty(work_size_for_parameters(p))

    t = state[S_T]
    h_abs = state[S_H]
    nfev = int(state[S_NFEV])
    steps = int(state[S_STEPS])
    accepted = int(state[S_ACCEPTED])
    rejected = int(state[S_REJECTED])
    nxt = int(state[S_NEXT])
    status = RUNNING
    attempts = 0
    while status == RUNNING and attempts < max_attempts:
        tries_left = max_steps - steps
        status, t_new, h, h_abs, tries = _step(
            p, t, y, f, h_abs, t_bound, tab, dop853, rtol, atol, tries_left, k, ytmp, ynew, work
        )
        nfev += tries * tab.n_stages
        steps += tries
        attempts += tries
        if status != RUNNING:
            rejected += tries
            break
        rejected += tries - 1
        accepted += 1
        nxt, extra = _samples(
            p, t, y, t_new, ynew, h, tab, dop853, k, dense, ytmp, work, t_eval, nxt, ys
        )
        nfev += extra
        for i in range(n):
            y[i] = ynew[i]
            f[i] = k[tab.n_stages, i]
        t = t_new
        if nxt >= t_eval.shape[0] or t >= t_bound:
            status = FINISHED
        elif steps >= max_steps:
            status = TOO_MANY_STEPS

    state[S_T] = t
    state[S_H] = h_abs
    state[S_NFEV] = float(nfev)
    state[S_STEPS] = float(steps)
    state[S_ACCEPTED] = float(accepted)
    state[S_REJECTED] = float(rejected)
    state[S_NEXT] = float(nxt)
    return status


def integrate_compiled(
    p: np.ndarray,
    y0: np.ndarray,
    t_eval: np.ndarray,
    *,
    method: str,
    rtol: float,
    atol: float,
    max_wall_s: float,
    max_steps: int = 10_000_000,
    info: dict | None = None,
) -> tuple[np.ndarray, int]:
    """Integrate ``dy/dt = rhs(t, y, p)`` from ``t_eval[0]`` and sample it at ``t_eval``.

    Parameters
    ----------
    p : (P,) float64, the packed parameter vector (:mod:`undulate.physics.layout`).
    y0 : (2N + 2 + servo states,) initial state at ``t_eval[0]`` (:func:`state_size`).
    t_eval : (samples,) strictly increasing output times [s]; the integration ends at the last.
    method : ``RK23``, ``RK45`` or ``DOP853`` (scipy's methods of the same names).
    rtol, atol : solve_ivp's tolerances on the SI state.
    max_wall_s : wall-time limit [s], checked every ``STEPS_PER_CALL`` step attempts.
    max_steps : limit on step attempts (accepted and rejected).
    info : if given, filled with ``accepted_steps``, ``rejected_steps`` and ``nfev``.

    Returns
    -------
    ys : (samples, state size) states at ``t_eval``; nfev : number of right-hand-side evaluations.

    Raises :class:`IntegrationError` on step-size underflow, a non-finite state, too many steps
    or the time limit.
    """
    run = CompiledRun(
        p,
        y0,
        t_eval,
        method=method,
        rtol=rtol,
        atol=atol,
        max_wall_s=max_wall_s,
        max_steps=max_steps,
    )
    run.advance_to(run.t_eval.size - 1)
    if info is not None:
        info.update(run.info())
    return run.ys, run.nfev


class CompiledRun:
    """The compiled integrator as a run that can be continued: :meth:`advance_to` integrates
    until the sample ``last`` is filled and stops there; a later call continues from the same
    state (``y``, ``f``, step size, counters), so a run can stop at the first period mark where
    it is good enough. Arguments as :func:`integrate_compiled`; ``ys`` (samples, state size)
    holds the samples filled so far, ``nfev`` the evaluations so far.

    Each call ends the integration exactly on ``t_eval[last]`` (the step is cut there, as at the
    end of :func:`integrate_compiled`): one call up to the last sample is
    :func:`integrate_compiled`, step for step.
    """

    def __init__(
        self,
        p: np.ndarray,
        y0: np.ndarray,
        t_eval: np.ndarray,
        *,
        method: str,
        rtol: float,
        atol: float,
        max_wall_s: float,
        max_steps: int = 10_000_000,
    ) -> None:
        if method not in METHODS:
            raise IntegrationError(
                f"method {method!r} is not available in the compiled integrator (it has "
                f"{', '.join(METHODS)}); use integrator: solve_ivp"
            )
        self.method = method
        self.code = METHODS[method]
        self.p = np.array(p, dtype=np.float64, order="C")
        self.y = np.array(y0, dtype=np.float64, order="C")
        self.t_eval = np.array(t_eval, dtype=np.float64, order="C")
        if self.t_eval.ndim != 1 or self.t_eval.size == 0 or np.any(np.diff(self.t_eval) <= 0):
            raise IntegrationError(
                "t_eval must be a non-empty, strictly increasing 1-D array of times"
            )
        n_state = state_size(self.p)
        if self.y.ndim != 1 or self.y.size != n_state:
            raise IntegrationError(
                f"y0 has {self.y.size} entries; the kernel's state has {n_state}"
            )
        self.rtol = max(float(rtol), 100.0 * EPS)  # scipy's floor on rtol
        self.atol = float(atol)
        self.max_wall_s = max_wall_s
        self.max_steps = int(max_steps)
        self.deadline = time.perf_counter() + max_wall_s
        self.ys = np.empty((self.t_eval.size, self.y.size))
        self.f = np.empty_like(self.y)
        self.state = np.zeros(N_STATE)
        self.status = _start(
            self.code,
            self.p,
            self.t_eval,
            self.y,
            self.f,
            self.state,
            self.ys,
            self.rtol,
            self.atol,
        )
        if self.status == FINISHED and self.t_eval.size > 1:
            self.status = RUNNING

    @property
    def nfev(self) -> int:
        return int(self.state[S_NFEV])

    def info(self) -> dict[str, int]:
        """Accepted and rejected steps and evaluations so far."""
        return {
            "accepted_steps": int(self.state[S_ACCEPTED]),
            "rejected_steps": int(self.state[S_REJECTED]),
            "nfev": self.nfev,
        }

    def advance_to(self, last: int) -> None:
        """Integrate until ``ys[last]`` (at ``t_eval[last]``) is filled; raises
        :class:`IntegrationError` as :func:`integrate_compiled` does."""
        state, method = self.state, self.method
        if self.status == RUNNING and int(state[S_NEXT]) <= last:
            t_part = self.t_eval[: last + 1]
            status = RUNNING
            while status == RUNNING:
                if time.perf_counter() > self.deadline:
                    raise IntegrationError(
                        f"time limit: stopped after {self.max_wall_s:g} s (solver.max_wall_s) "
                        f"at t = {state[S_T]:.4g} s of {t_part[-1]:.4g} s ({method})"
                    )
                status = _advance(
                    self.code,
                    self.p,
                    t_part,
                    self.y,
                    self.f,
                    state,
                    self.ys,
                    self.rtol,
                    self.atol,
                    STEPS_PER_CALL,
                    self.max_steps,
                )
            self.status = RUNNING if status == FINISHED else status
        status = self.status
        where = f"at t = {state[S_T]:.6g} s ({method}, rtol {self.rtol:g}, atol {self.atol:g})"
        if status == NON_FINITE:
            raise IntegrationError(
                f"non-finite state {where}: the right-hand side returned NaN or inf"
            )
        if status == TOO_SMALL_STEP:
            raise IntegrationError(
                f"step size underflow {where}: the required step is below the spacing of t"
            )
        if status == TOO_MANY_STEPS:
            raise IntegrationError(f"more than {self.max_steps} steps {where}")
