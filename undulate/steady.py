"""How far a run's window speed is from its steady state: one estimator for the stop and the label.

A run's centre of mass is taken at every period mark; ``d_k`` is its displacement over period
``k`` along the window's heading (``metrics.metrics_of``'s ``period_displacement_mm``). After
the drive starts, ``d_k`` approaches a steady value ``d_inf`` like a sum of decaying modes. The
reported speed is the mean of the last ``n_avg`` displacements over the period, so its remaining
error is ``|mean(d_window) - d_inf| / T``.

``d_inf`` is estimated by Aitken's delta-squared extrapolation on three successive
displacements, ``A_j = d_j - (d_j - d_{j-1})^2 / (d_j - 2 d_{j-1} + d_{j-2})``, exact for a
single geometric tail ``d_k = d_inf + c r^k`` (any ``r``, oscillating ones too). The estimate is
taken at the last three periods, ``A_K``, ``A_{K-1}``, ``A_{K-2}``, and at half the run,
``A_{ceil(K/2)}``; their spread says whether the tail is geometric over the run's second half.
To these it adds the drift that is left: ``s``, the slope of a least-squares line through the
last quarter of the displacements (at least three), per period, carried over
:data:`DRIFT_HORIZON_PERIODS` periods. The estimated remaining error of the window speed is

    error = (|mean(d_window) - A_K| + max_j |A_j - A_K| + |s| H) / T

so that a tail that is not (yet) geometric -- two modes of similar size, a slow mode still
hidden under a fast one, noise -- counts as error, not as settled. The drift term is what
catches a slow mode whose per-period change is too small and too noisy for Aitken's second
differences: (5, 1, 5) on cloth, panel and PoMC settles to 1e-3 mm/s around period 20, then
drifts by about 1e-4 mm/s per period for hundreds of periods; without the term those runs
stopped at period 20, 28 to 160 times the budget away from a 600-period reference. The
half-run estimate catches a slow mode near its turning point, where the last periods look
flat: the (5, 1, 5) body on cardboard sits still to 1e-4 mm/s per period around period 12,
then drifts away over hundreds of periods. A linear drift (no limit) has no estimate
(``error = inf``). The run is inside the budget when
``error <= max(rtol |A_K| / T, atol)``: the absolute floor covers a body that hardly moves.

The stop also jumps: :func:`limit_state` extrapolates the state at the period marks to the
periodic gait they approach (reduced-rank extrapolation of the drive-period map, on the part of
the state a gait returns to, :func:`reduce_state`), :func:`agreed_limit_state` accepts it only
when two extrapolations from overlapping marks agree, and the estimate above is then taken on
the periods integrated after the jump (``undulate.simulation.simulate_to_steady``).

Failure modes it does not see: a mode slower than the run's periods can resolve whose
per-period change stays below the noise of the displacements (about ``solver.rtol`` relative),
and a change of regime after the last period. ``docs/model.md`` (§7, steady state) says what
the measurements against long references show.

Pure numpy: arrays in, numbers out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from undulate.config import Experiment
from undulate.config.limits import MIN_ESTIMATE_PERIODS
from undulate.physics.kinematics import centre_of_mass, joint_points

# Successive Aitken estimates compared (then one more at half the run).
N_ESTIMATES = 3
DRIFT_HORIZON_PERIODS = 75
"""Periods over which the present drift of the displacements counts as error: a window is
settled only if it would stay inside the budget for this many more periods at that drift. 50
let (5, 1, 5) on PoMC stop at period 20, 28 times the budget off a 600-period reference
(docs/model.md §7 has the measurements)."""


@dataclass(frozen=True)
class SteadyEstimate:
    """The steady state of one run and the remaining error of its window speed.

    ``limit_m_s`` the estimated steady speed (``A_K / T``), ``window_m_s`` the window's speed
    (``mean(d_window) / T``), ``error_m_s`` the estimated remaining error of the window speed
    (``inf`` when there is no estimate), ``rel_error`` that error relative to ``|limit_m_s|``
    (NaN when the limit is 0 or unknown), ``budget_m_s`` what the budget allows, ``settled``
    whether the error is inside it.
    """

    limit_m_s: float
    window_m_s: float
    error_m_s: float
    rel_error: float
    budget_m_s: float
    settled: bool


def aitken(d: np.ndarray) -> float:
    """Aitken's delta-squared limit of the last three entries of ``d``; NaN for a linear drift.

    A sequence whose last two steps are both zero has settled: its limit is its last entry.
    """
    a = float(d[-1] - d[-2])
    b = float(d[-2] - d[-3])
    if a == 0.0:
        return float(d[-1])
    den = a - b
    if den == 0.0:
        return math.nan
    return float(d[-1] - a * a / den)


def estimate(
    per_period_m: np.ndarray, *, n_avg: int, period_s: float, rtol: float, atol_m_s: float
) -> SteadyEstimate:
    """The steady-state estimate of a run from its per-period displacements ``d_k`` [m].

    Parameters
    ----------
    per_period_m : (K,) displacement over each period along the heading [m], first to last.
    n_avg : periods in the averaging window (the last ``n_avg`` of ``per_period_m``).
    period_s : the drive period [s].
    rtol : the budget's relative part [-].
    atol_m_s : the budget's absolute part, on the speed [m/s].

    Fewer than :data:`MIN_ESTIMATE_PERIODS` periods give no estimate: not settled.
    """
    d = np.asarray(per_period_m, dtype=float)
    window = float(np.mean(d[-n_avg:])) / period_s if d.size >= 1 else math.nan
    if d.size < MIN_ESTIMATE_PERIODS or not np.all(np.isfinite(d)):
        return SteadyEstimate(math.nan, window, math.inf, math.nan, math.nan, False)
    ends = [d.size - j for j in range(N_ESTIMATES)] + [max(3, math.ceil(d.size / 2))]
    estimates = np.array([aitken(d[:end]) for end in ends])
    limit = float(estimates[0]) / period_s
    if not np.all(np.isfinite(estimates)):
        return SteadyEstimate(limit, window, math.inf, math.nan, math.nan, False)
    spread = float(np.max(np.abs(estimates - estimates[0]))) / period_s
    error = abs(window - limit) + spread + drift(d) * DRIFT_HORIZON_PERIODS / period_s
    budget = max(rtol * abs(limit), atol_m_s)
    rel = error / abs(limit) if limit != 0.0 else math.nan
    return SteadyEstimate(limit, window, error, rel, budget, bool(error <= budget))


def drift(d: np.ndarray) -> float:
    """The size of the present drift of ``d`` per period: the absolute slope of a least-squares
    line through its last quarter (at least three entries)."""
    tail = d[-max(3, math.ceil(d.size / 4)) :]
    x = np.arange(tail.size, dtype=float) - 0.5 * (tail.size - 1)
    return abs(float(x @ (tail - tail.mean())) / float(x @ x))


def window_heading(points_m: np.ndarray) -> float:
    """The heading over a window [rad]: the circular mean of the chord's angle from the first
    to the last of the points ``points_m`` (M, P, 2), tail to head."""
    chord = points_m[:, -1] - points_m[:, 0]
    chord_angle = np.arctan2(chord[:, 1], chord[:, 0])
    return math.atan2(np.mean(np.sin(chord_angle)), np.mean(np.cos(chord_angle)))


def steady_state(per_period_m: np.ndarray, experiment: Experiment) -> SteadyEstimate:
    """The steady-state estimate of a run (:func:`undulate.steady.estimate`) from its
    per-period displacements along the heading [m], with the protocol's window and budget."""
    proto = experiment.protocol
    return estimate(
        per_period_m,
        n_avg=proto.n_avg,
        period_s=2.0 * math.pi / experiment.actuation.omega_rad_s,
        rtol=proto.steady_rtol,
        atol_m_s=1e-3 * proto.steady_atol_mm_s,
    )


