"""What a kind of study is to the sweep runner: its command, config, points, summary table,
figures and report lines. The runner, the store and the CLI know kinds only through this.

Kind modules import their heavy dependencies (pandas, plots, the grid and the Evaluator)
inside their methods (``# lazy: CLI start-up``), so that the CLI can list every kind's command
without loading them (``undulate --help`` stays instant); the config models, which the CLI
loads anyway, they import at module level.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

if TYPE_CHECKING:
    import pandas as pd

    from undulate import config as cfg
    from undulate.sweeps.grid import Point


class SweepKind(ABC):
    """One kind of sweep. Subclasses set the class attributes and the methods below."""

    command: ClassVar[str]  # the CLI command, also the default results folder and table `kind`
    default_config: ClassVar[str]  # the shipped experiment YAML (configs/experiments/)
    help: ClassVar[str]  # one line for ``undulate --help``
    summary_file: ClassVar[str]  # the summary table, next to points.parquet
    summary_users: ClassVar[str]  # what leaves out unconverged points, e.g. "ranks and peaks"
    # a kind whose command takes options of its own (``undulate sweep --grid``) registers it
    # itself; the others share the command of undulate.cli.sweeps
    own_command: ClassVar[bool] = False

    @abstractmethod
    def config_model(self) -> type[cfg.Model]:
        """The pydantic model of this kind's sweep YAML."""

    @abstractmethod
    def points(self, sweep: Any) -> list[Point]:
        """The grid of a validated sweep, in grid order."""

    @abstractmethod
    def summarise(self, table: pd.DataFrame, include_unconverged: bool) -> pd.DataFrame:
        """The summary table (``summary_file``) of a points table."""

    @abstractmethod
    def figures(self, table: pd.DataFrame, summary: pd.DataFrame, out_dir: Path) -> list[Path]:
        """Write this kind's figures into ``out_dir``; return their paths."""

    @abstractmethod
    def report_lines(self, table: pd.DataFrame, summary: pd.DataFrame) -> list[str]:
        """The lines of the sweep's report that show its summary (none for an empty one)."""
