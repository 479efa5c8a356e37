"""Integrate one run -> Trajectory: the solve_ivp wrapper with its NaN guard and time limit, and
the converged stop, period by period, with its jump to the periodic gait and the gait's stability
check (docs/model.md §7)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from undulate.assemble import pack_parameters
from undulate.config import Experiment, Solver
from undulate.errors import IntegrationError
from undulate.physics import layout
from undulate.physics.integrator import CompiledRun, integrate_compiled
from undulate.physics.rhs import rhs, sample_outputs, servo_samples
from undulate.steady import (
    UNSTABLE_MULTIPLIER,
    agreed_limit_state,
    expand_state,
    reduce_state,
    steady_of_samples,
)


@dataclass(frozen=True)
class Trajectory:
    """A sampled run. Full coordinates include the prescribed head angle (docs/model.md §2).

    Attributes: ``t_s`` (samples,), ``q``/``dq``/``ddq`` (samples, N + 2) in m, rad and their
    rates, ``tau_N_m`` (samples,) the servo couple (the motor torque for the ``motor`` servo),
    link ``lengths_m`` and ``masses_kg`` (N,), the number of right-hand-side evaluations and the
    integrator that made it; the servo (samples,): its command ``phi_cmd_rad``, the achieved
    angle ``phi_rad`` and rate ``dphi_rad_s`` (docs/model.md §3.1), ``servo_saturated`` (bool).
    ``None`` for the servo arrays means the ideal servo, which follows its command exactly.
    ``extrapolated_at`` the period marks at which ``stop: converged`` continued the run from its
    extrapolated periodic state (:func:`simulate_to_steady`); the sample at such a mark is the
    state it continued from. ``gait_multiplier`` the largest Floquet multiplier of the periodic
    gait a run settled on (:func:`gait_multiplier`; NaN where it was not measured).
    """

    t_s: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau_N_m: np.ndarray
    lengths_m: np.ndarray
    masses_kg: np.ndarray
    n_rhs_evals: int
    integrator: str
    integration_wall_s: float
    phi_cmd_rad: np.ndarray | None = None
    phi_rad: np.ndarray | None = None
    dphi_rad_s: np.ndarray | None = None
    servo_saturated: np.ndarray | None = None
    extrapolated_at: tuple[int, ...] = ()
    gait_multiplier: float = math.nan

    @property
    def n_links(self) -> int:
        return int(self.lengths_m.size)


def sample_times(omega_rad_s: float, n_periods: int, samples_per_period: int) -> np.ndarray:
    """Output times: ``samples_per_period`` per drive period, both ends included [s]."""
    period = 2.0 * math.pi / omega_rad_s
    t = np.arange(n_periods * samples_per_period + 1) * (period / samples_per_period)
    t[-1] = n_periods * period
    return t


def initial_state(n_links: int, n_servo_states: int = 0) -> np.ndarray:
    """Straight along +x, tail tip at the origin, at rest but for the prescribed coordinate;
    a servo's own states (its angle and rate) start at 0, on the command ``phi_cmd(0) = 0``."""
    return np.zeros(2 * (n_links + 1) + n_servo_states)


class _TimeLimit(Exception):
    pass


def integrate(
    p: np.ndarray, y0: np.ndarray, t_eval: np.ndarray, solver: Solver
) -> tuple[np.ndarray, int, str]:
    """Integrate the kernel from ``t_eval[0]``; return the states sampled at ``t_eval``
    ``(samples, state size)``, the number of right-hand-side evaluations and the integrator's name.

    Raises :class:`IntegrationError` on solver failure, non-finite states or the time limit.
    """
    integrate = integrate_compiled if solver.integrator == "compiled" else integrate_solve_ivp
    ys, nfev = integrate(
        p,
        y0,
        t_eval,
        method=solver.method,
        rtol=solver.rtol,
        atol=solver.atol,
        max_wall_s=solver.max_wall_s,
    )
    return ys, nfev, f"{solver.integrator}:{solver.method}"