def steady_of_samples(
    q: np.ndarray, lengths_m: np.ndarray, masses_kg: np.ndarray, experiment: Experiment
) -> SteadyEstimate:
    """The steady-state estimate of a run sampled so far (``q`` (samples, N + 2) from the
    start to a period mark): what the ``converged`` stop asks after each period. It measures
    as :func:`metrics_of` does, the heading over the last ``n_avg`` periods."""
    proto = experiment.protocol
    spp = proto.samples_per_period
    window = q[q.shape[0] - 1 - proto.n_avg * spp :]
    heading = window_heading(joint_points(window, lengths_m))
    h = np.array([math.cos(heading), math.sin(heading)])
    marks = centre_of_mass(q[::spp], lengths_m, masses_kg)
    return steady_state(np.diff(marks, axis=0) @ h, experiment)


UNSTABLE_MULTIPLIER = 1.0005
"""A periodic gait whose largest Floquet multiplier (:func:`undulate.simulation.gait_multiplier`)
is above this is unstable: a deviation grows e-fold within about 1,000 periods. The margin over
1 is what a finite-difference period map resolves at the default tolerances; the unstable gaits
of the figure-10 grid measure 1.002 to 1.005 (docs/model.md §7)."""


def reduce_state(y: np.ndarray, n_links: int, *, relative: bool) -> tuple[np.ndarray, np.ndarray]:
    """The part of integrated states ``y`` (M, state size) that a periodic gait returns to, and
    the frame angle it was taken in (M,): the position on the ground (``x``, ``y``) is left
    out; in relative mode, where the whole body may turn freely, the angles are taken from their
    mean and the tail tip's velocity in that frame (the frame angle is 0 in absolute mode)."""
    y = np.atleast_2d(np.asarray(y, dtype=float))
    nf = n_links + 1
    z = y[:, 2:].copy()
    ref = np.zeros(y.shape[0])
    if relative:
        ref = np.mean(y[:, 2:nf], axis=1)
        z[:, : nf - 2] -= ref[:, None]
        c, s = np.cos(ref), np.sin(ref)
        vx, vy = y[:, nf], y[:, nf + 1]
        z[:, nf - 2], z[:, nf - 1] = c * vx + s * vy, -s * vx + c * vy
    return z, ref


