"""Why a claim fails: what the calibration (``make calibrate``) and the reach scan (``make
reach``) found about it, read from their own outputs.

A claim about a body of the paper on a substrate (the grid optimum, the best uniform body, the
speed or gain of the paper's optimum) is the ordering that the targets file
``configs/targets/paper_fig10.yaml`` names ``"<substrate> grid optimum"`` or ``"<substrate>
best uniform"``. For it:

- the calibration's ``fit.json`` (``results/make/calibrate/`` when present, else the shipped
  ``configs/parameter_sets/paper-calibrated/fit.json``) says how many of the ordering's pairs
  hold with the fitted values, the rank of the paper's body and its closest challenger;
- each reach scan's ``reach.parquet`` (``results/make/reach/<name>/``) says at how many points
  of its box of parameters the ordering holds, the best rank the paper's body reaches there,
  and which parameter sets the fastest body (the mechanism the scan points to).

When a study's outputs are absent the text says which ``make`` target makes them. A claim that
no study examines says so.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from undulate import config as cfg
from undulate.calibration.targets import OrderObservation, load_targets
from undulate.errors import UndulateError
from undulate.paths import display_path

CALIBRATION_DIRS = (
    Path("results") / "make" / "calibrate",
    cfg.CONFIG_ROOT / "parameter_sets" / "paper-calibrated",
)
REACH_DIR = Path("results") / "make" / "reach"
TARGETS = cfg.CONFIG_ROOT / "targets" / "paper_fig10.yaml"  # what make calibrate/reach order
HOW_CALIBRATE = "`make calibrate` (about 70 minutes on 2 cores) fits the friction plateaus"
HOW_REACH = (
    "`make reach` (12,500 runs, about 20 minutes on 2 cores) ranks the paper's orderings over "
    "a box of both friction plateaus"
)
# the claims whose verdict rests on one ordering of the targets file
GRID_TESTS = {"optimum", "speed", "factor", "gain_positive"}


@dataclass
class Evidence:
    """The outputs of the calibration and of the reach scans that exist."""

    orders: dict[str, str] = field(default_factory=dict)  # ordering label -> its faster body
    fit: dict[str, Any] | None = None  # the best alternative of fit.json
    fit_path: Path | None = None
    reach: list[tuple[str, Any, Path]] = field(default_factory=list)  # (name, table, path)
    problems: list[str] = field(default_factory=list)  # outputs present but unreadable


def load_evidence(
    *,
    calibration_dirs: tuple[Path, ...] | list[Path] = CALIBRATION_DIRS,
    reach_dir: Path | None = REACH_DIR,
    targets: Path = TARGETS,
) -> Evidence:
    """The orderings of ``targets``, the first ``fit.json`` of ``calibration_dirs`` and every
    ``reach.parquet`` under ``reach_dir`` (one folder per scan). Unreadable files are noted,
    never fatal."""
    ev = Evidence()
    try:
        spec, _ = load_targets(targets)
        ev.orders = {
            o.label: cfg.body_label(list(o.faster))
            for o in spec.observations
            if isinstance(o, OrderObservation) and o.label
        }
    except UndulateError as exc:
        ev.problems.append(f"{display_path(targets)} cannot be read ({exc})")
    for folder in calibration_dirs:
        path = Path(folder) / "fit.json"
        if not path.is_file():
            continue
        try:
            doc = json.loads(path.read_text())
            ev.fit = doc["alternatives"][int(doc.get("best", 0))]
            ev.fit_path = path
        except (OSError, ValueError, KeyError, IndexError, TypeError) as exc:
            ev.problems.append(f"{display_path(path)} cannot be read ({exc})")
            continue
        break
    if reach_dir is not None and Path(reach_dir).is_dir():
        for path in sorted(Path(reach_dir).glob("*/reach.parquet")):
            try:
                ev.reach.append((path.parent.name, pd.read_parquet(path), path))
            except Exception as exc:
                ev.problems.append(f"{display_path(path)} cannot be read ({exc})")
    return ev


def observation_of(record: dict[str, Any], body: list[int] | None) -> str | None:
    """The label of the targets' ordering that a claim rests on, or None."""
    substrate = record.get("substrate")
    if not substrate:
        return None
    if record["test"] == "best_uniform":
        return f"{substrate} best uniform"
    if record["test"] in GRID_TESTS:
        return f"{substrate} grid optimum"
    return None


def _orders(fit: dict[str, Any], label: str) -> list[dict[str, Any]]:
    return [
        t
        for t in fit.get("terms", [])
        if t.get("kind") == "order" and str(t.get("label", "")).split(": ", 1)[0] == label
    ]


def _pair(term: dict[str, Any]) -> tuple[str, str]:
    faster, _, other = str(term["label"]).split(": ", 1)[1].partition(" > ")
    return faster, other


