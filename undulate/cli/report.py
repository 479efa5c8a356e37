"""``undulate reproduce``, ``undulate report`` and ``undulate animate``: the paper's studies,
the report that compares them with the paper, and the animation of a run folder."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from undulate.cli.support import (
    ReuseStaleOption,
    SetOption,
    echo,
    execution_settings,
    reports_errors,
    user_path,
)
from undulate.cli.sweeps import BackendOption, SchedulerOption
from undulate.paths import display_path
from undulate.report.spec import DEFAULT_MANIFEST

PAPER_RESULTS = Path("results") / "paper"


@reports_errors
def reproduce(
    studies: Path | None = typer.Option(
        None,
        "--studies",
        help="Study manifest YAML (default: the shipped configs/experiments/paper/studies.yaml).",
    ),
    out: Path = typer.Option(PAPER_RESULTS, "--out", "-o", help="Folder of the studies."),
    set_: list[str] | None = SetOption,
    only: list[str] | None = typer.Option(
        None, "--only", metavar="ID", help="Only this study (repeatable), e.g. fig10."
    ),
    n_jobs: int = typer.Option(2, "--n-jobs", "-j", min=1, help="Worker processes."),
    progress: bool = typer.Option(True, "--progress/--quiet", help="Progress on stderr."),
    backend: str = BackendOption,
    scheduler: str | None = SchedulerOption,
    reuse_stale: bool = ReuseStaleOption,
    share_with: list[Path] | None = typer.Option(
        None,
        "--share-with",
        metavar="DIR",
        help="Another undulate reproduce folder (another parameter set's, say) whose stored "
        "runs are reused wherever a point's physics is the same (repeatable).",
    ),
) -> None:
    """Run every study of the paper (one per figure and table), reusing stored points."""
    from undulate.report.reproduce import run_studies  # lazy: CLI start-up

    execution = execution_settings(
        n_jobs=n_jobs,
        backend=backend,
        scheduler=scheduler,
        progress=progress,
        reuse_stale=reuse_stale,
    )
    result = run_studies(
        manifest_path=user_path(studies) if studies else DEFAULT_MANIFEST,
        out_dir=out,
        overrides=set_ or [],
        only=only,
        execution=execution,
        command=sys.argv,
        share_with=[user_path(p) for p in share_with or []],
    )
    echo(result.report())


@reports_errors
def report(
    studies: Path = typer.Option(
        PAPER_RESULTS, "--studies", help="Folder written by undulate reproduce."
    ),
    out: Path = typer.Option(Path("results") / "report", "--out", "-o", help="Report folder."),
    check: Path | None = typer.Option(
        None,
        "--check",
        metavar="EXPECTED.json",
        help="Exit 4 if a claim that held there fails now, or a number moved beyond its tolerance.",
    ),
    update_readme: Path | None = typer.Option(
        None, "--update-readme", metavar="README.md", help="Rewrite the README's generated block."
    ),
    write_expected: Path | None = typer.Option(
        None, "--write-expected", metavar="FILE.json", help="Store these claims as expected ones."
    ),
    compare: list[Path] | None = typer.Option(
        None,
        "--compare",
        metavar="DIR",
        help="Another undulate reproduce folder to show beside (repeatable).",
    ),
    robustness: Path | None = typer.Option(
        None,
        "--robustness",
        metavar="DIR",
        help="A finished undulate robustness folder: beside each claim it judged, the share of "
        "the plausible parameters in which the claim holds.",
    ),
) -> None:
    """Compare the reproduced studies with the paper: index.html, report.md, claims.json."""
    from undulate.report.build import ClaimsChanged, build_report  # lazy: CLI start-up

    result = build_report(
        studies_dir=user_path(studies),
        out_dir=out,
        check=user_path(check) if check else None,
        update_readme_path=update_readme,
        write_expected=write_expected,
        compare=[user_path(p) for p in compare or []],
        robustness=user_path(robustness) if robustness else None,
    )
    echo(result.report())
    if result.problems:
        raise ClaimsChanged(
            f"{len(result.problems)} claims changed against {user_path(check)}: "  # type: ignore[arg-type]
            f"{result.problems[0]}" + (" (and more above)" if len(result.problems) > 1 else "")
        )


@reports_errors
def animate(
    run_dir: Path = typer.Argument(..., help="A simulate run folder."),
    out: Path | None = typer.Option(
        None, "--out", "-o", help="GIF (default RUN_DIR/animation.gif)."
    ),
    frames: int = typer.Option(60, "--frames", help="Number of frames."),
    periods: float | None = typer.Option(
        None, "--periods", help="Drive periods shown from the start (default: the whole run)."
    ),
    fps: int = typer.Option(10, "--fps", help="Frames per second."),
    width: int = typer.Option(640, "--width", help="Width [px]."),
    height: int = typer.Option(280, "--height", help="Height [px]."),
) -> None:
    """Write a GIF of a run: links, joints, head servo, centre-of-mass trail, time, scale bar."""
    from undulate.animation import animate_run  # lazy: CLI start-up

    path = animate_run(
        run_dir=user_path(run_dir),
        out=out,
        n_frames=frames,
        n_periods=periods,
        fps=fps,
        width_px=width,
        height_px=height,
    )
    echo(f"animation        {display_path(path)} ({frames} frames)")


def register(app: typer.Typer) -> None:
    app.command()(reproduce)
    app.command()(report)
    app.command()(animate)
