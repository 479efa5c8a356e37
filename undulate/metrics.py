"""What a run measures, computed with array operations from a Trajectory.

All lengths leave this module in mm and speeds in mm/s (the paper's units); the names say so.
Everything is measured over the averaging window, the last ``n_avg`` drive periods.

Two lengths are easy to confuse:

- the **stride length** ``stride_length_mm`` is how far each link centre's path moves along the
  heading per drive period (speed x period at steady state): a property of the paths on the
  ground. Earlier versions called it ``wavelength_mm``; that column is kept as an alias for one
  release.
- the **body wavelength** ``body_wavelength_mm`` is the length of the bending wave along the body
  itself. Each joint's bending angle ``alpha_j = theta_{j+1} - theta_j`` is reduced to its first
  Fourier harmonic at the drive frequency, ``c_j = (2/M) sum_k alpha_j(t_k) exp(-i omega t_k)``
  over the window's ``M`` samples. The phase of joint ``j`` lags that of the head-side joint
  ``N-1`` by ``phase_lag_joint{j}_rad`` (neighbouring joints' phase differences taken in
  ``(-pi, pi]`` and summed from the head). A least-squares line through phase against the
  joints' arc-length positions from the tail tip gives the wave number ``k`` [rad/m]; the body
  wavelength is ``2 pi / k`` (NaN unless the wave travels from head to tail, ``k > 0``) and
  ``waves_on_body = k L / (2 pi)`` for a body of length ``L`` (negative for a wave travelling
  towards the head). A joint that does not bend has no phase: then all of these are NaN.

The lateral amplitude envelope ``amplitude_p{j}_mm`` is half the peak-to-peak displacement of
each joint point ``p_0`` (tail tip) .. ``p_N`` (head tip) perpendicular to the window's
centre-of-mass displacement; ``amplitude_link{i}_mm`` is the same at the link centres.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, fields
from typing import ClassVar

import numpy as np

from undulate import friction_laws, steady, storage
from undulate.config import Experiment
from undulate.physics.kinematics import centre_of_mass, centre_velocities, centres, joint_points
from undulate.simulation import Trajectory
from undulate.steady import steady_state, window_heading

# Per-period displacements below this are "not moving": convergence_rel_change compares
# changes against max(|d|, this floor) so a body at rest does not divide by zero.
CONVERGENCE_FLOOR_M = 1e-6
# The start of a folded run's message (a joint bent past body.max_bend_rad): tables count them.
FOLDED_MESSAGE = "folded body"
# A joint whose first-harmonic bending amplitude is below this does not bend: it has no phase.
BEND_FLOOR_RAD = 1e-9

# Per-body profiles (tuples, tail to head): each becomes one column per entry in tables
# (``flat``), named by this template; ``period_displacement_mm`` and the arc-length positions
# stay lists (summary.json only).
PROFILE_COLUMNS = {
    "link_amplitudes_mm": ("amplitude_link{}_mm", 1),
    "point_amplitudes_mm": ("amplitude_p{}_mm", 0),
    "joint_bend_amplitudes_rad": ("bend_amplitude_joint{}_rad", 1),
    "joint_phase_lags_rad": ("phase_lag_joint{}_rad", 1),
}
LIST_ONLY = ("period_displacement_mm", "point_arc_length_mm")


@dataclass(frozen=True)
class Metrics:
    """Window-averaged measures of one run. Units are in the names (see :meth:`units`)."""

    speed_mm_s: float
    net_speed_mm_s: float
    drift_rad: float
    heading_rad: float
    link_amplitudes_mm: tuple[float, ...]
    tail_amplitude_mm: float
    stride_length_mm: float
    wavelength_mm: float  # alias of stride_length_mm, kept for one release
    point_amplitudes_mm: tuple[float, ...]
    joint_bend_amplitudes_rad: tuple[float, ...]
    joint_phase_lags_rad: tuple[float, ...]
    phase_lag_rad: float
    body_wavelength_mm: float
    waves_on_body: float
    froude: float
    mu_n_max: float
    tau_mean_abs_N_m: float
    tau_max_abs_N_m: float
    power_mean_positive_W: float
    cost_of_transport: float
    servo_amplitude_rad: float
    tracking_error_rms_rad: float
    tracking_error_max_rad: float
    servo_rate_max_rad_s: float
    servo_saturated_pct: float
    period_displacement_mm: tuple[float, ...]
    convergence_rel_change: float
    converged: bool
    periods_integrated: int
    steady_speed_mm_s: float
    steady_error_mm_s: float
    steady_rel_change: float
    gait_multiplier: float
    bend_max_rad: float
    period_s: float
    point_arc_length_mm: tuple[float, ...]

    def as_dict(self) -> dict[str, object]:
        """What ``summary.json`` holds: every table column under its table name (``flat``),
        plus the profiles along the body and the per-period displacements as lists."""
        lists = asdict(self)
        out: dict[str, object] = dict(self.flat())
        out.update({k: list(lists[k]) for k in (*PROFILE_COLUMNS, *LIST_ONLY)})
        return out

    def flat(self) -> dict[str, float | bool]:
        """Scalar metrics, one table column each; profiles become one column per entry
        (``amplitude_link{i}_mm``, ``amplitude_p{j}_mm``, ``bend_amplitude_joint{j}_rad``,
        ``phase_lag_joint{j}_rad``)."""
        out: dict[str, float | bool] = {}
        for key, value in asdict(self).items():
            if key in PROFILE_COLUMNS:
                template, first = PROFILE_COLUMNS[key]
                out.update({template.format(i + first): v for i, v in enumerate(value)})
            elif key not in LIST_ONLY:
                out[key] = value
        return out

    def units(self) -> dict[str, str]:
        """The unit of every key of :meth:`as_dict` ('1' dimensionless, '' flags)."""
        return storage.column_units(list(self.as_dict()))


def flat_columns(n_links: int) -> list[str]:
    """The names of :meth:`Metrics.flat` for a body of ``n_links`` links, in order."""
    counts = {
        "link_amplitudes_mm": n_links,
        "point_amplitudes_mm": n_links + 1,
        "joint_bend_amplitudes_rad": n_links - 1,
        "joint_phase_lags_rad": n_links - 1,
    }
    names: list[str] = []
    for f in fields(Metrics):
        if f.name in PROFILE_COLUMNS:
            template, first = PROFILE_COLUMNS[f.name]
            names += [template.format(i + first) for i in range(counts[f.name])]
        elif f.name not in LIST_ONLY:
            names.append(f.name)
    return names


@dataclass(frozen=True)
class BodyWave:
    """The bending wave along the body (see the module docstring). Joints tail to head."""

    bend_amplitudes_rad: tuple[float, ...]
    phase_lags_rad: tuple[float, ...]
    phase_lag_rad: float
    wave_number_rad_m: float
    body_wavelength_m: float
    waves_on_body: float


def body_wave(
    t_s: np.ndarray, theta_rad: np.ndarray, lengths_m: np.ndarray, omega_rad_s: float
) -> BodyWave:
    """First-harmonic bending amplitude and phase of every joint, and the wave they make.

    ``t_s`` (M,) uniformly spaced samples covering whole drive periods (one end excluded),
    ``theta_rad`` (M, N) absolute link angles, ``lengths_m`` (N,).
    """
    alpha = np.diff(theta_rad, axis=1)  # (M, N-1) bending of joints 1 .. N-1
    c = 2.0 * np.mean(alpha * np.exp(-1j * omega_rad_s * t_s)[:, None], axis=0)
    amp = np.abs(c)
    n_joints = amp.size
    s_joint = np.cumsum(lengths_m)[:-1]  # joint j sits at the head end of link j
    total = float(np.sum(lengths_m))
    if n_joints < 2 or amp.min() < BEND_FLOOR_RAD:
        nan = (math.nan,) * n_joints
        return BodyWave(tuple(float(a) for a in amp), nan, math.nan, math.nan, math.nan, math.nan)
    step = np.angle(c[1:] * np.conj(c[:-1]))  # phase(j+1) - phase(j), in (-pi, pi]
    phase = np.concatenate([[0.0], np.cumsum(step)])  # unwrapped along the body
    lags = phase[-1] - phase
    k = float(np.polyfit(s_joint, phase, 1)[0])
    wavelength = 2.0 * math.pi / k if k > 0 else math.nan
    return BodyWave(
        bend_amplitudes_rad=tuple(float(a) for a in amp),
        phase_lags_rad=tuple(float(v) for v in lags),
        phase_lag_rad=float(lags[0]),
        wave_number_rad_m=k,
        body_wavelength_m=wavelength,
        waves_on_body=k * total / (2.0 * math.pi),
    )


def not_converged_message(
    error_mm_s: float | None,
    periods: int | None,
    experiment: Experiment,
    multiplier: float | None = None,
    bend_max_rad: float | None = None,
) -> str:
    """Why a run is not ``converged``: its body folded (a joint bent ``bend_max_rad`` past
    ``body.max_bend_rad``), the gait it settled on is unstable (its largest Floquet
    multiplier ``multiplier``), or its estimated remaining error against the budget, and
    whether the ``converged`` stop gave up at its most periods."""
    proto = experiment.protocol
    limit = experiment.body.max_bend_rad
    if bend_max_rad is not None and bend_max_rad > limit:
        return (
            f"{FOLDED_MESSAGE}: a joint bends by {bend_max_rad:.2f} rad in the averaging "
            f"window, past {limit:.2f} rad (body.max_bend_rad), where neighbouring modules "
            "would touch; the model has no contact between links, so this gait says nothing "
            f"about a robot and its speed has no error bound (after {periods} periods)"
        )
    if multiplier is not None and multiplier > steady.UNSTABLE_MULTIPLIER:
        return (
            f"unstable gait: the run settled after {periods} periods on a periodic gait whose "
            f"largest Floquet multiplier is {multiplier:.4f} (a deviation grows e-fold in about "
            f"{1.0 / math.log(multiplier):.0f} periods), so a body started from rest leaves it; "
            "the metrics are the gait's"
        )
    budget = (
        f"the budget max({proto.steady_rtol:g} x speed, {proto.steady_atol_mm_s:g} mm/s) "
        "(protocol.steady_rtol, protocol.steady_atol_mm_s)"
    )
    after = f" after {periods} periods" if periods is not None else ""
    if error_mm_s is None or not math.isfinite(error_mm_s):
        text = (
            f"window speed not settled{after}: no steady-state estimate (fewer than "
            f"{steady.MIN_ESTIMATE_PERIODS} periods, or no converging tail)"
        )
    else:
        text = (
            f"window speed not settled{after}: estimated remaining error {error_mm_s:.3g} mm/s "
            f"is over {budget}"
        )
    omega = experiment.actuation.omega_rad_s
    if proto.stop == "converged" and periods is not None and periods >= proto.max_periods_at(omega):
        text += "; the run stopped at its most periods (protocol.max_periods, protocol.max_time_s)"
    elif proto.stop == "fixed":
        text += "; run more periods (protocol.n_periods) or use protocol.stop=converged"
    return text


@dataclass(frozen=True)
class PathMeasures:
    """What the paths of a body's points say over a window (see :func:`path_measures`)."""

    heading_rad: float
    speed_m_s: float
    net_speed_m_s: float
    drift_rad: float
    centre_amplitudes_m: np.ndarray
    point_amplitudes_m: np.ndarray
    stride_length_m: float


