"""The files that describe the paper's studies: the study manifest and the published claims.

``configs/experiments/paper/studies.yaml`` lists the studies (one per figure and table), each a
shipped sweep config run by a sweep kind, or the runs of a stiffness study's optima;
``claims.yaml`` lists every published number and qualitative claim with its place in the paper
and the test that compares it with ours. Both are validated like every config (unknown keys are
errors, one line per problem).
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, model_validator

from undulate import config as cfg
from undulate.config.schema.base import Model, check_unique
from undulate.errors import ConfigError
from undulate.sweeps.kinds import KINDS

OPTIMA_RUNS = "optima-runs"  # a study that is not a sweep: one simulate run per optimum

PAPER_DIR = cfg.CONFIG_ROOT / "experiments" / "paper"
DEFAULT_MANIFEST = PAPER_DIR / "studies.yaml"


class Study(Model):
    """One figure or table of the paper: a sweep (``kind`` a sweep command) or the simulate
    runs of each substrate's optimum of an earlier stiffness study (``optima-runs``)."""

    id: str = Field(pattern=r"^[a-z0-9_]+$")
    title: str
    about: str = ""
    kind: str
    config: str  # relative to the manifest's folder, or absolute
    optima_of: str | None = None
    figures: bool = True  # the sweep's own figures (none for a single drive frequency)

    @model_validator(mode="after")
    def _check_kind(self) -> Study:
        if self.kind != OPTIMA_RUNS and self.kind not in KINDS:
            raise ValueError(
                f"kind {self.kind!r} is not one of: {', '.join([*KINDS, OPTIMA_RUNS])}"
            )
        if (self.kind == OPTIMA_RUNS) != (self.optima_of is not None):
            raise ValueError(f"optima_of is given exactly when kind is {OPTIMA_RUNS}")
        return self


class Manifest(Model):
    """The studies of a paper, run in order, and where its claims are listed."""

    paper: str
    claims: str
    expected: str | None = None
    studies: list[Study] = Field(min_length=1)

    @model_validator(mode="after")
    def _check_studies(self) -> Manifest:
        seen: dict[str, Study] = {}
        for study in self.studies:
            if study.id in seen:
                raise ValueError(f"study {study.id!r} is listed twice")
            if study.optima_of is not None:
                source = seen.get(study.optima_of)
                if source is None or source.kind != "sweep-stiffness":
                    raise ValueError(
                        f"study {study.id!r}: optima_of {study.optima_of!r} must name a "
                        "sweep-stiffness study listed before it"
                    )
            seen[study.id] = study
        return self

    def study(self, study_id: str) -> Study:
        for s in self.studies:
            if s.id == study_id:
                return s
        raise ConfigError(f"no study {study_id!r}; known: {', '.join(s.id for s in self.studies)}")


Test = Literal[
    "optimum",
    "speed",
    "factor",
    "gain_positive",
    "law_top",
    "best_uniform",
    "false_law",
    "frequency_spread",
    "frequency_range",
    "peak_height_spread",
    "band_wider",
]
Basis = Literal["prediction", "fitted", "range-fitted", "qualitative"]
Strength = Literal["strong", "weak"]


class Claim(Model):
    """One published number or qualitative claim and how ours is compared with it.

    ``paper`` is the published value as printed; ``paper_value`` its number (if it is one);
    ``tolerance`` what "holds" allows, in the test's own terms (see
    :mod:`undulate.report.claims`); ``check_tolerance`` how far our number may move before
    ``undulate report --check`` calls it changed (default: the test's). ``basis`` says what
    kind of agreement the claim is: an independent prediction of a published number or body
    (``prediction``), a number fitted to (``fitted``) or chosen to fall in the range of
    (``range-fitted``) the paper's, or a qualitative statement (``qualitative``: an ordering, a
    sign, a dependence). ``strength``: ``weak`` when the tolerance would let a clearly different
    answer pass too; left out, it follows from the tolerance
    (:func:`undulate.report.claims.claim_strength`).
    """

    id: str = Field(pattern=r"^[a-z0-9_.-]+$")
    study: str
    source: str  # where in the paper: figure, table, section
    statement: str  # the claim in words
    test: Test
    paper: str
    paper_value: float | None = None
    substrate: str | None = None
    body: list[int] | None = None  # stiffness labels, tail -> head; None: the optimum
    against: list[int] | None = None  # the second body of a comparison
    accepted: list[int] | None = None  # uniform labels that count as agreeing
    top: int | None = Field(None, ge=1)
    tolerance: float | None = Field(None, ge=0)
    check_tolerance: float | None = Field(None, ge=0)
    basis: Basis = "prediction"
    strength: Strength | None = None
    note: str = ""


class ClaimsFile(Model):
    paper: str
    claims: list[Claim] = Field(min_length=1)

    @model_validator(mode="after")
    def _check_ids(self) -> ClaimsFile:
        check_unique([c.id for c in self.claims], "claim ids given more than once: {}")
        return self


def load_manifest(path: str | Path = DEFAULT_MANIFEST) -> Manifest:
    return cfg.load_config(Manifest, Path(path))


def load_claims(manifest_path: str | Path = DEFAULT_MANIFEST) -> ClaimsFile:
    manifest_path = Path(manifest_path)
    manifest = load_manifest(manifest_path)
    claims = cfg.load_config(ClaimsFile, resolve(manifest_path, manifest.claims))
    ids = {s.id for s in manifest.studies}
    unknown = sorted({c.study for c in claims.claims} - ids)
    if unknown:
        raise ConfigError(f"claims name studies that the manifest does not list: {unknown}")
    return claims


def resolve(manifest_path: str | Path, relative: str) -> Path:
    """A path of the manifest, relative to its folder."""
    p = Path(relative)
    return p if p.is_absolute() else Path(manifest_path).parent / p
