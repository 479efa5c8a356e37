"""Figures: the data each one draws, the limits it chooses and its legend entries.

Sweep figures are built from small hand-made tables; run figures from one short simulation.
"""

from __future__ import annotations

import itertools
import math

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from undulate import config as cfg
from undulate.plots import run as run_plots
from undulate.plots import sweep as sweep_plots
from undulate.plots.style import legend_entries, nice_factor
from undulate.sweeps.kinds.frequency import shipped_default_omega

LABELS = {1: 0.0064, 2: 0.017, 3: 0.02, 4: 0.05, 5: 0.2}


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _frequency_table() -> pd.DataFrame:
    """Two substrates x three curves; (5,5,5) on cardboard is a 380 mm/s outlier, one point of
    (1,1,1) did not converge and one failed."""
    rows = []
    omegas = np.arange(1.0, 30.0, 2.0)
    shapes = {"(3,5,4)": 30.0, "(5,1,5)": 20.0, "(5,5,5)": 25.0}
    for substrate, (combo, top) in itertools.product(("cardboard", "panel"), shapes.items()):
        for w in omegas:
            speed = top * math.sin(math.pi * w / 30.0)
            if substrate == "cardboard" and combo == "(5,5,5)":
                speed = 380.0 * math.sin(math.pi * w / 30.0)
            rows.append(
                {
                    "substrate": substrate,
                    "combination": combo,
                    "omega_rad_s": w,
                    "speed_mm_s": speed,
                    "status": "ok",
                }
            )
    table = pd.DataFrame(rows)
    nc = (table["combination"] == "(3,5,4)") & (table["omega_rad_s"] == 5.0)
    table.loc[nc & (table["substrate"] == "panel"), "status"] = "not_converged"
    failed = (table["combination"] == "(5,1,5)") & (table["omega_rad_s"] == 9.0)
    table.loc[failed & (table["substrate"] == "panel"), ["status", "speed_mm_s"]] = [
        "failed",
        np.nan,
    ]
    return table


def _peaks(table: pd.DataFrame) -> pd.DataFrame:
    top = table.loc[table.groupby(["substrate", "combination"])["speed_mm_s"].idxmax()]
    extra = pd.DataFrame(
        [
            # a "maximum" below zero and one at a non-converged point: neither is drawn
            {"substrate": "panel", "combination": "(5,1,5)", "omega_rad_s": 1.0, "speed_mm_s": -3},
            {"substrate": "panel", "combination": "(3,5,4)", "omega_rad_s": 5.0, "speed_mm_s": 13},
        ]
    )
    return pd.concat([top[list(extra.columns)], extra], ignore_index=True)


def test_frequency_limits_keep_the_slow_curves_readable_and_say_what_is_clipped():
    table = _frequency_table()
    fig, info = sweep_plots.figure_frequency(table, _peaks(table), default_omega_rad_s=15.7)
    low, high = info.limits["y"]
    assert high < 40.0 and high > 30.0  # the 0-40 mm/s curves fill the axis
    assert low <= 0.0
    assert any("(5,5,5)" in n and "clipped" in n and "380" in n for n in info.notes)
    assert any("1 failed points left out" in n for n in info.notes)
    assert any("clipped" in t.get_text() for t in fig.texts)  # the note is in the figure
    assert all(ax.get_ylim() == (low, high) for ax in fig.axes)


def test_frequency_legend_marks_unconverged_maxima_and_the_default_frequency():
    table = _frequency_table()
    fig, info = sweep_plots.figure_frequency(table, _peaks(table), default_omega_rad_s=15.7)
    assert info.legend == [
        "(3,5,4)",
        "(5,1,5)",
        "(5,5,5)",
        "local maximum (converged)",
        "not converged (hollow, dashed)",
        "default drive 15.7 rad/s",
    ]
    # maxima are upward triangles, only at converged points with forward speed
    peaks = info.data["peaks"]
    assert (peaks["speed_mm_s"] > 0).all() and len(peaks) == 6
    markers = {line.get_marker() for ax in fig.axes for line in ax.lines if len(line.get_xdata())}
    assert "^" in markers and "v" not in markers
    # the default drive frequency is a vertical line in every panel
    for ax in fig.axes:
        assert any(
            np.allclose(line.get_xdata(), 15.7) and len(set(line.get_xdata())) == 1
            for line in ax.lines
        )
    # the non-converged point is drawn hollow, and the solid curve leaves it out
    curve = info.data["curves"][("panel", "(3,5,4)")]
    assert (curve["status"] == "not_converged").sum() == 1


