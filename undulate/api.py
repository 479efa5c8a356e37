"""The Python API: the commands of ``undulate`` as functions for notebooks and scripts.

Each function is a thin wrapper over the keyword-only library function its command calls
(``undulate simulate`` -> :func:`undulate.runs.run_simulation`, the sweeps ->
:func:`undulate.sweeps.sweep_from_config`, ``undulate optimize`` ->
:func:`undulate.studies.optimize.optimize`, ``undulate calibrate`` ->
:func:`undulate.calibration.run_calibration`), so a call gives what the command gives: the same
config rules, the same folders, the same run cache and the same errors (the exceptions of
:mod:`undulate.errors`; a bad value is a :class:`~undulate.errors.ConfigError` naming the field,
the value and the allowed range). A call that ends with an error (or Ctrl-C) leaves the folder
it claimed marked ``failed`` (``interrupted``), as the command does; calling again resumes.
docs/api.md shows each function with an example.

Overrides are ``--set`` assignments: a mapping ``{"actuation.omega_rad_s": 12.0}`` or a list of
texts ``["actuation.omega_rad_s=12"]`` (the path grammar of :mod:`undulate.config.assign`).
Every name here is importable from ``undulate`` itself (``undulate.simulate``), loaded on first
use so that ``import undulate`` stays cheap.
"""

from __future__ import annotations

import io
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from undulate import _API, storage
from undulate import config as cfg
from undulate.calibration import FitSettings, run_calibration
from undulate.config.assign import parse_assignment, value_text
from undulate.config.loader import read_bytes, read_text
from undulate.config.loading import experiment_at
from undulate.errors import ConfigError, StorageError
from undulate.metrics import compute_metrics
from undulate.report.heldout import claim_judge
from undulate.runs import run_simulation, trajectory_frame
from undulate.simulation import simulate as integrate
from undulate.storage import claims_settled
from undulate.studies.design import parse_design_variable
from undulate.studies.optimize import Constraints, checked_design, default_study_dir
from undulate.studies.optimize import optimize as run_optimize
from undulate.studies.trials import check_bounds
from undulate.sweeps import get_kind, sweep_from_config
from undulate.sweeps.execution import ExecutionSettings

if TYPE_CHECKING:
    from undulate.calibration import CalibrationResult
    from undulate.config import Experiment
    from undulate.metrics import Metrics
    from undulate.studies.optimize import OptimizationResult
    from undulate.sweeps import SweepResult

# the names the root package re-exports on first use: one list, kept there
__all__ = list(_API)

Overrides = Mapping[str, Any] | Sequence[str] | None
ConfigSource = str | Path | None

# the shipped experiments: package data of undulate.configs (as the CLI's defaults)
EXPERIMENTS = Path(str(resources.files("undulate.configs"))) / "experiments"
# a table or result file read back by read_results (a 125-point sweep's table is ~1 MB, a
# 20-period trajectory ~1 MB; a fit.json some kB)
MAX_TABLE_BYTES = 1 << 30
MAX_JSON_BYTES = 64 << 20


def _override_texts(overrides: Overrides) -> list[str]:
    """``--set`` texts of a mapping {path: value} or a sequence of ``path=value`` texts; a
    value is written back as text by the one rule of :func:`undulate.config.assign
    .value_text`, so that reading it gives the value again."""

    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        for path in overrides:
            if not isinstance(path, str) or "=" in path:
                raise ConfigError(
                    f"overrides: a key is a config path such as joints.0, got {path!r}"
                )
        return [f"{path}={value_text(value)}" for path, value in overrides.items()]
    if isinstance(overrides, str) or not all(isinstance(t, str) for t in overrides):
        raise ConfigError(
            "overrides: give a mapping {path: value} or a list of 'path=value' texts "
            f"(got {overrides!r})"
        )
    return list(overrides)


def _config_path(config: ConfigSource, default: str) -> Path:
    """A config file: ``config``, or the shipped ``configs/experiments/<default>``."""
    if config is None:
        return EXPERIMENTS / default
    if not isinstance(config, str | Path):
        raise ConfigError(f"config: a path to a YAML file, got {type(config).__name__}")
    return Path(config)


