"""One simulation as a run folder: the library function behind ``undulate simulate``."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from undulate import __version__, storage
from undulate import config as cfg
from undulate.errors import StorageError
from undulate.metrics import Metrics, compute_metrics
from undulate.paths import display_path
from undulate.physics import kernel_cached
from undulate.physics.kinematics import centre_of_mass, centres, joint_points
from undulate.plots.run import plot_run_figures, run_title
from undulate.provenance import describe, now_iso
from undulate.simulation import Trajectory, simulate, warm_up

RESULTS_ROOT = Path("results")
COMPILE_MESSAGE = "compiling the kernel once, ~30 s (numba; later runs load it from the cache)"

# A simulate folder holds only files (no sub-folders) with these suffixes, among them at least one
# of the marker files; anything else is not emptied by --overwrite. The provenance is written
# last, so a folder without it is an unfinished run.
RUN_FILE_SUFFIXES = (".parquet", ".json", ".yaml", ".png", ".gif", ".tmp")
RUN_MARKERS = ("provenance.json", "summary.json", "config.resolved.yaml", "trajectory.parquet")
PROVENANCE = "provenance.json"


def prepare_run_dir(run_dir: Path, *, overwrite: bool) -> Path:
    """Make ``run_dir`` ready for a new run: refuse a non-empty folder unless ``overwrite``.

    ``overwrite`` empties the folder only if it looks like a simulate run folder (see
    ``RUN_MARKERS``), provenance first, so an interrupted emptying still reads as unfinished.
    A sweep folder or a folder with anything else in it is never emptied.
    """
    storage.check_output_dir(run_dir, "run folder")
    shown = display_path(run_dir)
    entries = sorted(run_dir.iterdir()) if run_dir.is_dir() else []
    if entries and not overwrite:
        raise StorageError(
            f"run folder {shown} is not empty (it holds an earlier run); pass --overwrite to "
            "replace it, or choose another --out"
        )
    if entries:
        storage.check_folder(run_dir, kind="simulate", what="run folder")  # never another kind
        names = {p.name for p in entries}
        strangers = [
            p.name
            for p in entries
            if p.is_symlink() or not p.is_file() or p.suffix not in RUN_FILE_SUFFIXES
        ]
        if strangers or not names & {*RUN_MARKERS, storage.MANIFEST}:
            what = (
                f"it holds {', '.join(strangers[:3])}"
                if strangers
                else f"it has none of {', '.join(RUN_MARKERS)}"
            )
            raise StorageError(
                f"--overwrite: {shown} does not look like a simulate run folder ({what}); "
                "not emptying it"
            )
        for p in sorted(entries, key=lambda p: p.name not in (storage.MANIFEST, PROVENANCE)):
            p.unlink()
    return storage.ensure_writable_dir(run_dir)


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
    if traj.phi_cmd_rad is not None:  # a physical servo: its command and what it achieved
        cols["phi_cmd_rad"] = traj.phi_cmd_rad
        cols["phi_rad"] = traj.phi_rad
        cols["dphi_rad_s"] = traj.dphi_rad_s
        cols["servo_saturated"] = traj.servo_saturated
    return pd.DataFrame(cols)


@dataclass(frozen=True)
class SimulationResult:
    run_dir: Path
    experiment: cfg.Experiment
    metrics: Metrics
    wall_time_s: float
    n_rhs_evals: int
    integrator: str
    kernel_load_s: float = 0.0  # compiling or loading the kernel, before the timed run
    kernel_compiled: bool = False  # numba's cache was cold: the load was a compilation

    def _servo_lines(self) -> list[str]:
        """A physical servo's line: what it achieved against its command."""
        servo = self.experiment.actuation.servo
        if servo.model == "ideal":
            return []
        m = self.metrics
        command = math.degrees(abs(self.experiment.actuation.amplitude_rad))
        return [
            f"servo angle      {servo.model}: amplitude {math.degrees(m.servo_amplitude_rad):.2f} "
            f"deg of {command:.2f} commanded, tracking error rms "
            f"{math.degrees(m.tracking_error_rms_rad):.2f} deg (max "
            f"{math.degrees(m.tracking_error_max_rad):.2f}), peak rate "
            f"{m.servo_rate_max_rad_s:.1f} rad/s, saturated {m.servo_saturated_pct:.0f} %"
        ]

    def report(self) -> str:
        m = self.metrics
        amps = ", ".join(f"{a:.1f}" for a in m.link_amplitudes_mm)
        envelope = ", ".join(f"{a:.1f}" for a in m.point_amplitudes_mm)
        status = "converged" if m.converged else "NOT converged"
        return "\n".join(
            [
                f"speed            {m.speed_mm_s:8.2f} mm/s  (net {m.net_speed_mm_s:.2f} mm/s, "
                f"drift {math.degrees(m.drift_rad):+.2f} deg)",
                f"amplitudes       {amps} mm (tail -> head)",
                f"envelope         {envelope} mm (tail tip -> head tip)",
                f"stride length    {m.stride_length_mm:8.2f} mm per period;  Froude {m.froude:.4f}",
                f"body wave        phase lag {m.phase_lag_rad:.2f} rad (tail-side joint behind "
                f"head-side), wavelength {m.body_wavelength_mm:.0f} mm, "
                f"{m.waves_on_body:.2f} waves on the body; largest joint bend "
                f"{m.bend_max_rad:.2f} rad"
                + (
                    f" (FOLDED: past body.max_bend_rad {self.experiment.body.max_bend_rad:.2f} "
                    "rad, outside the model)"
                    if m.bend_max_rad > self.experiment.body.max_bend_rad
                    else ""
                ),
                f"servo            mean |tau| {1e3 * m.tau_mean_abs_N_m:.2f} mN m, "
                f"mean positive power {1e3 * m.power_mean_positive_W:.2f} mW, "
                f"CoT {m.cost_of_transport:.2f}",
                *self._servo_lines(),
                f"steady state     {status} after {m.periods_integrated} periods: estimated "
                f"remaining error {m.steady_error_mm_s:.2g} mm/s ({m.steady_rel_change:.1e} "
                f"relative) of a steady {m.steady_speed_mm_s:.3f} mm/s"
                + (
                    f"; gait's largest Floquet multiplier {m.gait_multiplier:.4f}"
                    if math.isfinite(m.gait_multiplier)
                    else ""
                ),
                f"run              {self.wall_time_s:.2f} s wall, {self.n_rhs_evals} rhs "
                f"evaluations ({self.integrator})"
                + (
                    f"; kernel compiled in {self.kernel_load_s:.0f} s before (not counted)"
                    if self.kernel_compiled
                    else ""
                ),
                f"files            {display_path(self.run_dir)}",
            ]
        )


