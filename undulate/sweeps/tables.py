"""The tables of a sweep: one row per point in grid order, its columns and their order, how
materials and bodies are named and identified (by content, never by labels), and which
statuses the summaries use."""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from undulate import config as cfg
from undulate.metrics import metric_columns

if TYPE_CHECKING:
    from undulate.sweeps.grid import Point

TIMING_COLUMNS = (
    "wall_time_s",
    "integration_wall_s",
)  # measured: left out of comparisons and hashes
# Statuses a summary, a peak table or a rank uses: converged points only, unless asked.
USED_DEFAULT = ("ok",)
USED_WITH_UNCONVERGED = ("ok", "not_converged")
NOT_CONVERGED_WHY = (
    "the estimated remaining error of their window speed is over the budget "
    "(protocol.steady_rtol, protocol.steady_atol_mm_s); allow more periods (protocol."
    "max_periods and max_time_s; with stop: fixed, protocol.n_periods) or pass "
    "--include-unconverged to use them anyway"
)


def used_statuses(include_unconverged: bool) -> tuple[str, ...]:
    """The statuses a summary, peak table, rank or 'best' uses."""
    return USED_WITH_UNCONVERGED if include_unconverged else USED_DEFAULT


def fastest_used(points: pd.DataFrame, used: tuple[str, ...]) -> pd.DataFrame:
    """The rows of ``points`` whose status is in ``used``, fastest first (ties by point)."""
    valid = points[points["status"].isin(used)]
    return valid.sort_values(["speed_mm_s", "point"], ascending=[False, True])


def point_counts(points: pd.DataFrame, valid: pd.DataFrame) -> dict[str, int]:
    """A summary row's counts: points, by status, and those used (``valid``)."""
    return {
        "n_points": len(points),
        "n_ok": int((points["status"] == "ok").sum()),
        "n_not_converged": int((points["status"] == "not_converged").sum()),
        "n_failed": int((points["status"] == "failed").sum()),
        "n_used": len(valid),
    }


def _content_hash(doc: Any) -> str:
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def material_hash(material: cfg.Material) -> str:
    """Content hash of a resolved material: every field, so another damping is another hash."""
    return cfg.config_hash(material)


def body_hash(pt: Point) -> str:
    """The identity of a point's body: its geometry and every joint's material, by content
    (never by labels or names), so two bodies that differ in any value never share a curve."""
    return _content_hash({"body": pt.experiment["body"], "joints": pt.experiment["joints"]})


SHORT_HASH = 8  # hex digits of a material's hash in its display name


@dataclass(frozen=True)
class MaterialNames:
    """How a sweep shows its materials: a name per material hash, unique within the sweep.

    Materials that share a name but differ in any value are shown as ``name#<hash prefix>``;
    a label stands for a material in combination names only while it names one material.
    """

    display: dict[str, str]  # material hash -> display name
    label_unique: dict[int, bool]  # label -> does it name a single material in this sweep?

    @classmethod
    def of(cls, points: list[Point]) -> MaterialNames:
        by_hash: dict[str, cfg.Material] = {}
        for pt in points:
            for mat in pt.materials:
                by_hash.setdefault(material_hash(mat), mat)
        names: dict[str, set[str]] = {}
        labels: dict[int, set[str]] = {}
        for h, mat in by_hash.items():
            names.setdefault(mat.name, set()).add(h)
            if mat.label is not None:
                labels.setdefault(mat.label, set()).add(h)
        display = {
            h: mat.name if len(names[mat.name]) == 1 else f"{mat.name}#{h[:SHORT_HASH]}"
            for h, mat in by_hash.items()
        }
        return cls(display=display, label_unique={k: len(v) == 1 for k, v in labels.items()})

    def part(self, mat: cfg.Material) -> str:
        if mat.label is not None and self.label_unique[mat.label]:
            return str(mat.label)
        return self.display[material_hash(mat)]


def _material_columns(pt: Point, names: MaterialNames) -> dict[str, Any]:
    cols: dict[str, Any] = {}
    for j, mat in enumerate(pt.materials, start=1):
        h = material_hash(mat)
        cols[f"k{j}_label"] = mat.label
        cols[f"k{j}_material"] = names.display[h]
        cols[f"k{j}_stiffness_N_m_per_rad"] = mat.stiffness_N_m_per_rad
        cols[f"k{j}_damping_N_m_s_per_rad"] = mat.damping_N_m_s_per_rad
        cols[f"k{j}_material_hash"] = h
    return cols