def _from_fit(fit: dict[str, Any], path: Path, label: str) -> str | None:
    terms = _orders(fit, label)
    if not terms:
        return None
    faster, _ = _pair(terms[0])
    preds = [float(t.get("predicted", math.nan)) for t in terms]
    held = [math.isfinite(p) and p >= float(t.get("margin", 0.0)) for t, p in zip(terms, preds)]
    worst = min(range(len(terms)), key=lambda k: preds[k] if math.isfinite(preds[k]) else -1e300)
    _, other = _pair(terms[worst])
    gap = preds[worst]
    relative = terms[worst].get("unit") == "fraction"
    if relative:
        closeness = f"{100 * abs(gap):.1f} % {'faster' if gap < 0 else 'slower'}"
    else:
        closeness = f"{abs(gap):.2f} mm/s {'faster' if gap < 0 else 'slower'}"
    rank = 1 + sum(not h for h in held)
    fitted = ", ".join(
        f"{p['name']} {p['estimate']:.3g}"
        for p in fit.get("parameters", [])
        if p.get("substrate") in (None, label.split(" ")[0]) and "estimate" in p
    )
    verdict = "holds" if all(held) else f"does not hold: {faster} ranks {rank}"
    return (
        f"Calibration ({display_path(path)}: friction plateaus, damping and waveform fitted to "
        f"figure 10): with the fitted values ({fitted}) {faster} beats {sum(held)} of the "
        f"{len(terms)} bodies it is ordered against, so the ordering {verdict}; its closest "
        f"challenger {other} is {closeness}."
    )


def _mechanism(table: Any, params: list[str]) -> str:
    """Which scanned parameter decides the fastest body: the one along which the most common
    fastest body changes most often, with that body at each of its levels."""
    best, best_changes = "", -1
    for p in params:
        modes = table.groupby(p, sort=True)["fastest"].agg(lambda s: s.value_counts().index[0])
        changes = int((modes != modes.shift()).sum()) - 1
        if changes > best_changes:
            best_changes = changes
            best = f"{_short(p)}: " + ", ".join(f"{k:.3g} {v}" for k, v in modes.items())
    if not best or best_changes <= 0:
        return ""
    return f" The fastest body there is set mostly by {best}."


def _short(path: str) -> str:
    return ".".join(path.split(".")[-2:])


def _from_reach(name: str, table: Any, path: Path, label: str) -> str | None:
    if "observation" not in table or not len(table):
        return None
    rows = table[table["observation"] == label]
    if not len(rows):
        return None
    params = [c for c in table.columns if "." in c]
    n_hold = int(rows["holds"].sum())
    best = rows.sort_values(["rank", "gap_mm_s"]).iloc[0]
    at = ", ".join(f"{_short(p)} {best[p]:.3g}" for p in params)
    where = (
        f"holds at {n_hold} of {len(rows)} points"
        if n_hold
        else f"holds at none of its {len(rows)} points; best rank {best['rank']:.0f} of "
        f"{best['n_bodies']:.0f} (at {at}, where {best['fastest']} is fastest)"
    )
    return (
        f"Reach scan `{name}` ({display_path(path)}): over its box of "
        f"{', '.join(_short(p) for p in params)} the ordering {where}." + _mechanism(rows, params)
    )


def _held_out(evidence: Evidence, claim_id: str) -> str | None:
    """What the calibration's held-out judgement (``calibrate --held-out``) found about a
    claim its targets do not encode, or None if it did not judge it."""
    if evidence.fit is None or evidence.fit_path is None:
        return None
    held = evidence.fit.get("held_out") or {}
    change = next((c for c in held.get("claims", []) if c.get("claim") == claim_id), None)
    if change is None:
        return None
    before, after = change.get("before"), change.get("after")
    if change.get("lost"):
        what = "loses it"
    elif change.get("gained"):
        what = "gains it"
    elif before == after:
        what = f"leaves it as it was ({after})"
    else:
        what = "does not make it hold"
    return (
        f"The calibration ({display_path(evidence.fit_path)}) holds this claim out of its "
        f"targets and {what}: it {before} at the initial values (ours "
        f"{change.get('ours_before')}) and {after} at the fit (ours "
        f"{change.get('ours_after')}); docs/parameters.md §8 lists the estimated values it "
        "depends on."
    )


def explain(record: dict[str, Any], body: list[int] | None, evidence: Evidence) -> list[str]:
    """What the studies found about one failing claim, in sentences (empty: it does not fail).

    ``body``: the claim's body of the paper (None: the claim is about the optimum or the best
    uniform body of its substrate)."""
    if record.get("verdict") != "fails":
        return []
    label = observation_of(record, body)
    faster = evidence.orders.get(label or "")
    shown = cfg.body_label(body) if body else None
    if faster is None or (shown is not None and shown != faster):
        held = _held_out(evidence, str(record.get("id", "")))
        if held:
            return [held]
        return [
            "No study of undulate examines this claim (make calibrate and make reach order the "
            "figure-10 optima and best uniform bodies only); docs/parameters.md §8 lists the "
            "estimated values it depends on."
        ]
    out = [f'It rests on the ordering "{label}" ({faster} the fastest) of the targets file.']
    found = None
    if evidence.fit is not None and evidence.fit_path is not None:
        found = _from_fit(evidence.fit, evidence.fit_path, label or "")
    out.append(found or f"No calibration output orders it: {HOW_CALIBRATE} to figure 10.")
    reached = [
        r
        for name, table, path in evidence.reach
        if (r := _from_reach(name, table, path, label or "")) is not None
    ]
    out += reached or [
        f"No reach scan of it in {display_path(REACH_DIR)}: {HOW_REACH} (make reach)."
    ]
    return out
