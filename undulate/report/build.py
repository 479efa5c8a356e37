"""``undulate report``: the reproduction report of a ``undulate reproduce`` folder.

Writes into the report folder (default ``results/report/``):

- ``claims.json`` and ``claims.parquet``: every claim of the manifest's claims file with the
  paper's value, ours, the tolerance, the verdict (``holds``, ``fails`` or ``no data``) and the
  study rows it was computed from;
- ``report.md`` and its ``figures/``;
- ``index.html``: the same as one self-contained page (every figure embedded as a data URI, no
  script, no font or style sheet from elsewhere), from the Jinja2 template
  ``undulate/report/templates/report.html.j2``.

``--robustness DIR`` adds beside each claim the share of the plausible parameters in which it
holds, from a folder of ``undulate robustness`` (:mod:`undulate.report.shares`).

``--update-readme FILE`` rewrites the block between :data:`README_BEGIN` and :data:`README_END`
with :func:`readme_block` of the claims (nothing else of the file changes); ``--check
EXPECTED.json`` compares the claims with a stored evaluation (:func:`check_claims`) and fails
with exit status 4 when one changed; ``--write-expected FILE`` stores this evaluation as one.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from undulate import __version__, storage
from undulate import config as cfg
from undulate.config.loader import read_text
from undulate.errors import StorageError, UndulateError
from undulate.paths import display_path
from undulate.provenance import git_commit, now_iso
from undulate.report import claims as claims_mod
from undulate.report import shares as robustness_mod
from undulate.report import why as why_mod
from undulate.report.figures import MIME, Drawn, Section, section_figures
from undulate.report.markdown import (
    BASIS_LEGEND,
    basis_text,
    check_readme,
    readme_block,
    report_md,
    update_readme,
)
from undulate.report.markdown import README_BEGIN as README_BEGIN  # re-exported, as before
from undulate.report.markdown import README_END as README_END
from undulate.report.markdown import claims_table_md as claims_table_md
from undulate.report.markdown import readme_block_of as readme_block_of
from undulate.report.params import SETTING, parameter_rows
from undulate.report.reproduce import RECORD
from undulate.report.spec import OPTIMA_RUNS, ClaimsFile, Manifest, resolve
from undulate.sweeps.kinds import get_kind

MAX_RECORD_BYTES = 16 * 1024 * 1024  # a reproduce.json is a few KB

TEMPLATE = "report.html.j2"


class ClaimsChanged(UndulateError):
    """``--check``: a claim that held fails now, or one of our numbers moved."""

    exit_code = 4


@dataclass
class ReportResult:
    out_dir: Path
    records: list[dict[str, Any]]
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    checked_against: Path | None = None
    readme: Path | None = None
    robustness: dict[str, Any] | None = None  # the header of report --robustness

    def report(self) -> str:
        s = claims_mod.summary(self.records)
        lines = [
            f"{s['n_claims']} claims: " + "; ".join(claims_mod.summary_sentences(self.records))
        ]
        width = max(len(r["id"]) for r in self.records)
        for r in self.records:
            lines.append(
                f"  {r['id']:<{width}}  {r['verdict']:<12}  {basis_text(r):<18}  "
                f"paper {r['paper']}; ours {r['ours']}"
            )
        if self.robustness is not None:
            judged = sum(r.get("robustness") is not None for r in self.records)
            lines.append(
                f"robustness column from {self.robustness['folder']}: {judged} of "
                f"{len(self.records)} claims judged ({self.robustness['n_samples']} samples)"
            )
        if self.readme is not None:
            lines.append(f"updated the generated block of {display_path(self.readme)}")
        if self.checked_against is not None:
            shown = display_path(self.checked_against)
            if self.problems:
                lines.append(f"check against {shown}: {len(self.problems)} changes")
                lines += [f"  changed: {p}" for p in self.problems]
            else:
                lines.append(f"check against {shown}: every claim as expected")
            lines += [f"  note: {n}" for n in self.notes]
        lines.append(f"files: {display_path(self.out_dir)}")
        return "\n".join(lines)


# ------------------------------------------------------------------------ reading the studies
def _read_record(studies_dir: Path) -> dict[str, Any]:
    path = studies_dir / RECORD
    try:
        if not path.exists():
            raise FileNotFoundError(path)
        record = json.loads(read_text(path, RECORD, max_bytes=MAX_RECORD_BYTES, error=StorageError))
        if not isinstance(record, dict) or not isinstance(record.get("manifest"), str):
            raise ValueError("not a record of undulate reproduce (no manifest)")
        if not isinstance(record.get("studies"), list):
            raise ValueError("not a record of undulate reproduce (no studies)")
        return record
    except FileNotFoundError:
        raise StorageError(
            f"{display_path(studies_dir)} holds no reproduced studies ({RECORD} is missing); "
            "run `undulate reproduce` (make reproduce) first"
        ) from None
    except (OSError, ValueError) as exc:
        raise StorageError(f"{display_path(path)} cannot be read: {exc}") from None


def read_tables(studies_dir: Path, manifest: Manifest) -> dict[str, Any]:
    """Every sweep study's ``points.parquet`` that exists, by study id."""
    tables = {}
    for study in manifest.studies:
        path = studies_dir / study.id / "points.parquet"
        if study.kind != OPTIMA_RUNS and path.is_file():
            try:
                tables[study.id] = pd.read_parquet(path)
            except Exception as exc:
                raise StorageError(f"{display_path(path)} cannot be read: {exc}") from None
    return tables


