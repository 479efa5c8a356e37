"""The one path from a bench-data file to a material or substrate YAML (docs/model.md §4, §5).

:func:`characterize` runs read -> fit -> document -> validate -> write YAML -> figure ->
``fit.json`` -> summary for every kind of bench test. What differs between the kinds is a
:class:`BenchTest`: the command's options, its fit, the YAML document it makes of the fit, and
the header, figure and summary lines. Nothing here prints.
"""

from __future__ import annotations

import math
import re
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Generic, NamedTuple, TypeVar

from undulate import storage
from undulate.characterize.reader import BenchData, Kind, read_bench_csv
from undulate.config import resolve_reference, validate
from undulate.config.schema.base import check_name
from undulate.errors import ConfigError, DataError
from undulate.provenance import dependency_versions, git_commit, now_iso
from undulate.storage import write_json, write_yaml

FitT = TypeVar("FitT")


@dataclass(frozen=True)
class CharacterizeResult:
    """What a ``characterize_*`` call wrote, and the numbers behind it.

    ``model`` is what the YAML file is: ``"material"`` or ``"substrate"``.
    """

    kind: str
    name: str
    fit: Any
    document: dict[str, Any]
    yaml_path: Path
    figure_path: Path
    json_path: Path
    summary: tuple[str, ...]
    model: str

    def report(self) -> str:
        lines = list(self.summary)
        notes = getattr(self.fit, "notes", ())
        lines += [f"  note: {n}" for n in notes]
        lines.append(
            f"wrote {self.yaml_path} ({self.model}), {self.figure_path.name}, "
            f"{self.json_path.name} in {self.yaml_path.parent}"
        )
        return "\n".join(lines)


class Document(NamedTuple):
    """A fit made into a YAML document; the workflow adds its ``provenance`` block."""

    doc: dict[str, Any]
    fit_statistics: dict[str, float]
    note: str


@dataclass(frozen=True)
class BenchTest(ABC, Generic[FitT]):
    """One kind of bench test with the options of one command, as :func:`characterize` needs it.

    A subclass names its ``kind`` (the bench-data format, the figure ``<kind>.png`` and the
    default output folder) and its ``model`` (the config model the YAML validates against), and
    holds the checked options of its ``characterize_*`` entry point.
    """

    kind: ClassVar[Kind]
    model: ClassVar[str]

    data_path: Path
    name: str

    @abstractmethod
    def schema(self) -> type:
        """The config model class of ``model`` (imported only when a file is written)."""

    @abstractmethod
    def options(self) -> Sequence[tuple[str, Any]]:
        """``(option, value)`` pairs of the command line in ``created_by``; None values omitted."""

    @abstractmethod
    def fit(self, data: BenchData) -> FitT: ...

    @abstractmethod
    def document(self, data: BenchData, fit: FitT) -> Document: ...

    def review(self, fit: FitT, validated: Any) -> FitT:
        """The fit with notes that need the validated document; by default unchanged."""
        return fit

    @abstractmethod
    def subject(self) -> str:
        """What the YAML header says was fitted, e.g. ``Joint material 'pdms': damping``."""

    @abstractmethod
    def results(self, fit: FitT) -> str:
        """The YAML header after ``... from <data file>``: the fitted values, other sources."""

    @abstractmethod
    def figure(self, path: Path, data: BenchData, fit: FitT) -> Path: ...

    @abstractmethod
    def summary(self, data: BenchData, fit: FitT) -> Sequence[str]:
        """The lines :meth:`CharacterizeResult.report` starts with."""

    def record(self) -> dict[str, Any]:
        """Fields of ``fit.json`` after ``kind``, before the data file; by default none."""
        return {}

    @staticmethod
    @abstractmethod
    def result_line(fit: dict[str, Any]) -> str:
        """What ``undulate show`` says a ``fit.json`` of this kind found, in one line."""


