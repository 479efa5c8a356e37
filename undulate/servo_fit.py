"""Fit the physical servo models to the paper's trapezoid (``make fit-servo``, docs/parameters.md).

The paper shows a trapezoid-like head angle at 15.7 rad/s; the shipped ideal drive is
``A tanh(3 sin wt) / tanh 3``. A position servo commanded with a square wave of the same
amplitude ramps at its maximum rate and dwells at the end stops, which is a trapezoid by itself.
Each fit runs the real kernel (the default experiment: body (3,5,4) on cardboard, absolute mode)
with a ``square`` command and compares the achieved servo angle over the last period with the
trapezoid in least squares, allowing a time lag (the command's phase is not observable in a
recorded angle):

- ``rate_limited``: ``max_rate_rad_s`` and ``time_constant_s``;
- ``motor``: ``kp_N_m_per_rad``, ``kd_N_m_s_per_rad`` and ``no_load_rate_rad_s``, with the stall
  torque and the reflected rotor inertia held at their micro-servo estimates (the achieved angle
  cannot tell a stronger motor from a faster one: only their combination is identified).

:func:`fit_servos` returns the fitted values and residuals; ``python -m undulate.servo_fit``
writes ``fit.json`` and ``servo_fit.png`` to a folder.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from undulate import config as cfg
from undulate import waveforms
from undulate.plots.style import pyplot, save
from undulate.simulation import simulate
from undulate.storage import write_json

SIMULATE = cfg.CONFIG_ROOT / "experiments" / "simulate.yaml"
N_PERIODS = 6  # the servo angle settles within two periods; the body's gait within a few more
SQUARE_BETA = 25.0
STALL_TORQUE_N_M = 0.18  # micro servo class (SG90/MG90S: 1.8-2.2 kg cm), estimated
ROTOR_INERTIA_KG_M2 = 5e-5  # ~5e-9 kg m^2 rotor x (gear ratio ~100)^2, estimated
MOTOR_START = {"kp_N_m_per_rad": 1.0, "kd_N_m_s_per_rad": 0.01, "no_load_rate_rad_s": 15.0}
RATE_START = {"max_rate_rad_s": 14.0, "time_constant_s": 0.01}
BOUNDS = {
    "max_rate_rad_s": (1.0, 200.0),
    "time_constant_s": (1e-4, 0.2),
    "kp_N_m_per_rad": (0.01, 50.0),
    "kd_N_m_s_per_rad": (0.0, 0.5),
    "no_load_rate_rad_s": (1.0, 200.0),
}


@dataclass(frozen=True)
class ServoFit:
    """One model's fit: values, the fitted lag [s], RMS residual [rad] and its share of A."""

    model: str
    values: dict[str, float]
    fixed: dict[str, float]
    lag_s: float
    residual_rms_rad: float
    residual_rms_pct_of_amplitude: float
    residual_max_rad: float
    n_runs: int
    time_s: list[float] = field(repr=False)
    achieved_rad: list[float] = field(repr=False)
    target_rad: list[float] = field(repr=False)


def _servo_yaml(model: str, values: dict[str, float]) -> str:
    return (
        "actuation.servo={"
        + ", ".join([f"model: {model}"] + [f"{k}: {v!r}" for k, v in values.items()])
        + "}"
    )


def _run(model: str, values: dict[str, float], overrides: Sequence[str]) -> tuple[Any, Any]:
    exp = cfg.load_config(
        cfg.Experiment,
        SIMULATE,
        [
            *overrides,
            f"actuation.waveform={{shape: square, beta: {SQUARE_BETA}}}",
            _servo_yaml(model, values),
            "protocol.stop=fixed",
            f"protocol.n_periods={N_PERIODS}",
            "protocol.n_avg=2",
        ],
    )
    return exp, simulate(exp)


def _last_period(exp: Any, traj: Any) -> tuple[np.ndarray, np.ndarray]:
    spp = exp.protocol.samples_per_period
    rows = slice(traj.t_s.size - 1 - spp, traj.t_s.size - 1)
    return traj.t_s[rows], traj.phi_rad[rows]


def _target(exp: Any, t: np.ndarray) -> np.ndarray:
    """The shipped trapezoid ``A tanh(3 sin wt) / tanh 3`` at times ``t``."""
    wave = cfg.TrapezoidWave(shape="trapezoid", beta=3.0)
    a, omega = exp.actuation.amplitude_rad, exp.actuation.omega_rad_s
    return a * waveforms.evaluate(wave, omega * t)[0]