def expand_state(
    z: np.ndarray, like: np.ndarray, ref: float, n_links: int, *, relative: bool
) -> np.ndarray:
    """The integrated state of the reduced state ``z`` (:func:`reduce_state`) in the frame of
    angle ``ref``, at the position on the ground of the state ``like``."""
    nf = n_links + 1
    out = np.array(like, dtype=float)
    out[2:] = z
    if relative:
        out[2:nf] += ref
        c, s = math.cos(ref), math.sin(ref)
        u, w = z[nf - 2], z[nf - 1]
        out[nf], out[nf + 1] = c * u - s * w, s * u + c * w
    return out


def limit_state(marks: np.ndarray, n_links: int, *, relative: bool) -> np.ndarray | None:
    """The periodic state a run's period marks approach: reduced-rank extrapolation (RRE) of the
    drive-period map, or None when there is no finite estimate.

    ``marks`` (M, state size) are the integrated states at M >= 3 successive period marks (the
    free coordinates and rates, then the servo's own states, as the kernels lay them out). The
    period map ``F`` takes the state at one mark to the next; the run's steady state is its
    fixed point ``z* = F(z*)``. Near it, ``z_{k+1} - z* ~ A (z_k - z*)``, and RRE takes the
    combination ``z* = sum_j g_j z_j`` (``sum_j g_j = 1``) whose differences cancel best, the
    ``g`` that minimises ``|sum_j g_j (z_{j+1} - z_j)|``: exact once the marks span the modes
    that are left, and a Krylov estimate dominated by the slow ones before that. A slow mode is
    what makes a run long, and is what this removes.

    The state is the part a gait returns to (:func:`reduce_state`); the result is at the last
    mark's position on the ground and in its frame. The caller integrates on from the returned
    state and judges the run by what it integrates (:func:`estimate`), never by the
    extrapolation itself.
    """
    y = np.asarray(marks, dtype=float)
    z, ref = reduce_state(y, n_links, relative=relative)
    d = np.diff(z, axis=0)
    # minimise |d^T g| subject to sum(g) = 1: with g_last = 1 - sum(c), a least-squares problem
    # in c on the differences themselves (not their normal equations, whose conditioning is
    # the square of theirs: the differences of a nearly settled run are nearly dependent)
    basis = (d[:-1] - d[-1]).T
    c = np.linalg.lstsq(basis, -d[-1], rcond=None)[0]
    g = np.append(c, 1.0 - c.sum())
    z_star = g @ z[:-1]
    if not np.all(np.isfinite(z_star)):
        return None
    return expand_state(z_star, y[-1], float(ref[-1]), n_links, relative=relative)


JUMP_AGREEMENT = 0.1
"""Two limit states of overlapping marks must agree to this share of the jump (scaled norm,
:func:`agreed_limit_state`) before a run is sent to one. Without the check, (3, 5, 4) on
cardboard at 49.84 rad/s, still ramping up at period 12, was sent to a different, slower gait
(30.4 mm/s, stable) than the 145.3 mm/s one it reaches from rest (docs/model.md §7)."""


def agreed_limit_state(
    marks: np.ndarray, n_links: int, *, relative: bool, agreement: float = JUMP_AGREEMENT
) -> np.ndarray | None:
    """The limit state of the marks (:func:`limit_state`) if it is settled enough to jump to:
    the estimates from all but the last mark and from all but the first must agree within
    ``agreement`` times the distance from the last mark to the second (each coordinate scaled
    by its range over the marks). None when they do not: the run is not yet near its gait, so a
    linear extrapolation may land anywhere, even in the basin of another gait."""
    y = np.asarray(marks, dtype=float)
    early = limit_state(y[:-1], n_links, relative=relative)
    late = limit_state(y[1:], n_links, relative=relative)
    if early is None or late is None:
        return None
    z, _ = reduce_state(y, n_links, relative=relative)
    scale = np.ptp(z, axis=0)
    scale[scale == 0.0] = 1.0
    z_early = reduce_state(early, n_links, relative=relative)[0][0] / scale
    z_late = reduce_state(late, n_links, relative=relative)[0][0] / scale
    jump = float(np.linalg.norm(z_late - z[-1] / scale))
    if float(np.linalg.norm(z_early - z_late)) > agreement * jump:
        return None
    return late