def parameter_set(
    studies_dir: Path, manifest: Manifest, overrides: Sequence[str] = ()
) -> dict[str, Any]:
    """Which parameter set the studies used: every value's provenance tag, counted, and the
    values tagged estimated or fitted (a calibrated set has fitted values). Its name is the one
    a ``--set parameter_set=NAME`` of ``overrides`` (the reproduce record's) gave, else told
    from the tags."""
    for study in manifest.studies:
        path = studies_dir / study.id / "sweep.resolved.yaml"
        if study.kind == OPTIMA_RUNS or not path.is_file():
            continue
        sweep = cfg.load_config(get_kind(study.kind).config_model(), path)
        tags = cfg.value_sources(sweep)
        dump = sweep.model_dump(mode="json")
        rows = parameter_rows(sweep, tags)
        counts: dict[str, int] = {}
        for r in rows:
            if r["tag"] and r["tag"] != SETTING:
                counts[r["tag"]] = counts.get(r["tag"], 0) + 1
        notes = sorted(
            {s["provenance"]["note"] for s in dump.get("substrates", []) if s["provenance"]["note"]}
        )
        if counts.get("fitted"):
            name, kind = "calibrated", "calibrated (some values fitted)"
        elif notes and all("paper-estimate" in n for n in notes):
            name, kind = "paper-estimate", "estimated (the shipped defaults)"
        else:
            name, kind = "custom", "user values (see the tags)"
        named = [
            o.partition("=")[2].strip().strip("'\"")
            for o in overrides
            if _set_field(o) == "parameter_set"
        ]
        return {
            "name": named[-1] if named else name,
            "kind": kind,
            "counts": counts,
            "values": rows,
            "notes": notes,
            "from_study": study.id,
        }
    return {"name": "unknown", "kind": "unknown", "counts": {}, "values": [], "notes": []}


def _set_field(override: str) -> str:
    """The field a ``--set FIELD=VALUE`` override names."""
    return override.partition("=")[0].strip()


# ------------------------------------------------------------------------------------ html
def _render_html(context: dict[str, Any]) -> str:
    import jinja2  # lazy: jinja2 only for the report

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("undulate.report", "templates"),
        autoescape=jinja2.select_autoescape(["html", "j2"]),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    return env.get_template(TEMPLATE).render(**context)


