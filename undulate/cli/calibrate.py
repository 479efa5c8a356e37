"""``undulate calibrate``: estimate free parameters from observations, over
:func:`undulate.calibration.run_calibration`."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import typer

from undulate.cli.support import (
    ReuseStaleOption,
    SetOption,
    config_option,
    echo,
    execution_settings,
    reports_errors,
    user_path,
)
from undulate.errors import ConfigError

CalibrateConfigOption = config_option(
    "simulate.yaml", "Experiment YAML: every field an observation does not set."
)


@reports_errors
def calibrate(
    ctx: typer.Context,
    targets: Path = typer.Option(
        ...,
        "--targets",
        "-t",
        help="Targets YAML (observations, and optionally parameters and alternatives).",
    ),
    fit_: list[str] | None = typer.Option(
        None,
        "--fit",
        metavar="PATH=LO:HI[:log]",
        help="A free shared parameter (repeatable), initial value from the experiment.",
    ),
    config: Path = CalibrateConfigOption,
    set_: list[str] | None = SetOption,
    n_starts: int = typer.Option(
        4, "--n-starts", min=1, help="Starts: the initial values and a seeded Latin hypercube."
    ),
    seed: int = typer.Option(0, "--seed", help="Seed of the Latin hypercube and global stage."),
    global_stage: bool = typer.Option(
        False,
        "--global",
        help="Add a differential-evolution stage; its best point is one more start.",
    ),
    max_nfev: int = typer.Option(40, "--max-nfev", min=1, help="Residual evaluations per start."),
    profiles: bool = typer.Option(
        True, "--profiles/--no-profiles", help="Profile likelihood of each parameter."
    ),
    profile_points: int = typer.Option(
        8,
        "--profile-points",
        min=2,
        help="Profile values evenly across each parameter's bounds (2: the bounds); points "
        "at 2 and 4 standard errors are added.",
    ),
    profile_max_nfev: int = typer.Option(
        15, "--profile-max-nfev", min=1, help="Residual evaluations per profile point."
    ),
    profile_se: str = typer.Option(
        "2,4",
        "--profile-se",
        metavar="K,K,...",
        help="Profile points at these multiples of the standard error either side.",
    ),
    n_jobs: int = typer.Option(2, "--n-jobs", "-j", min=1, help="Worker processes."),
    backend: str = typer.Option("local", "--backend", metavar="local|dask"),
    scheduler: str | None = typer.Option(None, "--scheduler", metavar="ADDRESS"),
    reuse_stale: bool = ReuseStaleOption,
    out: Path | None = typer.Option(
        None,
        "--out",
        "-o",
        help="Run folder (default results/calibrate/<targets>-<hash>; re-running resumes).",
    ),
    store: Path | None = typer.Option(None, "--store", help="Point store (default OUT/points)."),
    grid_rounds: int = typer.Option(
        3,
        "--grid-rounds",
        min=0,
        help="Orderings against the whole grid (than: grid): refits after adding the "
        "violated ones to the active set.",
    ),
    held_out: str = typer.Option(
        "none",
        "--held-out",
        metavar="none|grid|all",
        help="Judge the report's claims the targets do not encode, before and after each "
        "fit, and choose the alternative on them too: grid (the single-frequency studies, "
        "500 runs per vector, shared with the fit's whole-grid checks), all (also the "
        "frequency sweeps, about 1,200 more runs per vector).",
    ),
    manifest: Path | None = typer.Option(
        None, "--manifest", help="Study manifest of the claims (default: the paper's)."
    ),
) -> None:
    """Fit free parameters to observed speeds, orders and ratios; write estimates, standard
    errors, profiles, identifiability labels and calibrated config files."""
    from undulate.calibration import FitSettings, run_calibration  # lazy: CLI start-up
    from undulate.report.heldout import claim_judge  # lazy: CLI start-up

    execution = execution_settings(
        n_jobs=n_jobs, backend=backend, scheduler=scheduler, reuse_stale=reuse_stale, progress=False
    )
    settings = FitSettings(
        n_starts=n_starts,
        seed=seed,
        global_stage=global_stage,
        max_nfev=max_nfev,
        profiles=profiles,
        profile_points=profile_points,
        profile_max_nfev=profile_max_nfev,
        profile_se_multiples=_multiples(profile_se),
        grid_rounds=grid_rounds,
    )
    judge = claim_judge(
        targets_path=user_path(targets),
        mode=held_out,
        overrides=set_ or [],
        manifest_path=user_path(manifest) if manifest else None,
        execution=execution,
    )
    result = run_calibration(
        targets_path=user_path(targets),
        fit_options=fit_ or [],
        config_path=user_path(config),
        overrides=set_ or [],
        settings=settings,
        out_dir=out,
        store_dir=store,
        execution=execution,
        command=_command_line(ctx),
        log=lambda line: typer.echo(line, err=True),
        held_out=judge,
    )
    echo(result.report())


def _command_line(ctx: typer.Context) -> list[str]:
    """The command as typed when run as ``undulate calibrate ...``; rebuilt from the parsed
    options otherwise (an in-process call, a test runner), for the provenance blocks."""
    if len(sys.argv) > 1 and sys.argv[1] == "calibrate":
        return list(sys.argv)
    out = ["undulate", "calibrate"]
    for param in ctx.command.params:
        value = ctx.params.get(param.name or "")
        if value is None or value == [] or not getattr(param, "opts", None):
            continue
        flag = param.opts[0]
        if isinstance(value, bool):
            secondary = getattr(param, "secondary_opts", [])
            if value or secondary:
                out.append(flag if value else secondary[0])
            continue
        for v in value if isinstance(value, (list, tuple)) else [value]:
            out += [flag, str(v)]
    return out


def _multiples(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise ConfigError(f"--profile-se {text!r}: expected numbers such as 2,4") from None
    if not values or any(not math.isfinite(v) or not v > 0 for v in values):
        raise ConfigError(
            f"--profile-se {text!r}: give one or more finite positive multiples such as 2,4"
        )
    return values


@reports_errors
def reach(
    sweep_dir: Path = typer.Argument(
        ..., help="A field sweep folder (undulate sweep) over joints.0.. and parameters."
    ),
    targets: Path = typer.Option(
        ..., "--targets", "-t", help="Targets YAML: its order observations are checked."
    ),
    include_unconverged: bool = typer.Option(
        False, "--include-unconverged", help="Also rank runs that had not converged."
    ),
) -> None:
    """Where in a scanned parameter box the targets' orderings hold: at each parameter point,
    the rank of each ordering's faster body among its bodies, and the fastest body."""
    from undulate.calibration.reach import run_reach  # lazy: CLI start-up

    result, written = run_reach(
        user_path(sweep_dir),
        user_path(targets),
        include_unconverged,
        log=lambda line: typer.echo(line, err=True),
    )
    echo("\n".join(result.lines))
    echo("files: " + ", ".join(str(p) for p in written))


def register(app: typer.Typer) -> None:
    app.command()(calibrate)
    app.command()(reach)
