"""``undulate track import|metrics`` and ``undulate compare``: experiments as data, over
:mod:`undulate.tracks`."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from undulate.cli.support import SetOption, echo, reports_errors, user_path
from undulate.config.loader import parse_yaml
from undulate.errors import ConfigError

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
        help="Trial folder (default results/trials/<time>-<sha>): new, empty, or this export's.",
    ),
    fps: float | None = typer.Option(
        None, "--fps", help="Frame rate [Hz] (same as frame_rate_hz in the track YAML)."
    ),
    set_: list[str] | None = SetOption,
) -> None:
    """Read, clean and measure one trial; write its folder (trajectory, summary, provenance)."""
    from undulate.tracks.trial import import_trial  # lazy: CLI start-up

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
    from undulate.tracks.compare import trial_set_report  # lazy: CLI start-up

    echo(trial_set_report([user_path(t) for t in trials]))


@app.command("targets")
@reports_errors
def targets(
    trials: list[Path] = typer.Argument(..., help="Trial folders of one body."),
    substrate: str = typer.Option(
        ..., "--substrate", help="Substrate name or path (as in targets)."
    ),
    joints: str = typer.Option(
        ..., "--joints", help="The body's joints, tail to head, as YAML: [3, 5, 4]."
    ),
    out: Path = typer.Option(..., "--out", "-o", help="Targets YAML to write."),
) -> None:
    """Observations for undulate calibrate from trials: mean +- standard error as sigma."""
    from undulate.tracks.compare import write_targets  # lazy: CLI start-up

    try:
        body = parse_yaml(joints)
    except Exception:
        body = None
    if not isinstance(body, list) or not body:
        raise ConfigError(f"--joints {joints}: give a YAML list, e.g. [3, 5, 4]")
    written = write_targets(out, [user_path(t) for t in trials], substrate=substrate, joints=body)
    for o in written:
        value = o.get("value_mm_s", o.get("value"))
        sigma = o.get("sigma_mm_s", o.get("sigma"))
        echo(f"{o.get('metric', 'speed_mm_s'):<22} {value:10.4g} +- {sigma:.2g}")
    echo(f"targets          {user_path(out)}")


@reports_errors
def compare(
    trial_dir: Path = typer.Argument(..., help="A trial folder (undulate track import)."),
    run_dir: Path = typer.Argument(..., help="A simulate run folder."),
    out: Path | None = typer.Option(
        None,
        "--out",
        "-o",
        help="Folder for compare.json and compare.png (default results/compare/...): new, "
        "empty, or a compare folder.",
    ),
) -> None:
    """Model against experiment: metric differences with uncertainties and one figure."""
    from undulate.tracks.compare import compare_trial_run  # lazy: CLI start-up

    result = compare_trial_run(
        trial_dir=user_path(trial_dir), run_dir=user_path(run_dir), out_dir=out, command=sys.argv
    )
    echo(result.report())


def register(root: typer.Typer) -> None:
    root.add_typer(app, name="track")
    root.command()(compare)