def test_frequency_draws_curves_without_maxima():
    table = _frequency_table()
    _, info = sweep_plots.figure_frequency(table, _peaks(table).iloc[:0], default_omega_rad_s=1)
    assert info.data["peaks"].empty and len(info.data["curves"]) == 6


def test_frequency_default_marker_comes_from_the_shipped_actuation():
    table = _frequency_table()
    omega = cfg.resolve_reference("actuation", "default", None)["omega_rad_s"]
    assert shipped_default_omega() == omega  # what the frequency kind's figure marks
    _, info = sweep_plots.figure_frequency(table, _peaks(table), shipped_default_omega())
    assert f"default drive {omega:g} rad/s" in info.legend
    _, info = sweep_plots.figure_frequency(table, _peaks(table))
    assert not any("default drive" in entry for entry in info.legend)


def test_frequency_without_outliers_clips_nothing():
    table = _frequency_table()
    table = table[table["combination"] != "(5,5,5)"]
    _, info = sweep_plots.figure_frequency(table, _peaks(table), default_omega_rad_s=15.7)
    assert not any("clipped" in n for n in info.notes)
    assert info.limits["y"][1] == pytest.approx(30.0 * 1.1 + 0.0, rel=0.05)


def _stiffness_table() -> pd.DataFrame:
    rows = []
    for point, (a, b, c) in enumerate(itertools.product((1, 3, 5), repeat=3)):
        k = [LABELS[a], LABELS[b], LABELS[c]]
        rows.append(
            {
                "point": point,
                "substrate": "cardboard",
                "combination": f"({a},{b},{c})",
                **{f"k{j + 1}_label": lab for j, lab in enumerate((a, b, c))},
                **{f"k{j + 1}_material": f"m{lab}" for j, lab in enumerate((a, b, c))},
                **{f"k{j + 1}_stiffness_N_m_per_rad": k[j] for j in range(3)},
                "speed_mm_s": 10.0 + b - 0.5 * abs(a - c) + 0.1 * point,
                "status": "ok",
                "law_k1_le_k2_gt_k3": (k[0] <= k[1]) & (k[1] > k[2]),
            }
        )
    table = pd.DataFrame(rows)
    table.loc[table["combination"] == "(5,5,5)", "status"] = "not_converged"
    table.loc[table["combination"] == "(1,1,1)", ["status", "speed_mm_s"]] = ["failed", np.nan]
    return table


def test_ranking_lists_the_top_15_with_the_law_and_unconverged_marked():
    table = _stiffness_table()
    fig, info = sweep_plots.figure_stiffness_ranking(table, "cardboard")
    ranked = info.data["ranked"]
    valid = table[table["status"] != "failed"].sort_values("speed_mm_s", ascending=False)
    assert list(ranked["combination"]) == list(valid["combination"].head(15))
    assert list(ranked["obeys_law"]) == list(valid["law_k1_le_k2_gt_k3"].head(15))
    assert ranked.loc[ranked["combination"] == "(5,5,5)", "hollow"].item()
    assert info.legend == ["obeys k1 <= k2 > k3", "breaks k1 <= k2 > k3", "not converged (hollow)"]
    assert f"{int(ranked['obeys_law'].sum())} of the top 15 obey" in info.notes[0]
    assert "1 failed points left out" in info.notes
    ticks = [t.get_text() for t in fig.axes[0].get_yticklabels()]
    assert ticks[0] == f"1. {ranked['combination'].iloc[0]}"
    assert info.limits["x"][1] > ranked["speed_mm_s"].max()


