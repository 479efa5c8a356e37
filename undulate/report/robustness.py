"""``undulate robustness``: in which share of the plausible parameters each claim of the report
holds (docs/robustness.md).

The priors (:class:`~undulate.config.schema.priors.Priors`, ``configs/priors/paper.yaml``) span
a unit cube, one coordinate per parameter and choice. ``n_samples`` points of a scrambled Sobol
sequence (or a Latin hypercube) of it, seeded, are the samples: a sample is one set of values,
assigned to every point of every study the claims need (the report's manifest and its study
configs, :mod:`undulate.report.spec`) as ``--set`` values are (:mod:`undulate.config.assign`).
The points run through the Evaluator (:func:`undulate.sweeps.batch.evaluate`) with the run
cache under the study folder (resumable; local or dask workers), one sample at a time; each
study's table is built as a sweep builds it (its kind's ``table``), and
every claim is decided by the report's own tests (:func:`undulate.report.claims
.evaluate_claims`). The studies with a frequency grid (several drive frequencies) are run for
the first ``n_frequency_samples`` samples only; the first ``m`` points of the sequence are a
design of their own, so those claims are judged on fewer, still balanced, samples.

Written per claim: the share of the samples in which it holds with a Wilson 95 % interval
(inconclusive and no-data samples count as not holding, and are counted), and the parameters
that decide it: the Spearman rank correlation of each coordinate with the claim's verdict
(holds = 1) and with its margin, the claim's own number (``our_value``: a rank, a speed, a
count). A rank correlation works on any design; SALib's Sobol and Morris indices need their own
sampling schemes (Saltelli's or trajectories), which one space-filling design for thirty-odd
claims does not fit.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from scipy.stats import qmc

from undulate import config as cfg
from undulate import storage
from undulate.config.assign import Assignment, apply
from undulate.config.errors import not_one_of
from undulate.config.limits import MAX_ROBUSTNESS_SAMPLES, MAX_STUDY_RUNS, check_seed
from undulate.config.loading import validate
from undulate.config.schema.priors import DAMPING_DEFAULTS, Priors
from undulate.errors import ConfigError
from undulate.paths import display_path
from undulate.plots.studies import plot_shares
from undulate.report.claims import evaluate_claims
from undulate.report.spec import DEFAULT_MANIFEST, OPTIMA_RUNS, load_claims, load_manifest, resolve
from undulate.sweeps.batch import evaluate_counted, point_of
from undulate.sweeps.execution import ExecutionSettings, shared_workers
from undulate.sweeps.kinds import get_kind
from undulate.sweeps.progress import stderr_warning
from undulate.sweeps.tables import build_table

if TYPE_CHECKING:
    from undulate.report.spec import Claim
    from undulate.sweeps.grid import Point

DEFAULT_PRIORS = cfg.CONFIG_ROOT / "priors" / "paper.yaml"
DESIGNS = ("sobol", "lhs")
DEFAULT_FREQUENCY_SAMPLES = 16
Z95 = 1.959963984540054  # the two-sided 95 % normal quantile
RESULT = "robustness.json"
FILES = ("robustness.json", "shares.parquet", "verdicts.parquet", "samples.parquet")
FIGURE = "shares.png"


# ------------------------------------------------------------------------------- statistics
def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a share ``k / n`` (NaN for ``n = 0``)."""
    if n <= 0:
        return math.nan, math.nan
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    # at k = 0 (k = n) the bound is 0 (1) exactly; rounding would leave it a hair inside
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return low, high