def _execution(**options: Any) -> Any:

    return ExecutionSettings(**options)


def load_experiment(config: ConfigSource = None, *, overrides: Overrides = None) -> Experiment:
    """Read, override, resolve and validate an experiment YAML.

    Parameters
    ----------
    config : str or Path, optional
        Experiment YAML (default: the shipped ``configs/experiments/simulate.yaml``, the (3,5,4)
        body on cardboard).
    overrides : mapping or list of str, optional
        ``--set`` assignments, e.g. ``{"actuation.omega_rad_s": 12.0, "joints": [3, 3, 3]}``.

    Returns
    -------
    undulate.config.Experiment
        The validated experiment (SI units; every field's unit is in its name).

    Raises
    ------
    undulate.errors.ConfigError
        A missing file, an unknown field or a value out of range, named in the message.
    """

    path = _config_path(config, "simulate.yaml")
    return cfg.load_config(cfg.Experiment, path, _override_texts(overrides))


@dataclass(frozen=True)
class Simulation:
    """One run: its experiment, its metrics and its trajectory.

    Attributes
    ----------
    experiment : undulate.config.Experiment
        The resolved experiment that ran.
    metrics : undulate.metrics.Metrics
        What ``summary.json`` holds: ``speed_mm_s``, ``cost_of_transport``, ``froude``, ...
    trajectory : pandas.DataFrame
        One row per sample, the columns of ``trajectory.parquet`` (``time_s``, ``x_com_m``,
        ``theta1_rad``, ``x_c1_m``, ``tau_N_m``, ...; docs/api.md lists them).
    run_dir : Path or None
        The run folder, when one was written (``out_dir``).
    """

    experiment: Experiment
    metrics: Metrics
    trajectory: pd.DataFrame
    n_rhs_evals: int
    integrator: str
    run_dir: Path | None = None

    def summary(self) -> pd.Series:
        """The scalar metrics as a Series indexed by column name (the units are in the names;
        a sweep's points table has the same columns)."""

        return pd.Series(self.metrics.flat(), name="value")


@claims_settled()
def simulate(
    config: ConfigSource | Experiment = None,
    *,
    overrides: Overrides = None,
    out_dir: str | Path | None = None,
    figures: bool = True,
    overwrite: bool = False,
) -> Simulation:
    """Simulate one experiment from rest and measure it, as ``undulate simulate``.

    Parameters
    ----------
    config : str, Path or Experiment, optional
        Experiment YAML (default the shipped ``simulate.yaml``) or an experiment from
        :func:`load_experiment`.
    overrides : mapping or list of str, optional
        ``--set`` assignments applied to ``config``.
    out_dir : str or Path, optional
        Write the run folder of ``undulate simulate`` there (``trajectory.parquet``,
        ``summary.json``, ``config.resolved.yaml``, figures, provenance); it must be new or
        empty (``overwrite`` empties an earlier run folder). Without it nothing is written.
        A run folder is made from a config file: ``config`` must then be a path.
    figures : bool
        With ``out_dir``: also write the run's figures (paths, snapshots, joints, body wave).
    overwrite : bool
        With ``out_dir``: replace an earlier run in it.

    Returns
    -------
    Simulation
        The experiment, its :class:`~undulate.metrics.Metrics` and its trajectory table.

    Raises
    ------
    undulate.errors.ConfigError
        A bad config or override.
    undulate.errors.IntegrationError
        The integration failed (a NaN, the wall-time limit, a solver failure).
    undulate.errors.StorageError
        ``out_dir`` is not usable.

    Notes
    -----
    The first run in a fresh install compiles the kernel (numba, ~30-60 s); later runs, in
    any process, load it from numba's cache.
    """

    if out_dir is not None:
        if not isinstance(config, str | Path | None):
            raise ConfigError(
                "simulate: out_dir writes a run folder from a config file; give config as a "
                "path (an Experiment object is simulated in memory, without out_dir)"
            )
        result = run_simulation(
            config_path=_config_path(config, "simulate.yaml"),
            overrides=_override_texts(overrides),
            out_dir=out_dir,
            figures=figures,
            overwrite=overwrite,
        )
        return Simulation(
            experiment=result.experiment,
            metrics=result.metrics,
            trajectory=_read_table(result.run_dir / "trajectory.parquet"),
            n_rhs_evals=result.n_rhs_evals,
            integrator=result.integrator,
            run_dir=result.run_dir,
        )

    experiment = _experiment(config, overrides)
    traj = integrate(experiment)
    return Simulation(
        experiment=experiment,
        metrics=compute_metrics(traj, experiment),
        trajectory=trajectory_frame(traj),
        n_rhs_evals=traj.n_rhs_evals,
        integrator=traj.integrator,
    )


