"""Figures of the design studies, from their tables: a grid over config fields (line plot or
heat maps), an optimisation (convergence, Pareto front) and a sensitivity study (indices with
confidence intervals). DataFrame in, file out; matplotlib is imported inside the functions.
Points that are not converged are drawn hollow; failed points have no speed and are left out.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from undulate.plots.style import pyplot, save


def _axis_positions(values: pd.Series) -> tuple[np.ndarray, list[str], bool]:
    """Positions of a field's values on an axis: the numbers themselves (log-spaced if they span
    more than a decade of positive values), or indices with the values as labels."""
    uniq = list(dict.fromkeys(values.tolist()))
    numeric = all(isinstance(v, (int, float, np.integer, np.floating)) for v in uniq)
    if numeric:
        return np.array(uniq, dtype=float), [f"{v:g}" for v in uniq], True
    return np.arange(len(uniq), dtype=float), [str(v) for v in uniq], False


def plot_field_line(table: pd.DataFrame, column: str, path: Path) -> Path:
    """Speed against the one varied field, one line per substrate."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    pos, labels, numeric = _axis_positions(table[column])
    where = dict(zip(dict.fromkeys(table[column].tolist()), pos))
    for substrate, rows in table.groupby("substrate", sort=False):
        sub = rows[rows["status"] != "failed"]
        x = np.array([where[v] for v in sub[column]])
        order = np.argsort(x)
        (line,) = ax.plot(x[order], sub["speed_mm_s"].to_numpy()[order], "-", label=substrate)
        ok = (sub["status"] == "ok").to_numpy()[order]
        y = sub["speed_mm_s"].to_numpy()[order]
        ax.plot(x[order][ok], y[ok], "o", ms=4, color=line.get_color())
        ax.plot(x[order][~ok], y[~ok], "o", ms=4, mfc="none", color=line.get_color())
    if numeric and pos.min() > 0 and pos.max() / pos.min() > 10:
        ax.set_xscale("log")
    if not numeric:
        ax.set_xticks(pos, labels)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel(column)
    ax.set_ylabel("speed [mm/s]")
    ax.set_title("Speed against the varied field (hollow: not converged)", fontsize=10)
    ax.legend()
    return save(fig, path)


def plot_field_heatmap(sub: pd.DataFrame, axes: list[str], path: Path, substrate: str) -> Path:
    """Speed over the first two fields of one substrate's points (the fastest over any
    further fields); a not-converged cell is marked with a dot, a failed one left blank."""
    plt = pyplot()
    rows_col, cols_col = axes[0], axes[1]
    used = sub[sub["status"] != "failed"]
    grid = used.pivot_table(index=rows_col, columns=cols_col, values="speed_mm_s", aggfunc="max")
    rows = list(dict.fromkeys(sub[rows_col].tolist()))
    cols = list(dict.fromkeys(sub[cols_col].tolist()))
    grid = grid.reindex(index=rows, columns=cols)
    fig, ax = plt.subplots(figsize=(1.2 + 0.55 * max(len(cols), 4), 1.5 + 0.4 * max(len(rows), 4)))
    image = ax.imshow(grid.to_numpy(dtype=float), origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(cols)), [f"{c:g}" if isinstance(c, float) else str(c) for c in cols])
    ax.set_yticks(range(len(rows)), [f"{r:g}" if isinstance(r, float) else str(r) for r in rows])
    if len(cols) > 12:
        ax.tick_params(axis="x", labelrotation=90)
    nc = sub[sub["status"] == "not_converged"]
    for _, r in nc.iterrows():
        ax.plot(cols.index(r[cols_col]), rows.index(r[rows_col]), ".", color="white", ms=4)
    ax.grid(False)
    ax.set_xlabel(cols_col)
    ax.set_ylabel(rows_col)
    more = f"; fastest over {', '.join(axes[2:])}" if len(axes) > 2 else ""
    ax.set_title(f"{substrate}: speed [mm/s] (dot: not converged){more}", fontsize=10)
    fig.colorbar(image, ax=ax, label="speed [mm/s]")
    return save(fig, path)