def rank_correlation(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rho of ``x`` and ``y`` over the pairs where both are finite (NaN when fewer
    than three pairs, or either is constant: nothing to rank)."""

    keep = np.isfinite(x) & np.isfinite(y)
    if keep.sum() < 3:
        return math.nan
    rx = pd.Series(x[keep]).rank().to_numpy()
    ry = pd.Series(y[keep]).rank().to_numpy()
    if rx.std() == 0.0 or ry.std() == 0.0:
        return math.nan
    return float(np.corrcoef(rx, ry)[0, 1])


# --------------------------------------------------------------------------- the design
def unit_design(d: int, n: int, *, design: str, seed: int) -> np.ndarray:
    """``n`` points of the unit cube in ``d`` dimensions: scrambled Sobol (``n`` a power of 2,
    so the sequence keeps its balance) or a Latin hypercube, seeded. The first ``m`` Sobol
    points are the same for any ``n >= m``."""

    if design == "sobol":
        if n < 1 or n & (n - 1):
            raise ConfigError(f"--samples: a Sobol design needs a power of 2 (got {n})")
        return qmc.Sobol(d, scramble=True, seed=seed).random_base2(int(math.log2(n)))
    return qmc.LatinHypercube(d, seed=seed).random(n)


@dataclass(frozen=True)
class Sample:
    """One parameter vector: its coordinates, the values and options they stand for."""

    index: int
    unit: tuple[float, ...]
    values: dict[str, float]
    options: dict[str, str]


def samples_of(priors: Priors, unit: np.ndarray) -> list[Sample]:
    out = []
    n_par = len(priors.parameters)
    for i, row in enumerate(unit):
        values = {p.name: p.value(float(u)) for p, u in zip(priors.parameters, row[:n_par])}
        options = {c.name: c.option(float(u)).name for c, u in zip(priors.choices, row[n_par:])}
        out.append(Sample(i, tuple(float(u) for u in row), values, options))
    return out


def assignments_for(priors: Priors, sample: Sample, substrate: str) -> list[Assignment]:
    """The ``--set`` assignments of one sample on a point of ``substrate``, in order: the
    priors' ``set``, each choice's option, the path parameters (a substrate's own only on it)."""
    where = f"sample {sample.index}"
    items = [Assignment(p, v, f"priors set: {p}") for p, v in priors.set.items()]
    for choice in priors.choices:
        option = next(o for o in choice.options if o.name == sample.options[choice.name])
        items += [
            Assignment(p, v, f"priors choice {choice.name}={option.name}: {p}")
            for p, v in option.set.items()
        ]
    for par in priors.parameters:
        if par.rule != "paths" or par.substrate not in (None, substrate):
            continue
        value = sample.values[par.name]
        for k, path in enumerate(par.paths):
            f = par.factors[k] if par.factors is not None else 1.0
            items.append(
                Assignment(path, value * f, f"priors parameter {par.name}={value:g} ({where})")
            )
    return items


def derived_assignments(priors: Priors, sample: Sample, doc: dict[str, Any]) -> dict[str, Any]:
    """The values of the rule parameters for an experiment (``doc``: its resolved dump):
    every joint's damping from the ratio and inertia, the link masses from the head's share."""
    rules = {p.rule: sample.values[p.name] for p in priors.parameters if p.rule != "paths"}
    out: dict[str, Any] = {}
    if "damping_ratio" in rules or "damping_inertia" in rules:
        zeta = rules.get("damping_ratio", DAMPING_DEFAULTS["damping_ratio"])
        inertia = rules.get("damping_inertia", DAMPING_DEFAULTS["damping_inertia"])
        for j, joint in enumerate(doc["joints"]):
            k = joint["stiffness_N_m_per_rad"]
            out[f"joints.{j}.damping_N_m_s_per_rad"] = 2.0 * zeta * math.sqrt(k * inertia)
    if "head_mass_share" in rules:
        body = cfg.Body.model_validate(doc["body"])
        total, n = sum(body.masses_kg()), body.n_links
        share = rules["head_mass_share"]
        out["body.total_mass_kg"] = None
        out["body.link_masses_kg"] = [total * (1 - share) / (n - 1)] * (n - 1) + [total * share]
    return out


def experiment_of(priors: Priors, sample: Sample, point: Point) -> cfg.Experiment:
    """The experiment of a study point at one sample (validated like a config file)."""

    doc = apply(point.experiment, assignments_for(priors, sample, point.substrate))
    if any(p.rule != "paths" for p in priors.parameters):
        doc = validate(cfg.Experiment, doc, source=f"(sample {sample.index})").model_dump(
            mode="json"
        )
        doc = apply(doc, derived_assignments(priors, sample, doc))
    return validate(cfg.Experiment, doc, source=f"(priors, sample {sample.index})")


# ---------------------------------------------------------------------------- the studies
@dataclass
class ClaimStudy:
    """A study of the manifest a claim needs: its points at the report's settings."""

    id: str
    kind: str
    sweep_hash: str
    points: list[Point]
    frequency: bool  # several drive frequencies: run for the first n_frequency_samples only


def claim_studies(
    manifest_path: Path, claims: Sequence[Claim], overrides: Sequence[str]
) -> list[ClaimStudy]:
    """The sweep studies the claims name, in manifest order, with their points (the report's
    configs and ``overrides``). A claim on a study that is not a sweep is a ConfigError."""

    manifest = load_manifest(manifest_path)
    wanted = {c.study for c in claims}
    out = []
    for study in manifest.studies:
        if study.id not in wanted:
            continue
        if study.kind == OPTIMA_RUNS:
            raise ConfigError(f"claims on study {study.id}: an optima-runs study is not a sweep")
        kind = get_kind(study.kind)
        sweep = cfg.load_config(
            kind.config_model(), resolve(manifest_path, study.config), list(overrides)
        )
        points = kind.points(sweep)
        omegas = {round(p.omega_rad_s, 9) for p in points}
        out.append(
            ClaimStudy(study.id, study.kind, cfg.config_hash(sweep), points, len(omegas) > 1)
        )
    return out


def check_priors(priors: Priors, studies: Sequence[ClaimStudy]) -> None:
    """Refuse, before any run, a prior whose substrate no study has, and any value the config
    refuses at either end of a range (every option of every choice with the parameters at
    their low, then at their high ends), on the first point of each study and substrate."""
    substrates = sorted({p.substrate for s in studies for p in s.points})
    for par in priors.parameters:
        if par.substrate is not None and par.substrate not in substrates:
            raise ConfigError(
                f"priors parameter {par.name}: substrate {par.substrate!r} is not a substrate "
                f"of the studies; allowed: {', '.join(substrates)}"
            )
    firsts = {}
    for s in studies:
        for p in s.points:
            firsts.setdefault((s.id, p.substrate), p)
    d = len(priors.dimensions)
    n_par = len(priors.parameters)
    for end in (0.0, 1.0):
        for c, choice in enumerate(priors.choices):
            total = sum(o.weight for o in choice.options)
            edge = 0.0
            for option in choice.options:
                row = np.full(d, end)
                row[n_par + c] = edge / total  # the option's first quantile
                edge += option.weight
                sample = samples_of(priors, row[None, :])[0]
                for point in firsts.values():
                    _checked(priors, sample, point, f"option {choice.name}={option.name}, ", end)
        if not priors.choices:
            sample = samples_of(priors, np.full((1, d), end))[0]
            for point in firsts.values():
                _checked(priors, sample, point, "", end)


def _checked(priors: Priors, sample: Sample, point: Point, what: str, end: float) -> None:
    ends = "low" if end == 0.0 else "high"
    try:
        experiment_of(priors, sample, point)
    except ConfigError as exc:
        problem = " ".join(line.strip() for line in str(exc).splitlines())
        raise ConfigError(
            f"priors ({what}every parameter at its {ends} end, {point.substrate}): {problem}"
        ) from None


# ---------------------------------------------------------------------------- the study
@dataclass
class RobustnessResult:
    out_dir: Path
    shares: Any  # pandas.DataFrame, one row per claim
    verdicts: Any
    samples: Any
    n_runs: int
    n_computed: int
    wall_time_s: float
    notes: list[str] = field(default_factory=list)

    def report(self) -> str:

        lines = [
            f"robustness: {self.samples['sample'].nunique()} samples, {self.n_runs} runs "
            f"({self.n_computed} computed), {self.wall_time_s:.1f} s wall",
            f"{'claim':<44} {'holds in':>9} {'95 % interval':>15}   n  hold/fail/open  decided by",
        ]
        for _, r in self.shares.iterrows():
            if not r["n_samples"]:
                lines.append(f"{r['claim']:<44} not judged (no sample ran its study)")
                continue
            lines.append(
                f"{r['claim']:<44} {100 * r['share_holds']:8.1f}% "
                f"[{100 * r['share_low']:5.1f}, {100 * r['share_high']:5.1f}] "
                f"{int(r['n_samples']):3d}  {int(r['n_holds']):4d}/{int(r['n_fails']):4d}/"
                f"{int(r['n_inconclusive']) + int(r['n_no_data']):4d}  {r['decided_by'] or '-'}"
            )
        lines.append(
            "open: inconclusive (a rival's speed within its error bound, e.g. a folded body's, "
            "which has none) or no data; an open sample counts as not holding"
        )
        lines += [f"note: {n}" for n in self.notes]
        lines.append(f"files: {display_path(self.out_dir)}")
        return "\n".join(lines)


def study_identity(**parts: Any) -> str:
    text = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def check_size(
    n_samples: int, n_frequency_samples: int, studies: Sequence[ClaimStudy]
) -> tuple[int, int]:
    """The runs of the study (grid, frequency), refused past the limits before any work."""
    if not 1 <= n_samples <= MAX_ROBUSTNESS_SAMPLES:
        raise ConfigError(
            f"--samples: {n_samples}; allowed: 1 to {MAX_ROBUSTNESS_SAMPLES} parameter vectors"
        )
    if not 0 <= n_frequency_samples <= n_samples:
        raise ConfigError(
            f"--frequency-samples: {n_frequency_samples}; allowed: 0 to --samples ({n_samples})"
        )
    # distinct runs: points shared by studies (figure 8 and table 1 are points of figure 10)
    # stay shared at every sample, since every point of a sample gets the same values
    grid_keys = {p.run_key for s in studies if not s.frequency for p in s.points}
    grid = len(grid_keys)
    freq = len({p.run_key for s in studies if s.frequency for p in s.points} - grid_keys)
    runs = n_samples * grid + n_frequency_samples * freq
    if runs > MAX_STUDY_RUNS:
        raise ConfigError(
            f"--samples {n_samples}, --frequency-samples {n_frequency_samples}: {runs} runs "
            f"({grid} grid and {freq} frequency points per sample); at most {MAX_STUDY_RUNS} "
            "are allowed"
        )
    return n_samples * grid, n_frequency_samples * freq


def robustness(
    *,
    priors_path: str | Path = DEFAULT_PRIORS,
    manifest_path: str | Path | None = None,
    out_dir: str | Path,
    n_samples: int = 128,
    n_frequency_samples: int | None = None,
    seed: int = 0,
    design: str = "sobol",
    overrides: Sequence[str] = (),
    execution: ExecutionSettings | None = None,
    figures: bool = True,
    command: Sequence[str] = (),
    on_sample: Callable[[str], None] | None = None,
    warn: Callable[[str], None] = stderr_warning,
) -> RobustnessResult:
    """Draw the samples, run every claim's studies at each, decide the claims; write the
    tables, ``robustness.json``, ``summary.txt`` and the figure into ``out_dir``.

    ``on_sample`` receives one line per finished sample: samples done and the running shares.
    An interrupt keeps every finished run in ``out_dir/points``; the same call resumes.
    """

    t0 = time.perf_counter()
    if design not in DESIGNS:
        raise ConfigError(not_one_of("--design", design, list(DESIGNS)))
    check_seed(seed)
    execution = execution or ExecutionSettings()
    manifest_path = Path(manifest_path or DEFAULT_MANIFEST)
    priors_path = Path(priors_path)
    priors: Priors = cfg.load_config(Priors, priors_path)
    claims = load_claims(manifest_path).claims
    studies = claim_studies(manifest_path, claims, overrides)
    if n_frequency_samples is None:  # the default: 16, or every sample when there are fewer
        n_frequency_samples = min(DEFAULT_FREQUENCY_SAMPLES, n_samples)
    n_grid_runs, n_freq_runs = check_size(n_samples, n_frequency_samples, studies)
    frequency_ids = {s.id for s in studies if s.frequency}
    if design == "sobol" and n_samples & (n_samples - 1):
        raise ConfigError(f"--samples: {n_samples}; a Sobol design needs a power of 2")
    if (
        design == "sobol"
        and n_frequency_samples
        and n_frequency_samples & (n_frequency_samples - 1)
    ):
        raise ConfigError(
            f"--frequency-samples: {n_frequency_samples}; with a Sobol design a power of 2 "
            "(the first 2^k points are balanced), or 0"
        )
    check_priors(priors, studies)
    unit = unit_design(len(priors.dimensions), n_samples, design=design, seed=seed)
    samples = samples_of(priors, unit)
    identity = study_identity(
        priors=priors.model_dump(mode="json"),
        studies={s.id: s.sweep_hash for s in studies},
        claims=[c.model_dump(mode="json") for c in claims],
        seed=seed,
        design=design,
    )
    claim = storage.claim_folder(
        out_dir,
        kind="robustness",
        identity=identity,
        other_identity="holds a robustness study of other priors, studies, seed or design; "
        "choose another --out",
        command=list(command),
        inputs=[
            storage.file_input("priors", priors_path),
            storage.file_input("manifest", manifest_path),
        ],
    )
    out = claim.folder
    records: list[dict[str, Any]] = []
    n_computed = 0
    with shared_workers(execution.n_jobs):  # one pool for all samples, not one per sample
        for sample in samples:
            n_computed += _run_sample(
                sample,
                priors,
                studies,
                claims,
                n_frequency_samples,
                out,
                execution,
                warn,
                records,
                n_samples,
            )
            if on_sample is not None:
                on_sample(_running_line(sample.index + 1, n_samples, records))
    verdicts = pd.DataFrame.from_records(records)
    verdicts["our_value"] = pd.to_numeric(verdicts["our_value"]).astype(float)
    samples_frame = _samples_frame(priors, samples, n_frequency_samples)
    shares, deciders = _shares(claims, priors, verdicts, samples_frame)
    notes = []
    if frequency_ids and n_frequency_samples < n_samples:
        shown = ", ".join(sorted(frequency_ids))
        notes.append(
            f"claims on {shown} (several drive frequencies) are judged on the first "
            f"{n_frequency_samples} of the {n_samples} samples"
            if n_frequency_samples
            else f"claims on {shown} (several drive frequencies) are not judged "
            "(--frequency-samples 0)"
        )
    for name, frame in (
        ("verdicts.parquet", verdicts),
        ("samples.parquet", samples_frame),
        ("shares.parquet", shares),
    ):
        meta = {"seed": seed, "design": design, "units": storage.column_units(list(frame))}
        storage.write_parquet(out / name, frame, meta)
    wall = time.perf_counter() - t0
    result = RobustnessResult(
        out, shares, verdicts, samples_frame, n_grid_runs + n_freq_runs, n_computed, wall, notes
    )
    storage.write_json(
        out / RESULT,
        {
            "priors": str(priors_path.resolve()),
            "manifest": str(manifest_path.resolve()),
            "overrides": list(overrides),
            "design": design,
            "seed": seed,
            "n_samples": n_samples,
            "n_frequency_samples": n_frequency_samples,
            "frequency_studies": sorted(frequency_ids),
            "n_runs": n_grid_runs + n_freq_runs,
            "n_computed": n_computed,
            "wall_time_s": wall,
            "n_jobs": execution.n_jobs,
            "backend": execution.backend,
            "dimensions": priors.dimensions,
            "conf_level": 0.95,
            "interval": "wilson",
            "sensitivity": "spearman rank correlation of each coordinate with the verdict and "
            "with the claim's own number (our_value)",
            "claims": shares.to_dict(orient="records"),
            "deciders": deciders.to_dict(orient="records"),
            "notes": notes,
            "command": list(command),
        },
    )
    storage.write_text(out / "summary.txt", result.report() + "\n")
    owned = [*FILES, "summary.txt", "points"]
    if figures and len(shares):
        owned.append(plot_shares(shares, out / FIGURE).name)
    claim.finish(owned)
    return result


def _run_sample(
    sample: Sample,
    priors: Priors,
    studies: Sequence[ClaimStudy],
    claims: Sequence[Claim],
    n_frequency_samples: int,
    out: Path,
    execution: ExecutionSettings,
    warn: Callable[[str], None],
    records: list[dict[str, Any]],
    n_samples: int,
) -> int:
    """Run one sample's studies through the Evaluator, build their tables, decide the claims
    (appended to ``records``); the number of runs it computed."""

    with_freq = sample.index < n_frequency_samples
    run = [s for s in studies if with_freq or not s.frequency]
    experiments = [experiment_of(priors, sample, p) for s in run for p in s.points]
    store = out / "points"
    rows, n_computed = evaluate_counted(
        experiments,
        execution,
        store_dir=store,
        label=f"sample {sample.index + 1}/{n_samples}",
        warn=warn,
    )
    tables = study_tables(run, experiments, rows)
    frequency_ids = {s.id for s in studies if s.frequency}
    decided = [c for c in claims if with_freq or c.study not in frequency_ids]
    for rec in evaluate_claims(claims=decided, tables=tables):
        records.append(
            {
                "sample": sample.index,
                "claim": rec["id"],
                "study": rec["study"],
                "verdict": rec["verdict"],
                "holds": rec["holds"] is True,
                "our_value": rec["our_value"],
                "ours": rec["ours"],
            }
        )
    return n_computed


def study_tables(
    studies: Sequence[ClaimStudy],
    experiments: Sequence[cfg.Experiment],
    rows: Sequence[dict[str, Any]],
) -> dict[str, pd.DataFrame]:
    """Each study's table (study id -> table, as its ``points.parquet``) from the rows of its
    points' experiments (``experiments`` and ``rows``: every study's points in order)."""
    tables, i = {}, 0
    for s in studies:
        chunk = experiments[i : i + len(s.points)]
        pts = [point_of(p.index, e) for p, e in zip(s.points, chunk)]
        by_key = {pt.run_key: r for pt, r in zip(pts, rows[i : i + len(s.points)])}
        # a sweep kind's table carries the columns it owns (the stiffness law), as the study's
        # points.parquet does; the optima runs are a plain table
        if s.kind == OPTIMA_RUNS:
            tables[s.id] = build_table(pts, by_key, s.sweep_hash)
        else:
            tables[s.id] = get_kind(s.kind).table(pts, by_key, s.sweep_hash)
        i += len(s.points)
    return tables


def _running_line(done: int, total: int, records: list[dict[str, Any]]) -> str:
    """``samples 3/128; so far 6 claims hold in every sample, 26 in none; between: fig10.law
    67 %, ...``: the running share of each claim that is neither always nor never true."""
    seen: dict[str, list[int]] = {}
    for r in records:
        k, n = seen.get(r["claim"], [0, 0])
        seen[r["claim"]] = [k + int(r["holds"]), n + 1]
    always = sum(k == n for k, n in seen.values())
    never = sum(k == 0 for k, n in seen.values())
    between = ", ".join(f"{c} {100 * k / n:.0f} %" for c, (k, n) in seen.items() if 0 < k < n)
    return (
        f"samples {done}/{total}; so far {always} claims hold in every sample, {never} in "
        f"none; between: {between or '-'}"
    )


def _samples_frame(priors: Priors, samples: list[Sample], n_frequency: int) -> pd.DataFrame:

    rows = []
    for s in samples:
        row: dict[str, Any] = {"sample": s.index, "frequency_studies": s.index < n_frequency}
        row.update({f"u.{name}": u for name, u in zip(priors.dimensions, s.unit)})
        row.update(s.values)
        row.update(s.options)
        rows.append(row)
    return pd.DataFrame.from_records(rows)


def _shares(
    claims: Sequence[Claim], priors: Priors, verdicts: pd.DataFrame, samples: pd.DataFrame
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per claim: counts, the share holding with its Wilson interval, the three coordinates
    with the largest rank correlation with the verdict (else the margin); and every
    coordinate's correlations."""

    rows, deciders = [], []
    for claim in claims:
        sub = verdicts[verdicts["claim"] == claim.id].merge(samples, on="sample")
        n = len(sub)
        k = int(sub["holds"].sum()) if n else 0
        low, high = wilson(k, n)
        counts = sub["verdict"].value_counts() if n else {}
        rhos = []
        for name in priors.dimensions:
            u = sub[f"u.{name}"].to_numpy(dtype=float)
            r_v = rank_correlation(u, sub["holds"].to_numpy(dtype=float))
            r_m = rank_correlation(u, sub["our_value"].to_numpy(dtype=float))
            rhos.append((name, r_v, r_m))
            deciders.append(
                {"claim": claim.id, "parameter": name, "rho_holds": r_v, "rho_margin": r_m}
            )
        key = 1 if any(math.isfinite(r) for _, r, _ in rhos) else 2
        ranked = sorted((r for r in rhos if math.isfinite(r[key])), key=lambda r: -abs(r[key]))[:3]
        rows.append(
            {
                "claim": claim.id,
                "study": claim.study,
                "test": claim.test,
                "basis": claim.basis,
                "statement": claim.statement,
                "n_samples": n,
                "n_holds": k,
                "n_fails": int(counts.get("fails", 0)),
                "n_inconclusive": int(counts.get("inconclusive", 0)),
                "n_no_data": int(counts.get("no data", 0)),
                "share_holds": k / n if n else math.nan,
                "share_low": low,
                "share_high": high,
                "decided_by": ", ".join(f"{x[0]} ({x[key]:+.2f})" for x in ranked),
                "decided_on": "" if not ranked else ("verdict" if key == 1 else "margin"),
            }
        )
    return pd.DataFrame.from_records(rows), pd.DataFrame.from_records(deciders)