def run_simulation(
    *,
    config_path: str | Path,
    overrides: list[str],
    out_dir: str | Path | None = None,
    command: list[str] | None = None,
    figures: bool = True,
    overwrite: bool = False,
    notify: Callable[[str], None] | None = None,
) -> SimulationResult:
    """Load, simulate, measure and write one run folder; return what was measured.

    A non-empty ``out_dir`` is refused unless ``overwrite`` (see :func:`prepare_run_dir`).
    The compiled kernel is compiled (or loaded from numba's cache) before the timed run, so
    ``wall_time_s`` is the run's own; ``notify`` (if given) is told once when it compiles.
    """
    started = now_iso()
    experiment = cfg.load_config(cfg.Experiment, config_path, overrides)
    digest = cfg.config_hash(experiment)
    run_dir = Path(out_dir) if out_dir else storage.new_run_dir(RESULTS_ROOT, "simulate", digest)
    prepare_run_dir(run_dir, overwrite=overwrite)
    claim = storage.claim_folder(
        run_dir,
        kind="simulate",
        what="run folder",
        identity=digest,
        command=command,
        inputs=[storage.file_input("config", config_path), storage.hash_input("config", digest)],
    )

    kernel_load_s, compiled = 0.0, False
    if experiment.solver.integrator == "compiled":
        compiled = not kernel_cached()
        if notify is not None and compiled:
            notify(COMPILE_MESSAGE)
        kernel_load_s = warm_up(experiment)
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
        "units": metrics.units(),
        "status": "ok" if metrics.converged else "not_converged",
        "n_rhs_evals": traj.n_rhs_evals,
        "integrator": traj.integrator,
        "wall_time_s": wall,
        "kernel_load_s": kernel_load_s,
        "config_hash": digest,
    }
    storage.write_json(run_dir / "summary.json", summary)
    if figures:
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
    storage.write_json(  # a folder with provenance holds one complete run
        run_dir / PROVENANCE,
        describe(
            command=list(command or []),
            config_hash=digest,
            integrator=traj.integrator,
            started=started,
        ),
    )
    claim.finish([p for p in run_dir.iterdir() if p.name[0] != "." and p.name != storage.MANIFEST])
    return SimulationResult(
        run_dir=run_dir,
        experiment=experiment,
        metrics=metrics,
        wall_time_s=wall,
        n_rhs_evals=traj.n_rhs_evals,
        integrator=traj.integrator,
        kernel_load_s=kernel_load_s,
        kernel_compiled=compiled,
    )
