"""``undulate track import|metrics`` and ``undulate compare``: experiments as data, over
:mod:`undulate.tracks`."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from undulate.cli.support import SetOption, echo, reports_errors, user_path

app = typer.Typer(
    no_args_is_help=True,
    rich_markup_mode=None,
    help="Tracked marker paths (Kinovea, DeepLabCut, plain CSV) as trial folders.",
)


@app.command("import")
@reports_errors
def import_(
    tracks: Path = typer.Argument(..., help="Marker export: plain CSV, Kinovea or DeepLabCut."),
    spec: Path = typer.Option(
        ..., "--spec", "-s", help="Track YAML: body, marker-to-link assignment, scale."
    ),
    out: Path | None = typer.Option(
        None,
        "--out",
        "-o",
        help="Trial folder (default results/trials/<time>-<sha>). New or empty.",
    ),
    fps: float | None = typer.Option(
        None, "--fps", help="Frame rate [Hz] (same as frame_rate_hz in the track YAML)."
    ),
    set_: list[str] | None = SetOption,
) -> None:
    """Read, clean and measure one trial; write its folder (trajectory, summary, provenance)."""
    from undulate.tracks.trial import import_trial

    overrides = list(set_ or []) + ([f"frame_rate_hz={fps!r}"] if fps is not None else [])
    result = import_trial(
        tracks_path=user_path(tracks),
        spec_path=user_path(spec),
        out_dir=out,
        overrides=overrides,
        command=sys.argv,
    )
    echo(result.report())


@app.command("metrics")
@reports_errors
def metrics(
    trials: list[Path] = typer.Argument(..., help="Trial folders of one body."),
) -> None:
    """Each trial's metrics with their standard errors, and their mean over the trials."""
    from undulate.tracks.compare import trial_set_report

    echo(trial_set_report([user_path(t) for t in trials]))


@reports_errors
def compare(
    trial_dir: Path = typer.Argument(..., help="A trial folder (undulate track import)."),
    run_dir: Path = typer.Argument(..., help="A simulate run folder."),
    out: Path | None = typer.Option(
        None,
        "--out",
        "-o",
        help="Folder for compare.json and compare.png (default results/compare/...).",
    ),
) -> None:
    """Model against experiment: metric differences with uncertainties and one figure."""
    from undulate.tracks.compare import compare_trial_run

    result = compare_trial_run(
        trial_dir=user_path(trial_dir), run_dir=user_path(run_dir), out_dir=out, command=sys.argv
    )
    echo(result.report())


def register(root: typer.Typer) -> None:
    root.add_typer(app, name="track")
    root.command()(compare)