def path_measures(
    com_m: np.ndarray,
    points_m: np.ndarray,
    centres_m: np.ndarray,
    samples_per_period: int,
    window_s: float,
) -> PathMeasures:
    """Heading, speed, drift, lateral amplitudes and stride length over a window (§7 of
    docs/model.md).

    ``com_m`` (M, 2) the centre of mass, ``points_m`` (M, P, 2) points tail to head (the chord
    from the first to the last gives the heading; their amplitudes are the envelope),
    ``centres_m`` (M, C, 2) the points whose amplitudes and per-period shift are measured, all
    sampled uniformly with ``samples_per_period`` samples per drive period over a window of
    ``window_s`` (both ends included, ``M - 1`` samples long).
    """
    heading = window_heading(points_m)
    h = np.array([math.cos(heading), math.sin(heading)])

    disp = com_m[-1] - com_m[0]
    speed = float(disp @ h) / window_s
    net_speed = float(np.hypot(*disp)) / window_s
    drift = math.atan2(h[0] * disp[1] - h[1] * disp[0], float(h @ disp))

    # amplitudes perpendicular to the window's displacement (heading if it did not move)
    d_norm = float(np.hypot(*disp))
    along = disp / d_norm if d_norm > 0 else h
    perp = np.array([-along[1], along[0]])
    lateral = centres_m @ perp
    amplitudes = 0.5 * (lateral.max(axis=0) - lateral.min(axis=0))
    lateral_p = points_m @ perp  # (s, P): the envelope at the points, tail to head
    point_amplitudes = 0.5 * (lateral_p.max(axis=0) - lateral_p.min(axis=0))

    # stride length: shift of each centre path per period along the heading
    spp = samples_per_period
    shift = (centres_m[spp:] - centres_m[:-spp]) @ h  # (s - spp, C)
    return PathMeasures(
        heading_rad=heading,
        speed_m_s=speed,
        net_speed_m_s=net_speed,
        drift_rad=drift,
        centre_amplitudes_m=amplitudes,
        point_amplitudes_m=point_amplitudes,
        stride_length_m=float(shift.mean()),
    )