def integrate_solve_ivp(
    p: np.ndarray,
    y0: np.ndarray,
    t_eval: np.ndarray,
    *,
    method: str,
    rtol: float,
    atol: float,
    max_wall_s: float,
) -> tuple[np.ndarray, int]:
    """solve_ivp around the jitted kernel (the reference path)."""
    from scipy.integrate import solve_ivp  # lazy: scipy, slow to import

    deadline = time.perf_counter() + max_wall_s
    calls = [0]

    def fun(t: float, y: np.ndarray) -> np.ndarray:
        calls[0] += 1
        if calls[0] % 2000 == 0 and time.perf_counter() > deadline:
            raise _TimeLimit
        return rhs(t, y, p)

    try:
        sol = solve_ivp(
            fun,
            (float(t_eval[0]), float(t_eval[-1])),
            y0,
            method=method,
            t_eval=t_eval,
            rtol=rtol,
            atol=atol,
        )
    except _TimeLimit:
        raise IntegrationError(
            f"time limit: stopped after {max_wall_s:g} s (solver.max_wall_s)"
        ) from None
    if not sol.success:
        raise IntegrationError(f"solver failed ({method}): {sol.message}")
    ys = sol.y.T
    if ys.shape[0] != t_eval.size or not np.all(np.isfinite(ys)):
        raise IntegrationError(f"solver produced non-finite states ({method})")
    return ys, int(sol.nfev)


