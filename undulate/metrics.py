"""What a run measures (model.md §7), computed with array operations from a Trajectory.

All lengths leave this module in mm and speeds in mm/s (the paper's units); the names say so.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from undulate.config import Experiment, mu_max
from undulate.physics.kinematics import centre_of_mass, centre_velocities, centres, joint_points
from undulate.simulation import Trajectory

# Per-period displacements below this are "not moving": the convergence test compares
# changes against max(|d|, this floor) so a body at rest does not divide by zero.
CONVERGENCE_FLOOR_M = 1e-6

UNITS = {
    "speed_mm_s": "mm/s",
    "net_speed_mm_s": "mm/s",
    "drift_rad": "rad",
    "heading_rad": "rad",
    "tail_amplitude_mm": "mm",
    "wavelength_mm": "mm",
    "froude": "1",
    "mu_n_max": "1",
    "tau_mean_abs_N_m": "N m",
    "tau_max_abs_N_m": "N m",
    "power_mean_positive_W": "W",
    "cost_of_transport": "1",
    "convergence_rel_change": "1",
    "converged": "bool",
    "period_displacement_mm": "mm",
    "link_amplitudes_mm": "mm",
    "period_s": "s",
}


@dataclass(frozen=True)
class Metrics:
    """Window-averaged measures of one run. Units are in the names (see ``UNITS``)."""

    speed_mm_s: float
    net_speed_mm_s: float
    drift_rad: float
    heading_rad: float
    link_amplitudes_mm: tuple[float, ...]
    tail_amplitude_mm: float
    wavelength_mm: float
    froude: float
    mu_n_max: float
    tau_mean_abs_N_m: float
    tau_max_abs_N_m: float
    power_mean_positive_W: float
    cost_of_transport: float
    period_displacement_mm: tuple[float, ...]
    convergence_rel_change: float
    converged: bool
    period_s: float

    def as_dict(self) -> dict[str, object]:
        return asdict(self)

    def flat(self) -> dict[str, float | bool]:
        """Scalar metrics only, with per-link amplitudes as ``amplitude_link{i}_mm`` columns."""
        out: dict[str, float | bool] = {}
        for key, value in asdict(self).items():
            if key == "link_amplitudes_mm":
                out.update({f"amplitude_link{i + 1}_mm": v for i, v in enumerate(value)})
            elif key != "period_displacement_mm":
                out[key] = value
        return out


def _window(traj: Trajectory, n_avg: int, samples_per_period: int) -> slice:
    end = traj.t_s.size - 1
    return slice(end - n_avg * samples_per_period, end + 1)


def compute_metrics(traj: Trajectory, experiment: Experiment) -> Metrics:
    """All metrics of model.md §7 over the last ``n_avg`` periods."""
    proto = experiment.protocol
    spp = proto.samples_per_period
    period = 2.0 * math.pi / experiment.actuation.omega_rad_s
    win = _window(traj, proto.n_avg, spp)
    window_len = proto.n_avg * period
    lengths, masses = traj.lengths_m, traj.masses_kg

    com = centre_of_mass(traj.q, lengths, masses)
    points = joint_points(traj.q[win], lengths)
    chord = points[:, -1] - points[:, 0]
    chord_angle = np.arctan2(chord[:, 1], chord[:, 0])
    heading = math.atan2(np.mean(np.sin(chord_angle)), np.mean(np.cos(chord_angle)))
    h = np.array([math.cos(heading), math.sin(heading)])

    disp = com[win.stop - 1] - com[win.start]
    speed = float(disp @ h) / window_len
    net_speed = float(np.hypot(*disp)) / window_len
    drift = math.atan2(h[0] * disp[1] - h[1] * disp[0], float(h @ disp))

    # amplitudes perpendicular to the window's displacement (heading if it did not move)
    d_norm = float(np.hypot(*disp))
    along = disp / d_norm if d_norm > 0 else h
    perp = np.array([-along[1], along[0]])
    c_win = centres(traj.q[win], lengths)  # (s, N, 2)
    lateral = c_win @ perp
    amplitudes = 0.5 * (lateral.max(axis=0) - lateral.min(axis=0))

    # stride wavelength: shift of each centre path per period along the heading
    shift = (c_win[spp:] - c_win[:-spp]) @ h  # (s - spp, N)
    wavelength = float(shift.mean())

    # friction dominance: Froude number with the largest normal coefficient reached
    v_c = centre_velocities(traj.q[win], traj.dq[win], lengths)
    th = traj.q[win, 2:]
    v_n = np.abs(-v_c[..., 0] * np.sin(th) + v_c[..., 1] * np.cos(th))
    mu_n = mu_max(experiment.substrate.normal, float(v_n.max()))
    g = experiment.gravity_m_s2
    froude = wavelength / (mu_n * period**2 * g) if mu_n > 0 else math.nan

    # actuator: couple, power, cost of transport (window mean over whole periods)
    body = slice(win.start, win.stop - 1)
    tau = traj.tau_N_m[body]
    if experiment.actuation.mode == "relative":
        rate = traj.dq[body, -1] - traj.dq[body, -2]
    else:
        rate = traj.dq[body, -1]
    power = tau * rate
    p_pos = float(np.mean(np.maximum(power, 0.0)))
    v_m_s = speed
    total_mass = float(masses.sum())
    cot = p_pos / (total_mass * g * v_m_s) if v_m_s > 0 else math.nan

    # convergence of the per-period displacement along the heading
    n_per = (traj.t_s.size - 1) // spp
    marks = com[::spp][: n_per + 1]
    per_period = np.diff(marks, axis=0) @ h
    last, prev = per_period[-1], per_period[-2]
    rel_change = float(abs(last - prev) / max(abs(last), CONVERGENCE_FLOOR_M))

    return Metrics(
        speed_mm_s=1e3 * speed,
        net_speed_mm_s=1e3 * net_speed,
        drift_rad=drift,
        heading_rad=heading,
        link_amplitudes_mm=tuple(float(a) for a in 1e3 * amplitudes),
        tail_amplitude_mm=float(1e3 * amplitudes[0]),
        wavelength_mm=1e3 * wavelength,
        froude=froude,
        mu_n_max=mu_n,
        tau_mean_abs_N_m=float(np.mean(np.abs(tau))),
        tau_max_abs_N_m=float(np.max(np.abs(tau))),
        power_mean_positive_W=p_pos,
        cost_of_transport=cot,
        period_displacement_mm=tuple(float(d) for d in 1e3 * per_period),
        convergence_rel_change=rel_change,
        converged=bool(rel_change <= experiment.protocol.convergence_tol),
        period_s=period,
    )