def test_ranking_of_a_sweep_where_every_point_failed():
    table = _stiffness_table().assign(status="failed", speed_mm_s=np.nan)
    fig, info = sweep_plots.figure_stiffness_ranking(table, "cardboard")
    assert info.data["ranked"].empty and info.notes[-1] == "27 failed points left out"
    assert info.limits["x"] == (0.0, 1.0)
    assert "no combination computed successfully" in [t.get_text() for t in fig.axes[0].texts]


def test_heatmaps_hatch_unconverged_cells_and_box_the_summary_optimum():
    table = _stiffness_table()
    fig, info = sweep_plots.figure_stiffness_heatmaps(table, "cardboard")
    assert info.legend == ["optimum", "not converged (hatched)"]
    finished = table[table["status"] != "failed"]  # the summary's optimum: every finished point
    best = finished.loc[finished["speed_mm_s"].idxmax(), "combination"]
    assert f"optimum {best} =" in fig._suptitle.get_text()
    assert np.isnan(info.data["grids"]["1"][0, 0])  # (1,1,1) failed
    assert info.data["grids"]["5"][2, 2] == table.loc[26, "speed_mm_s"]


def test_uniform_draws_unconverged_points_hollow_with_a_legend_entry():
    table = _stiffness_table()
    _, info = sweep_plots.figure_uniform(table)
    assert info.legend == ["cardboard", "not converged (hollow)"]
    drawn = info.data["cardboard"]
    assert list(drawn["status"]) == ["ok", "not_converged"]  # (1,1,1) failed: left out
    assert info.notes == ["1 failed uniform bodies left out"]


def test_nice_factor():
    assert [nice_factor(r) for r in (0.3, 1.0, 1.9, 4.9, 5.0, 37.0, math.inf)] == [
        1,
        1,
        1,
        2,
        5,
        20,
        1,
    ]


# --------------------------------------------------------------------------- run figures
@pytest.fixture(scope="module")
def short_run():
    from undulate.metrics import compute_metrics
    from undulate.runs import trajectory_frame
    from undulate.simulation import simulate

    exp = cfg.load_config(
        cfg.Experiment,
        cfg.CONFIG_ROOT / "experiments" / "simulate.yaml",
        [
            "protocol.stop=fixed",
            "protocol.n_periods=4",
            "protocol.n_avg=2",
            "protocol.samples_per_period=40",
        ],
    )
    traj = simulate(exp)
    return exp, trajectory_frame(traj), compute_metrics(traj, exp)


def test_run_title_names_labels_and_materials():
    title = run_plots.run_title("panel", [(3, "pdms"), (5, "flexible_80a"), (None, "foam")], 23.41)
    assert title == "panel, joints (3,5,foam) = pdms-flexible_80a-foam: 23.4 mm/s"


def test_paths_state_the_exaggeration_and_legend_the_outlines(short_run):
    exp, frame, metrics = short_run
    fig, info = run_plots.figure_paths(frame, title="t", period_s=metrics.period_s)
    n = exp.body.n_links
    assert info.legend == [
        "tail (link 1)",
        "link 2",
        "link 3",
        "link 4",
        f"head (link {n})",
        "centre of mass",
        "body at t = 0.00 s",
        f"body at t = {frame['time_s'].iloc[-1]:.2f} s",
    ]
    factor = float(info.notes[0].rsplit("x", 1)[1])
    assert factor > 1 and fig.axes[0].get_aspect() == factor
    assert f"exaggerated x{factor:g}" in fig.axes[0].get_title()
    lateral = info.data["lateral_mm"]
    assert lateral["time_s"].iloc[0] == pytest.approx(
        frame["time_s"].iloc[-1] - 2 * metrics.period_s, abs=1e-9
    )
    # the lateral panel is true scale: its span is the links' lateral excursion
    assert lateral.drop(columns="time_s").abs().to_numpy().max() < 0.05 * 287


def test_snapshots_are_coloured_by_phase_offset_and_have_no_legend(short_run):
    _, frame, metrics = short_run
    fig, info = run_plots.figure_snapshots(frame, metrics.period_s)
    assert info.legend == []
    assert np.all(np.diff(info.data["phase"]) > 0) and info.data["phase"][0] == 0.0
    assert info.data["phase"][-1] < 1.0
    assert len(fig.axes) == 2 and "phase" in fig.axes[1].get_ylabel()  # the colour bar
    baselines = fig.axes[0].get_yticks()
    assert np.allclose(np.diff(baselines), -info.data["offset_mm"])