def prepare(experiment: Experiment) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kernel parameters ``p``, the initial state and the output times of one experiment
    (``stop: converged``: up to its most periods, :meth:`Protocol.max_periods_at`)."""
    p = pack_parameters(
        body=experiment.body,
        joints=list(experiment.joints),
        actuation=experiment.actuation,
        substrate=experiment.substrate,
        gravity_m_s2=experiment.gravity_m_s2,
    )
    proto = experiment.protocol
    omega = experiment.actuation.omega_rad_s
    t_eval = sample_times(omega, proto.max_periods_at(omega), proto.samples_per_period)
    servo_states = layout.state_size(p) - 2 * (experiment.body.n_links + 1)
    return p, initial_state(experiment.body.n_links, servo_states), t_eval


def trajectory(
    experiment: Experiment,
    p: np.ndarray,
    t_eval: np.ndarray,
    ys: np.ndarray,
    *,
    n_rhs_evals: int,
    integrator: str,
    integration_wall_s: float,
    outputs: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
    extrapolated_at: tuple[int, ...] = (),
    multiplier: float = math.nan,
) -> Trajectory:
    """The Trajectory of sampled states: full coordinates, accelerations, servo couple and, for
    a physical servo, its command, achieved angle and saturation. ``outputs`` are the first
    four if already computed (``q``, ``dq``, ``ddq``, ``tau`` of ``sample_outputs``)."""
    ys = np.ascontiguousarray(ys)
    q, dq, ddq, tau = sample_outputs(t_eval, ys, p) if outputs is None else outputs
    servo: dict[str, np.ndarray] = {}
    if experiment.actuation.servo.model != "ideal":
        phi_cmd, phi, dphi, saturated = servo_samples(t_eval, ys, p)
        servo = {
            "phi_cmd_rad": phi_cmd,
            "phi_rad": phi,
            "dphi_rad_s": dphi,
            "servo_saturated": saturated > 0.5,
        }
    return Trajectory(
        t_s=t_eval,
        q=q,
        dq=dq,
        ddq=ddq,
        tau_N_m=tau,
        lengths_m=np.asarray(experiment.body.lengths_m()),
        masses_kg=np.asarray(experiment.body.masses_kg()),
        n_rhs_evals=n_rhs_evals,
        integrator=integrator,
        integration_wall_s=integration_wall_s,
        extrapolated_at=extrapolated_at,
        gait_multiplier=multiplier,
        **servo,
    )


def warm_up(experiment: Experiment) -> float:
    """Compile (or load from numba's cache) the kernels a run of ``experiment`` needs, on its
    first three output samples; return the seconds it took. A run timed after this measures
    the integration, not the compilation."""
    start = time.perf_counter()
    p, y0, t_eval = prepare(experiment)
    short = t_eval[:3]
    ys, nfev, integrator = integrate(p, y0, short, experiment.solver)
    trajectory(
        experiment, p, short, ys, n_rhs_evals=nfev, integrator=integrator, integration_wall_s=0.0
    )
    return time.perf_counter() - start


def simulate(experiment: Experiment) -> Trajectory:
    """Run one experiment from rest and return its sampled trajectory: ``n_periods`` (``stop:
    fixed``) or up to the first period mark, after ``min_periods``, where the window speed is
    inside the budget (``stop: converged``, :func:`simulate_to_steady`)."""
    if experiment.protocol.stop == "converged":
        return simulate_to_steady(experiment)
    p, y0, t_eval = prepare(experiment)
    start = time.perf_counter()
    ys, nfev, integrator = integrate(p, y0, t_eval, experiment.solver)
    wall = time.perf_counter() - start
    return trajectory(
        experiment, p, t_eval, ys, n_rhs_evals=nfev, integrator=integrator, integration_wall_s=wall
    )


class _SegmentedSolveIvp:
    """solve_ivp period by period (the reference path of ``stop: converged``): each segment
    starts again from the state at the last mark; the time limit is the whole run's."""

    def __init__(self, p: np.ndarray, y0: np.ndarray, t_eval: np.ndarray, solver: Solver):
        self.p, self.t_eval, self.solver = p, t_eval, solver
        self.ys = np.empty((t_eval.size, y0.size))
        self.ys[0] = y0
        self.filled = 0
        self.nfev = 0
        self.deadline = time.perf_counter() + solver.max_wall_s

    def advance_to(self, last: int) -> None:
        left = self.deadline - time.perf_counter()
        if left <= 0:
            raise IntegrationError(
                f"time limit: stopped after {self.solver.max_wall_s:g} s (solver.max_wall_s)"
            )
        part = self.t_eval[self.filled : last + 1]
        ys, nfev = integrate_solve_ivp(
            self.p,
            self.ys[self.filled],
            part,
            method=self.solver.method,
            rtol=self.solver.rtol,
            atol=self.solver.atol,
            max_wall_s=left,
        )
        self.ys[self.filled + 1 : last + 1] = ys[1:]
        self.filled = last
        self.nfev += nfev

    def restart(self, mark: int, y: np.ndarray) -> None:
        """Continue from state ``y`` at sample ``mark`` (filled, the last one or an earlier one)."""
        self.ys[mark] = y
        self.filled = mark


class _RestartableCompiled:
    """The compiled integrator for ``stop: converged``: one :class:`CompiledRun` per segment
    between extrapolations, into one array of samples, under the whole run's time limit."""

    def __init__(self, p: np.ndarray, y0: np.ndarray, t_eval: np.ndarray, solver: Solver):
        self.p, self.t_eval, self.solver = p, t_eval, solver
        self.ys = np.empty((t_eval.size, y0.size))
        self.deadline = time.perf_counter() + solver.max_wall_s
        self.nfev_done = 0
        self._start(0, y0)

    def _start(self, mark: int, y: np.ndarray) -> None:
        self.offset = self.filled = mark
        self.run = CompiledRun(
            self.p,
            y,
            self.t_eval[mark:],
            method=self.solver.method,
            rtol=self.solver.rtol,
            atol=self.solver.atol,
            max_wall_s=max(self.deadline - time.perf_counter(), 1e-9),
        )
        self.ys[mark] = self.run.ys[0]

    @property
    def nfev(self) -> int:
        return self.nfev_done + self.run.nfev

    def advance_to(self, last: int) -> None:
        first = self.offset
        self.run.advance_to(last - first)
        self.ys[self.filled : last + 1] = self.run.ys[self.filled - first : last - first + 1]
        self.filled = last

    def restart(self, mark: int, y: np.ndarray) -> None:
        """Continue from state ``y`` at sample ``mark`` (filled, the last one or an earlier one)."""
        self.nfev_done += self.run.nfev
        self._start(mark, y)


# relative step of the finite-difference period map (gait_multiplier): large against the
# integration error of a period at the default rtol (1e-8), small against the gait's own scale
MULTIPLIER_STEP = 1e-4


def gait_multiplier(
    p: np.ndarray, y: np.ndarray, t_s: tuple[float, float], experiment: Experiment
) -> tuple[float, int]:
    """The largest Floquet multiplier (modulus) of the periodic gait through state ``y`` at
    time ``t_s[0]``, one drive period ``t_s`` long, and the evaluations it took.

    The period map is differentiated by forward differences on the state a gait returns to
    (:func:`undulate.steady.reduce_state`): one period from ``y`` and one from each coordinate
    moved by ``MULTIPLIER_STEP (1 + |z_i|)``, every one integrated from a fresh start with the
    run's solver, so that their integration errors are alike and largely cancel. Above 1 (by
    :data:`undulate.steady.UNSTABLE_MULTIPLIER`), a small deviation from the gait grows from one
    period to the next: the gait exists, but a body does not stay on it.
    """
    n_links = experiment.body.n_links
    relative = experiment.actuation.mode == "relative"
    t_pair = np.array(t_s, dtype=float)
    z0, ref = reduce_state(y, n_links, relative=relative)
    z0 = z0[0]
    nfev = 0

    def period(z: np.ndarray) -> np.ndarray:
        nonlocal nfev
        y_start = expand_state(z, y, float(ref[0]), n_links, relative=relative)
        ys, n, _ = integrate(p, y_start, t_pair, experiment.solver)
        nfev += n
        return reduce_state(ys[-1], n_links, relative=relative)[0][0]

    f0 = period(z0)
    jac = np.empty((z0.size, z0.size))
    for i in range(z0.size):
        h = MULTIPLIER_STEP * (1.0 + abs(z0[i]))
        z = z0.copy()
        z[i] += h
        jac[:, i] = (period(z) - f0) / h
    return float(np.max(np.abs(np.linalg.eigvals(jac)))), nfev


# Periods in a row with a joint bent past body.max_bend_rad after which a run from rest is
# folded for good and stops: a fold in the transient from rest lasts 1-3 periods and the gait
# after it may be sound ((5,1,5) at 45-50 rad/s); a fold that lasts lasts hundreds of periods.
FOLDED_PERIODS = 10


def _bends_past(q: np.ndarray, limit_rad: float) -> bool:
    """Does any joint of the samples ``q`` (samples, N + 2) bend by more than ``limit_rad``?"""
    return bool(np.max(np.abs(np.diff(q[:, 2:], axis=1))) > limit_rad)


def simulate_to_steady(experiment: Experiment) -> Trajectory:
    """Integrate period by period and stop at the first period mark, after ``min_periods``,
    where the estimated remaining error of the window speed is inside the budget
    (:func:`undulate.steady.steady_of_samples`), or at the most periods
    (:meth:`Protocol.max_periods_at`) unsettled. The trajectory ends at that mark; its metrics
    say whether it settled (``converged``).

    Once a segment has ``jump_periods`` periods, the run continues from the periodic state its
    period marks approach (:func:`undulate.steady.agreed_limit_state`: two extrapolations of
    overlapping marks must agree, else it tries again a period later) instead of integrating
    the transient out; the estimate is then taken on the periods since the last such jump, once
    there are ``settle_periods`` of them, so a run is judged by what it integrated from there.
    No jump is made that would leave fewer than ``settle_periods`` before the most periods, so
    the averaging window never straddles one, and at most ``max_jumps``: a run whose marks
    approach no periodic state (an irregular gait) integrates on plainly from the last one.
    A run from rest whose body stays folded (a joint bent past ``body.max_bend_rad`` in
    :data:`FOLDED_PERIODS` periods in a row: the model has no contact between links) stops
    there, its window folded and its metrics saying so; a brief fold in the transient does not
    stop it. A jumped segment that folds goes back to integrate from the first jump's state, as
    an unstable gait does.
    A run that settles after a jump has its gait's stability measured (:func:`gait_multiplier`):
    a jump finds a periodic gait whether or not a body started from rest would stay on it. If
    the gait is unstable, or if ``max_jumps`` jumps found none, the run goes back to the state
    its first jump left and integrates on plainly from there, as the plain stop would: a jumped
    run reports a stable gait it verified, or what the run from rest gives.
    """
    proto, solver = experiment.protocol, experiment.solver
    p, y0, t_eval = prepare(experiment)
    spp = proto.samples_per_period
    n_max = (t_eval.size - 1) // spp
    start = time.perf_counter()
    if solver.integrator == "compiled":
        run: _RestartableCompiled | _SegmentedSolveIvp = _RestartableCompiled(p, y0, t_eval, solver)
    else:
        run = _SegmentedSolveIvp(p, y0, t_eval, solver)
    n_q = experiment.body.n_links + 2
    q, dq, ddq = (np.empty((t_eval.size, n_q)) for _ in range(3))
    tau = np.empty(t_eval.size)
    lengths = np.asarray(experiment.body.lengths_m())
    masses = np.asarray(experiment.body.masses_kg())
    relative = experiment.actuation.mode == "relative"
    done = 0  # samples whose outputs are computed: 0 .. done - 1
    periods = n_max
    segment = 0  # the period mark the current segment started from
    jumps: list[int] = []
    first: tuple[int, np.ndarray] | None = None  # the first jump's mark and the state it left
    may_jump = proto.jump_periods > 0
    multiplier, extra_nfev = math.nan, 0
    bent_periods = 0  # consecutive periods, up to this one, with a joint bent past the limit

    def outputs_at(sl: slice) -> None:
        q[sl], dq[sl], ddq[sl], tau[sl] = sample_outputs(
            t_eval[sl], np.ascontiguousarray(run.ys[sl]), p
        )

    k = 0
    while k < n_max:
        k += 1
        end = k * spp
        run.advance_to(end)
        if not np.all(np.isfinite(run.ys[done : end + 1])):
            raise IntegrationError(f"solver produced non-finite states ({solver.method})")
        outputs_at(slice(done, end + 1))
        bent = _bends_past(q[done : end + 1], experiment.body.max_bend_rad)
        done = end + 1
        bent_periods = bent_periods + 1 if bent else 0
        if bent_periods >= FOLDED_PERIODS and not jumps and k >= proto.n_avg:
            # the run from rest stays folded: its window is folded wherever it stops, and the
            # model, which has no contact between links, does not hold there
            periods = k
            break
        length = k - segment
        checked = k >= proto.min_periods and (not jumps or length >= proto.settle_periods)
        since = q[segment * spp : done]  # the periods since the last jump
        jump = may_jump and proto.jump_periods <= length and k + proto.settle_periods <= n_max
        # a run already inside the budget is not sent anywhere
        inside = (checked or jump) and steady_of_samples(since, lengths, masses, experiment).settled
        back = False
        if bent and jumps:
            back = True  # the gait a jump found folds: what does the run from rest do?
        elif inside and checked:
            if not jumps:
                periods = k
                break
            # settled on a gait it was sent to: is the gait stable?
            m, n = gait_multiplier(
                p, run.ys[end - spp], (t_eval[end - spp], t_eval[end]), experiment
            )
            extra_nfev += n
            if m <= UNSTABLE_MULTIPLIER:
                periods, multiplier = k, m
                break
            back = True  # a body started from rest leaves that gait: where does it go?
        elif jump and not inside:
            if len(jumps) >= proto.max_jumps:
                back = True  # the jumps found no gait: integrate the run from rest instead
            else:
                marks = run.ys[(k - proto.jump_periods) * spp : done : spp]
                y_star = agreed_limit_state(marks, experiment.body.n_links, relative=relative)
                if y_star is not None:
                    if first is None:
                        first = (k, run.ys[end].copy())
                    run.restart(end, y_star)
                    outputs_at(slice(end, end + 1))
                    segment = k
                    jumps.append(k)
        if back and first is not None:
            # continue plainly from the state the first jump left, as if it never jumped
            k, y_first = first
            run.restart(k * spp, y_first)
            outputs_at(slice(k * spp, k * spp + 1))
            done, segment, jumps, may_jump = k * spp + 1, 0, [], False
            bent_periods = 0
    nfev = run.nfev + extra_nfev
    wall = time.perf_counter() - start
    n = periods * spp + 1
    return trajectory(
        experiment,
        p,
        t_eval[:n],
        run.ys[:n],
        n_rhs_evals=nfev,
        integrator=f"{solver.integrator}:{solver.method}",
        integration_wall_s=wall,
        outputs=(q[:n], dq[:n], ddq[:n], tau[:n]),
        extrapolated_at=tuple(jumps),
        multiplier=multiplier,
    )