def servo_measures(
    traj: Trajectory | RawWindow, window: slice, achieved_rad: np.ndarray, rate_rad_s: np.ndarray
) -> dict[str, float]:
    """The servo over the window (docs/model.md §7): achieved amplitude (half range of the
    servo angle ``phi``), tracking error ``phi - phi_cmd`` (RMS and max |.|), peak |rate| and the
    share of time saturated [%]. The ideal servo (no command recorded) tracks exactly."""
    if traj.phi_cmd_rad is None or traj.servo_saturated is None:
        error = np.zeros_like(achieved_rad)
        saturated = 0.0
    else:
        error = achieved_rad - traj.phi_cmd_rad[window]
        saturated = float(np.mean(traj.servo_saturated[window]))
    return {
        "servo_amplitude_rad": float(0.5 * np.ptp(achieved_rad)),
        "tracking_error_rms_rad": float(np.sqrt(np.mean(error**2))),
        "tracking_error_max_rad": float(np.max(np.abs(error))),
        "servo_rate_max_rad_s": float(np.max(np.abs(rate_rad_s))),
        "servo_saturated_pct": 100.0 * saturated,
    }


@dataclass(frozen=True)
class RawWindow:
    """What every metric needs of a run: the samples of its averaging window (the last
    ``n_avg`` periods, both ends included: ``n_avg * samples_per_period + 1`` samples) and the
    centre of mass at every period mark of the whole run. The run cache stores this, so metrics
    are computed when a table is read and a new metric needs no new simulation.

    ``t_s``, ``tau_N_m`` (W,), ``q``, ``dq`` (W, N + 2), ``period_com_m`` (periods + 1, 2),
    ``lengths_m``, ``masses_kg`` (N,); the servo command ``phi_cmd_rad`` and ``servo_saturated``
    (W,) or None for the ideal servo; ``extrapolated_at`` (J,) the period marks where ``stop:
    converged`` continued from an extrapolated state, or None when it never did (the steady
    state is estimated from the periods after the last one); ``gait_multiplier`` (1,) the
    largest Floquet multiplier of the gait such a run settled on, or None where not measured.
    """

    t_s: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau_N_m: np.ndarray
    period_com_m: np.ndarray
    lengths_m: np.ndarray
    masses_kg: np.ndarray
    phi_cmd_rad: np.ndarray | None = None
    servo_saturated: np.ndarray | None = None
    extrapolated_at: np.ndarray | None = None
    gait_multiplier: np.ndarray | None = None

    ARRAYS: ClassVar[tuple[str, ...]] = (
        "t_s",
        "q",
        "dq",
        "tau_N_m",
        "period_com_m",
        "lengths_m",
        "masses_kg",
        "phi_cmd_rad",
        "servo_saturated",
        "extrapolated_at",
        "gait_multiplier",
    )

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays by name (the servo ones only for a physical servo)."""
        return {k: getattr(self, k) for k in self.ARRAYS if getattr(self, k) is not None}


def _window(traj: Trajectory, n_avg: int, samples_per_period: int) -> slice:
    end = traj.t_s.size - 1
    return slice(end - n_avg * samples_per_period, end + 1)


def window_of(traj: Trajectory, experiment: Experiment) -> RawWindow:
    """The raw window of a trajectory (see :class:`RawWindow`)."""
    proto = experiment.protocol
    spp = proto.samples_per_period
    win = _window(traj, proto.n_avg, spp)
    n_per = (traj.t_s.size - 1) // spp
    # of the whole run, then every period mark: numpy's sums depend on the array's layout, so
    # this gives the marks to the last bit as before
    com = centre_of_mass(traj.q, traj.lengths_m, traj.masses_kg)[::spp]

    def cut(a: np.ndarray | None) -> np.ndarray | None:
        return None if a is None else np.ascontiguousarray(a[win])

    return RawWindow(
        t_s=cut(traj.t_s),
        q=cut(traj.q),
        dq=cut(traj.dq),
        tau_N_m=cut(traj.tau_N_m),
        period_com_m=np.ascontiguousarray(com[: n_per + 1]),
        lengths_m=np.asarray(traj.lengths_m, dtype=float),
        masses_kg=np.asarray(traj.masses_kg, dtype=float),
        phi_cmd_rad=cut(traj.phi_cmd_rad),
        servo_saturated=cut(traj.servo_saturated),
        # stored as floats (the run cache keeps float and bool arrays): whole period marks
        extrapolated_at=(
            np.asarray(traj.extrapolated_at, dtype=float) if traj.extrapolated_at else None
        ),
        gait_multiplier=(
            None if math.isnan(traj.gait_multiplier) else np.array([traj.gait_multiplier])
        ),
    )


def _period_marks(marks: np.ndarray, samples_per_period: int) -> np.ndarray:
    """The period marks as the strided view of a whole run's centre of mass (which
    :func:`centre_of_mass` returns column-major) that they were taken from: numpy's matrix
    product picks its summation by the memory layout, and this layout gives the per-period
    displacements to the last bit as they were computed before the run cache stored raw
    windows (a contiguous copy differs in the last digit)."""
    full = np.empty(((marks.shape[0] - 1) * samples_per_period + 1, 2), order="F")
    full[::samples_per_period] = marks
    return full[::samples_per_period]


def compute_metrics(traj: Trajectory, experiment: Experiment) -> Metrics:
    """Every metric of a run over its averaging window (the last ``n_avg`` periods)."""
    return metrics_of(window_of(traj, experiment), experiment)


def metrics_of(raw: RawWindow, experiment: Experiment) -> Metrics:
    """Every metric of a run from its raw window (:func:`window_of`)."""
    proto = experiment.protocol
    spp = proto.samples_per_period
    period = 2.0 * math.pi / experiment.actuation.omega_rad_s
    window_len = proto.n_avg * period
    lengths, masses = raw.lengths_m, raw.masses_kg
    q, dq = raw.q, raw.dq

    com = centre_of_mass(q, lengths, masses)
    path = path_measures(com, joint_points(q, lengths), centres(q, lengths), spp, window_len)
    heading, speed, net_speed, drift = (
        path.heading_rad,
        path.speed_m_s,
        path.net_speed_m_s,
        path.drift_rad,
    )
    h = np.array([math.cos(heading), math.sin(heading)])
    amplitudes, point_amplitudes = path.centre_amplitudes_m, path.point_amplitudes_m
    wavelength = path.stride_length_m

    # body wave: first harmonic of each joint's bending over whole periods (last sample is
    # the first of the next period, so it is left out)
    whole = slice(0, q.shape[0] - 1)
    wave = body_wave(raw.t_s[whole], q[whole, 2:], lengths, experiment.actuation.omega_rad_s)

    # friction dominance: Froude number with the largest normal coefficient reached
    v_c = centre_velocities(q, dq, lengths)
    th = q[:, 2:]
    v_n = np.abs(-v_c[..., 0] * np.sin(th) + v_c[..., 1] * np.cos(th))
    mu_n = friction_laws.mu_max(experiment.substrate.normal, float(v_n.max()))
    g = experiment.gravity_m_s2
    froude = wavelength / (mu_n * period**2 * g) if mu_n > 0 else math.nan

    # actuator: couple, power, cost of transport (window mean over whole periods)
    body = whole
    tau = raw.tau_N_m[body]
    if experiment.actuation.mode == "relative":
        rate = dq[body, -1] - dq[body, -2]
        achieved = q[body, -1] - q[body, -2]
    else:
        rate = dq[body, -1]
        achieved = q[body, -1]
    power = tau * rate
    servo = servo_measures(raw, body, achieved, rate)
    p_pos = float(np.mean(np.maximum(power, 0.0)))
    v_m_s = speed
    total_mass = float(masses.sum())
    cot = p_pos / (total_mass * g * v_m_s) if v_m_s > 0 else math.nan

    # convergence of the per-period displacement along the heading
    per_period = np.diff(_period_marks(raw.period_com_m, spp), axis=0) @ h
    last, prev = per_period[-1], per_period[-2]
    rel_change = float(abs(last - prev) / max(abs(last), CONVERGENCE_FLOOR_M))
    # converged: the estimated remaining error of the window speed is inside the budget, from
    # the periods integrated since the last extrapolation (the one before it ends on a jump)
    jumps = raw.extrapolated_at
    since = int(jumps[-1]) if jumps is not None and jumps.size else 0
    est = steady_state(per_period[since:], experiment)
    multiplier = float(raw.gait_multiplier[0]) if raw.gait_multiplier is not None else math.nan
    unstable = multiplier > steady.UNSTABLE_MULTIPLIER  # False for NaN
    # a folded body (a joint bent past body.max_bend_rad, its links crossing) is outside the
    # model, which has no contact between links: its speed has no bound on what a robot does
    bend_max = float(np.max(np.abs(np.diff(q[:, 2:], axis=1))))
    folded = bend_max > experiment.body.max_bend_rad

    return Metrics(
        speed_mm_s=1e3 * speed,
        net_speed_mm_s=1e3 * net_speed,
        drift_rad=drift,
        heading_rad=heading,
        link_amplitudes_mm=tuple(float(a) for a in 1e3 * amplitudes),
        tail_amplitude_mm=float(1e3 * amplitudes[0]),
        stride_length_mm=1e3 * wavelength,
        wavelength_mm=1e3 * wavelength,
        point_amplitudes_mm=tuple(float(a) for a in 1e3 * point_amplitudes),
        joint_bend_amplitudes_rad=wave.bend_amplitudes_rad,
        joint_phase_lags_rad=wave.phase_lags_rad,
        phase_lag_rad=wave.phase_lag_rad,
        body_wavelength_mm=1e3 * wave.body_wavelength_m,
        waves_on_body=wave.waves_on_body,
        froude=froude,
        mu_n_max=mu_n,
        tau_mean_abs_N_m=float(np.mean(np.abs(tau))),
        tau_max_abs_N_m=float(np.max(np.abs(tau))),
        power_mean_positive_W=p_pos,
        cost_of_transport=cot,
        **servo,
        period_displacement_mm=tuple(float(d) for d in 1e3 * per_period),
        convergence_rel_change=rel_change,
        converged=est.settled and not unstable and not folded,
        periods_integrated=int(per_period.size),
        steady_speed_mm_s=1e3 * est.limit_m_s,
        steady_error_mm_s=(
            1e3 * est.error_m_s if math.isfinite(est.error_m_s) and not folded else math.nan
        ),
        steady_rel_change=est.rel_error,
        gait_multiplier=multiplier,
        bend_max_rad=bend_max,
        period_s=period,
        point_arc_length_mm=tuple(
            float(v) for v in 1e3 * np.concatenate([[0.0], np.cumsum(lengths)])
        ),
    )


# ------------------------------------------------------------------ metrics as table columns
Value = float | bool | None


@dataclass(frozen=True)
class MetricSet:
    """A group of table columns computed from a run's raw window: a pure function, versioned.

    ``columns(n_links)`` names the columns in order; ``compute(raw, experiment)`` returns them
    (any other key is an error). Raise ``version`` whenever ``compute`` changes what it gives:
    the run cache keeps computed columns by :func:`metrics_version`, never re-simulates.
    """

    version: int
    columns: Callable[[int], list[str]]
    compute: Callable[[RawWindow, Experiment], Mapping[str, Value]]


def _core(raw: RawWindow, experiment: Experiment) -> Mapping[str, Value]:
    return metrics_of(raw, experiment).flat()


# The metric columns of every table, in this order. A new metric is one entry here: a re-run of
# any study fills its column from the stored runs without simulating again.
METRIC_SETS: dict[str, MetricSet] = {
    "core": MetricSet(version=3, columns=flat_columns, compute=_core)
}


def metrics_version() -> str:
    """The identity of :data:`METRIC_SETS` (their names and versions), 16 hex digits."""
    text = ";".join(f"{name}={m.version}" for name, m in METRIC_SETS.items())
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def metric_columns(n_links: int) -> list[str]:
    """Every metric column of a body of ``n_links`` links, in table order."""
    return [c for m in METRIC_SETS.values() for c in m.columns(n_links)]


def metric_row(raw: RawWindow, experiment: Experiment) -> dict[str, Value]:
    """Every metric column of one run, in table order; raises whatever a metric raises, or
    ValueError when a metric set gives other columns than it names."""
    n_links = int(raw.lengths_m.size)
    row: dict[str, Value] = {}
    for name, m in METRIC_SETS.items():
        values = dict(m.compute(raw, experiment))
        wanted = m.columns(n_links)
        if list(values) != wanted:
            raise ValueError(
                f"metric set {name!r} gave columns {sorted(values)}, not {sorted(wanted)}"
            )
        row.update(values)
    return row