def test_joints_figure_shows_the_last_two_periods_with_the_command(short_run):
    exp, frame, metrics = short_run
    _, info = run_plots.figure_joints_and_torque(frame, metrics.period_s)
    assert info.legend == [
        "joint 1 (tail side) bend",
        "joint 2 (middle) bend",
        "joint 3 (head side) bend",
        "joint 4 (servo) bend",
        "commanded head angle theta_5",
    ]
    detail = info.data["detail"]
    span = detail["time_s"].iloc[-1] - detail["time_s"].iloc[0]
    assert span == pytest.approx(2 * metrics.period_s, rel=1e-6)
    command = detail["commanded head angle theta_5"]
    assert command.abs().max() == pytest.approx(np.degrees(exp.actuation.amplitude_rad), rel=0.02)
    envelope = info.data["envelope"]["joint 1 (tail side) bend"]
    assert len(envelope) == exp.protocol.n_periods
    assert info.limits["envelope x"][0] <= 0.0 + metrics.period_s


def test_joints_figure_has_a_place_for_the_achieved_angle(short_run):
    _, frame, metrics = short_run
    achieved = 0.9 * frame["theta5_rad"].to_numpy()
    _, info = run_plots.figure_joints_and_torque(frame, metrics.period_s, achieved_rad=achieved)
    assert info.legend[-1] == "achieved head angle (servo)"


def test_joints_figure_of_a_physical_servo_shows_its_command_and_achieved_angle():
    from undulate.runs import trajectory_frame
    from undulate.simulation import simulate

    exp = cfg.load_config(
        cfg.Experiment,
        cfg.CONFIG_ROOT / "experiments" / "simulate.yaml",
        [
            "actuation=servo_rate_limited",
            "protocol.stop=fixed",
            "protocol.n_periods=2",
            "protocol.n_avg=2",
        ],
    )
    frame = trajectory_frame(simulate(exp))
    _, info = run_plots.figure_joints_and_torque(frame, 2 * np.pi / exp.actuation.omega_rad_s)
    detail = info.data["detail"]
    assert info.legend[-1] == "achieved head angle (servo)"
    rows = frame["time_s"].isin(detail["time_s"])
    commanded = detail["commanded head angle theta_5"].to_numpy()
    np.testing.assert_array_equal(commanded, np.degrees(frame["phi_cmd_rad"][rows]))
    np.testing.assert_array_equal(
        detail["achieved head angle (servo)"], np.degrees(frame["theta5_rad"][rows])
    )
    assert np.max(np.abs(commanded - detail["achieved head angle (servo)"])) > 10.0  # it lags


def test_body_wave_amplitudes_are_the_metric_and_the_tail_lags(short_run):
    exp, frame, metrics = short_run
    wave = run_plots.body_wave(frame, metrics.period_s, exp.protocol.n_avg)
    assert np.allclose(wave["amplitude_mm"], metrics.link_amplitudes_mm, rtol=1e-12)
    assert wave["phase_lag_deg"].iloc[-1] == 0.0 and wave["phase_lag_deg"].iloc[0] > 0.0
    assert np.isnan(wave["bend_phase_lag_deg"].iloc[-1])
    _, info = run_plots.figure_body_wave(frame, metrics.period_s, exp.protocol.n_avg)
    assert info.legend == ["link centre (behind the head)", "joint bend (behind the servo joint)"]
    assert info.limits["amplitude y"][1] > wave["amplitude_mm"].max()


def test_legend_entries_reads_axes_and_figure_legends():
    fig, ax = plt.subplots()
    ax.plot([0, 1], label="a")
    ax.legend()
    fig.legend(handles=[plt.Line2D([], [], label="b")])
    assert legend_entries(fig) == ["a", "b"]