def plot_convergence(trials: pd.DataFrame, objective: str, path: Path) -> Path:
    """Every evaluation's objective value by generation, and the best so far."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    feasible = trials[trials["feasible"]]
    column = "speed_mm_s" if objective == "speed" else "cost_of_transport"
    ax.plot(feasible["generation"], feasible[column], ".", color="0.6", ms=4, label="evaluations")
    best = feasible.groupby("generation")[column]
    per_gen = best.max() if objective == "speed" else best.min()
    so_far = per_gen.cummax() if objective == "speed" else per_gen.cummin()
    # the best so far changes only when a generation finds better: a step, not a ramp
    ax.step(so_far.index, so_far.to_numpy(), where="post", color="C3", lw=2, label="best so far")
    from matplotlib.ticker import MaxNLocator  # lazy: matplotlib at the first figure

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # generations are whole numbers
    ax.set_xlabel("generation")
    ax.set_ylabel("speed [mm/s]" if objective == "speed" else "cost of transport [-]")
    n_out = int((~trials["feasible"]).sum())
    ax.set_title(
        f"Convergence ({len(trials)} evaluations; {n_out} infeasible not drawn)", fontsize=10
    )
    ax.legend()
    return save(fig, path)


def plot_pareto(
    trials: pd.DataFrame, front: pd.DataFrame, grid: pd.DataFrame | None, path: Path
) -> Path:
    """Speed against cost of transport: every feasible evaluation, the non-dominated front,
    and the material grid's points beside them when given."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    feasible = trials[trials["feasible"]]
    ax.plot(
        feasible["cost_of_transport"],
        feasible["speed_mm_s"],
        ".",
        color="0.7",
        ms=4,
        label="evaluations",
    )
    if grid is not None and len(grid):
        ok = grid[grid["status"] == "ok"]
        ax.plot(
            ok["cost_of_transport"],
            ok["speed_mm_s"],
            "s",
            mfc="none",
            color="C0",
            ms=4,
            label=f"material grid ({len(grid)} points)",
        )
    f = front.sort_values("cost_of_transport")
    ax.plot(f["cost_of_transport"], f["speed_mm_s"], "o-", color="C3", ms=5, label="Pareto front")
    cot = pd.concat([feasible["cost_of_transport"], f["cost_of_transport"]]).to_numpy(float)
    cot = cot[np.isfinite(cot) & (cot > 0)]
    if cot.size and cot.max() / cot.min() > 20:
        ax.set_xscale("log")
    ax.set_xlabel("cost of transport [-] (lower is better)")
    ax.set_ylabel("speed [mm/s] (higher is better)")
    ax.set_title("Speed against cost of transport", fontsize=10)
    ax.legend()
    return save(fig, path)


def plot_indices(indices: pd.DataFrame, path: Path) -> Path:
    """Sensitivity indices with their confidence intervals, one panel per output."""
    plt = pyplot()
    outputs = list(dict.fromkeys(indices["output"]))
    method = indices["method"].iloc[0]
    fig, axs = plt.subplots(
        1,
        len(outputs),
        figsize=(4.5 * len(outputs), 1.6 + 0.45 * indices["parameter"].nunique()),
        squeeze=False,
        sharey=True,
        layout="constrained",  # the suptitle gets its own room above the panels
    )
    pairs = (
        [("mu_star", "mu_star_conf", "mu*")]
        if method == "morris"
        else [("S1", "S1_conf", "first order S1"), ("ST", "ST_conf", "total ST")]
    )
    # one order for the shared parameter axis: most influential first, on the first output
    main = pairs[-1][0]
    first = indices[indices["output"] == outputs[0]].set_index("parameter")[main]
    names = list(first.sort_values(ascending=False, kind="stable").index)
    for k_ax, (ax, output) in enumerate(zip(axs[0], outputs)):
        sub = indices[indices["output"] == output]
        y = np.arange(len(names))
        h = 0.8 / len(pairs)
        for k, (col, conf, label) in enumerate(pairs):
            vals = sub.set_index("parameter").loc[names]
            ax.barh(
                y + (k - (len(pairs) - 1) / 2) * h,
                vals[col],
                height=h,
                xerr=vals[conf],
                capsize=3,
                label=label,
            )
        if k_ax == 0:  # the panels share the parameter axis: labels once, on the left
            ax.set_yticks(y, names)
            ax.invert_yaxis()
        ax.set_title(output, fontsize=10)
        ax.set_xlabel(
            f"mu* [units of {output}]"
            if method == "morris"
            else "Sobol index [-] (share of variance)"
        )
        ax.legend(fontsize=8)
    unit = " (in the output's units)" if method == "morris" else ""
    order = f"; sorted by {pairs[-1][2]} of {outputs[0]}"
    fig.suptitle(f"{method} indices with confidence intervals{unit}{order}", fontsize=10)
    return save(fig, path)


def plot_shares(shares: pd.DataFrame, path: Path) -> Path:
    """The share of the prior in which each claim holds, with its 95 % interval (robustness)."""
    plt = pyplot()
    n = len(shares)
    fig, ax = plt.subplots(figsize=(8, 1.2 + 0.24 * n))
    y = np.arange(n)[::-1]
    share = 100 * shares["share_holds"].to_numpy(float)
    low = 100 * shares["share_low"].to_numpy(float)
    high = 100 * shares["share_high"].to_numpy(float)
    ax.barh(y, share, color="C0", alpha=0.6, height=0.7)
    ax.errorbar(share, y, xerr=[share - low, high - share], fmt="none", ecolor="k", lw=1)
    ax.set_yticks(y, [f"{c} (n={k})" for c, k in zip(shares["claim"], shares["n_samples"])])
    ax.tick_params(axis="y", labelsize=7)
    ax.set_xlim(0, 100)
    ax.set_xlabel("holds in this share of the prior [%] (lines: 95 % Wilson interval)")
    ax.set_title("Which claims survive the unknowns", fontsize=10)
    return save(fig, path)
