# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # undulate from Python: a first walk-through
#
# This notebook is kept as a [jupytext](https://jupytext.readthedocs.io) percent script: open
# it in Jupyter with jupytext installed, or convert it with
# `jupytext --to notebook examples/notebook.py`. The tests execute it (short protocols, well
# under a minute once the kernel is compiled). Every function used here is described in
# `docs/api.md`; each does what the `undulate` command of the same name does.
#
# Everything is written under `OUT`, a folder relative to the working directory.

# %%
from pathlib import Path

import matplotlib.pyplot as plt

import undulate
from undulate.plots.run import figure_body_wave, figure_paths

OUT = Path("notebook-results")
# a short fixed protocol for this walk-through: 8 drive periods, the last 3 averaged (the shipped
# experiments integrate until the window speed is inside the accuracy budget, docs/model.md §7:
# use those for numbers you report)
SHORT = {
    "protocol.stop": "fixed",
    "protocol.n_periods": 8,
    "protocol.n_avg": 3,
    "protocol.samples_per_period": 50,
}

# %% [markdown]
# ## Load the default experiment
#
# The shipped `configs/experiments/simulate.yaml`: a five-link body with joints of materials
# 3, 5 and 4 (tail to head) on cardboard, driven at the head. Overrides follow the rules of
# `--set`: a dotted config path and a value. Every field carries its unit in its name.

# %%
experiment = undulate.load_experiment(overrides=SHORT)
print(experiment.substrate.name, [j.name for j in experiment.joints])
print(f"omega {experiment.actuation.omega_rad_s} rad/s, {experiment.protocol.n_periods} periods")

# %% [markdown]
# ## Simulate one run
#
# `simulate` returns the experiment, its metrics and the trajectory as a DataFrame (one row
# per sample). The first call in a fresh install compiles the kernel (~30-60 s, once).

# %%
run = undulate.simulate(experiment)
m = run.metrics
print(f"speed {m.speed_mm_s:.2f} mm/s, cost of transport {m.cost_of_transport:.2f}")
print(f"stride {m.stride_length_mm:.2f} mm per period, converged: {m.converged}")
run.trajectory[["time_s", "x_com_m", "y_com_m", "theta1_rad", "tau_N_m"]].tail()

# %% tags=["metrics"]
run.summary().loc[["speed_mm_s", "froude", "phase_lag_rad", "waves_on_body"]]

# %% [markdown]
# ## The body wave and the paths
#
# The figures of a run folder are functions of the trajectory table (DataFrame in, Figure out).

# %% tags=["body-wave"]
fig, _ = figure_body_wave(run.trajectory, m.period_s, experiment.protocol.n_avg)
plt.show()

# %% tags=["paths"]
fig, _ = figure_paths(run.trajectory, title="(3,5,4) on cardboard", period_s=m.period_s)
plt.show()

# %% [markdown]
# The trajectory is plain data: the centre of mass, say, in millimetres.

# %% tags=["com-path"]
fig, ax = plt.subplots(figsize=(6, 2.5))
ax.plot(1e3 * run.trajectory["x_com_m"], 1e3 * run.trajectory["y_com_m"])
ax.set(xlabel="x [mm]", ylabel="y [mm]", title="centre of mass")
plt.show()

# %% [markdown]
# ## A small frequency sweep
#
# Three uniform bodies at five drive frequencies on cardboard (the paper sweeps 75). Points
# are stored in the sweep folder's run cache: calling again with the same `out_dir` resumes
# and recomputes nothing. With 8 periods a few runs may not have settled (`status`
# `not_converged`): the summary ranks them with their estimated remaining error
# (`steady_error_mm_s`) and says which peaks those errors leave undecided. Two of these curves
# still rise at 30 rad/s, the grid's last point: a peak needs a wider grid.

# %% tags=["frequency-table"]
frequency = undulate.sweep_frequency(
    overrides={
        **SHORT,
        "omega.start_rad_s": 6.0,
        "omega.stop_rad_s": 30.0,
        "omega.step_rad_s": 6.0,
        "joint_sets": [[1, 1, 1], [3, 3, 3], [5, 5, 5]],
    },
    substrates=["cardboard"],
    out_dir=OUT / "frequency",
    n_jobs=2,
    figures=False,
)
frequency.table[["combination", "omega_rad_s", "status", "speed_mm_s", "cost_of_transport"]]

# %%
speeds = frequency.table.pivot(index="omega_rad_s", columns="combination", values="speed_mm_s")
ax = speeds.plot(marker="o", figsize=(6, 3.5))
ax.set(xlabel="drive frequency omega [rad/s]", ylabel="speed [mm/s]")
plt.show()

# %% [markdown]
# ## A small stiffness grid
#
# Every combination of materials 1, 3 and 5 on the three passive joints: 27 bodies on
# cardboard. `extra` is the summary: the fastest body against the best uniform one.

# %% tags=["stiffness-table"]
grid = undulate.sweep_stiffness(
    overrides={**SHORT, "materials": [1, 3, 5]},
    substrates=["cardboard"],
    out_dir=OUT / "stiffness",
    n_jobs=2,
    figures=False,
)
columns = ["combination", "k1_label", "k2_label", "k3_label", "status", "speed_mm_s"]
grid.table[columns].sort_values("speed_mm_s", ascending=False).head(10)

# %%
grid.extra[
    [
        "substrate",
        "optimum",
        "optimum_speed_mm_s",
        "optimum_decided",
        "best_uniform",
        "gain_over_uniform_pct",
    ]
]

# %% [markdown]
# ## Reading a folder back
#
# `read_results` reads any simulate, sweep, calibrate or optimize folder (from this API or
# from the command line) as DataFrames.

# %% tags=["read-back"]
stored = undulate.read_results(OUT / "stiffness")
print(stored.kind, list(stored.tables))
stored["points"].groupby("k3_label")["speed_mm_s"].mean()