def test_body_wave_says_which_phase_lag_is_the_summarys_in_its_one_unit(short_run):
    exp, frame, metrics = short_run
    fig, _ = run_plots.figure_body_wave(frame, metrics.period_s, exp.protocol.n_avg)
    amp, lag = fig.axes[:2]
    assert "envelope" not in amp.get_title().lower()  # the summary's envelope is another thing
    assert lag.get_ylabel() == "phase lag [rad]" and "deg" not in lag.get_title()
    # the summary's phase lag: joint 1's bend behind the servo joint's, as the title says
    assert f"by {metrics.phase_lag_rad:.2f} rad (the summary's phase lag)" in lag.get_title()


def _captured(monkeypatch, module):
    figs = []
    monkeypatch.setattr(module, "save", lambda fig, path, **kw: figs.append(fig) or path)
    return figs


def test_convergence_counts_whole_generations_and_steps_the_best_so_far(monkeypatch, tmp_path):
    from undulate.plots import studies

    figs = _captured(monkeypatch, studies)
    trials = pd.DataFrame(
        {"generation": [0, 0, 1, 1, 2], "feasible": True, "speed_mm_s": [1.0, 2.0, 1.5, 3.0, 2.5]}
    )
    studies.plot_convergence(trials, "speed", tmp_path / "c.png")
    ax = figs[0].axes[0]
    figs[0].canvas.draw()
    ticks = [t for t in ax.get_xticks() if ax.get_xlim()[0] <= t <= ax.get_xlim()[1]]
    assert ticks and all(float(t).is_integer() for t in ticks)
    best = next(line for line in ax.get_lines() if line.get_label() == "best so far")
    assert best.get_drawstyle() == "steps-post"
    assert list(best.get_ydata()) == [2.0, 3.0, 3.0]


def test_sensitivity_bars_are_sorted_and_their_axis_is_labelled(monkeypatch, tmp_path):
    from undulate.plots import studies

    figs = _captured(monkeypatch, studies)
    rows = [
        {"output": o, "method": "morris", "parameter": p, "mu_star": v, "mu_star_conf": 0.1}
        for o in ("speed_mm_s", "cost_of_transport")
        for p, v in (("a", 0.5), ("b", 3.0), ("c", 1.2))
    ]
    studies.plot_indices(pd.DataFrame(rows), tmp_path / "i.png")
    ax = figs[0].axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["b", "c", "a"]  # largest first
    assert ax.get_xlabel() == "mu* [units of speed_mm_s]"
    assert figs[0].get_layout_engine() is not None  # the suptitle has its own room


def test_an_unlabelled_observation_is_named_by_its_substrate_and_body():
    from undulate.calibration.targets import Targets, observation_label

    t = Targets.model_validate(
        {"observations": [
            {"kind": "speed", "substrate": "panel", "joints": [3, 5, 4], "value_mm_s": 20.0,
             "sigma_mm_s": 1.0},
            {"kind": "speed", "substrate": "panel", "joints": [3, 5, 4], "value_mm_s": 20.0,
             "sigma_mm_s": 1.0, "label": "mine"},
        ]}
    )  # fmt: skip
    assert [observation_label(o) for o in t.observations] == ["panel (3,5,4) speed", "mine"]


def test_robustness_bars_keep_the_claims_order_and_draw_each_interval(monkeypatch, tmp_path):
    from undulate.plots import studies

    figs = _captured(monkeypatch, studies)
    shares = pd.DataFrame(
        {
            "claim": ["a", "b"],
            "n_samples": [8, 4],
            "share_holds": [0.25, 1.0],
            "share_low": [0.07, 0.51],
            "share_high": [0.59, 1.0],
        }
    )
    studies.plot_shares(shares, tmp_path / "s.png")
    ax = figs[0].axes[0]
    at = dict(zip((t.get_text() for t in ax.get_yticklabels()), ax.get_yticks()))
    assert at["a (n=8)"] > at["b (n=4)"]  # the first claim on top
    assert sorted(p.get_width() for p in ax.patches) == [25.0, 100.0]
    segments = ax.collections[0].get_segments()  # one interval line per claim, in %
    assert sorted((s[0][0], s[1][0]) for s in segments) == [(7.0, 59.0), (51.0, 100.0)]
