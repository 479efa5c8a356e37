"""What a kind of study is to the sweep runner: its command, config, points, summary table,
figures and report lines. The runner, the store and the CLI know kinds only through this.

Kind modules import their heavy dependencies (pandas, plots, the grid and the Evaluator)
inside their methods (``# lazy: CLI start-up``), so that the CLI can list every kind's command
without loading them (``undulate --help`` stays instant); the config models, which the CLI
loads anyway, they import at module level.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from undulate import config as cfg

if TYPE_CHECKING:
    import pandas as pd

    from undulate.sweeps.grid import Point


@dataclass(frozen=True)
class KindOption:
    """A command-line option a kind's command takes besides the options every sweep command
    takes, as plain data (the CLI makes it an option): repeatable text, given to
    :meth:`SweepKind.load` as a list under ``name``."""

    name: str  # the keyword of load(), also the option's parameter name
    flags: tuple[str, ...]  # e.g. ("--grid", "-g")
    metavar: str
    help: str
    required: bool = False


class SweepKind(ABC):
    """One kind of sweep. Subclasses set the class attributes and the methods below.

    The contract of a kind, which the runner, the run cache, ``undulate show`` and the CLI rely
    on and nothing else:

    1. ``command`` is unique among :data:`~undulate.sweeps.kinds.KINDS` (its key there); it
       names the CLI command, the default results folder ``results/<command>/`` and the
       ``kind`` of the folder's manifest and tables.
    2. ``config_model()`` is a pydantic model of :mod:`undulate.config` (units in its field
       names, unknown keys refused) with a ``substrates`` list and a ``solver``; read from a
       sweep YAML (:func:`~undulate.sweeps.runner.sweep_from_config`) it also has
       ``select_substrates(names)`` (``--substrate``). ``default_config`` is a shipped file
       of ``configs/experiments/``. ``load(...)`` makes the validated sweep from the
       command's config, ``--set`` overrides, ``--substrate`` names and the kind's own
       ``options`` (plain :class:`KindOption` data, e.g. the field grid's ``--grid``), and
       refuses a bad one with a :class:`~undulate.errors.ConfigError` before anything runs.
    3. ``points(sweep)`` is deterministic: the same sweep gives the same points, indexed
       ``0..n-1`` in grid order, each with its resolved experiment
       (:func:`~undulate.sweeps.grid.make_point` or
       :func:`~undulate.sweeps.batch.point_of`); it refuses a grid too large for memory
       (:func:`~undulate.sweeps.grid.check_grid_memory`) before building it. A point's
       coordinates beyond its body and drive frequency go in ``Point.coords`` (a column each).
    4. The kind never simulates, stores or reads runs: the runner computes every point through
       the Evaluator and the run cache, so points shared with any other study are computed
       once.
    5. ``own_columns(table)`` appends the columns the kind owns (the stiffness kind's law
       column) to the generic points table of :func:`~undulate.sweeps.tables.build_table`,
       whose columns and order it keeps; it is a pure function of the table.
    6. ``summarise(table)`` is a pure function of the points table: whatever it ranks (an
       optimum, a peak) it ranks over the finished points with their error bounds
       (:func:`~undulate.sweeps.tables.used_runs`) and says whether the lead is decided
       (:func:`~undulate.sweeps.tables.lead`); ``summary_users`` names what uses the points
       (e.g. "ranks and peaks"); its columns carry their units in their names;
       ``summary_file`` names the file it is written to.
    7. ``figures`` writes only into ``out_dir`` and returns every path it wrote (the folder's
       manifest owns them); ``report_lines`` returns text only, none for an empty summary.
    8. A module imports pandas, plots and the runner's modules inside its methods only
       (``undulate --help`` lists every kind without loading them).

    A new kind is one module of ``undulate/sweeps/kinds/``, its entry in ``KINDS`` and its
    shipped default config; a new config model, if it needs one, goes in
    ``config/schema/sweeps.py``. Its command is made by :mod:`undulate.cli.sweeps` from the
    class attributes below (options and help texts are data), like every other kind's.
    """

    command: ClassVar[str]  # the CLI command, also the default results folder and table `kind`
    default_config: ClassVar[str]  # the shipped experiment YAML (configs/experiments/)
    help: ClassVar[str]  # one line for ``undulate --help``
    summary_file: ClassVar[str]  # the summary table, next to points.parquet
    summary_users: ClassVar[str]  # what orders the points, e.g. "ranks and peaks"
    # options of the kind's own, before the shared ones; load() takes each as a keyword
    options: ClassVar[tuple[KindOption, ...]] = ()
    # the help of --config, --substrate ({shipped}: the shipped substrate names) and --out
    config_help: ClassVar[str] = "Sweep YAML."
    substrate_help: ClassVar[str] = (
        "Only this substrate (repeatable): a name among the config's substrates (shipped: "
        "{shipped}). Default: all in the config."
    )
    out_help: ClassVar[str] = (
        "Sweep folder (default results/<command>/<config hash>; re-running resumes)."
    )

    @abstractmethod
    def config_model(self) -> type[cfg.Model]:
        """The pydantic model of this kind's sweep YAML."""

    def load(
        self,
        *,
        config_path: str | Path,
        overrides: Sequence[str],
        substrates: Sequence[str] | None = None,
        **options: Any,
    ) -> Any:
        """The validated sweep of a sweep YAML with ``--set`` overrides and a ``--substrate``
        selection (a kind with ``options`` takes them here)."""
        if options:
            raise TypeError(f"{self.command} takes no options {sorted(options)}")
        sweep = cfg.load_config(self.config_model(), config_path, list(overrides))
        if substrates:
            sweep = sweep.select_substrates(list(substrates))
        return sweep

    @abstractmethod
    def points(self, sweep: Any) -> list[Point]:
        """The grid of a validated sweep, in grid order."""

    def table(
        self,
        points: list[Point],
        rows: dict[str, dict[str, Any]],
        sweep_hash: str,
    ) -> pd.DataFrame:
        """The points table (``points.parquet``): the generic columns of every point
        (:func:`~undulate.sweeps.tables.build_table`), then the kind's own
        (:meth:`own_columns`)."""
        from undulate.sweeps.tables import build_table  # lazy: CLI start-up

        return self.own_columns(build_table(points, rows, sweep_hash))

    def own_columns(self, table: pd.DataFrame) -> pd.DataFrame:
        """``table`` with the columns this kind owns appended (none by default)."""
        return table

    @abstractmethod
    def summarise(self, table: pd.DataFrame) -> pd.DataFrame:
        """The summary table (``summary_file``) of a points table."""

    @abstractmethod
    def figures(self, table: pd.DataFrame, summary: pd.DataFrame, out_dir: Path) -> list[Path]:
        """Write this kind's figures into ``out_dir``; return their paths."""

    @abstractmethod
    def report_lines(self, table: pd.DataFrame, summary: pd.DataFrame) -> list[str]:
        """The lines of the sweep's report that show its summary (none for an empty one)."""
