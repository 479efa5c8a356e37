"""One simulation as a run folder: the library function behind ``undulate simulate``."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from undulate import __version__, storage
from undulate import config as cfg
from undulate.metrics import UNITS, Metrics, compute_metrics
from undulate.physics.kinematics import centre_of_mass, centres, joint_points
from undulate.provenance import describe, now_iso
from undulate.simulation import Trajectory, simulate

RESULTS_ROOT = Path("results")


def trajectory_frame(traj: Trajectory) -> pd.DataFrame:
    """The trajectory table: one row per sample, unit-suffixed columns."""
    n = traj.n_links
    cols: dict[str, np.ndarray] = {"time_s": traj.t_s}
    cols["u1_m"], cols["u2_m"] = traj.q[:, 0], traj.q[:, 1]
    for i in range(n):
        cols[f"theta{i + 1}_rad"] = traj.q[:, 2 + i]
    cols["du1_m_s"], cols["du2_m_s"] = traj.dq[:, 0], traj.dq[:, 1]
    for i in range(n):
        cols[f"dtheta{i + 1}_rad_s"] = traj.dq[:, 2 + i]
    c = centres(traj.q, traj.lengths_m)
    for i in range(n):
        cols[f"x_c{i + 1}_m"], cols[f"y_c{i + 1}_m"] = c[:, i, 0], c[:, i, 1]
    p = joint_points(traj.q, traj.lengths_m)
    for j in range(n + 1):
        cols[f"x_p{j}_m"], cols[f"y_p{j}_m"] = p[:, j, 0], p[:, j, 1]
    com = centre_of_mass(traj.q, traj.lengths_m, traj.masses_kg)
    cols["x_com_m"], cols["y_com_m"] = com[:, 0], com[:, 1]
    cols["tau_N_m"] = traj.tau_N_m
    return pd.DataFrame(cols)


@dataclass(frozen=True)
class SimulationResult:
    run_dir: Path
    experiment: cfg.Experiment
    metrics: Metrics
    wall_time_s: float
    n_rhs_evals: int
    integrator: str

    def report(self) -> str:
        m = self.metrics
        amps = ", ".join(f"{a:.1f}" for a in m.link_amplitudes_mm)
        status = "converged" if m.converged else "NOT converged"
        return "\n".join(
            [
                f"speed            {m.speed_mm_s:8.2f} mm/s  (net {m.net_speed_mm_s:.2f} mm/s, "
                f"drift {math.degrees(m.drift_rad):+.2f} deg)",
                f"amplitudes       {amps} mm (tail -> head)",
                f"wavelength       {m.wavelength_mm:8.2f} mm per period;  Froude {m.froude:.4f}",
                f"servo            mean |tau| {1e3 * m.tau_mean_abs_N_m:.2f} mN m, "
                f"mean positive power {1e3 * m.power_mean_positive_W:.2f} mW, "
                f"CoT {m.cost_of_transport:.2f}",
                f"per-period disp. {status}: relative change {m.convergence_rel_change:.2e} "
                f"(tol {self.experiment.protocol.convergence_tol:g})",
                f"run              {self.wall_time_s:.2f} s wall, {self.n_rhs_evals} rhs "
                f"evaluations ({self.integrator})",
                f"files            {self.run_dir}",
            ]
        )


def run_simulation(
    *,
    config_path: str | Path,
    overrides: list[str],
    out_dir: str | Path | None = None,
    command: list[str] | None = None,
    figures: bool = True,
) -> SimulationResult:
    """Load, simulate, measure and write one run folder; return what was measured."""
    started = now_iso()
    experiment = cfg.load_config(cfg.Experiment, config_path, overrides)
    digest = cfg.config_hash(experiment)
    run_dir = Path(out_dir) if out_dir else storage.new_run_dir(RESULTS_ROOT, "simulate", digest)
    storage.ensure_writable_dir(run_dir)

    t0 = time.perf_counter()
    traj = simulate(experiment)
    metrics = compute_metrics(traj, experiment)
    wall = time.perf_counter() - t0

    frame = trajectory_frame(traj)
    meta = {
        "config_hash": digest,
        "undulate_version": __version__,
        "integrator": traj.integrator,
        "units": storage.column_units(list(frame)),
    }
    storage.write_parquet(run_dir / "trajectory.parquet", frame, meta)
    storage.write_yaml(
        run_dir / "config.resolved.yaml",
        experiment.model_dump(mode="json"),
        header=f"Resolved configuration (all defaults filled in). config_hash: {digest}",
    )
    summary = {
        "metrics": metrics.as_dict(),
        "units": UNITS,
        "status": "ok" if metrics.converged else "not_converged",
        "n_rhs_evals": traj.n_rhs_evals,
        "integrator": traj.integrator,
        "wall_time_s": wall,
        "config_hash": digest,
    }
    storage.write_json(run_dir / "summary.json", summary)
    if figures:
        from undulate.plots.run import plot_run_figures, run_title

        title = run_title(
            experiment.substrate.name,
            [(j.label, j.name) for j in experiment.joints],
            metrics.speed_mm_s,
        )
        plot_run_figures(
            frame,
            run_dir,
            title=title,
            period_s=metrics.period_s,
            n_avg=experiment.protocol.n_avg,
            mode=experiment.actuation.mode,
        )
    storage.write_json(
        run_dir / "provenance.json",
        describe(
            command=list(command or []),
            config_hash=digest,
            integrator=traj.integrator,
            started=started,
        ),
    )
    return SimulationResult(
        run_dir=run_dir,
        experiment=experiment,
        metrics=metrics,
        wall_time_s=wall,
        n_rhs_evals=traj.n_rhs_evals,
        integrator=traj.integrator,
    )