def _experiment(config: ConfigSource | Experiment, overrides: Overrides) -> Experiment:
    """The experiment of a path (read with the overrides) or of an Experiment (the overrides
    assigned to it by the same rules)."""

    if not isinstance(config, cfg.Experiment):
        return load_experiment(config, overrides=overrides)

    return experiment_at(config, [parse_assignment(t) for t in _override_texts(overrides)])


_SWEEP_PARAMETERS = """
    overrides : mapping or list of str, optional
        ``--set`` assignments applied to the config.
    substrates : list of str, optional
        Only these substrates (names among the config's; for :func:`sweep`, shipped names or
        ``.yaml`` paths, default the experiment's).
    out_dir : str or Path, optional
        The sweep folder (default ``results/<command>/<config hash>`` under the working
        directory). Every point is stored in its run cache (``points/``): calling again with
        the same folder resumes and recomputes nothing already stored.
    n_jobs : int
        Worker processes (local backend) or workers of a local dask cluster.
    progress : bool
        Progress lines on stderr.
    retry_failed, reuse_stale : bool
        As ``--retry-failed`` (recompute points stored as failed) and ``--reuse-stale`` (use
        points stored by other physics; column ``stale`` marks them).
    backend : {"local", "dask"}
        ``local`` (joblib processes) or ``dask`` (dask.distributed; ``scheduler`` its address).
    figures : bool
        Write the sweep's figures.

    Returns
    -------
    undulate.sweeps.SweepResult
        ``table`` (the points table, one row per point: ``status``, ``speed_mm_s``, ...),
        ``extra`` (the kind's summary table), ``n_failed``, ``out_dir``, ``report()``.
        Failed points are rows (``status`` ``failed``, reason in ``message``), not an error.

    Raises
    ------
    undulate.errors.ConfigError
        A bad config, override or substrate.
    undulate.errors.StorageError
        ``out_dir`` is not usable (or holds another kind of folder).
    undulate.sweeps.SweepInterrupted
        Ctrl-C: the stored points stay, calling again resumes.
"""


def _sweep_function(kind: str, about: str) -> Callable[..., SweepResult]:
    """The API function of a sweep kind through :func:`undulate.sweeps.sweep_from_config`:
    every kind takes the same options (and its own, such as the field grid's ``grid``, as
    keywords); ``about`` begins its docstring, the shared parameters end it."""

    @claims_settled()
    def run(
        config: ConfigSource = None,
        *,
        overrides: Overrides = None,
        substrates: Sequence[str] | None = None,
        out_dir: str | Path | None = None,
        n_jobs: int = 2,
        progress: bool = False,
        retry_failed: bool = False,
        reuse_stale: bool = False,
        backend: str = "local",
        scheduler: str | None = None,
        figures: bool = True,
        **kind_options: Any,
    ) -> SweepResult:
        sweep_kind = get_kind(kind)
        unknown = sorted(set(kind_options) - {option.name for option in sweep_kind.options})
        if unknown:  # as Python says it of a keyword-only signature
            raise TypeError(f"{run.__name__}() got an unexpected keyword argument {unknown[0]!r}")
        return sweep_from_config(
            kind=kind,
            config_path=_config_path(config, sweep_kind.default_config),
            overrides=_override_texts(overrides),
            substrates=list(substrates) if substrates is not None else None,
            out_dir=out_dir,
            kind_options=kind_options,
            execution=_execution(
                n_jobs=n_jobs,
                backend=backend,
                scheduler=scheduler,
                progress=progress,
                retry_failed=retry_failed,
                reuse_stale=reuse_stale,
            ),
            figures=figures,
        )

    run.__name__ = run.__qualname__ = kind.replace("-", "_")
    run.__doc__ = about + _SWEEP_PARAMETERS
    return run