def fit_model(
    model: str,
    start: dict[str, float],
    fixed: dict[str, float] | None = None,
    overrides: Sequence[str] = (),
) -> ServoFit:
    """Least-squares fit of ``model``'s ``start`` parameters (and a lag) to the trapezoid."""
    from scipy.optimize import least_squares  # lazy: scipy, slow to import

    fixed = dict(fixed or {})
    names = list(start)
    runs = [0]

    def residual(x: np.ndarray) -> np.ndarray:
        values = {**dict(zip(names, (float(v) for v in x[:-1]), strict=True)), **fixed}
        exp, traj = _run(model, values, overrides)
        runs[0] += 1
        t, phi = _last_period(exp, traj)
        return phi - _target(exp, t - x[-1])

    lo = [BOUNDS[n][0] for n in names] + [-0.1]
    hi = [BOUNDS[n][1] for n in names] + [0.1]
    x0 = np.array([start[n] for n in names] + [0.01])
    sol = least_squares(residual, x0, bounds=(lo, hi), x_scale="jac", diff_step=1e-4)
    values = {**dict(zip(names, (float(v) for v in sol.x[:-1]), strict=True)), **fixed}
    exp, traj = _run(model, values, overrides)
    t, phi = _last_period(exp, traj)
    lag = float(sol.x[-1])
    target = _target(exp, t - lag)
    err = phi - target
    rms = float(np.sqrt(np.mean(err**2)))
    return ServoFit(
        model=model,
        values={n: values[n] for n in names},
        fixed=fixed,
        lag_s=lag,
        residual_rms_rad=rms,
        residual_rms_pct_of_amplitude=100.0 * rms / abs(exp.actuation.amplitude_rad),
        residual_max_rad=float(np.max(np.abs(err))),
        n_runs=runs[0] + 1,
        time_s=[float(v) for v in t],
        achieved_rad=[float(v) for v in phi],
        target_rad=[float(v) for v in target],
    )


def fit_servos() -> list[ServoFit]:
    """Both physical servo models fitted to the trapezoid (see the module docstring)."""
    return [
        fit_model("rate_limited", RATE_START),
        fit_model(
            "motor",
            MOTOR_START,
            fixed={
                "stall_torque_N_m": STALL_TORQUE_N_M,
                "rotor_inertia_kg_m2": ROTOR_INERTIA_KG_M2,
            },
        ),
    ]


def plot_fit(fits: Sequence[ServoFit], path: Path) -> Path:
    """The trapezoid, the square command and each fitted servo's achieved angle (one period)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    first = fits[0]
    t = np.asarray(first.time_s)
    t_rel = t - t[0]
    exp = cfg.load_config(cfg.Experiment, SIMULATE)
    a, omega = exp.actuation.amplitude_rad, exp.actuation.omega_rad_s

    square = cfg.SquareWave(shape="square", beta=SQUARE_BETA)
    ax.plot(
        t_rel,
        np.degrees(a * waveforms.evaluate(square, omega * t)[0]),
        color="0.6",
        lw=1.0,
        label=f"square command (beta {SQUARE_BETA:g})",
    )
    ax.plot(
        t_rel,
        np.degrees(first.target_rad),
        "k--",
        lw=1.8,
        label="shipped trapezoid beta = 3 (lag fitted per model)",
    )
    for fit, color in zip(fits, ("tab:blue", "tab:red"), strict=False):
        shown = ", ".join(f"{k} {v:.3g}" for k, v in fit.values.items())
        ax.plot(
            t_rel,
            np.degrees(fit.achieved_rad),
            color=color,
            lw=1.4,
            label=f"{fit.model}: {shown} (rms {fit.residual_rms_pct_of_amplitude:.1f} % of A)",
        )
    ax.set_xlabel("time in the last period [s]")
    ax.set_ylabel("head angle [deg]")
    ax.set_title("Servo models fitted to the trapezoid at 15.7 rad/s", fontsize=10)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=1)
    return save(fig, path)


def write_fit(out: Path) -> list[ServoFit]:
    """Fit both models; write ``fit.json`` and ``servo_fit.png`` under ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    fits = fit_servos()
    summary = [
        {k: v for k, v in asdict(f).items() if k not in ("time_s", "achieved_rad", "target_rad")}
        for f in fits
    ]
    write_json(out / "fit.json", {"fits": summary, "curves": [asdict(f) for f in fits]})
    plot_fit(fits, out / "servo_fit.png")
    return fits


if __name__ == "__main__":  # make fit-servo
    import sys

    folder = Path(sys.argv[1] if len(sys.argv) > 1 else "results/servo-fit")
    for f in write_fit(folder):
        values = ", ".join(f"{k} = {v:.4g}" for k, v in f.values.items())
        fixed = ", ".join(f"{k} = {v:.4g}" for k, v in f.fixed.items()) or "none"
        sys.stdout.write(
            f"{f.model:13s} {values}; fixed {fixed}; lag {1e3 * f.lag_s:.1f} ms; residual rms "
            f"{math.degrees(f.residual_rms_rad):.2f} deg ({f.residual_rms_pct_of_amplitude:.1f} % "
            f"of A), max {math.degrees(f.residual_max_rad):.2f} deg; {f.n_runs} runs\n"
        )
    sys.stdout.write(f"files {folder}\n")