def characterize(test: BenchTest[Any], *, out_dir: str | Path | None) -> CharacterizeResult:
    """Read, fit, document, validate and write ``<name>.yaml``, ``<kind>.png`` and ``fit.json``.

    ``out_dir`` defaults to ``results/characterize/<kind>-<data file stem>``. Files are written
    only once the document validates.
    """
    claim = storage.check_folder(_out_dir(out_dir, test.kind, test.data_path), kind="characterize")
    data = read_bench_csv(test.data_path, test.kind)
    fit = test.fit(data)
    command = _command(test.kind, test.data_path, test.options())
    doc, stats, note = test.document(data, fit)
    doc["provenance"] = _provenance(data, command, stats, note=note)
    fit = test.review(fit, _validated(test.schema(), doc, test.model))
    out = claim.start().folder
    header = (
        f"{test.subject()} fitted by `undulate characterize {test.kind}` from "
        f"{data.path.as_posix()}{test.results(fit)}"
    )
    yaml_path = write_yaml(out / f"{test.name}.yaml", doc, header=header)
    figure = test.figure(out / f"{test.kind}.png", data, fit)
    json_path = write_json(
        out / "fit.json",
        {
            "kind": test.kind,
            **test.record(),
            "data_file": data.path.as_posix(),
            "data_sha256": data.sha256,
            "created_by": command,
            **_run_record(),
            **fit.to_dict(),
        },
    )
    inputs = [storage.hash_input("data", data.sha256, data.path)]
    claim.finish([yaml_path, figure, json_path], inputs=inputs)  # the last file
    summary = tuple(test.summary(data, fit))
    return CharacterizeResult(
        test.kind, test.name, fit, doc, yaml_path, figure, json_path, summary, test.model
    )


# --------------------------------------------------------------------------- shared pieces
def output_name(name: str | None, data_path: Path) -> str:
    """``--name``, or the data file stem made safe (other characters become ``_``); a name is
    the config's ``name`` and its file name, so it must be a safe name (config ``SafeName``)."""
    if name is None:
        name = re.sub(r"[^A-Za-z0-9_.-]", "_", data_path.stem).lstrip("._-")[:64] or "fitted"
        name = re.sub(r"\.{2,}", ".", name)
    try:
        return check_name(name)
    except ValueError as exc:
        raise DataError(f"--name {name!r}: {exc} (the name of <name>.yaml)") from None


def load_reference(schema: type, folder: str, option: str, ref: str | Path) -> Any:
    """The validated config named by ``ref`` (a shipped name in ``folder`` or a path)."""
    try:
        doc = resolve_reference(folder, str(ref), None)
    except ValueError as exc:
        raise ConfigError(f"{option}: {exc}") from None
    return validate(schema, doc, source=f"({option} {ref})")


def show_number(value: Any, spec: str = ".4g") -> str:
    """``value`` formatted with ``spec``, or ``n/a`` for a missing or non-numeric value (how
    ``undulate show`` prints the numbers of a run folder)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return "n/a"
    return format(value, spec) if math.isfinite(value) else str(value)


def show_pm(value: Any, se: Any, spec: str = ".4g") -> str:
    """``value ± se`` of a ``fit.json`` (just the value when the error is absent)."""
    text = show_number(value, spec)
    return text if show_number(se, ".2g") == "n/a" else f"{text} ± {show_number(se, '.2g')}"


def significant(value: float, digits: int = 6) -> float:
    """Round to ``digits`` significant digits for the YAML (fit.json keeps full precision)."""
    return float(f"{value:.{digits}g}")


def plus_minus(value: float, se: float) -> str:
    return f"{value:.4g} ± {se:.2g}" if math.isfinite(se) else f"{value:.4g} (no SE)"


def _out_dir(out_dir: str | Path | None, kind: str, data_path: Path) -> Path:
    return (
        Path(out_dir)
        if out_dir is not None
        else Path("results") / "characterize" / f"{kind}-{data_path.stem}"
    )


def _provenance(
    data: BenchData, command: str, stats: dict[str, float], note: str = ""
) -> dict[str, Any]:
    return {
        "source": "fitted",
        "note": note,
        "data_file": data.path.as_posix(),
        "data_sha256": data.sha256,
        "created_by": command,
        "fit_statistics": {k: float(v) for k, v in stats.items() if math.isfinite(v)},
    }


def _validated(model: type, doc: dict[str, Any], what: str) -> Any:
    try:
        return validate(model, doc, source=f"(fitted {what})")
    except ConfigError as exc:
        raise DataError(f"the fitted values do not make a valid {what}: {exc}") from None


def _command(kind: str, data_path: Path, options: Sequence[tuple[str, Any]]) -> str:
    parts = ["undulate characterize", kind, data_path.as_posix()]
    parts += [f"{opt} {val}" for opt, val in options if val is not None]
    return " ".join(parts)


def _run_record() -> dict[str, Any]:
    """Versions, git commit and time of this fit, for ``fit.json``."""
    return {"versions": dependency_versions(), "git_commit": git_commit(), "created": now_iso()}
