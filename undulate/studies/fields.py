"""``undulate sweep``: a grid over any config fields of an experiment, run as a sweep kind
(:mod:`undulate.sweeps.kinds.fields`) through the sweep runner."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from undulate import config as cfg
from undulate import storage
from undulate.errors import ConfigError
from undulate.studies.design import check_design, parse_axis
from undulate.sweeps.kinds import get_kind
from undulate.sweeps.runner import default_out_dir, run_sweep


def field_sweep_config(
    *,
    config_path: str | Path,
    overrides: Sequence[str],
    grid: Sequence[str],
    substrates: Sequence[str] | None = None,
) -> cfg.FieldSweep:
    """The validated grid: the experiment of ``config_path`` with ``overrides``, on
    ``substrates`` (shipped names or paths; default the experiment's own), over the ``--grid``
    axes. Every point is built and validated before anything runs (a bad value is one
    :class:`ConfigError`)."""
    if not grid:
        raise ConfigError("--grid: give at least one axis (PATH=START:STOP:STEP, ...)")
    axes = [parse_axis(text) for text in grid]
    path = Path(config_path)
    experiment = cfg.load_config(cfg.Experiment, path, list(overrides))
    check_design(experiment, axes)
    doc: dict[str, Any] = {
        "experiment": experiment.model_dump(mode="json"),
        "substrates": list(substrates or [experiment.substrate.model_dump(mode="json")]),
        "grid": [{"path": a.path, "values": list(a.values)} for a in axes],
    }
    return cfg.validate(cfg.FieldSweep, doc, source="(--grid)", base_dir=Path.cwd())


def field_sweep(
    *,
    config_path: str | Path,
    overrides: Sequence[str],
    grid: Sequence[str],
    substrates: Sequence[str] | None = None,
    out_dir: str | Path | None = None,
    **run_options: Any,
) -> Any:
    """Run (or resume) the grid of :func:`field_sweep_config` into ``out_dir`` (default
    ``results/sweep/<sweep hash>``); returns the :class:`~undulate.sweeps.runner.SweepResult`."""
    sweep = field_sweep_config(
        config_path=config_path, overrides=overrides, grid=grid, substrates=substrates
    )
    points = get_kind("sweep").points(sweep)
    out = storage.check_output_dir(Path(out_dir) if out_dir else default_out_dir("sweep", sweep))
    return run_sweep(kind="sweep", sweep=sweep, points=points, out_dir=out, **run_options)