sweep_stiffness = _sweep_function(
    "sweep-stiffness",
    """Every combination of joint materials over the passive joints, per substrate, as
    ``undulate sweep-stiffness``; ``extra`` is the summary (each substrate's optimum
    against its best uniform body).

    Parameters
    ----------
    config : str or Path, optional
        Stiffness sweep YAML (default the shipped ``sweep_stiffness.yaml``: 125 bodies on
        each of four substrates).""",
)
sweep_frequency = _sweep_function(
    "sweep-frequency",
    """Speed against drive frequency for each joint set, per substrate, as
    ``undulate sweep-frequency``; ``extra`` is the peaks table (the fastest frequency of
    each body and substrate).

    Parameters
    ----------
    config : str or Path, optional
        Frequency sweep YAML (default the shipped ``sweep_frequency.yaml``: 75 frequencies
        from 1 to 50 rad/s, five uniform bodies, cardboard and panel).""",
)
_field_sweep = _sweep_function("sweep", "")


def sweep(grid: Sequence[str], config: ConfigSource = None, **options: Any) -> SweepResult:
    """A grid over any config fields of an experiment, per substrate, as ``undulate sweep``;
    ``extra`` is the summary (the fastest point per substrate). The other keywords are those
    of :func:`sweep_stiffness`.

    Parameters
    ----------
    grid : list of str
        The axes, as ``--grid``: ``PATH=START:STOP:STEP``, ``PATH=log:LOW:HIGH:N`` or
        ``PATH=A,B,C`` (e.g. ``"joints.1=1,3,5"``, ``"actuation.omega_rad_s=8:16:4"``).
    config : str or Path, optional
        Experiment YAML (default the shipped ``simulate.yaml``)."""

    return _field_sweep(config, grid=[grid] if isinstance(grid, str) else list(grid), **options)


sweep.__doc__ = (sweep.__doc__ or "") + _SWEEP_PARAMETERS


