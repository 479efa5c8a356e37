"""A compiled adaptive Runge-Kutta integrator around the kernel (the ``compiled`` integrator).

The numerical core follows ``scipy.integrate.solve_ivp`` step for step, so that ``rtol`` and
``atol`` mean the same thing on both paths and the two agree to well within the tolerance:

* methods ``RK23`` (Bogacki-Shampine 3(2)), ``RK45`` (Dormand-Prince 5(4)) and ``DOP853``
  (Dormand-Prince 8(5,3)) with scipy's coefficients, local extrapolation and FSAL;
* error norm ``sqrt(mean((err / (atol + rtol max(|y|, |y_new|)))^2))`` (DOP853: scipy's blend
  of its 5th- and 3rd-order estimates), step accepted when it is below 1;
* step-size controller ``h *= min(10, 0.9 norm^(-1/(q+1)))`` on acceptance (no growth right
  after a rejection), ``h *= max(0.2, 0.9 norm^(-1/(q+1)))`` on rejection, ``q`` the order of
  the error estimator; a step below ``10 ulp(t)`` is an underflow;
* scipy's initial step (``select_initial_step``, Hairer, Norsett & Wanner II.4);
* samples at the requested times from each method's dense output, as ``t_eval`` does (the
  last sample is the state at ``t_eval[-1]``, where the integration ends exactly).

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
``tests/unit/test_integrator.py`` checks that the integrator runs the current kernel.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from undulate.errors import IntegrationError
from undulate.physics.layout import I_N
from undulate.physics.rhs import rhs_into, work_size

METHODS = {"RK23": 0, "RK45": 1, "DOP853": 2}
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


def _lower_triangular(rows: list[list[float]]) -> np.ndarray:
    """Square matrix whose row ``s`` (from 1) starts with ``rows[s - 1]``; zeros elsewhere."""
    a = np.zeros((len(rows) + 1, len(rows) + 1))
    for s, row in enumerate(rows, start=1):
        a[s, : len(row)] = row
    return a


# Bogacki-Shampine 3(2), as scipy's RK23
_RK23_C = np.array([0.0, 1 / 2, 3 / 4])
_RK23_A = _lower_triangular([[1 / 2], [0.0, 3 / 4]])
_RK23_B = np.array([2 / 9, 1 / 3, 4 / 9])
_RK23_E = np.array([5 / 72, -1 / 12, -1 / 9, 1 / 8])
_RK23_P = np.array(
    [[1, -4 / 3, 5 / 9], [0, 1, -2 / 3], [0, 4 / 3, -8 / 9], [0, -1, 1]], dtype=float
)

# Dormand-Prince 5(4), as scipy's RK45 (dense output: Shampine's quartic with optimal c_6)
_RK45_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_RK45_A = _lower_triangular(
    [
        [1 / 5],
        [3 / 40, 9 / 40],
        [44 / 45, -56 / 15, 32 / 9],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    ]
)
_RK45_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_RK45_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_RK45_P = np.array(
    [
        [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0, 0, 0, 0],
        [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ],
    dtype=float,
)

# Dormand-Prince 8(5,3) (Hairer's DOP853 as in scipy.integrate._ivp.dop853_coefficients)
_DOP853_C = np.array(
    [
        0.0,
        0.05260015195876773,
        0.0789002279381516,
        0.1183503419072274,
        0.2816496580927726,
        0.3333333333333333,
        0.25,
        0.3076923076923077,
        0.6512820512820513,
        0.6,
        0.8571428571428571,
        1.0,
        1.0,
        0.1,
        0.2,
        0.7777777777777778,
    ]
)
_DOP853_A = _lower_triangular(
    [
        [
            0.05260015195876773,
        ],
        [
            0.0197250569845379,
            0.0591751709536137,
        ],
        [
            0.02958758547680685,
            0.0,
            0.08876275643042054,
        ],
        [
            0.2413651341592667,
            0.0,
            -0.8845494793282861,
            0.924834003261792,
        ],
        [
            0.037037037037037035,
            0.0,
            0.0,
            0.17082860872947386,
            0.12546768756682242,
        ],
        [
            0.037109375,
            0.0,
            0.0,
            0.17025221101954405,
            0.06021653898045596,
            -0.017578125,
        ],
        [
            0.03709200011850479,
            0.0,
            0.0,
            0.17038392571223998,
            0.10726203044637328,
            -0.015319437748624402,
            0.008273789163814023,
        ],
        [
            0.6241109587160757,
            0.0,
            0.0,
            -3.3608926294469414,
            -0.868219346841726,
            27.59209969944671,
            20.154067550477894,
            -43.48988418106996,
        ],
        [
            0.47766253643826434,
            0.0,
            0.0,
            -2.4881146199716677,
            -0.590290826836843,
            21.230051448181193,
            15.279233632882423,
            -33.28821096898486,
            -0.020331201708508627,
        ],
        [
            -0.9371424300859873,
            0.0,
            0.0,
            5.186372428844064,
            1.0914373489967295,
            -8.149787010746927,
            -18.52006565999696,
            22.739487099350505,
            2.4936055526796523,
            -3.0467644718982196,
        ],
        [
            2.273310147516538,
            0.0,
            0.0,
            -10.53449546673725,
            -2.0008720582248625,
            -17.9589318631188,
            27.94888452941996,
            -2.8589982771350235,
            -8.87285693353063,
            12.360567175794303,
            0.6433927460157636,
        ],
        [
            0.054293734116568765,
            0.0,
            0.0,
            0.0,
            0.0,
            4.450312892752409,
            1.8915178993145003,
            -5.801203960010585,
            0.3111643669578199,
            -0.1521609496625161,
            0.20136540080403034,
            0.04471061572777259,
        ],
        [
            0.056167502283047954,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.25350021021662483,
            -0.2462390374708025,
            -0.12419142326381637,
            0.15329179827876568,
            0.00820105229563469,
            0.007567897660545699,
            -0.008298,
        ],
        [
            0.03183464816350214,
            0.0,
            0.0,
            0.0,
            0.0,
            0.028300909672366776,
            0.053541988307438566,
            -0.05492374857139099,
            0.0,
            0.0,
            -0.00010834732869724932,
            0.0003825710908356584,
            -0.00034046500868740456,
            0.1413124436746325,
        ],
        [
            -0.42889630158379194,
            0.0,
            0.0,
            0.0,
            0.0,
            -4.697621415361164,
            7.683421196062599,
            4.06898981839711,
            0.3567271874552811,
            0.0,
            0.0,
            0.0,
            -0.0013990241651590145,
            2.9475147891527724,
            -9.15095847217987,
        ],
    ]
)
_DOP853_B = np.array(
    [
        0.054293734116568765,
        0.0,
        0.0,
        0.0,
        0.0,
        4.450312892752409,
        1.8915178993145003,
        -5.801203960010585,
        0.3111643669578199,
        -0.1521609496625161,
        0.20136540080403034,
        0.04471061572777259,
    ]
)
_DOP853_E3 = np.array(
    [
        -0.18980075407240762,
        0.0,
        0.0,
        0.0,
        0.0,
        4.450312892752409,
        1.8915178993145003,
        -5.801203960010585,
        -0.4226823213237919,
        -0.1521609496625161,
        0.20136540080403034,
        0.02265179219836082,
        0.0,
    ]
)
_DOP853_E5 = np.array(
    [
        0.01312004499419488,
        0.0,
        0.0,
        0.0,
        0.0,
        -1.2251564463762044,
        -0.4957589496572502,
        1.6643771824549864,
        -0.35032884874997366,
        0.3341791187130175,
        0.08192320648511571,
        -0.022355307863886294,
        0.0,
    ]
)
_DOP853_D = np.array(
    [
        [
            -8.428938276109013,
            0.0,
            0.0,
            0.0,
            0.0,
            0.5667149535193777,
            -3.0689499459498917,
            2.38466765651207,
            2.117034582445028,
            -0.871391583777973,
            2.2404374302607883,
            0.6315787787694688,
            -0.08899033645133331,
            18.148505520854727,
            -9.194632392478356,
            -4.436036387594894,
        ],
        [
            10.427508642579134,
            0.0,
            0.0,
            0.0,
            0.0,
            242.28349177525817,
            165.20045171727028,
            -374.5467547226902,
            -22.113666853125306,
            7.733432668472264,
            -30.674084731089398,
            -9.332130526430229,
            15.697238121770845,
            -31.139403219565178,
            -9.35292435884448,
            35.81684148639408,
        ],
        [
            19.985053242002433,
            0.0,
            0.0,
            0.0,
            0.0,
            -387.0373087493518,
            -189.17813819516758,
            527.8081592054236,
            -11.57390253995963,
            6.8812326946963,
            -1.0006050966910838,
            0.7777137798053443,
            -2.778205752353508,
            -60.19669523126412,
            84.32040550667716,
            11.99229113618279,
        ],
        [
            -25.69393346270375,
            0.0,
            0.0,
            0.0,
            0.0,
            -154.18974869023643,
            -231.5293791760455,
            357.6391179106141,
            93.40532418362432,
            -37.45832313645163,
            104.0996495089623,
            29.8402934266605,
            -43.53345659001114,
            96.32455395918828,
            -39.17726167561544,
            -149.72683625798564,
        ],
    ]
)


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


@njit(cache=True)
def _all_finite(x: np.ndarray) -> bool:
    # an explicit loop: numba compiles it without allocating, unlike all(<generator>)
    for i in range(x.shape[0]):  # noqa: SIM110
        if not math.isfinite(x[i]):
            return False
    return True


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
    """Evaluate ``f(t0, y0)``, store the sample at ``t0`` and select the initial step as scipy's
    ``select_initial_step`` does (two evaluations). Fills ``f`` and ``state``; returns a status."""
    n = y.shape[0]
    t0 = t_eval[0]
    t_bound = t_eval[t_eval.shape[0] - 1]
    work = np.empty(work_size(n // 2 - 1))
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
    order = 2.0 if code == 0 else (4.0 if code == 1 else 7.0)  # of the error estimator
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
    state[S_NFEV] = 2.0
    d2 = 0.0
    for i in range(n):
        d2 += ((f1[i] - f[i]) / (atol + abs(y[i]) * rtol)) ** 2
    d2 = math.sqrt(d2 / n) / h0
    if not math.isfinite(d2):
        return NON_FINITE
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (order + 1.0))
    state[S_H] = min(100.0 * h0, h1, interval)
    return RUNNING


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
    # tableau: a, c, b; error weights e (DOP853: 5th-order e and 3rd-order e3); dense-output
    # matrix (RK: P, DOP853: D); stages; order of the error estimator
    if code == 0:
        a, c, b, e, e3, dense_p = _RK23_A, _RK23_C, _RK23_B, _RK23_E, _RK23_E, _RK23_P
        n_stages, order = 3, 2.0
    elif code == 1:
        a, c, b, e, e3, dense_p = _RK45_A, _RK45_C, _RK45_B, _RK45_E, _RK45_E, _RK45_P
        n_stages, order = 6, 4.0
    else:
        a, c, b, e, e3, dense_p = _DOP853_A, _DOP853_C, _DOP853_B, _DOP853_E5, _DOP853_E3, _DOP853_D
        n_stages, order = 12, 7.0
    dop853 = code == 2
    n = y.shape[0]
    n_out = t_eval.shape[0]
    t_bound = t_eval[n_out - 1]
    exponent = -1.0 / (order + 1.0)

    # stages; row n_stages is f(t_new, y_new) (FSAL); DOP853's interpolant adds rows 13-15
    k = np.empty((16, n))
    dense = np.empty((7, n))
    ytmp = np.empty(n)
    ynew = np.empty(n)
    work = np.empty(work_size(n // 2 - 1))

    t = state[S_T]
    h_abs = state[S_H]
    nfev = int(state[S_NFEV])
    steps = int(state[S_STEPS])
    accepted = int(state[S_ACCEPTED])
    rejected_total = int(state[S_REJECTED])
    nxt = int(state[S_NEXT])
    status = RUNNING
    attempts = 0

    while status == RUNNING:
        if attempts >= max_attempts:
            break
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        h_abs = max(h_abs, min_step)
        rejected = False
        non_finite = False
        while True:
            if h_abs < min_step:
                status = NON_FINITE if non_finite else TOO_SMALL_STEP
                break
            t_new = min(t + h_abs, t_bound)
            h = t_new - t
            h_abs = abs(h)

            for i in range(n):
                k[0, i] = f[i]
            for s in range(1, n_stages):
                _stage(p, t, y, h, a, c, s, k, ytmp, work)
            for i in range(n):
                ynew[i] = y[i]
            for j in range(n_stages):
                w = h * b[j]
                if w != 0.0:
                    for i in range(n):
                        ynew[i] += w * k[j, i]
            rhs_into(t_new, ynew, p, k[n_stages], work)
            nfev += n_stages
            steps += 1
            attempts += 1

            # error norm (scipy's _estimate_error_norm)
            if dop853:
                err5 = 0.0
                err3 = 0.0
                for i in range(n):
                    sc = atol + max(abs(y[i]), abs(ynew[i])) * rtol
                    s5 = 0.0
                    s3 = 0.0
                    for j in range(n_stages + 1):
                        s5 += e[j] * k[j, i]
                        s3 += e3[j] * k[j, i]
                    err5 += (s5 / sc) ** 2
                    err3 += (s3 / sc) ** 2
                if err5 == 0.0 and err3 == 0.0:
                    error_norm = 0.0
                else:
                    error_norm = abs(h) * err5 / math.sqrt((err5 + 0.01 * err3) * n)
            else:
                acc = 0.0
                for i in range(n):
                    sc = atol + max(abs(y[i]), abs(ynew[i])) * rtol
                    s1 = 0.0
                    for j in range(n_stages + 1):
                        s1 += e[j] * k[j, i]
                    acc += (h * s1 / sc) ** 2
                error_norm = math.sqrt(acc / n)
            finite = math.isfinite(error_norm) and _all_finite(ynew) and _all_finite(k[n_stages])

            if finite and error_norm < 1.0:
                if error_norm == 0.0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * error_norm**exponent)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            if finite:
                h_abs *= max(MIN_FACTOR, SAFETY * error_norm**exponent)
            else:  # a trial step left the finite numbers: shrink as hard as allowed
                h_abs *= MIN_FACTOR
            non_finite = not finite
            rejected = True
            rejected_total += 1
            if steps >= max_steps:
                status = TOO_MANY_STEPS
                break
        if status != RUNNING:
            break
        accepted += 1

        # samples in (t, t_new] from the dense output (built once per step, when needed)
        have_dense = False
        while nxt < n_out and t_eval[nxt] <= t_new:
            ts = t_eval[nxt]
            if ts == t_new:
                for i in range(n):
                    ys[nxt, i] = ynew[i]
                nxt += 1
                continue
            if not have_dense:
                have_dense = True
                if dop853:
                    for s in range(13, 16):
                        _stage(p, t, y, h, a, c, s, k, ytmp, work)
                    nfev += 3
                    for i in range(n):
                        dy = ynew[i] - y[i]
                        dense[0, i] = dy
                        dense[1, i] = h * k[0, i] - dy
                        dense[2, i] = 2.0 * dy - h * (k[n_stages, i] + k[0, i])
                    for r in range(4):
                        for i in range(n):
                            acc = 0.0
                            for j in range(16):
                                acc += dense_p[r, j] * k[j, i]
                            dense[3 + r, i] = h * acc
                else:
                    for r in range(dense_p.shape[1]):
                        for i in range(n):
                            acc = 0.0
                            for j in range(n_stages + 1):
                                acc += k[j, i] * dense_p[j, r]
                            dense[r, i] = h * acc
            x = (ts - t) / h
            if dop853:
                for i in range(n):
                    v = 0.0
                    for r in range(7):
                        v += dense[6 - r, i]
                        v *= x if r % 2 == 0 else 1.0 - x
                    ys[nxt, i] = y[i] + v
            else:
                n_p = dense_p.shape[1]
                for i in range(n):
                    v = 0.0
                    for r in range(n_p - 1, -1, -1):
                        v = (v + dense[r, i]) * x
                    ys[nxt, i] = y[i] + v
            nxt += 1

        for i in range(n):
            y[i] = ynew[i]
            f[i] = k[n_stages, i]
        t = t_new
        if nxt >= n_out or t >= t_bound:
            status = FINISHED
        elif steps >= max_steps:
            status = TOO_MANY_STEPS

    state[S_T] = t
    state[S_H] = h_abs
    state[S_NFEV] = float(nfev)
    state[S_STEPS] = float(steps)
    state[S_ACCEPTED] = float(accepted)
    state[S_REJECTED] = float(rejected_total)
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
    y0 : (2N + 2,) initial free state at ``t_eval[0]``.
    t_eval : (samples,) strictly increasing output times [s]; the integration ends at the last.
    method : ``RK23``, ``RK45`` or ``DOP853`` (scipy's methods of the same names).
    rtol, atol : solve_ivp's tolerances on the SI state.
    max_wall_s : wall-time limit [s], checked every ``STEPS_PER_CALL`` step attempts.
    max_steps : limit on step attempts (accepted and rejected).
    info : if given, filled with ``accepted_steps``, ``rejected_steps`` and ``nfev``.

    Returns
    -------
    ys : (samples, 2N + 2) states at ``t_eval``; nfev : number of right-hand-side evaluations.

    Raises :class:`IntegrationError` on step-size underflow, a non-finite state, too many steps
    or the time limit.
    """
    if method not in METHODS:
        raise IntegrationError(
            f"method {method!r} is not available in the compiled integrator (it has "
            f"{', '.join(METHODS)}); use integrator: solve_ivp"
        )
    code = METHODS[method]
    p = np.array(p, dtype=np.float64, order="C")
    y = np.array(y0, dtype=np.float64, order="C")
    t_eval = np.array(t_eval, dtype=np.float64, order="C")
    if t_eval.ndim != 1 or t_eval.size == 0 or np.any(np.diff(t_eval) <= 0):
        raise IntegrationError("t_eval must be a non-empty, strictly increasing 1-D array of times")
    n_state = 2 * (int(p[I_N]) + 1)
    if y.ndim != 1 or y.size != n_state:
        raise IntegrationError(f"y0 has {y.size} entries; the kernel's state has {n_state}")
    rtol = max(float(rtol), 100.0 * EPS)  # scipy's floor on rtol
    atol = float(atol)
    deadline = time.perf_counter() + max_wall_s
    ys = np.empty((t_eval.size, y.size))
    f = np.empty_like(y)
    state = np.zeros(N_STATE)
    status = _start(code, p, t_eval, y, f, state, ys, rtol, atol)
    while status == RUNNING:
        if time.perf_counter() > deadline:
            raise IntegrationError(
                f"time limit: stopped after {max_wall_s:g} s (solver.max_wall_s) at "
                f"t = {state[S_T]:.4g} s of {t_eval[-1]:.4g} s ({method})"
            )
        status = _advance(
            code, p, t_eval, y, f, state, ys, rtol, atol, STEPS_PER_CALL, int(max_steps)
        )
    if info is not None:
        info.update(
            accepted_steps=int(state[S_ACCEPTED]),
            rejected_steps=int(state[S_REJECTED]),
            nfev=int(state[S_NFEV]),
        )
    where = f"at t = {state[S_T]:.6g} s ({method}, rtol {rtol:g}, atol {atol:g})"
    if status == NON_FINITE:
        raise IntegrationError(f"non-finite state {where}: the right-hand side returned NaN or inf")
    if status == TOO_SMALL_STEP:
        raise IntegrationError(
            f"step size underflow {where}: the required step is below the spacing of t"
        )
    if status == TOO_MANY_STEPS:
        raise IntegrationError(f"more than {max_steps} steps {where}")
    return ys, int(state[S_NFEV])
