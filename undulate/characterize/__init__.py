"""Joint materials and substrates from bench-test data (docs/model.md §4, §5).

- :mod:`~undulate.characterize.reader`: :func:`read_bench_csv` turns any bench-data CSV into
  validated columns or one :class:`~undulate.errors.DataError`.
- Three fits, each a pure function of arrays that returns a frozen dataclass:
  :func:`fit_stiffness` (cantilever test, :mod:`~undulate.characterize.stiffness`),
  :func:`fit_damping` (free-decay trace, :mod:`~undulate.characterize.damping`) and
  :func:`fit_friction` (pulling tests, :mod:`~undulate.characterize.friction`).
- :mod:`~undulate.characterize.workflow`: the one path from a data file to a YAML that
  validates against :mod:`undulate.config`, a figure and ``fit.json``, used by the keyword-only
  entry points :func:`characterize_stiffness`, :func:`characterize_damping`
  (:mod:`~undulate.characterize.materials`) and :func:`characterize_friction`
  (:mod:`~undulate.characterize.substrates`). Each returns a :class:`CharacterizeResult` whose
  :meth:`~CharacterizeResult.report` is the summary the CLI prints. Nothing here prints.
"""

from undulate.characterize.damping import DampingFit, fit_damping
from undulate.characterize.friction import (
    LAWS,
    PARAMETERS,
    FrictionFit,
    LawFit,
    fit_friction,
    friction_samples,
    law_mu,
)
from undulate.characterize.materials import (
    CantileverTest,
    FreeDecayTest,
    characterize_damping,
    characterize_stiffness,
)
from undulate.characterize.reader import (
    COLUMN_SETS,
    FORMATS,
    MAX_ABS_VALUE,
    MAX_FILE_BYTES,
    TEXT_COLUMNS,
    BenchData,
    Kind,
    file_sha256,
    read_bench_csv,
)
from undulate.characterize.stiffness import SpecimenStiffness, StiffnessFit, fit_stiffness
from undulate.characterize.substrates import DIRECTIONS, PullingTest, characterize_friction
from undulate.characterize.workflow import BenchTest, CharacterizeResult

# every kind of bench test by its kind (the ``kind`` of its fit.json)
BENCH_TESTS: dict[str, type[BenchTest]] = {
    t.kind: t for t in (CantileverTest, FreeDecayTest, PullingTest)
}

__all__ = [
    "BENCH_TESTS",
    "COLUMN_SETS",
    "DIRECTIONS",
    "FORMATS",
    "LAWS",
    "MAX_ABS_VALUE",
    "MAX_FILE_BYTES",
    "PARAMETERS",
    "TEXT_COLUMNS",
    "BenchData",
    "CharacterizeResult",
    "DampingFit",
    "FrictionFit",
    "Kind",
    "LawFit",
    "SpecimenStiffness",
    "StiffnessFit",
    "characterize_damping",
    "characterize_friction",
    "characterize_stiffness",
    "file_sha256",
    "fit_damping",
    "fit_friction",
    "fit_stiffness",
    "friction_samples",
    "law_mu",
    "read_bench_csv",
]