@claims_settled()
def optimize(
    vary: Sequence[str],
    config: ConfigSource = None,
    *,
    overrides: Overrides = None,
    objective: str = "speed",
    budget: int = 200,
    seed: int = 0,
    popsize: int | None = None,
    allow_unconverged: bool = False,
    max_torque_N_m: float | None = None,
    max_power_W: float | None = None,
    max_drift_rad: float | None = None,
    compare_materials: bool = False,
    snap_materials: bool = True,
    out_dir: str | Path | None = None,
    n_jobs: int = 2,
    progress: bool = False,
    reuse_stale: bool = False,
    backend: str = "local",
    scheduler: str | None = None,
    figures: bool = True,
) -> OptimizationResult:
    """Search config fields for the fastest design, the cheapest (cost of transport) or the
    speed-cost Pareto front, as ``undulate optimize`` (CMA-ES or NSGA-II; checkpointed after
    every generation, so calling again with the same ``out_dir`` resumes).

    Parameters
    ----------
    vary : list of str
        Design variables, as ``--vary``: ``PATH=LOW:HIGH[:log|:int]`` or ``PATH=A,B,...``
        (``joints.*.stiffness_N_m_per_rad=1e-3:1:log`` varies every passive joint).
    config : str or Path, optional
        Experiment YAML (default the shipped ``simulate.yaml``).
    overrides : mapping or list of str, optional
        ``--set`` assignments applied to the config.
    objective : {"speed", "cost_of_transport", "pareto"}
        Maximise speed, minimise cost of transport, or both.
    budget : int
        Evaluations at most (``budget // popsize`` generations).
    seed : int
        Seed of the optimiser's random numbers.
    popsize : int, optional
        Designs per generation (default CMA-ES ``4 + 3 ln d``, at least 6; NSGA-II 20).
    allow_unconverged : bool
        Accept designs whose run had not converged.
    max_torque_N_m, max_power_W, max_drift_rad : float, optional
        Bounds on the peak servo torque [N m], the mean positive servo power [W] and |drift|
        [rad]; a design beyond one is infeasible.
    compare_materials : bool
        Also run the shipped material grid and report its optimum beside the continuous one.
    snap_materials : bool
        Snap the best design to the nearest shipped materials and run it.
    out_dir : str or Path, optional
        Study folder (default ``results/optimize/<study hash>``).
    n_jobs, progress, reuse_stale, backend, scheduler, figures
        As for :func:`sweep`.

    Returns
    -------
    undulate.studies.optimize.OptimizationResult
        ``trials`` (a DataFrame, one row per evaluated design: its variables, ``status``,
        ``speed_mm_s``, ``cost_of_transport``, ``feasible``, ...), ``best`` (what ``best.json``
        holds), ``n_evaluations``, ``n_generations``, ``out_dir``, ``report()``.

    Raises
    ------
    undulate.errors.ConfigError
        A bad variable, bound, objective or config.
    """

    if isinstance(vary, str):
        vary = [vary]
    check_bounds(
        {
            "max_torque_N_m": max_torque_N_m,
            "max_power_W": max_power_W,
            "max_drift_rad": max_drift_rad,
        }
    )
    execution = _execution(
        n_jobs=n_jobs,
        backend=backend,
        scheduler=scheduler,
        progress=progress,
        reuse_stale=reuse_stale,
    )
    base, variables = checked_design(
        config_path=_config_path(config, "simulate.yaml"),
        overrides=_override_texts(overrides),
        vary=list(vary),
        parse=parse_design_variable,
    )
    parts = {"objective": objective, "seed": seed, "popsize": popsize, "budget": budget}
    out = Path(out_dir) if out_dir is not None else None
    return run_optimize(
        base=base,
        variables=variables,
        objective=objective,  # type: ignore[arg-type]
        budget=budget,
        seed=seed,
        popsize=popsize,
        constraints=Constraints(
            converged_only=not allow_unconverged,
            max_torque_N_m=max_torque_N_m,
            max_power_W=max_power_W,
            max_drift_rad=max_drift_rad,
        ),
        out_dir=out or default_study_dir("optimize", base, vary=list(vary), **parts),
        snap_materials=snap_materials,
        compare_materials=compare_materials,
        figures=figures,
        execution=execution,
    )


