"""The validation set: the error of today's run settings against long, tight references.

Every case is one experiment users run (docs/model.md §6, *Accuracy budget*): the 125-body
grid on the four substrates (``configs/experiments/sweep_stiffness.yaml``), the five uniform
bodies at 1, 15.7, 30 and 50 rad/s on the substrates of ``sweep_frequency.yaml``, the three
servo models and both actuation modes on the default run, and the 7-link example. Each case
runs four times, through the run cache (:func:`undulate.sweeps.evaluate`: parallel, and a killed
validation resumes):

- ``default``: the case as configured (its protocol and solver settings, whatever they are);
- ``tight``: the same protocol at ``rtol`` 1e-12 (:data:`TIGHT_SOLVER`);
- ``reference``: the fixed protocol for ``P`` periods, at least :data:`REFERENCE_MIN_S` simulated
  seconds and :data:`REFERENCE_MIN_FACTOR` times the case's own periods, at ``rtol`` 1e-12;
- ``reference_half``: the same for ``P / 2`` periods. ``|reference - reference_half|`` is the
  reference's own uncertainty (a slow transient shows there: it is an upper bound while the
  transient decays geometrically).

For every metric column the error of ``default`` against ``reference`` is split into the
integrator's share (``default`` against ``tight``: same protocol, tolerances only) and the
protocol's share (``tight`` against ``reference``: how far the run's window still is from the
steady state), each compared with the column's tolerance (:func:`tolerance`). Within each
125-body grid the speed ranking of ``default`` is compared with that of ``reference``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from undulate import config as cfg
from undulate import storage
from undulate.metrics import flat_columns
from undulate.plots.style import pyplot, save
from undulate.storage import column_units
from undulate.sweeps import evaluate
from undulate.sweeps.grid import make_point, stiffness_points

TIGHT_SOLVER = {"integrator": "compiled", "method": "DOP853", "rtol": 1e-12, "atol": 1e-14}
"""The solver of ``tight`` and the references: DOP853 at rtol 1e-12 (atol on the SI state,
1e-14 m, rad, m/s, rad/s: below 1e-12 of every state component that matters)."""
REFERENCE_MIN_S = 32.0
"""Simulated seconds of a reference at least: transients last seconds, not periods (80
periods at 15.7 rad/s, the length of issue 23's references; longer with ``--reference-s``)."""
REFERENCE_MIN_FACTOR = 4
"""A reference integrates at least this many times the case's own number of periods."""
REFERENCE_MAX_WALL_S = 3600.0
"""Time limit of one reference run [s]."""
QUICK_REFERENCE_MIN_S = 16.0
QUICK_REFERENCE_MIN_FACTOR = 2
VARIANTS = ("default", "tight", "reference", "reference_half")

SPEED_TOLERANCE = (0.005, 1e-4)
"""The speed budget: within 1e-4 relative of the reference or 0.005 mm/s, whichever is larger."""
# (column suffix, absolute floor, relative tolerance): the first matching suffix applies
TOLERANCES: tuple[tuple[str, float, float], ...] = (
    ("speed_mm_s", *SPEED_TOLERANCE),  # speed_mm_s, net_speed_mm_s
    ("_mm", 0.01, 1e-3),  # amplitudes, stride length, body wavelength [mm]
    ("_rad_s", 1e-3, 1e-3),  # servo rate [rad/s]
    ("_rad", 1e-3, 0.0),  # angles: drift, heading, bending amplitudes, phase lags [rad]
    ("_pct", 0.1, 0.0),  # servo saturation [%]
    ("_N_m", 1e-9, 1e-3),  # servo couple
    ("_W", 1e-9, 1e-3),  # power
    ("", 1e-6, 1e-3),  # dimensionless: froude, cost_of_transport, mu_n_max, waves_on_body
)
SKIPPED_COLUMNS = frozenset(
    {
        "convergence_rel_change",  # labels and run facts, not measures of the gait
        "converged",
        "gait_multiplier",  # measured by the converged stop on its gait; a fixed run has none
        "period_s",
        "periods_integrated",
        "steady_error_mm_s",  # an estimate of the error, checked by the stop's own tests
        "steady_rel_change",
        "wavelength_mm",  # alias of stride_length_mm
    }
)
REFERENCE_COLUMN = {"steady_speed_mm_s": "speed_mm_s"}
"""Columns compared with another column of the reference: the steady-state estimate of a run
is compared with the reference's window speed (the reference is the steady state)."""


@dataclass(frozen=True)
class Case:
    """One case of the validation set: its name, its group (``grid:<substrate>``,
    ``frequency``, ``servo``, ``mode``, ``example``) and its experiment."""

    name: str
    group: str
    experiment: cfg.Experiment


@dataclass(frozen=True)
class ReferenceSize:
    """How long references are: at least ``min_s`` simulated seconds and ``min_factor`` times
    the case's own periods."""

    min_s: float = REFERENCE_MIN_S
    min_factor: int = REFERENCE_MIN_FACTOR

    def periods(self, experiment: cfg.Experiment) -> int:
        """Periods ``P`` of the reference of ``experiment`` (even, so that ``P / 2`` is whole)."""
        period_s = 2.0 * math.pi / experiment.actuation.omega_rad_s
        least = experiment.protocol.periods_at_least()  # n_periods, or the converged stop's min
        n = max(self.min_factor * least, math.ceil(self.min_s / period_s))
        return n + (n % 2)


QUICK_SIZE = ReferenceSize(QUICK_REFERENCE_MIN_S, QUICK_REFERENCE_MIN_FACTOR)


# --------------------------------------------------------------------------- the cases
def _body_name(experiment: cfg.Experiment) -> str:
    """``(3,5,4)``: the joints' stiffness labels, or material names where they have none."""
    return cfg.body_label(m.label if m.label is not None else m.name for m in experiment.joints)


def _experiment(overrides: Sequence[str], path: Path | None = None) -> cfg.Experiment:
    path = path or cfg.CONFIG_ROOT / "experiments" / "simulate.yaml"
    return cfg.load_config(cfg.Experiment, path, list(overrides))


def grid_cases(*, materials: Sequence[int] | None = None) -> list[Case]:
    """The stiffness grid of ``sweep_stiffness.yaml`` on its substrates (``materials``: a
    subset of its stiffness labels, for a quick set)."""

    overrides = [f"materials={list(materials)}"] if materials else []
    sweep = cfg.load_config(
        cfg.StiffnessSweep, cfg.CONFIG_ROOT / "experiments" / "sweep_stiffness.yaml", overrides
    )
    cases = []
    for pt in stiffness_points(sweep):
        exp = cfg.Experiment.model_validate(pt.experiment)
        cases.append(Case(f"{pt.substrate} {_body_name(exp)}", f"grid:{pt.substrate}", exp))
    return cases


FREQUENCIES_RAD_S = (1.0, 15.7, 30.0, 50.0)


def frequency_cases(
    *, omegas: Sequence[float] = FREQUENCIES_RAD_S, labels: Sequence[int] = (1, 2, 3, 4, 5)
) -> list[Case]:
    """The uniform bodies (``labels``) at ``omegas`` on the substrates of
    ``sweep_frequency.yaml``, with its run settings."""

    n_joints = 3  # the default body's passive joints (the sweep checks its body agrees)
    sets = [[label] * n_joints for label in labels]
    sweep = cfg.load_config(
        cfg.FrequencySweep,
        cfg.CONFIG_ROOT / "experiments" / "sweep_frequency.yaml",
        [f"joint_sets={sets}"],
    )
    cases = []
    for substrate in sweep.substrates:
        for joints in sweep.joint_sets:
            for omega in omegas:
                pt = make_point(0, sweep, substrate, joints, omega)
                exp = cfg.Experiment.model_validate(pt.experiment)
                name = f"{substrate.name} {_body_name(exp)} {omega:g} rad/s"
                cases.append(Case(name, "frequency", exp))
    return cases


SERVO_OVERRIDES = {
    "ideal": (),
    "rate_limited": ("actuation=servo_rate_limited",),
    "motor": ("actuation=servo_motor",),
}
MODE_OVERRIDES = {"absolute": (), "relative": ("actuation=relative",)}
EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "experiments" / "seven_links.yaml"


def validation_cases(*, quick: bool = False) -> list[Case]:
    """Every case of the validation set (``quick``: the grid over labels 1 and 5 on its
    substrates, two frequencies on two uniform bodies, and every other case)."""
    cases = grid_cases(materials=(1, 5) if quick else None)
    if quick:
        cases += frequency_cases(omegas=(15.7, 50.0), labels=(1, 5))
    else:
        cases += frequency_cases()
    for name, overrides in SERVO_OVERRIDES.items():
        cases.append(Case(f"servo {name}", "servo", _experiment(overrides)))
    for name, overrides in MODE_OVERRIDES.items():
        cases.append(Case(f"mode {name}", "mode", _experiment(overrides)))
    if EXAMPLE.is_file():  # a source tree: the example is not part of the package
        cases.append(Case("example seven_links", "example", _experiment((), EXAMPLE)))
    return cases


# --------------------------------------------------------------------------- the runs
def _fixed(protocol: dict[str, Any], n_periods: int) -> dict[str, Any]:
    """A fixed protocol of ``n_periods`` periods with the case's window and sampling; where the
    protocol has a stop rule, the fixed one (the references are plain long runs)."""
    out = {**protocol, "n_periods": n_periods}
    if "stop" in cfg.Protocol.model_fields:
        out["stop"] = "fixed"
    return out


def variants(
    case: Case, size: ReferenceSize, overrides: Sequence[str] = ()
) -> dict[str, cfg.Experiment]:
    """The four runs of ``case`` (:data:`VARIANTS`); ``overrides`` (``--set`` texts) change
    the settings under test (``default``, and ``tight``'s protocol with it), never the
    references' solver or length."""
    doc = case.experiment.model_dump(mode="json")
    if overrides:
        changed = cfg.apply_overrides(doc, list(overrides), Path.cwd())
        doc = cfg.validate(cfg.Experiment, changed, f"(--set, case {case.name})").model_dump(
            mode="json"
        )
    n_ref = size.periods(case.experiment)
    solver = {**doc["solver"], **TIGHT_SOLVER}
    ref_solver = {**solver, "max_wall_s": max(REFERENCE_MAX_WALL_S, doc["solver"]["max_wall_s"])}
    docs = {
        "default": doc,
        "tight": {**doc, "solver": solver},
        "reference": {
            **doc,
            "protocol": _fixed(doc["protocol"], n_ref),
            "solver": ref_solver,
        },
        "reference_half": {
            **doc,
            "protocol": _fixed(doc["protocol"], n_ref // 2),
            "solver": ref_solver,
        },
    }
    return {k: cfg.Experiment.model_validate(v) for k, v in docs.items()}


# --------------------------------------------------------------------------- the errors
def tolerance(column: str, reference: float) -> float:
    """The absolute tolerance of metric ``column`` at the reference value ``reference``:
    the larger of the column's absolute floor and its relative tolerance (:data:`TOLERANCES`)."""
    for suffix, floor, rel in TOLERANCES:
        if column.endswith(suffix):
            scale = abs(reference) if math.isfinite(reference) else 0.0
            return max(floor, rel * scale)
    raise AssertionError("the last entry of TOLERANCES matches every column")


def _number(value: Any) -> float:
    if value is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return math.nan
    return float(value)


def difference(a: float, b: float) -> float:
    """``|a - b|``; 0 when both are NaN (a quantity undefined in both), inf when one is."""
    if math.isnan(a) and math.isnan(b):
        return 0.0
    if math.isnan(a) or math.isnan(b):
        return math.inf
    return abs(a - b)


def metric_columns(rows: Sequence[dict[str, Any]], n_links: int) -> list[str]:
    """The metric columns compared: every column of :func:`undulate.metrics.flat_columns` but
    labels and aliases (:data:`SKIPPED_COLUMNS`)."""

    del rows
    return [c for c in flat_columns(n_links) if c not in SKIPPED_COLUMNS]


def error_rows(case: Case, rows: dict[str, dict[str, Any]], n_ref: int) -> list[dict[str, Any]]:
    """One row per metric column of ``case``: the four values, the reference's own
    uncertainty, the total error and its two shares, the tolerance and the verdict."""

    n_links = case.experiment.body.n_links
    columns = metric_columns(list(rows.values()), n_links)
    units = column_units(columns)
    exp = case.experiment
    common = {
        "case": case.name,
        "group": case.group,
        "substrate": exp.substrate.name,
        "body": _body_name(exp),
        "omega_rad_s": exp.actuation.omega_rad_s,
        "n_periods_default": exp.protocol.n_periods,
        "n_periods_reference": n_ref,
        **{f"status_{v}": rows[v]["status"] for v in VARIANTS},
        **{f"n_rhs_evals_{v}": _number(rows[v].get("n_rhs_evals")) for v in VARIANTS},
    }
    out = []
    for col in columns:
        val = {v: _number(rows[v].get(col)) for v in VARIANTS}
        if col in REFERENCE_COLUMN:  # the references' own columns are their steady state
            for v in ("reference", "reference_half"):
                val[v] = _number(rows[v].get(REFERENCE_COLUMN[col]))
        ref = val["reference"]
        # the relative part scales with the reference, or the tight run where it has no value
        tol = tolerance(col, ref if math.isfinite(ref) else val["tight"])
        total = difference(val["default"], ref)
        out.append(
            {
                **common,
                "metric": col,
                "unit": units[col],
                **{f"value_{v}": val[v] for v in VARIANTS},
                "reference_uncertainty": difference(ref, val["reference_half"]),
                "error_total": total,
                "error_integrator": difference(val["default"], val["tight"]),
                "error_protocol": difference(val["tight"], ref),
                "tolerance": tol,
                "total_over_tolerance": total / tol,
                "within_tolerance": bool(total <= tol),
            }
        )
    return out


def rank_orders(table: Any) -> list[dict[str, Any]]:
    """Per 125-body grid: does ``default`` order the bodies by speed as the reference does?

    ``discordant_pairs`` counts pairs ordered differently whose reference speeds differ by more
    than both references' uncertainty (closer pairs have no defined order); the optimum is the
    fastest body of each."""

    out = []
    speed = table[table["metric"] == "speed_mm_s"]
    for group, g in speed.groupby("group", sort=True):
        if not str(group).startswith("grid:"):
            continue
        ref = g["value_reference"].to_numpy()
        dflt = g["value_default"].to_numpy()
        unc = g["reference_uncertainty"].to_numpy()
        i, j = np.triu_indices(len(g), k=1)
        decided = np.abs(ref[i] - ref[j]) > (unc[i] + unc[j])
        flipped = np.sign(ref[i] - ref[j]) != np.sign(dflt[i] - dflt[j])
        bodies = g["body"].to_numpy()
        out.append(
            {
                "group": group,
                "n_bodies": len(g),
                "pairs": int(i.size),
                "decided_pairs": int(decided.sum()),
                "discordant_pairs": int((decided & flipped).sum()),
                "optimum_reference": str(bodies[int(np.nanargmax(ref))]),
                "optimum_default": str(bodies[int(np.nanargmax(dflt))]),
            }
        )
    return out


# --------------------------------------------------------------------------- the study
@dataclass
class ValidationResult:
    """What :func:`run_validation` found and wrote (``table`` one row per case and column)."""

    table: Any
    summary: dict[str, Any]
    files: list[Path] = field(default_factory=list)

    def report(self) -> str:
        return format_summary(self.summary)


def worst(table: Any, column: str, *, by: str = "total_over_tolerance") -> dict[str, Any]:
    """The row of ``table`` with the largest ``by`` for metric ``column`` (a small dict)."""
    rows = table[table["metric"] == column]
    if rows.empty:
        return {}
    r = rows.loc[rows[by].astype(float).idxmax()]
    return {
        "case": r["case"],
        "reference": float(r["value_reference"]),
        "default": float(r["value_default"]),
        "error_total": float(r["error_total"]),
        "error_integrator": float(r["error_integrator"]),
        "error_protocol": float(r["error_protocol"]),
        "reference_uncertainty": float(r["reference_uncertainty"]),
        "tolerance": float(r["tolerance"]),
        "total_over_tolerance": float(r["total_over_tolerance"]),
    }


def summarize(table: Any, size: ReferenceSize, settings_note: str) -> dict[str, Any]:
    """The summary: per metric column the worst case, its shares and how many cases are
    outside the tolerance; the worst speed errors, the reference's largest own uncertainty
    relative to the speed tolerance, and the grid rank orders."""
    per_metric = {}
    for col, g in table.groupby("metric", sort=False):
        per_metric[col] = {
            "unit": str(g["unit"].iloc[0]),
            "n_cases": len(g),
            "n_outside": int((~g["within_tolerance"]).sum()),
            "max_integrator_over_tolerance": float((g["error_integrator"] / g["tolerance"]).max()),
            "max_protocol_over_tolerance": float((g["error_protocol"] / g["tolerance"]).max()),
            "max_reference_uncertainty_over_tolerance": float(
                (g["reference_uncertainty"] / g["tolerance"]).max()
            ),
            "worst": worst(table, str(col)),
        }
    speed = table[table["metric"] == "speed_mm_s"].copy()
    speed["rel"] = speed["error_total"] / speed["value_reference"].abs()
    worst_speed = speed.sort_values("total_over_tolerance", ascending=False).head(10)
    return {
        "n_cases": int(table["case"].nunique()),
        "reference": {
            "min_s": size.min_s,
            "min_factor": size.min_factor,
            **{k: v for k, v in TIGHT_SOLVER.items() if k != "integrator"},
        },
        "speed_tolerance": {"abs_mm_s": SPEED_TOLERANCE[0], "rel": SPEED_TOLERANCE[1]},
        "settings": settings_note,
        "failed_runs": int(
            sum((table[f"status_{v}"] == "failed").sum() for v in VARIANTS)
            // max(1, table["metric"].nunique())
        ),
        "speed_worst": [
            {
                "case": r["case"],
                "reference_mm_s": float(r["value_reference"]),
                "default_mm_s": float(r["value_default"]),
                "error_rel": float(r["rel"]),
                "integrator_mm_s": float(r["error_integrator"]),
                "protocol_mm_s": float(r["error_protocol"]),
                "reference_uncertainty_mm_s": float(r["reference_uncertainty"]),
                "over_tolerance": float(r["total_over_tolerance"]),
            }
            for _, r in worst_speed.iterrows()
        ],
        "metrics": per_metric,
        "rank_orders": rank_orders(table),
        "rhs_evals": {v: float(speed[f"n_rhs_evals_{v}"].sum()) for v in VARIANTS},
    }


def format_summary(s: dict[str, Any]) -> str:
    """``summary.txt``: the worst speed errors, every column's worst case, the rank orders."""
    ref = s["reference"]
    lines = [
        f"validation set: {s['n_cases']} cases; reference DOP853 rtol {ref['rtol']:g} atol "
        f"{ref['atol']:g}, at least {ref['min_s']:g} s simulated and {ref['min_factor']} x the "
        f"case's periods; failed runs: {s['failed_runs']}",
        f"settings: {s['settings']}",
        f"speed budget: {s['speed_tolerance']['rel']:g} relative or "
        f"{s['speed_tolerance']['abs_mm_s']:g} mm/s, whichever is larger",
        "",
        "worst speed errors (default against reference) [mm/s]:",
        f"  {'case':34s} {'reference':>10s} {'default':>10s} {'rel':>9s} {'integr.':>9s} "
        f"{'protocol':>9s} {'ref unc.':>9s} {'/tol':>7s}",
    ]
    for r in s["speed_worst"]:
        lines.append(
            f"  {r['case']:34s} {r['reference_mm_s']:10.4f} {r['default_mm_s']:10.4f} "
            f"{r['error_rel']:9.2e} {r['integrator_mm_s']:9.2e} {r['protocol_mm_s']:9.2e} "
            f"{r['reference_uncertainty_mm_s']:9.2e} {r['over_tolerance']:7.2f}"
        )
    lines += [
        "",
        "per column: cases outside tolerance, worst error / tolerance (integrator, protocol, "
        "reference's own), worst case",
    ]
    for col, m in s["metrics"].items():
        w = m["worst"]
        lines.append(
            f"  {col:28s} {m['n_outside']:4d}/{m['n_cases']:<4d} "
            f"{w.get('total_over_tolerance', math.nan):9.3g} "
            f"({m['max_integrator_over_tolerance']:.2g}, {m['max_protocol_over_tolerance']:.2g}, "
            f"{m['max_reference_uncertainty_over_tolerance']:.2g})  {w.get('case', '')}"
        )
    lines += ["", "rank order of speed in each grid (default against reference):"]
    for r in s["rank_orders"]:
        lines.append(
            f"  {r['group']:16s} {r['discordant_pairs']} discordant of {r['decided_pairs']} "
            f"decided pairs ({r['pairs']} pairs); optimum reference {r['optimum_reference']}, "
            f"default {r['optimum_default']}"
        )
    evals = s["rhs_evals"]
    lines += [
        "",
        "right-hand-side evaluations: " + ", ".join(f"{v} {evals[v]:.4g}" for v in VARIANTS),
    ]
    return "\n".join(lines)


def plot_errors(table: Any, path: Path) -> Path:
    """Speed error against the reference per case (total, integrator's and protocol's share,
    the reference's own uncertainty), relative to the speed tolerance; and the worst other
    column per case."""

    plt = pyplot()
    speed = table[table["metric"] == "speed_mm_s"].reset_index(drop=True)
    other = table[table["metric"] != "speed_mm_s"]
    worst_other = other.groupby("case", sort=False)["total_over_tolerance"].max()
    x = np.arange(len(speed))
    floor = 1e-6
    fig, axes = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True)
    ax = axes[0]
    for col, label, style in (
        ("error_total", "total (default vs reference)", "o"),
        ("error_integrator", "integrator (default vs rtol 1e-12)", "."),
        ("error_protocol", "protocol (rtol 1e-12 vs reference)", "x"),
        ("reference_uncertainty", "reference's own (P vs P/2)", "_"),
    ):
        ax.semilogy(x, np.maximum(speed[col] / speed["tolerance"], floor), style, ms=4, label=label)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_ylabel("speed error / tolerance")
    ax.legend(fontsize=8, ncol=2)
    ax = axes[1]
    ax.semilogy(x, np.maximum(worst_other.reindex(speed["case"]).to_numpy(), floor), "o", ms=3)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_ylabel("worst other column\nerror / tolerance")
    starts = [i for i in range(len(speed)) if i == 0 or speed["group"][i] != speed["group"][i - 1]]
    for a in axes:
        for i in starts[1:]:
            a.axvline(i - 0.5, color="0.6", lw=0.6)
    ax.set_xticks(starts, [str(speed["group"][i]) for i in starts], rotation=30, ha="left")
    ax.set_xlabel("case (grouped)")
    fig.suptitle("validation set: error of the default settings against long, tight references")
    return save(fig, path)


def run_validation(
    *,
    out_dir: Path,
    settings: Any,
    quick: bool = False,
    cases: Sequence[Case] | None = None,
    size: ReferenceSize | None = None,
    overrides: Sequence[str] = (),
    store_dir: Path | None = None,
    notify: Callable[[str], None] = lambda line: None,
) -> ValidationResult:
    """Run the validation set into ``out_dir`` and write ``validation.parquet`` (one row per
    case and metric column), ``summary.json``, ``summary.txt`` and ``errors.png``.

    Runs are kept in ``store_dir`` (default ``out_dir/points``, the run cache): a second call
    recomputes nothing, and validations of other settings sharing one store compute their
    references once. ``cases`` replaces the shipped set (:func:`validation_cases`), ``size``
    the reference length; ``overrides`` (``--set`` texts) change the settings under test.
    """

    out_dir = Path(out_dir)
    storage.check_output_dir(out_dir)
    size = size or (QUICK_SIZE if quick else ReferenceSize())
    cases = list(cases) if cases is not None else validation_cases(quick=quick)
    runs = [variants(c, size, overrides) for c in cases]
    flat = [r[v] for r in runs for v in VARIANTS]
    store_dir = Path(store_dir) if store_dir is not None else out_dir / "points"
    notify(f"validation: {len(cases)} cases, {len(flat)} runs into {store_dir}")
    rows = evaluate(flat, settings, store_dir=store_dir, label="validate")
    records = []
    for i, case in enumerate(cases):
        by_variant = dict(zip(VARIANTS, rows[i * len(VARIANTS) : (i + 1) * len(VARIANTS)]))
        records += error_rows(case, by_variant, size.periods(case.experiment))
    table = pd.DataFrame.from_records(records)
    first = runs[0]["default"]
    note = (
        f"default = each case as configured{' with ' + ' '.join(overrides) if overrides else ''}"
        f" ({first.solver.method} rtol {first.solver.rtol:g} atol {first.solver.atol:g}, "
        f"{first.protocol.n_periods} periods for the first case)"
    )
    summary = summarize(table, size, note)
    files = [
        storage.write_parquet(out_dir / "validation.parquet", table, {"summary": summary}),
        storage.write_json(out_dir / "summary.json", summary),
        storage.write_text(out_dir / "summary.txt", format_summary(summary) + "\n"),
        plot_errors(table, out_dir / "errors.png"),
    ]
    return ValidationResult(table=table, summary=summary, files=files)


# --------------------------------------------------------------------------- integrator study
STUDY_METHODS = ("DOP853", "RK45", "RK23")
STUDY_RTOLS = (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10)
STUDY_ATOL_FACTOR = 1e-2
"""``atol = rtol x 1e-2`` on the SI state in the study (the shipped pair is 1e-8, 1e-10)."""


def study_cases() -> list[Case]:
    """A representative subset for the integrator study: the default run, the uniform bodies
    (1,1,1) and (5,5,5), the slow (5,1,5), the default body at 50 rad/s, the relative mode, the
    motor servo and the 7-link example."""
    cases = [
        Case("default (3,5,4) cardboard", "study", _experiment(())),
        Case("(1,1,1) cardboard", "study", _experiment(("joints=[1,1,1]",))),
        Case("(5,5,5) cardboard", "study", _experiment(("joints=[5,5,5]",))),
        Case("(5,1,5) cardboard", "study", _experiment(("joints=[5,1,5]",))),
        Case("(3,5,4) 50 rad/s", "study", _experiment(("actuation.omega_rad_s=50",))),
        Case("mode relative", "study", _experiment(MODE_OVERRIDES["relative"])),
        Case("servo motor", "study", _experiment(SERVO_OVERRIDES["motor"])),
    ]
    if EXAMPLE.is_file():
        cases.append(Case("example seven_links", "study", _experiment((), EXAMPLE)))
    return cases


def _with_solver(experiment: cfg.Experiment, **solver: Any) -> cfg.Experiment:
    doc = experiment.model_dump(mode="json")
    doc["solver"] = {**doc["solver"], **solver}
    return cfg.Experiment.model_validate(doc)


def run_integrator_study(
    *,
    out_dir: Path,
    settings: Any,
    cases: Sequence[Case] | None = None,
    methods: Sequence[str] = STUDY_METHODS,
    rtols: Sequence[float] = STUDY_RTOLS,
    notify: Callable[[str], None] = lambda line: None,
) -> Any:
    """Cost (right-hand-side evaluations) against the integrator's error for each compiled
    method and tolerance on ``cases`` (each case's own protocol), against the same protocol at
    rtol 1e-12; writes ``integrators.parquet`` and ``integrators.txt`` into ``out_dir`` and
    returns the table (one row per case, method and rtol; ``worst_over_tolerance`` is the
    largest error / tolerance over every metric column)."""

    out_dir = Path(out_dir)
    storage.check_output_dir(out_dir)
    cases = list(cases) if cases is not None else study_cases()
    settings_list = [(m, r) for m in methods for r in rtols]
    runs = []
    for case in cases:
        runs.append(_with_solver(case.experiment, **TIGHT_SOLVER))
        for method, rtol in settings_list:
            runs.append(
                _with_solver(
                    case.experiment, method=method, rtol=rtol, atol=rtol * STUDY_ATOL_FACTOR
                )
            )
    notify(f"integrator study: {len(cases)} cases, {len(runs)} runs into {out_dir / 'points'}")
    rows = evaluate(runs, settings, store_dir=out_dir / "points", label="integrators")
    per_case = len(settings_list) + 1
    records = []
    for i, case in enumerate(cases):
        tight = rows[i * per_case]
        columns = metric_columns([tight], case.experiment.body.n_links)
        for j, (method, rtol) in enumerate(settings_list):
            row = rows[i * per_case + 1 + j]
            ratios = {
                c: difference(_number(row.get(c)), _number(tight.get(c)))
                / tolerance(c, _number(tight.get(c)))
                for c in columns
            }
            worst_col = max(ratios, key=lambda c: ratios[c])
            speed_ref = _number(tight.get("speed_mm_s"))
            records.append(
                {
                    "case": case.name,
                    "method": method,
                    "rtol": rtol,
                    "atol": rtol * STUDY_ATOL_FACTOR,
                    "status": row["status"],
                    "n_rhs_evals": _number(row.get("n_rhs_evals")),
                    "n_rhs_evals_tight": _number(tight.get("n_rhs_evals")),
                    "speed_mm_s": _number(row.get("speed_mm_s")),
                    "speed_tight_mm_s": speed_ref,
                    "speed_error_mm_s": difference(_number(row.get("speed_mm_s")), speed_ref),
                    "speed_over_tolerance": ratios["speed_mm_s"],
                    "worst_over_tolerance": ratios[worst_col],
                    "worst_column": worst_col,
                }
            )
    table = pd.DataFrame.from_records(records)
    storage.write_parquet(out_dir / "integrators.parquet", table)
    storage.write_text(out_dir / "integrators.txt", format_study(table) + "\n")
    return table


def format_study(table: Any) -> str:
    """Per method and rtol: total evaluations over the cases, and the worst speed and
    worst-column error / tolerance over the cases."""
    lines = [
        "integrator study: error against the same protocol at rtol 1e-12, worst over "
        f"{table['case'].nunique()} cases; atol = rtol x {STUDY_ATOL_FACTOR:g}",
        f"  {'method':7s} {'rtol':>7s} {'rhs evals':>11s} {'evals/DOP853 1e-8':>18s} "
        f"{'speed/tol':>10s} {'worst/tol':>10s}  worst column",
    ]
    base = table[(table["method"] == "DOP853") & (table["rtol"] == 1e-8)]["n_rhs_evals"].sum()
    for (method, rtol), g in table.groupby(["method", "rtol"], sort=False):
        w = g.loc[g["worst_over_tolerance"].idxmax()]
        ratio = g["n_rhs_evals"].sum() / base if base else math.nan
        lines.append(
            f"  {method:7s} {rtol:7.0e} {g['n_rhs_evals'].sum():11.4g} {ratio:18.3f} "
            f"{g['speed_over_tolerance'].max():10.3g} {w['worst_over_tolerance']:10.3g}  "
            f"{w['worst_column']} ({w['case']})"
        )
    return "\n".join(lines)