def combination_name(pt: Point, names: MaterialNames | None = None) -> str:
    """``(3,5,4)`` from labels; a material's display name where it has no label or where its
    label stands for more than one material in the sweep, so different bodies never share one."""
    names = names or MaterialNames.of([pt])
    return cfg.body_label(names.part(m) for m in pt.materials)


JOINT_COLUMN = re.compile(
    r"k\d+_(label|material|stiffness_N_m_per_rad|damping_N_m_s_per_rad|material_hash)"
)


def build_table(
    points: list[Point],
    rows: dict[str, dict[str, Any]],
    sweep_hash: str,
    include_unconverged: bool = False,
) -> pd.DataFrame:
    """One row per point in grid order; failed points keep their row with NaN metrics.

    ``rank`` orders the points of one substrate and drive frequency by speed, among converged
    points only (``include_unconverged`` ranks ``not_converged`` points too); others get none.
    """
    names = MaterialNames.of(points)
    records = []
    for pt in points:
        row = rows[pt.run_key]
        records.append(
            {
                "point": pt.index,
                "substrate": pt.substrate,
                "combination": combination_name(pt, names),
                "body_hash": body_hash(pt),
                **_material_columns(pt, names),
                "omega_rad_s": pt.omega_rad_s,
                **pt.coords,
                **row,
                "config_hash": pt.key,
                "sweep_hash": sweep_hash,
            }
        )
    frame = pd.DataFrame.from_records(records)
    n_joints = len(points[0].materials) if points else 0
    for j in range(1, n_joints + 1):
        frame[f"k{j}_label"] = frame[f"k{j}_label"].astype("Int64")
    frame["n_rhs_evals"] = frame["n_rhs_evals"].astype("Int64")
    if "speed_mm_s" not in frame:  # every point failed
        frame["speed_mm_s"] = np.nan
    frame["speed_mm_s"] = frame["speed_mm_s"].astype(float)
    ranked = frame["status"].isin(used_statuses(include_unconverged))
    frame["rank"] = (
        frame["speed_mm_s"]
        .where(ranked)
        .groupby([frame["substrate"], frame["omega_rad_s"]])
        .rank(ascending=False, method="min")
        .astype("Int64")
    )
    first = [
        "point",
        "substrate",
        "combination",
        "omega_rad_s",
        "status",
        "message",
        "speed_mm_s",
        "rank",
    ]
    fields = list(points[0].coords) if points else []  # a grid over config fields
    grid = ["body_hash", *fields] + [c for c in frame.columns if JOINT_COLUMN.fullmatch(c)]

    metrics = [c for c in metric_columns(n_joints + 2) if c in frame.columns and c not in first]
    order = first + grid + metrics
    return frame[order + [c for c in frame.columns if c not in order]]


def n_joints_of(table: pd.DataFrame) -> int:
    return sum(1 for c in table.columns if re.fullmatch(r"k\d+_stiffness_N_m_per_rad", c))


def shared_names(table: pd.DataFrame) -> dict[str, list[str]]:
    """Material names that stand for more than one material in the table: name -> the display
    names (``name#<hash prefix>``) that keep them apart."""
    pairs: set[tuple[str, str]] = set()
    for j in range(1, n_joints_of(table) + 1):
        if f"k{j}_material_hash" not in table or f"k{j}_material" not in table:
            return {}
        for shown, h in zip(table[f"k{j}_material"], table[f"k{j}_material_hash"]):
            pairs.add((shown, h))
    out: dict[str, list[str]] = {}
    for shown, h in sorted(pairs):
        suffix = f"#{h[:SHORT_HASH]}"
        if shown.endswith(suffix):
            out.setdefault(shown.removesuffix(suffix), []).append(shown)
    return out


def shared_names_note(table: pd.DataFrame) -> str:
    shared = shared_names(table)
    return "; ".join(
        f"{len(shown)} different materials are named {name!r}: {', '.join(shown)}"
        for name, shown in shared.items()
    )


def comparable(table: pd.DataFrame) -> pd.DataFrame:
    """The table without measured timings: what 'identical tables' compares."""
    return table.drop(columns=[c for c in TIMING_COLUMNS if c in table.columns])
