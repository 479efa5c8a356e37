"""``undulate characterize``: joint materials and substrates from bench-test data.

Thin typer commands over :mod:`undulate.characterize` (imported inside each command, so
``undulate --help`` stays instant). An :class:`~undulate.errors.UndulateError` becomes one
``error: ...`` line on stderr and its exit code (2 for unusable data), never a traceback. An
``--out`` that cannot be written is refused before the data is read.
"""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path

import typer

from undulate.cli.support import reports_errors

app = typer.Typer(
    name="characterize",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    help="Fit joint materials and substrates from bench-test CSV data (docs/model.md §4, §5).",
)


class Direction(StrEnum):
    normal = "normal"
    tangential = "tangential"


DataArg = typer.Argument(..., help="Bench-data CSV (header row, SI units).", show_default=False)
NameOption = typer.Option(
    None, "--name", help="Name in the YAML and its file name (default: the data file stem)."
)
OutOption = typer.Option(
    None, "--out", "-o", help="Output folder (default results/characterize/<kind>-<stem>/)."
)


def _check_out(out: Path | None) -> None:
    if out is not None:
        from undulate.storage import check_output_dir  # lazy: CLI start-up

        check_output_dir(out)


@app.command()
@reports_errors
def stiffness(
    data: Path = DataArg,
    length: float = typer.Option(
        ..., "--length", help="Specimen free length l [m].", show_default=False
    ),
    damping: float = typer.Option(
        0.0, "--damping", help="Damping to write into the material [N m s/rad]; 0 = not measured."
    ),
    name: str | None = NameOption,
    out: Path | None = OutOption,
) -> None:
    """Cantilever test (columns force_N,deflection_m[,specimen]) -> material YAML.

    k = F l^2 / (3 v(l)) from a least-squares fit of force against deflection through the origin.
    """
    from undulate.characterize import characterize_stiffness  # lazy: CLI start-up

    _check_out(out)

    result = characterize_stiffness(
        data_path=data, length_m=length, damping_N_m_s_per_rad=damping, name=name, out_dir=out
    )
    typer.echo(result.report())


@app.command()
@reports_errors
def damping(
    data: Path = DataArg,
    mass: float = typer.Option(
        ..., "--mass", help="Specimen mass m [kg] (I = m l^2 / 3).", show_default=False
    ),
    length: float = typer.Option(
        ..., "--length", help="Specimen length l [m].", show_default=False
    ),
    stiffness_: float | None = typer.Option(
        None, "--stiffness", help="Specimen stiffness k [N m/rad] (default: the --into material's)."
    ),
    into: str | None = typer.Option(
        None,
        "--into",
        help="Material (shipped name or .yaml path) whose damping is replaced; written to --out.",
    ),
    cycles: int | None = typer.Option(
        None, "--cycles", help="Cycles n of the decrement (default: all)."
    ),
    name: str | None = NameOption,
    out: Path | None = OutOption,
) -> None:
    """Free-decay trace (time_s plus displacement_m or angle_rad) -> material YAML.

    delta = (1/n) ln(a_1/a_{n+1}), zeta = delta / sqrt(4 pi^2 + delta^2), b = 2 zeta sqrt(k I).
    """
    from undulate.characterize import characterize_damping  # lazy: CLI start-up

    _check_out(out)

    result = characterize_damping(
        data_path=data,
        mass_kg=mass,
        length_m=length,
        stiffness_N_m_per_rad=stiffness_,
        into=into,
        cycles=cycles,
        name=name,
        out_dir=out,
    )
    typer.echo(result.report())


@app.command()
@reports_errors
def friction(
    data: Path = DataArg,
    direction: Direction = typer.Option(
        ..., "--direction", help="Which friction law the data measures.", show_default=False
    ),
    base: str = typer.Option(
        "cardboard",
        "--base",
        help="Substrate (shipped name or .yaml path) whose other direction is kept.",
    ),
    law: str | None = typer.Option(
        None,
        "--law",
        help="Force this law, one of the fitted laws of docs/model.md §5 (default: lowest AIC).",
    ),
    name: str | None = NameOption,
    out: Path | None = OutOption,
) -> None:
    """Pulling tests (speed_m_s,force_N,weight_N or speed_m_s,mu) -> substrate YAML.

    Fits each friction law that characterize can fit (docs/model.md §5) to the per-speed mean
    mu and keeps the best.
    """
    from undulate.characterize import characterize_friction  # lazy: CLI start-up

    _check_out(out)

    result = characterize_friction(
        data_path=data,
        direction=direction.value,
        base=base,
        law=law,
        name=name,
        out_dir=out,
    )
    typer.echo(result.report())
