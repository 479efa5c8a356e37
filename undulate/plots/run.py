"""Figures of one run, from its trajectory table (``trajectory.parquet`` columns).

Each figure has a ``figure_*`` function that builds it and returns it with a
:class:`~undulate.plots.style.FigureInfo` (the data drawn, the limits chosen, the legend
entries), and a ``plot_*`` function that saves it. Lateral motion (1-7 mm) is small against the
body length (287 mm), so plan views state the lateral exaggeration they use.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from undulate.labels import body_label
from undulate.plots.style import FigureInfo, joint_name, legend_entries, nice_factor, pyplot, save


def _n_links(frame: pd.DataFrame) -> int:
    return sum(1 for c in frame.columns if re.fullmatch(r"x_c\d+_m", c))


def _link_name(i: int, n: int) -> str:
    return "tail (link 1)" if i == 1 else (f"head (link {n})" if i == n else f"link {i}")


def _samples_per_period(frame: pd.DataFrame, period_s: float) -> int:
    t = frame["time_s"].to_numpy()
    return max(1, round(period_s / float(t[1] - t[0])))


def _last_periods(frame: pd.DataFrame, period_s: float | None, n: int) -> slice:
    """Rows of the last ``n`` whole drive periods (the whole run if ``period_s`` is None)."""
    if period_s is None:
        return slice(0, len(frame))
    spp = _samples_per_period(frame, period_s)
    return slice(max(0, len(frame) - 1 - n * spp), len(frame))


def _centres(frame: pd.DataFrame, rows: slice) -> np.ndarray:
    """Link centres ``(samples, links, 2)`` [m]."""
    n = _n_links(frame)
    part = frame.iloc[rows]
    return np.stack([part[[f"x_c{i}_m", f"y_c{i}_m"]].to_numpy() for i in range(1, n + 1)], axis=1)


def _lateral_axis(frame: pd.DataFrame, rows: slice) -> np.ndarray:
    """Unit vector perpendicular to the centre-of-mass displacement over ``rows``."""
    part = frame.iloc[rows]
    disp = np.array(
        [
            part["x_com_m"].iloc[-1] - part["x_com_m"].iloc[0],
            part["y_com_m"].iloc[-1] - part["y_com_m"].iloc[0],
        ]
    )
    norm = float(np.hypot(*disp))
    along = disp / norm if norm > 0 else np.array([1.0, 0.0])
    return np.array([-along[1], along[0]])


def run_title(substrate: str, joints: Sequence[tuple[int | None, str]], speed_mm_s: float) -> str:
    """``cardboard, joints (3,5,4) = pdms-flexible_80a-elastic_50a: 23.4 mm/s``."""
    labels = body_label(lab if lab is not None else name for lab, name in joints)
    names = "-".join(name for _, name in joints)
    return f"{substrate}, joints {labels} = {names}: {speed_mm_s:.1f} mm/s"


# --------------------------------------------------------------------------- paths
def figure_paths(
    frame: pd.DataFrame, title: str = "", period_s: float | None = None
) -> tuple[Any, FigureInfo]:
    """Link-centre paths in the plane (lateral axis exaggerated by a stated factor, body drawn
    at the start and the end) above each link's lateral offset from the centre of mass against
    time over the last two periods (the whole run without ``period_s``)."""
    plt = pyplot()
    n = _n_links(frame)
    t = frame["time_s"].to_numpy()
    fig, (ax, lat) = plt.subplots(2, 1, figsize=(8, 6.4), height_ratios=(1.2, 1))
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, n))
    info = FigureInfo()
    for i in range(1, n + 1):
        ax.plot(
            1e3 * frame[f"x_c{i}_m"],
            1e3 * frame[f"y_c{i}_m"],
            lw=0.9,
            color=colors[i - 1],
            label=_link_name(i, n),
        )
    ax.plot(1e3 * frame["x_com_m"], 1e3 * frame["y_com_m"], "k--", lw=1.2, label="centre of mass")
    for row, color in ((0, "0.6"), (len(frame) - 1, "k")):
        xs = [1e3 * frame[f"x_p{j}_m"].iloc[row] for j in range(n + 1)]
        ys = [1e3 * frame[f"y_p{j}_m"].iloc[row] for j in range(n + 1)]
        ax.plot(xs, ys, "-o", color=color, lw=2.5, ms=3, label=f"body at t = {t[row]:.2f} s")
    ax.autoscale_view()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    exaggeration = nice_factor(0.25 * (x1 - x0) / max(y1 - y0, 1e-9))
    ax.set_aspect(exaggeration, adjustable="box")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel(f"y [mm] (true mm; axis stretched x{exaggeration:g})")
    head = title or "Link-centre paths"
    ax.set_title(f"{head}\nplan view, lateral axis exaggerated x{exaggeration:g}")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)

    rows = _last_periods(frame, period_s, 2)
    perp = _lateral_axis(frame, rows)
    com = frame.iloc[rows][["x_com_m", "y_com_m"]].to_numpy()
    offsets = 1e3 * ((_centres(frame, rows) - com[:, None, :]) @ perp)  # (s, N) [mm]
    lateral = pd.DataFrame(
        {"time_s": t[rows], **{f"link{i}_mm": offsets[:, i - 1] for i in range(1, n + 1)}}
    )
    for i in range(1, n + 1):
        lat.plot(lateral["time_s"], lateral[f"link{i}_mm"], color=colors[i - 1], lw=1.2)
    lat.axhline(0.0, color="0.5", lw=0.8)
    lat.set_xlabel("time [s]")
    lat.set_ylabel("lateral offset from\ncentre of mass [mm]")
    span = "the last two periods" if period_s is not None else "the whole run"
    lat.set_title(f"Lateral motion of each link (true scale) over {span}", fontsize=10)
    fig.tight_layout()
    info.data = {
        "paths_mm": frame[[c for c in frame.columns if re.fullmatch(r"[xy]_(c\d+|com)_m", c)]]
        * 1e3,
        "lateral_mm": lateral,
    }
    info.limits = {
        "paths x": ax.get_xlim(),
        "paths y": ax.get_ylim(),
        "lateral x": lat.get_xlim(),
        "lateral y": lat.get_ylim(),
    }
    info.legend = legend_entries(fig)
    info.notes = [f"lateral axis exaggerated x{exaggeration:g}"]
    return fig, info


def plot_paths(
    frame: pd.DataFrame, path: Path, title: str = "", period_s: float | None = None
) -> Path:
    """Save :func:`figure_paths`."""
    fig, _ = figure_paths(frame, title=title, period_s=period_s)
    return save(fig, path)


# --------------------------------------------------------------------------- snapshots
def figure_snapshots(
    frame: pd.DataFrame, period_s: float, n_snapshots: int = 10
) -> tuple[Any, FigureInfo]:
    """Centreline over the last drive period in the frame moving with the centre of mass (the
    paper's figure 11): one line per phase, coloured by phase (colour bar), each offset below
    the previous one so every shape can be read."""
    plt = pyplot()
    n = _n_links(frame)
    t = frame["time_s"].to_numpy()
    last = np.nonzero(t >= t[-1] - period_s - 1e-12)[0]
    picks = np.linspace(last[0], last[-1], n_snapshots, endpoint=False).round().astype(int)
    phases = (t[picks] - t[last[0]]) / period_s
    shapes = []
    for row in picks:
        xs = [frame[f"x_p{j}_m"].iloc[row] - frame["x_com_m"].iloc[row] for j in range(n + 1)]
        ys = [frame[f"y_p{j}_m"].iloc[row] - frame["y_com_m"].iloc[row] for j in range(n + 1)]
        shapes.append(1e3 * np.array([xs, ys]))
    # neighbours may overlap a little: the head's swing sets the spread, the body moves less
    step = max(0.6 * max(float(np.ptp(s[1])) for s in shapes), 1e-6)
    fig, ax = plt.subplots(figsize=(7.5, 6.8))
    cmap = plt.cm.plasma
    norm = plt.Normalize(0.0, 1.15)  # the light yellow end of plasma is left unused
    for k, (shape, phase) in enumerate(zip(shapes, phases)):
        base = -k * step
        ax.axhline(base, color="0.85", lw=0.6, zorder=0)
        ax.plot(shape[0], shape[1] + base, "-", lw=1.8, color=cmap(norm(phase)))
        ax.plot(shape[0][-1], shape[1][-1] + base, "o", ms=4, color=cmap(norm(phase)))  # head
    ax.set_yticks([-k * step for k in range(n_snapshots)], [f"{p:.2f} T" for p in phases])
    ax.autoscale_view()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    exaggeration = nice_factor(1.3 * (x1 - x0) / max(y1 - y0, 1e-9))
    ax.set_aspect(exaggeration, adjustable="box")
    ax.grid(False)
    ax.set_xlabel("x - x_com [mm] (head marked by a dot)")
    ax.set_ylabel(f"phase in the last period T = {period_s:.3f} s")
    ax.set_title(
        "Centreline over the last period in the centre-of-mass frame\n"
        f"each snapshot offset by {step:.1f} mm; lateral axis exaggerated x{exaggeration:g}",
        fontsize=10,
    )
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=norm)
    bar = fig.colorbar(sm, ax=ax, shrink=0.8, label="phase [fraction of the period]")
    bar.ax.set_ylim(0.0, 1.0)
    info = FigureInfo(
        data={
            "phase": phases,
            "time_s": t[picks],
            "shapes_mm": shapes,
            "offset_mm": step,
        },
        limits={"x": ax.get_xlim(), "y": ax.get_ylim()},
        legend=legend_entries(fig),
        notes=[f"each snapshot offset by {step:.1f} mm", f"lateral axis x{exaggeration:g}"],
    )
    return fig, info


def plot_snapshots(
    frame: pd.DataFrame,
    path: Path,
    period_s: float,
    n_snapshots: int = 10,
    title: str | None = None,
) -> Path:
    """Save :func:`figure_snapshots`; ``title`` (which run it is) goes above its own."""
    fig, _ = figure_snapshots(frame, period_s, n_snapshots)
    if title:
        fig.suptitle(title, fontsize=11)
    return save(fig, path)


# --------------------------------------------------------------------------- joints and servo
def _bend_rad(frame: pd.DataFrame, j: int) -> np.ndarray:
    return (frame[f"theta{j + 1}_rad"] - frame[f"theta{j}_rad"]).to_numpy()


def _per_period(values: np.ndarray, t: np.ndarray, period_s: float) -> pd.DataFrame:
    """Minimum, maximum and half range of ``values`` in each drive period, at its middle."""
    n_periods = max(1, round((t[-1] - t[0]) / period_s))
    index = np.minimum(((t - t[0]) / period_s + 1e-9).astype(int), n_periods - 1)
    grouped = pd.DataFrame({"period": index, "v": values}).groupby("period")["v"]
    out = pd.DataFrame({"min": grouped.min(), "max": grouped.max()})
    out["half_range"] = 0.5 * (out["max"] - out["min"])
    out["time_s"] = t[0] + (out.index.to_numpy() + 0.5) * period_s
    return out.reset_index()


def figure_joints_and_torque(
    frame: pd.DataFrame,
    period_s: float,
    mode: str = "absolute",
    achieved_rad: np.ndarray | None = None,
) -> tuple[Any, FigureInfo]:
    """Joint bends, the commanded head angle and the servo couple over the last two periods
    (left) beside the whole run's envelope, the half range of each in every period (right).

    The commanded angle is read from the trajectory: with the ideal servo the prescribed
    coordinate is eliminated, so the head's world angle (``absolute``) or the servo joint's bend
    (``relative``) follows the command exactly; a physical servo's run carries its command
    (``phi_cmd_rad``) and its achieved angle (``phi_rad``), drawn dotted beside the command
    (``achieved_rad`` overrides it: one value per trajectory row).
    """
    plt = pyplot()
    n = _n_links(frame)
    t = frame["time_s"].to_numpy()
    rows = _last_periods(frame, period_s, 2)
    fig, axes = plt.subplots(
        2, 2, figsize=(11, 6.4), sharex="col", width_ratios=(1.5, 1), height_ratios=(1.4, 1)
    )
    (detail, envelope), (tau_detail, tau_envelope) = axes
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, n - 1))
    commanded = frame[f"theta{n}_rad"].to_numpy() if mode == "absolute" else _bend_rad(frame, n - 1)
    command_label = (
        f"commanded head angle theta_{n}" if mode == "absolute" else "commanded servo bend"
    )
    if "phi_cmd_rad" in frame:  # a physical servo: the command, and the angle it achieved
        commanded = frame["phi_cmd_rad"].to_numpy()
        if achieved_rad is None:
            achieved_rad = frame["phi_rad"].to_numpy()
    data: dict[str, Any] = {"time_s": t[rows]}
    envelopes: dict[str, pd.DataFrame] = {}
    for j in range(1, n):
        bend = np.degrees(_bend_rad(frame, j))
        label = f"{joint_name(j, n)} bend"
        detail.plot(t[rows], bend[rows], lw=1.3, color=colors[j - 1], label=label)
        env = _per_period(bend, t, period_s)
        envelope.plot(env["time_s"], env["half_range"], "-", lw=1.3, color=colors[j - 1])
        data[label] = bend[rows]
        envelopes[label] = env
    detail.plot(t[rows], np.degrees(commanded[rows]), "k--", lw=1.3, label=command_label)
    data[command_label] = np.degrees(commanded[rows])
    if achieved_rad is not None:
        achieved = np.degrees(np.asarray(achieved_rad))
        detail.plot(t[rows], achieved[rows], "k:", lw=1.6, label="achieved head angle (servo)")
        data["achieved head angle (servo)"] = achieved[rows]
    detail.set_ylabel("angle [deg]")
    detail.set_title("Last two periods", fontsize=10)
    tau = 1e3 * frame["tau_N_m"].to_numpy()
    tau_detail.plot(t[rows], tau[rows], color="tab:red", lw=1.2)
    tau_detail.set_ylabel("servo couple [mN m]")
    tau_detail.set_xlabel("time [s]")
    data["servo couple [mN m]"] = tau[rows]
    tau_env = _per_period(tau, t, period_s)
    envelopes["servo couple [mN m]"] = tau_env
    tau_envelope.plot(tau_env["time_s"], tau_env["max"], "-", color="tab:red", lw=1.2)
    tau_envelope.plot(tau_env["time_s"], tau_env["min"], "-", color="tab:red", lw=1.2)
    for ax in (envelope, tau_envelope):
        ax.axvspan(t[rows][0], t[rows][-1], color="0.8", alpha=0.6, lw=0)
    envelope.set_ylim(bottom=0.0)
    envelope.set_title("Whole run, one value per period (grey: left)", fontsize=10)
    envelope.set_ylabel("bend half range [deg]")
    tau_envelope.set_ylabel("couple min, max [mN m]")
    tau_envelope.set_xlabel("time [s]")
    handles, labels = detail.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8)
    fig.suptitle("Joint bends theta_{j+1} - theta_j, servo command and couple", fontsize=11)
    fig.tight_layout(rect=(0.0, 0.09, 1.0, 1.0))
    info = FigureInfo(
        data={"detail": pd.DataFrame(data), "envelope": envelopes},
        limits={
            "detail x": detail.get_xlim(),
            "detail y": detail.get_ylim(),
            "envelope x": envelope.get_xlim(),
        },
        legend=legend_entries(fig),
    )
    return fig, info


def plot_joints_and_torque(
    frame: pd.DataFrame,
    path: Path,
    period_s: float,
    mode: str = "absolute",
    achieved_rad: np.ndarray | None = None,
) -> Path:
    """Save :func:`figure_joints_and_torque`."""
    fig, _ = figure_joints_and_torque(frame, period_s, mode=mode, achieved_rad=achieved_rad)
    return save(fig, path, tight=False)


# --------------------------------------------------------------------------- body wave
def _wrap_deg(angle: np.ndarray) -> np.ndarray:
    return (angle + 180.0) % 360.0 - 180.0


def body_wave(frame: pd.DataFrame, period_s: float, n_avg: int) -> pd.DataFrame:
    """Lateral amplitude and phase along the body over the last ``n_avg`` periods.

    One row per link (tail first): ``amplitude_mm``, half the peak-to-peak excursion of the link
    centre perpendicular to the centre-of-mass displacement over the window (the definition of
    the ``amplitude_link{i}_mm`` metric); ``phase_lag_deg``, how far the link's lateral motion
    lags the head's at the drive frequency (phase of its fundamental Fourier component,
    unwrapped from head to tail); ``bend_phase_lag_deg``, how far the bend of joint ``i``
    (between links ``i`` and ``i + 1``) lags the servo joint's bend (NaN for the head link).
    """
    n = _n_links(frame)
    spp = _samples_per_period(frame, period_s)
    rows = slice(len(frame) - 1 - n_avg * spp, len(frame))
    lateral = _centres(frame, rows) @ _lateral_axis(frame, rows)  # (s, N)
    amplitude = 0.5 * (lateral.max(axis=0) - lateral.min(axis=0))
    t = frame["time_s"].to_numpy()[rows][:-1]  # whole periods only
    basis = np.exp(-1j * 2.0 * math.pi * t / period_s)

    def lag_deg(signals: np.ndarray) -> np.ndarray:
        phase = np.degrees(np.angle(basis @ (signals - signals.mean(axis=0))))
        lag = np.zeros(signals.shape[1])
        for i in range(signals.shape[1] - 2, -1, -1):  # head to tail
            lag[i] = lag[i + 1] + _wrap_deg(phase[i + 1] - phase[i])
        return lag

    lat_lag = lag_deg(lateral[:-1])
    part = frame.iloc[rows]
    bends = np.stack([_bend_rad(part, j) for j in range(1, n)], axis=1)[:-1]
    bend_lag = lag_deg(bends)
    return pd.DataFrame(
        {
            "link": np.arange(1, n + 1),
            "amplitude_mm": 1e3 * amplitude,
            "phase_lag_deg": lat_lag,
            "bend_phase_lag_deg": np.append(bend_lag, np.nan),
        }
    )


def figure_body_wave(frame: pd.DataFrame, period_s: float, n_avg: int) -> tuple[Any, FigureInfo]:
    """Lateral amplitude (left) and phase lag behind the head (right) along the body."""
    plt = pyplot()
    wave = body_wave(frame, period_s, n_avg)
    fig, (amp, lag) = plt.subplots(1, 2, figsize=(9, 3.6))
    amp.plot(wave["link"], wave["amplitude_mm"], "-o", color="tab:blue")
    amp.set_ylim(0.0, 1.15 * float(wave["amplitude_mm"].max()))
    amp.set_xlabel("link (1 = tail)")
    amp.set_ylabel("lateral amplitude [mm]")
    amp.set_title("Link-centre amplitudes (the summary's 'amplitudes')", fontsize=10)
    for column, style, colour, label in (
        ("phase_lag_deg", "-o", "tab:blue", "link centre (behind the head)"),
        ("bend_phase_lag_deg", "--s", "tab:orange", "joint bend (behind the servo joint)"),
    ):
        # radians, as the summary's phase lag (one unit per quantity)
        lag.plot(wave["link"], np.radians(wave[column]), style, color=colour, label=label)
    lag.set_xlabel("link i (1 = tail); joint i joins links i and i+1")
    lag.set_ylabel("phase lag [rad]")
    lag.legend(fontsize=8)
    total = math.radians(float(wave["phase_lag_deg"].iloc[0]))
    bend = math.radians(float(wave["bend_phase_lag_deg"].iloc[0]))
    lag.set_title(
        f"Tail link centre lags the head link by {total:.2f} rad ({total / (2 * math.pi):.2f} "
        f"periods);\njoint 1's bend lags the servo joint's by {bend:.2f} rad (the summary's "
        "phase lag)",
        fontsize=9,
    )
    for ax in (amp, lag):
        ax.set_xticks(wave["link"])
    fig.suptitle(f"Body wave over the last {n_avg} periods (lateral motion, true scale)")
    fig.tight_layout()
    info = FigureInfo(
        data={"wave": wave},
        limits={"amplitude y": amp.get_ylim(), "lag y": lag.get_ylim()},
        legend=legend_entries(fig),
    )
    return fig, info


def plot_body_wave(frame: pd.DataFrame, path: Path, period_s: float, n_avg: int) -> Path:
    """Save :func:`figure_body_wave`."""
    fig, _ = figure_body_wave(frame, period_s, n_avg)
    return save(fig, path)


def plot_run_figures(
    frame: pd.DataFrame,
    run_dir: Path,
    *,
    title: str,
    period_s: float,
    n_avg: int,
    mode: str = "absolute",
) -> list[Path]:
    """Every figure of a run folder: paths, snapshots, joints_torque and body_wave."""
    return [
        plot_paths(frame, run_dir / "paths.png", title=title, period_s=period_s),
        plot_snapshots(frame, run_dir / "snapshots.png", period_s=period_s),
        plot_joints_and_torque(frame, run_dir / "joints_torque.png", period_s, mode=mode),
        plot_body_wave(frame, run_dir / "body_wave.png", period_s, n_avg),
    ]