@claims_settled()
def calibrate(
    targets: str | Path,
    config: ConfigSource = None,
    *,
    fit: Sequence[str] = (),
    overrides: Overrides = None,
    n_starts: int = 4,
    seed: int = 0,
    global_stage: bool = False,
    max_nfev: int = 40,
    profiles: bool = True,
    profile_points: int = 8,
    profile_max_nfev: int = 15,
    profile_se: Sequence[float] = (2.0, 4.0),
    grid_rounds: int = 3,
    held_out: str = "none",
    manifest: str | Path | None = None,
    out_dir: str | Path | None = None,
    store_dir: str | Path | None = None,
    n_jobs: int = 2,
    reuse_stale: bool = False,
    backend: str = "local",
    scheduler: str | None = None,
    figures: bool = True,
    log: Any = None,
) -> CalibrationResult:
    """Fit free parameters to observed speeds, orders and ratios, as ``undulate calibrate``
    (multi-start least squares; standard errors, profiles, identifiability labels).

    Parameters
    ----------
    targets : str or Path
        Targets YAML (observations, and optionally parameters and alternatives; docs/
        calibration.md), e.g. the shipped ``configs/targets/paper_fig10.yaml``.
    config : str or Path, optional
        Experiment YAML: every field an observation does not set (default ``simulate.yaml``).
    fit : list of str
        Further free shared parameters, as ``--fit``: ``PATH=LO:HI[:log]``.
    overrides : mapping or list of str, optional
        ``--set`` assignments applied to the config.
    n_starts, seed, global_stage, max_nfev, profiles, profile_points, profile_max_nfev, \
profile_se, grid_rounds
        The search settings of ``undulate calibrate`` (its ``--help`` and docs/calibration.md).
    held_out : {"none", "grid", "all"}
        The report's claims the targets do not encode, judged before and after each fit and
        used in the choice of the alternative, as ``--held-out``.
    manifest : str or Path, optional
        Study manifest of those claims (default: the paper's).
    out_dir : str or Path, optional
        Run folder (default ``results/calibrate/<targets>-<hash>``); calling again resumes.
    store_dir : str or Path, optional
        Point store (default ``out_dir/points``).
    n_jobs, reuse_stale, backend, scheduler, figures
        As for :func:`sweep`.
    log : callable, optional
        Told each progress line (a str), e.g. ``print``.

    Returns
    -------
    undulate.calibration.CalibrationResult
        ``out_dir`` (``fit.json``, ``evaluations.parquet``, calibrated ``configs/``), ``fits``,
        ``best``, ``report()``; :func:`read_results` reads the folder as tables.

    Raises
    ------
    undulate.errors.ConfigError, undulate.errors.DataError
        A bad targets file, parameter or setting.
    """

    settings = FitSettings(
        n_starts=n_starts,
        seed=seed,
        global_stage=global_stage,
        max_nfev=max_nfev,
        profiles=profiles,
        profile_points=profile_points,
        profile_max_nfev=profile_max_nfev,
        profile_se_multiples=tuple(profile_se),
        grid_rounds=grid_rounds,
    )
    execution = _execution(
        n_jobs=n_jobs, backend=backend, scheduler=scheduler, reuse_stale=reuse_stale
    )
    overrides_list = _override_texts(overrides)
    judge = claim_judge(
        targets_path=Path(targets),
        mode=held_out,
        overrides=overrides_list,
        manifest_path=manifest,
        execution=execution,
    )
    return run_calibration(
        targets_path=Path(targets),
        fit_options=[fit] if isinstance(fit, str) else list(fit),
        config_path=_config_path(config, "simulate.yaml"),
        overrides=overrides_list,
        settings=settings,
        out_dir=out_dir,
        store_dir=store_dir,
        execution=execution,
        figures=figures,
        log=log,
        held_out=judge,
    )


@dataclass(frozen=True)
class Results:
    """The tables of a folder undulate wrote, by name (``results["points"]``).

    Attributes
    ----------
    folder : Path
    kind : str
        ``simulate``, ``sweep-stiffness``, ``sweep-frequency``, ``sweep``, ``calibrate`` or
        ``optimize``.
    tables : dict of str to pandas.DataFrame
        simulate: ``trajectory``, ``metrics`` (one row); a sweep: ``points`` and its summary
        (``summary``, or ``peaks`` for a frequency sweep); calibrate: ``evaluations``,
        ``parameters``; optimize: ``trials``.
    """

    folder: Path
    kind: str
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)

    def __getitem__(self, name: str) -> pd.DataFrame:
        try:
            return self.tables[name]
        except KeyError:
            raise KeyError(
                f"{self.kind} folder {self.folder} has no table {name!r}; it has: "
                f"{', '.join(self.tables)}"
            ) from None


def _read_table(path: Path) -> pd.DataFrame:
    """A Parquet table of a run folder, bounded in size; a bad one is a StorageError."""

    data = read_bytes(path, "result table", max_bytes=MAX_TABLE_BYTES, error=StorageError)
    try:
        return pd.read_parquet(io.BytesIO(data))
    except (OSError, ValueError) as exc:  # pyarrow's errors are these
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise StorageError(f"{path} cannot be read as a table: {why}") from None