# ------------------------------------------------------------------------------------- build
def build_report(
    *,
    studies_dir: str | Path = Path("results") / "paper",
    out_dir: str | Path = Path("results") / "report",
    check: str | Path | None = None,
    update_readme_path: str | Path | None = None,
    write_expected: str | Path | None = None,
    compare: list[str | Path] | None = None,
    evidence: why_mod.Evidence | None = None,
    robustness: str | Path | None = None,
) -> ReportResult:
    """Evaluate the claims on a reproduced folder and write the report; see the module doc.

    ``compare``: other reproduced folders (another parameter set, say), whose verdicts are shown
    beside each claim's; the claims, the check and the README use ``studies_dir`` only.
    ``robustness``: a finished folder of ``undulate robustness`` whose shares are shown beside
    each claim it judged (``not judged`` beside the others), checked before anything is written.
    ``evidence``: what the calibration and reach studies found, shown beside each failing claim
    (default: :func:`undulate.report.why.load_evidence` from their usual folders).

    Everything is written before ``check`` is applied: a failed check raises
    :class:`ClaimsChanged` after the report and the README are up to date.
    """
    studies_dir = Path(studies_dir)
    # the files given as options first: a bad one is refused before anything is read or written
    expected = _read_expected(Path(check)) if check is not None else None
    if update_readme_path is not None:
        check_readme(Path(update_readme_path))
    record = _read_record(studies_dir)
    manifest_path = Path(record["manifest"])
    manifest: Manifest = cfg.load_config(Manifest, manifest_path)
    spec: ClaimsFile = cfg.load_config(ClaimsFile, resolve(manifest_path, manifest.claims))
    robust = (
        robustness_mod.read_robustness(Path(robustness), spec.claims)
        if robustness is not None
        else None
    )
    robust_header = robust["header"] if robust is not None else None
    claim = storage.claim_folder(  # never into a folder of other files: it prunes figures/
        out_dir,
        kind="report",
        what="report folder",
        inputs=[storage.file_input("reproduce record", studies_dir / RECORD)],
    )
    out = claim.folder
    figures_dir = storage.ensure_writable_dir(out / "figures")
    drawn = Drawn(figures_dir)

    tables = read_tables(studies_dir, manifest)
    titles = {s.id: s.title for s in manifest.studies}
    records = claims_mod.evaluate_claims(claims=list(spec.claims), tables=tables)
    for r, c in zip(records, spec.claims):
        r["study_title"] = titles[c.study]
        r["substrate"] = c.substrate
        if robust is not None:  # None: a claim the study did not judge
            r["robustness"] = robust["shares"].get(c.id)
    evidence = evidence if evidence is not None else why_mod.load_evidence()
    for r, c in zip(records, spec.claims):
        r["_why"] = why_mod.explain(r, c.body, evidence)
    compared = [_compared(Path(d), manifest, spec) for d in compare or []]
    for i, r in enumerate(records):
        r["_compare"] = [
            {
                "label": c["label"],
                "ours": c["claims"][i]["ours"],
                "verdict": c["claims"][i]["verdict"],
            }
            for c in compared
        ]
    sections = []
    for study in manifest.studies:
        mine = [r for r in records if r["study"] == study.id]
        figs = section_figures(study, studies_dir, tables, records, figures_dir, drawn)
        sections.append(Section(study.id, study.title, study.about, figs, mine))
    kept = {f.name for sec in sections for f in sec.figures}
    drawn.save(kept)
    for old in figures_dir.glob("*"):  # figures of an earlier report that this one has not
        if old.is_file() and old.suffix in MIME and old.name not in kept:
            old.unlink()
    params = parameter_set(studies_dir, manifest, record.get("overrides", []))
    run = {
        "n_points": sum(s["n_points"] for s in record["studies"]),
        "n_computed": sum(s["n_computed"] for s in record["studies"]),
        "wall_time_s": record.get("wall_time_s"),
        "load": record.get("load_average_start"),
    }
    plain = [{k: v for k, v in r.items() if not k.startswith("_")} for r in records]
    doc: dict[str, Any] = {
        "paper": manifest.paper,
        "parameter_set": {k: params[k] for k in ("name", "kind", "counts", "notes")},
        "summary": claims_mod.summary(plain),
        "claims": plain,
    }
    if robust is not None:
        doc["robustness"] = robust["header"]
    expected_doc = dict(doc)  # --write-expected: the claims, not what this machine's studies say
    doc["why"] = {r["id"]: r["_why"] for r in records if r["_why"]}
    doc["evidence"] = {
        "calibration": str(evidence.fit_path) if evidence.fit_path else None,
        "reach": [str(p) for _, _, p in evidence.reach],
        "problems": evidence.problems,
    }
    if compared:
        doc["compared"] = [
            {
                "label": c["label"],
                "studies": c["studies"],
                "overrides": c["overrides"],
                "parameter_set": c["parameter_set"],
                "summary": claims_mod.summary(c["claims"]),
                "claims": c["claims"],
            }
            for c in compared
        ]
    storage.write_json(out / "claims.json", doc)
    frame = claims_mod.claims_frame(plain)
    storage.write_parquet(
        out / "claims.parquet",
        frame,
        {
            "kind": "claims",
            "paper": manifest.paper,
            "undulate_version": __version__,
            "units": {**storage.column_units(list(frame)), "our_value": "see unit"},
        },
    )
    storage.write_text(
        out / "report.md",
        report_md(manifest.paper, params, run, sections, compared, robust_header),
    )
    context = {
        "compared": compared,
        "robustness": robust_header,
        "robustness_column": robustness_mod.COLUMN,
        "robustness_text": robustness_mod.header_text(robust_header) if robust_header else "",
        "share_text": robustness_mod.share_text,
        "paper": manifest.paper,
        "params": params,
        "run": run,
        "sections": sections,
        "summary": claims_mod.summary(records),
        "counts": claims_mod.summary_sentences(records),
        "basis_legend": BASIS_LEGEND,
        "version": __version__,
        "commit": git_commit() or "unknown",
        "made": now_iso(),
    }
    storage.write_text(out / "index.html", _render_html(context))
    storage.write_json(
        out / "provenance.json",
        {
            "undulate_version": __version__,
            "git_commit": git_commit(),
            "made": now_iso(),
            "studies": str(studies_dir.resolve()),
            "manifest": str(manifest_path),
            "reproduce": record,
        },
    )
    owned = ["claims.json", "claims.parquet", "report.md", "index.html", "provenance.json"]
    claim.finish([*owned, *(figures_dir / name for name in sorted(kept))])  # the last file
    result = ReportResult(out_dir=out, records=plain, robustness=robust_header)
    if update_readme_path is not None:
        path = Path(update_readme_path)
        update_readme(path, readme_block(plain, robust_header))
        result.readme = path
    if write_expected is not None:
        storage.write_json(Path(write_expected), {**expected_doc, **_compared_of(doc)})
    if expected is not None:
        result.problems, result.notes = claims_mod.check_claims(current=plain, expected=expected)
        result.checked_against = Path(check)  # type: ignore[arg-type]
    return result


def _compared_of(doc: dict[str, Any]) -> dict[str, Any]:
    return {"compared": doc["compared"]} if "compared" in doc else {}


def _compared(studies_dir: Path, manifest: Manifest, spec: ClaimsFile) -> dict[str, Any]:
    """The claims of another reproduced folder, for ``--compare``."""
    record = _read_record(studies_dir)
    tables = read_tables(studies_dir, manifest)
    overrides = list(record.get("overrides", []))
    label = studies_dir.name + (f" ({', '.join(overrides)})" if overrides else "")
    params = parameter_set(studies_dir, manifest, overrides)
    return {
        "label": label,
        "studies": str(studies_dir.resolve()),
        "overrides": overrides,
        "parameter_set": {k: params[k] for k in ("name", "kind", "counts", "notes")},
        "claims": (found := claims_mod.evaluate_claims(claims=list(spec.claims), tables=tables)),
        "counts": claims_mod.summary_sentences(found),
    }


def _read_expected(path: Path) -> list[dict[str, Any]]:
    return claims_mod.read_expected(path)
