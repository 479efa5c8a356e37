"""The figures of ``undulate report``: those a study wrote (copied into the report's
``figures/``, the snapshots and animations of the optimum runs too) and the report's own
(drawn with :mod:`undulate.plots.report`, redrawn only when what they show changed).
"""

from __future__ import annotations

import base64
import filecmp
import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from undulate import config as cfg
from undulate import storage
from undulate.plots import report as plots  # matplotlib itself only when one is drawn
from undulate.report.reproduce import ANIMATION, SNAPSHOTS
from undulate.report.spec import OPTIMA_RUNS

MIME = {".png": "image/png", ".gif": "image/gif"}
WIDE_PX = 1200  # a figure wider than this gets the page's whole width (and can be enlarged)


@dataclass
class Figure:
    path: Path  # in the report's figures/ folder
    caption: str

    @property
    def name(self) -> str:
        return self.path.name

    @property
    def width_px(self) -> int:
        """The image's natural width in pixels, from its header (PNG, GIF); 0 if unknown."""
        head = self.path.read_bytes()[:32]
        if head[:8] == b"\x89PNG\r\n\x1a\n":
            return int.from_bytes(head[16:20], "big")
        if head[:3] == b"GIF":
            return int.from_bytes(head[6:8], "little")
        return 0

    @property
    def wide(self) -> bool:
        """Wider than two figures side by side can show legibly: it gets a row of its own."""
        return self.width_px > WIDE_PX

    def data_uri(self) -> str:
        data = base64.b64encode(self.path.read_bytes()).decode("ascii")
        return f"data:{MIME[self.path.suffix]};base64,{data}"


@dataclass
class Section:
    """One section of the report: a study's title, what it is about, its figures and claims."""

    id: str
    title: str
    about: str
    figures: list[Figure] = field(default_factory=list)
    claims: list[dict[str, Any]] = field(default_factory=list)


def _copy(src: Path, figures_dir: Path, name: str) -> Path:
    dst = figures_dir / name
    if dst.is_file() and filecmp.cmp(src, dst, shallow=False):
        return dst
    with storage.atomic_path(dst) as tmp:
        shutil.copyfile(src, tmp)
    return dst


def _sweep_figures(study_dir: Path, study_id: str, figures_dir: Path) -> list[Figure]:
    """The figures a sweep wrote (its table's metadata lists them), the rankings left out."""
    try:
        names = storage.read_parquet_metadata(study_dir / "points.parquet").get("figures", [])
    except Exception:
        return []
    out = []
    for name in names:
        src = study_dir / name
        if name.startswith("ranking_") or not src.is_file():
            continue
        caption = name.removesuffix(".png").replace("_", " ")
        out.append(Figure(_copy(src, figures_dir, f"{study_id}_{name}"), caption))
    return out


class Drawn:
    """The report's own figures, redrawn only when what they show changed: each one's key is
    the checksum of its inputs, kept in ``figures/.keys.json``."""

    VERSION = 1  # raise when a drawing changes

    def __init__(self, figures_dir: Path) -> None:
        self.file = figures_dir / ".keys.json"
        try:
            self.keys = json.loads(self.file.read_text())
        except (OSError, ValueError):
            self.keys = {}

    def get(self, path: Path, inputs: Any, draw: Any) -> Path:
        key = storage.content_sha256({"version": self.VERSION, "inputs": inputs})
        if self.keys.get(path.name) != key or not path.is_file():
            draw()
            self.keys[path.name] = key
        return path

    def save(self, kept: set[str]) -> None:
        storage.write_json(self.file, {k: v for k, v in self.keys.items() if k in kept})


def _shown(table: Any) -> list[dict[str, Any]]:
    cols = ["substrate", "combination", "status", "speed_mm_s"]
    return table[cols].to_dict(orient="records")


def section_figures(
    study: Any,
    studies_dir: Path,
    tables: dict[str, Any],
    records: list[dict[str, Any]],
    figures_dir: Path,
    drawn: Drawn,
) -> list[Figure]:
    study_dir = studies_dir / study.id
    mine = [r for r in records if r["study"] == study.id]
    if study.kind == OPTIMA_RUNS:
        figs = []
        for run in (
            sorted(p for p in study_dir.iterdir() if p.is_dir()) if study_dir.is_dir() else []
        ):
            speed = _run_speed(run)
            for name, what in ((SNAPSHOTS, "centreline snapshots"), (ANIMATION, "animation")):
                if (run / name).is_file():
                    dst = _copy(run / name, figures_dir, f"{study.id}_{run.name}_{name}")
                    figs.append(Figure(dst, f"{run.name}, optimum {speed}: {what}"))
        return figs
    table = tables.get(study.id)
    if table is None:
        return []
    figs = _sweep_figures(study_dir, study.id, figures_dir) if study.figures else []
    if figs:
        return figs
    if table["omega_rad_s"].nunique() != 1:
        return []
    tests = {r["test"] for r in mine}
    path = figures_dir / f"{study.id}.png"
    if "false_law" in tests:
        ref = next(r for r in mine if r["test"] == "false_law")
        against = ref["rows"][0] if ref["rows"] else ""
        reference = _combination_of(table, against) or "(3,5,4)"
        drawn.get(
            path, [_shown(table), reference], lambda: plots.plot_false_law(table, path, reference)
        )
        return [Figure(path, "speeds, fastest first")]
    factor = [r for r in mine if r["test"] == "factor" and r["our_value"] is not None]
    if factor:
        labels = [_label_of(r, table) for r in factor]
        ours = [r["our_value"] for r in factor]
        paper = [r["paper_value"] for r in factor]
        title = "Our simulated speeds against the robot's (table 1)"
        drawn.get(
            path,
            [labels, ours, paper, title],
            lambda: plots.plot_against_paper(labels, ours, paper, path, title),
        )
        return [Figure(path, "our speeds beside the robot's")]
    if "best_uniform" in tests:
        marked = {s: _paper_bodies(r) for s, r in _by_substrate(mine).items()}
        drawn.get(
            path, [_shown(table), marked], lambda: plots.plot_uniform_bars(table, path, marked)
        )
        return [Figure(path, "speeds of the bodies on each substrate")]
    return []


def _by_substrate(records: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    return {
        r["substrate"]: r for r in records if r["test"] == "best_uniform" and r.get("substrate")
    }


def _paper_bodies(record: dict[str, Any]) -> list[str]:
    return [p.strip() for p in record["paper"].replace(" or ", "|").split("|")]


def _combination_of(table: Any, row_ref: str) -> str | None:
    try:
        point = int(row_ref.split("/")[1])
    except (IndexError, ValueError):
        return None
    rows = table[table["point"] == point]
    return str(rows["combination"].iloc[0]) if len(rows) else None


def _label_of(record: dict[str, Any], table: Any) -> str:
    body = _combination_of(table, record["rows"][0]) if record["rows"] else ""
    return f"{record.get('substrate', '')} {body}".strip()


def _run_speed(run: Path) -> str:
    try:
        summary = json.loads((run / "summary.json").read_text())
        config = cfg.read_yaml(run / "config.resolved.yaml")
        labels = [j.get("label") for j in config["joints"]]
        body = cfg.body_label(labels)
        return f"{body} {summary['metrics']['speed_mm_s']:.2f} mm/s"
    except Exception:
        return "?"
