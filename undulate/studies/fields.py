"""``undulate sweep``: a grid over any config fields of an experiment, run as a sweep kind
(:mod:`undulate.sweeps.kinds.fields`) through the sweep runner."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from undulate.sweeps.kinds.fields import field_sweep_config as field_sweep_config
from undulate.sweeps.runner import sweep_from_config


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
    return sweep_from_config(
        kind="sweep",
        config_path=config_path,
        overrides=list(overrides),
        substrates=list(substrates) if substrates else None,
        out_dir=out_dir,
        kind_options={"grid": list(grid)},
        **run_options,
    )
