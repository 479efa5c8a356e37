"""The tables of a sweep: one row per point in grid order, its columns and their order, how
materials and bodies are named and identified (by content, never by labels), and which
runs an ordering uses: every finished run, with the bound of its speed's remaining error."""

from __future__ import annotations

import hashlib
import json
import math
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from undulate import config as cfg
from undulate.metrics import FOLDED_MESSAGE, metric_columns

if TYPE_CHECKING:
    from undulate.sweeps.grid import Point

TIMING_COLUMNS = (
    "wall_time_s",
    "integration_wall_s",
)  # measured: left out of comparisons and hashes
# The one rule for which runs an ordering (a rank, a summary's optimum, a peak, a claim) uses:
# every finished run, each with the bound of its speed's remaining error. failed and
# metric_error runs have no speed and never take part.
USED = ("ok", "not_converged")
BOUND_COLUMN = "error_bound_mm_s"
ORDERING_RULE = "finished-runs-with-error-bounds"  # in a table's metadata: the rule it was made by
UNSETTLED_NOTE = (
    "their window speed is not inside the budget (protocol.steady_rtol, "
    "protocol.steady_atol_mm_s): they are ranked by their speed and decide an ordering only "
    "where they are further from their rivals than their estimated remaining error "
    "(steady_error_mm_s); allow more periods (protocol.max_periods and max_time_s; with "
    "stop: fixed, protocol.n_periods) to settle them"
)


def error_bound_mm_s(points: pd.DataFrame) -> pd.Series:
    """Per row, how far its speed may be from its steady value [mm/s]: an ``ok`` run its
    recorded ``steady_error_mm_s`` (inside the budget), a ``not_converged`` one its recorded
    error, infinite when it has none (no estimate); in a table from before the column, 0 and
    infinite. NaN for runs that take no part (``failed``, ``metric_error``)."""
    status = points["status"]
    if "steady_error_mm_s" in points:
        err = pd.to_numeric(points["steady_error_mm_s"], errors="coerce").astype(float).abs()
    else:
        err = pd.Series(np.nan, index=points.index)
    bound = pd.Series(np.nan, index=points.index, dtype=float)
    ok, nc = status == "ok", status == "not_converged"
    bound[ok] = err[ok].fillna(0.0)
    bound[nc] = err[nc].fillna(np.inf)
    return bound


def used_runs(points: pd.DataFrame) -> pd.DataFrame:
    """The rows of ``points`` an ordering uses (:data:`USED`), fastest first (ties by point),
    with their bound in :data:`BOUND_COLUMN`."""
    used = points[points["status"].isin(USED)]
    used = used.assign(**{BOUND_COLUMN: error_bound_mm_s(used)})
    return used.sort_values(["speed_mm_s", "point"], ascending=[False, True])


def speed_range(rows: pd.DataFrame) -> tuple[float, float]:
    """The lowest and highest value the fastest steady speed of ``rows`` (used runs with their
    bounds) may have [mm/s]: ``(max(v - e), max(v + e))``; ``(-inf, -inf)`` for no rows."""
    if not len(rows):
        return -math.inf, -math.inf
    v, e = rows["speed_mm_s"].to_numpy(float), rows[BOUND_COLUMN].to_numpy(float)
    return float(np.max(v - e)), float(np.max(v + e))


def faster(fast: pd.DataFrame, slow: pd.DataFrame) -> tuple[bool | None, pd.DataFrame]:
    """Is the fastest of ``fast`` faster than the fastest of ``slow``, for every steady speed
    inside the runs' bounds (True), for none (False), or for some only (None)? Also the rows
    of ``slow`` that may be as fast as the fastest of ``fast`` (they keep the ordering from
    being decided), fastest first. Both are :func:`used_runs` rows."""
    lo_fast, hi_fast = speed_range(fast)
    lo_slow, hi_slow = speed_range(slow)
    rivals = slow[slow["speed_mm_s"] + slow[BOUND_COLUMN] >= lo_fast]
    if lo_fast > hi_slow:
        return True, rivals
    if hi_fast <= lo_slow:
        return False, rivals
    return None, rivals


@dataclass(frozen=True)
class Lead:
    """Whether the fastest of some used runs is decided: faster than every other by more than
    the two error bounds; ``rival`` the fastest other run that may be as fast (None if
    decided)."""

    decided: bool
    rival: pd.Series | None


def lead(used: pd.DataFrame) -> Lead:
    """:class:`Lead` of the first row of ``used`` (:func:`used_runs`, fastest first) over
    the others; decided for a single run, undecided for none."""
    if len(used) < 2:
        return Lead(len(used) == 1, None)
    holds, rivals = faster(used.iloc[:1], used.iloc[1:])
    return Lead(bool(holds), None if holds else rivals.iloc[0])


# What `undulate reach` and the servo comparison still use (converged runs, or all finished ones
# when asked); every sweep table, summary and claim uses USED with the bounds.
USED_DEFAULT = ("ok",)
USED_WITH_UNCONVERGED = USED


def is_folded(message: object) -> bool:
    """Does a row's ``message`` say its body folded (a joint bent past ``body.max_bend_rad``:
    outside the model, no error bound; docs/model.md §8)? The one test of it on a table."""
    return isinstance(message, str) and message.startswith(FOLDED_MESSAGE)


def n_folded(points: pd.DataFrame) -> int:
    """The ``not_converged`` rows whose body folded (:func:`is_folded`)."""
    if "message" not in points:
        return 0
    nc = points[points["status"] == "not_converged"]
    return sum(is_folded(m) for m in nc["message"])


def used_statuses(include_unconverged: bool) -> tuple[str, ...]:
    """The statuses ``undulate reach`` uses (``--include-unconverged`` adds not_converged)."""
    return USED_WITH_UNCONVERGED if include_unconverged else USED_DEFAULT


def point_counts(points: pd.DataFrame, valid: pd.DataFrame) -> dict[str, int]:
    """A summary row's counts: points, by status, those used (``valid``) and the unsettled
    (``not_converged``) runs among them."""
    return {
        "n_points": len(points),
        "n_ok": int((points["status"] == "ok").sum()),
        "n_not_converged": int((points["status"] == "not_converged").sum()),
        "n_failed": int((points["status"] == "failed").sum()),
        "n_used": len(valid),
        "n_unsettled_used": int((valid["status"] == "not_converged").sum()),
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
) -> pd.DataFrame:
    """One row per point in grid order; failed points keep their row with NaN metrics.

    ``rank`` orders the finished points (:data:`USED`) of one substrate and drive frequency by
    speed; failed ones get none. A rank is only as sure as the points' error bounds
    (``steady_error_mm_s``): the summaries say which leads are decided.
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
    ranked = frame["status"].isin(USED)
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