def _read_json(path: Path) -> dict[str, Any]:

    text = read_text(path, "result file", max_bytes=MAX_JSON_BYTES, error=StorageError)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise StorageError(f"{path} is corrupt (not JSON: {exc})") from None
    if not isinstance(data, dict):
        raise StorageError(f"{path} is corrupt (a JSON {type(data).__name__}, not an object)")
    return data


def _simulate_tables(folder: Path) -> dict[str, pd.DataFrame]:

    metrics = _read_json(folder / "summary.json").get("metrics")
    if not isinstance(metrics, dict):
        raise StorageError(f"{folder / 'summary.json'} is corrupt (no metrics object)")
    scalars = {k: v for k, v in metrics.items() if not isinstance(v, list | dict)}
    return {
        "trajectory": _read_table(folder / "trajectory.parquet"),
        "metrics": pd.DataFrame([scalars]),
    }


def _sweep_tables(folder: Path, kind: str) -> dict[str, pd.DataFrame]:

    summary = get_kind(kind).summary_file
    tables = {"points": _read_table(folder / "points.parquet")}
    if (folder / summary).is_file():
        tables[Path(summary).stem] = _read_table(folder / summary)
    return tables


def _calibrate_tables(folder: Path) -> dict[str, pd.DataFrame]:

    fit = _read_json(folder / "fit.json")
    rows = []
    try:
        for i, alt in enumerate(fit["alternatives"]):
            for p in alt["parameters"]:
                lo, hi = p.get("profile_interval_95") or (None, None)
                rows.append(
                    {
                        "alternative": alt["label"],
                        "best": i == fit["best"],
                        "parameter": p["name"],
                        "paths": ", ".join(p["paths"]),
                        "initial": p["initial"],
                        "estimate": p["estimate"],
                        "standard_error": p["standard_error"],
                        "profile_low_95": lo,
                        "profile_high_95": hi,
                        "low": p["low"],
                        "high": p["high"],
                        "scale": p["scale"],
                        "label": p["label"],
                        "chi2": alt["chi2"],
                    }
                )
    except (KeyError, TypeError, ValueError) as exc:
        raise StorageError(f"{folder / 'fit.json'} is corrupt (no {exc})") from None
    return {
        "evaluations": _read_table(folder / "evaluations.parquet"),
        "parameters": pd.DataFrame(rows),
    }


def read_results(folder: str | Path) -> Results:
    """The tables of a finished folder of ``undulate simulate``, a sweep, ``calibrate`` or
    ``optimize`` (from this API or the CLI), as DataFrames.

    Parameters
    ----------
    folder : str or Path
        The folder (``out_dir`` of the call, ``--out`` of the command).

    Returns
    -------
    Results
        Its kind and tables (see :class:`Results`); every column carries its unit in its name.

    Raises
    ------
    undulate.errors.StorageError
        Not an undulate folder, a folder of another kind, an unfinished one (its command
        resumes it), or a damaged file.
    """

    where = Path(folder)
    if not where.is_dir():
        raise StorageError(f"{where} is not a folder")
    manifest = storage.read_manifest(where)
    kind = manifest.kind if manifest is not None else storage.legacy_kind(where)
    if kind is None:
        raise StorageError(f"{where} is not a folder undulate wrote (no manifest.json)")
    if manifest is not None and manifest.status != "finished":
        raise StorageError(
            f"{where} is not finished ({manifest.status}); run its command again to finish it"
        )
    if kind == "simulate":
        tables = _simulate_tables(where)
    elif kind in ("sweep-stiffness", "sweep-frequency", "sweep"):
        tables = _sweep_tables(where, kind)
    elif kind == "calibrate":
        tables = _calibrate_tables(where)
    elif kind == "optimize":
        tables = {"trials": _read_table(where / "trials.parquet")}
    else:
        raise StorageError(
            f"{where} is a {kind} folder; read_results reads simulate, sweep, calibrate and "
            "optimize folders (undulate show describes any folder)"
        )
    return Results(folder=where, kind=kind, tables=tables)
