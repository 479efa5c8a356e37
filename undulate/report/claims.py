"""The paper's claims, evaluated on our study tables, and the regression check on them.

Each claim of ``claims.yaml`` names a study (its ``points.parquet``), a ``test`` and the
published value. A test computes our value from the study's converged points (``status ==
"ok"``; a claim whose rows are missing or did not converge is ``no data``, never a pass) and says
whether the claim holds. The tests are in :mod:`undulate.report.claim_tests`.

``undulate report --check EXPECTED.json`` compares a new evaluation with a stored one
(:func:`check_claims`): a claim that held and now does not, a categorical result that changed,
or a number that moved by more than its check tolerance is a problem.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from undulate.report.claim_tests import EPS, TESTS, no_data
from undulate.report.spec import Claim

if TYPE_CHECKING:
    import pandas as pd

# how far our number may move before --check calls it changed: (kind, default)
CHECK_DEFAULTS: dict[str, tuple[str, float]] = {
    "optimum": ("absolute", 0.0),
    "speed": ("relative", 0.01),
    "factor": ("relative", 0.01),
    "gain_positive": ("absolute", 1.0),
    "law_top": ("absolute", 0.0),
    "best_uniform": ("absolute", 0.0),
    "false_law": ("absolute", 0.0),
    "frequency_spread": ("absolute", 0.01),
    "frequency_range": ("absolute", 0.01),
    "peak_height_spread": ("absolute", 0.01),
    "band_wider": ("absolute", 0.01),
}
CATEGORICAL = {"optimum", "best_uniform"}  # ``ours`` is a body: it must not change either
UNITS = {
    "optimum": "rank",
    "speed": "mm/s",
    "factor": "mm/s",
    "gain_positive": "%",
    "law_top": "count",
    "best_uniform": "label",
    "false_law": "count",
    "frequency_spread": "rad/s",
    "frequency_range": "rad/s",
    "peak_height_spread": "1",
    "band_wider": "rad/s",
}


def tolerance_text(claim: Claim) -> str:
    t = claim.tolerance
    return {
        "speed": f"within ±{100 * (t or 0):.0f} %",
        "factor": f"within a factor of {t:g}" if t else "",
        "frequency_spread": f"spread <= {t:g} rad/s" if t is not None else "",
        "frequency_range": f"span > {t:g} rad/s" if t is not None else "",
        "peak_height_spread": f"difference > {100 * (t or 0):.0f} %",
        "band_wider": f"band at >= {t:g} x top speed" if t is not None else "",
        "law_top": f"all of the top {claim.top or 5}",
        "optimum": "exact",
        "best_uniform": "label in " + ", ".join(str(a) for a in claim.accepted or []),
        "gain_positive": "gain > 0",
        "false_law": "all slower",
    }[claim.test]


def verdict(holds: bool | None) -> str:
    return "no data" if holds is None else ("holds" if holds else "fails")


def evaluate_claims(
    *, claims: list[Claim], tables: dict[str, pd.DataFrame]
) -> list[dict[str, Any]]:
    """Every claim on the study tables (``study id -> points.parquet``), as JSON-ready records
    in the order of ``claims``."""
    out = []
    for claim in claims:
        table = tables.get(claim.study)
        if table is None or not len(table):
            outcome = no_data(f"study {claim.study} has no table")
        else:
            outcome = TESTS[claim.test](claim, claim.study, table)
        rows = list(dict.fromkeys(outcome.rows))  # each row once, in order
        kind, default = CHECK_DEFAULTS[claim.test]
        check = claim.check_tolerance if claim.check_tolerance is not None else default
        out.append(
            {
                "id": claim.id,
                "study": claim.study,
                "source": claim.source,
                "statement": claim.statement,
                "test": claim.test,
                "paper": claim.paper,
                "paper_value": claim.paper_value,
                "ours": outcome.ours,
                "our_value": None if math.isnan(outcome.our_value) else outcome.our_value,
                "unit": UNITS[claim.test],
                "tolerance": claim.tolerance,
                "tolerance_text": tolerance_text(claim),
                "check_tolerance": check,
                "check_tolerance_kind": kind,
                "holds": outcome.holds,
                "verdict": verdict(outcome.holds),
                "basis": claim.basis,
                "detail": outcome.detail,
                "note": claim.note,
                "rows": [f"{s}/{p}" for s, p, _ in rows],
                "config_hashes": [h for _, _, h in rows],
            }
        )
    return out


def claims_frame(records: list[dict[str, Any]]) -> pd.DataFrame:
    """The claims as a table (``claims.parquet``): one row per claim; ``rows`` lists the
    ``study/point`` rows it was computed from, ``config_hashes`` their point hashes."""
    import pandas as pd

    frame = pd.DataFrame.from_records(records)
    frame = frame.rename(columns={"id": "claim"})
    frame["holds"] = frame["holds"].astype("boolean")
    for col in ("paper_value", "our_value", "tolerance", "check_tolerance"):
        frame[col] = pd.to_numeric(frame[col], errors="coerce").astype(float)
    return frame


def summary(records: list[dict[str, Any]]) -> dict[str, int]:
    return {
        "n_claims": len(records),
        "n_hold": sum(r["holds"] is True for r in records),
        "n_fail": sum(r["holds"] is False for r in records),
        "n_no_data": sum(r["holds"] is None for r in records),
    }


def check_claims(
    *, current: list[dict[str, Any]], expected: list[dict[str, Any]]
) -> tuple[list[str], list[str]]:
    """``(problems, notes)`` of ``current`` against ``expected`` claim records.

    A problem: an expected claim that is gone, one that held and does not now, a categorical
    result (a body) that changed, a number that moved by more than its check tolerance (the
    expected record's). A note: a claim that failed and now holds (update the expected file).
    """
    now = {r["id"]: r for r in current}
    problems, notes = [], []
    for exp in expected:
        cid = exp["id"]
        cur = now.get(cid)
        if cur is None:
            problems.append(f"{cid}: expected, but no longer evaluated")
            continue
        if exp.get("holds") is True and cur.get("holds") is not True:
            problems.append(
                f"{cid}: held ({exp.get('ours')}) and now {verdict(cur.get('holds'))} "
                f"({cur.get('ours')})"
            )
        elif exp.get("holds") is not True and cur.get("holds") is True:
            notes.append(f"{cid}: now holds ({cur.get('ours')}); was {verdict(exp.get('holds'))}")
        if exp.get("test") in CATEGORICAL and _body_of(exp) != _body_of(cur):
            problems.append(f"{cid}: changed from {exp.get('ours')} to {cur.get('ours')}")
        moved = _moved(exp, cur)
        if moved:
            problems.append(f"{cid}: {moved}")
    return problems, notes


def _body_of(record: dict[str, Any]) -> str:
    return str(record.get("ours", "")).split(" ")[0]


def _moved(exp: dict[str, Any], cur: dict[str, Any]) -> str:
    a, b = exp.get("our_value"), cur.get("our_value")
    if a is None:
        return ""
    unit = exp.get("unit", "")
    if b is None:
        return f"our value was {a:g} {unit}, now none"
    tol = float(exp.get("check_tolerance") or 0.0)
    relative = exp.get("check_tolerance_kind") == "relative"
    allowed = tol * abs(a) if relative else tol
    if abs(b - a) > allowed + EPS * max(1.0, abs(a)):
        shown = f"{100 * tol:g} %" if relative else f"{tol:g} {unit}"
        return f"our value moved from {a:g} to {b:g} {unit} (tolerance {shown})"
    return ""
