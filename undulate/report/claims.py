"""The paper's claims, evaluated on our study tables, and the regression check on them.

Each claim of ``claims.yaml`` names a study (its ``points.parquet``), a ``test`` and the
published value. A test computes our value from the study's converged points (``status ==
"ok"``; a claim whose rows are missing or did not converge is ``no data``, never a pass) and says
whether the claim holds. The tests are in :mod:`undulate.report.claim_tests`.

``undulate report --check EXPECTED.json`` compares a new evaluation with a stored one
(:func:`check_claims`): a claim that held and now does not, a categorical result that changed,
a number that moved by more than its check tolerance (the claim definition's), or a current
claim the expected file lacks is a problem; an expected file is validated when read
(:func:`read_expected`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pandas as pd

from undulate.config.loader import read_text
from undulate.errors import StorageError
from undulate.paths import display_path
from undulate.report.claim_tests import EPS, TESTS, no_data
from undulate.report.spec import Claim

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


# a tolerance that lets through numbers this far (relative) from the paper's is weak: a clearly
# different answer would pass too (31.93 mm/s "within a factor of 2" passes 16 to 64 mm/s)
WEAK_RELATIVE = 0.10
BASES = ("prediction", "fitted", "range-fitted", "qualitative")  # the header's order
BASIS_NAMES = {
    "prediction": "independent predictions",
    "fitted": "fitted numbers",
    "range-fitted": "range-fitted numbers",
    "qualitative": "qualitative claims",
}
VERDICTS = ("holds", "fails", "inconclusive", "no data")


def claim_strength(claim: Claim) -> str:
    """``weak`` when the claim's tolerance admits numbers more than :data:`WEAK_RELATIVE` from
    the paper's (or the claims file says so), else ``strong``."""
    if claim.strength is not None:
        return claim.strength
    t = claim.tolerance
    if claim.test == "speed" and t is not None and t > WEAK_RELATIVE:
        return "weak"
    if claim.test == "factor" and t is not None and t > 1.0 + WEAK_RELATIVE:
        return "weak"
    return "strong"


def verdict(holds: bool | None, inconclusive: bool = False) -> str:
    if inconclusive:
        return "inconclusive"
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
                "holds": None if outcome.inconclusive else outcome.holds,
                "verdict": verdict(outcome.holds, outcome.inconclusive),
                "basis": claim.basis,
                "strength": claim_strength(claim),
                "detail": outcome.detail,
                "note": claim.note,
                "rows": [f"{s}/{p}" for s, p, _ in rows],
                "config_hashes": [h for _, _, h in rows],
            }
        )
    return out


def claims_frame(records: list[dict[str, Any]]) -> pd.DataFrame:
    """The claims as a table (``claims.parquet``): one row per claim; ``rows`` lists the
    ``study/point`` rows it was computed from, ``config_hashes`` their point hashes; with
    ``report --robustness`` the ``robustness_*`` columns hold each claim's share."""
    frame = pd.DataFrame.from_records(records)
    frame = frame.rename(columns={"id": "claim"})
    frame["holds"] = frame["holds"].astype("boolean")
    for col in ("paper_value", "our_value", "tolerance", "check_tolerance"):
        frame[col] = pd.to_numeric(frame[col], errors="coerce").astype(float)
    if "robustness" in frame:  # report --robustness: one column per number, NaN: not judged
        shares = frame.pop("robustness")
        for key in ("share_holds", "share_low", "share_high"):
            frame[f"robustness_{key}"] = [float(s[key]) if s else math.nan for s in shares]
        frame["robustness_n_samples"] = pd.array(
            [s["n_samples"] if s else None for s in shares], dtype="Int64"
        )
    return frame


def _count(records: list[dict[str, Any]]) -> dict[str, int]:
    def n(v: str) -> int:
        return sum(_verdict_of(r) == v for r in records)

    return {
        "n_claims": len(records),
        "n_hold": n("holds"),
        "n_hold_weak": sum(
            _verdict_of(r) == "holds" and r.get("strength") == "weak" for r in records
        ),
        "n_fail": n("fails"),
        "n_inconclusive": n("inconclusive"),
        "n_no_data": n("no data"),
    }


def summary(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The verdicts counted, over all claims and per basis (``by_basis``, in :data:`BASES`
    order, the bases with claims only): a range-fitted number that holds is not a prediction
    that holds, and a weak one (``n_hold_weak``) is counted apart."""
    out: dict[str, Any] = _count(records)
    out["by_basis"] = {
        b: _count([r for r in records if r.get("basis", "prediction") == b])
        for b in BASES
        if any(r.get("basis", "prediction") == b for r in records)
    }
    return out


def summary_sentences(records: list[dict[str, Any]]) -> list[str]:
    """The header's counts in words, one sentence per basis: "of 16 independent predictions,
    6 hold (4 of them only weakly), 10 fail"."""
    out = []
    for basis, c in summary(records)["by_basis"].items():
        parts = [f"{c['n_hold']} hold"]
        if c["n_hold_weak"]:
            parts[0] += (
                " (all weakly)"
                if c["n_hold_weak"] == c["n_hold"]
                else f" ({c['n_hold_weak']} of them weakly)"
            )
        parts += [
            f"{c[k]} {word}"
            for k, word in (
                ("n_fail", "fail"),
                ("n_inconclusive", "inconclusive"),
                ("n_no_data", "without data"),
            )
            if c[k]
        ]
        out.append(f"of {c['n_claims']} {BASIS_NAMES[basis]}, " + ", ".join(parts))
    return out


def _verdict_of(record: dict[str, Any]) -> str:
    v = record.get("verdict")
    return v if v in VERDICTS else verdict(record.get("holds"))


MAX_EXPECTED_BYTES = 64 * 1024 * 1024  # a claims.json is some hundred KB


def read_expected(path: Path) -> list[dict[str, Any]]:
    """The claim records of an expected file (``--check``; a ``claims.json`` or a
    ``--write-expected`` file), each checked: an id given once, ``holds`` true, false or null,
    ``our_value`` null or a finite number, ``ours`` text. A file that is not such a list of
    claims, or holds none, is one StorageError."""
    shown = display_path(path)
    if not Path(path).exists():
        raise StorageError(f"--check: {shown} does not exist")
    text = read_text(path, "claims file", max_bytes=MAX_EXPECTED_BYTES, error=StorageError)
    try:
        doc = json.loads(text)
        claims = doc.get("claims") if isinstance(doc, dict) else None
        if not isinstance(claims, list) or not claims:
            raise ValueError("'claims' is not a list of claim records, or is empty")
        seen: set[str] = set()
        for i, c in enumerate(claims):
            _check_record(i, c, seen)
    except (ValueError, KeyError, TypeError) as exc:
        raise StorageError(f"--check: {shown} is not a claims file ({exc})") from None
    return claims


def _check_record(i: int, c: Any, seen: set[str]) -> None:
    if not isinstance(c, dict) or not isinstance(c.get("id"), str) or not c["id"]:
        raise ValueError(f"claim {i} has no id")
    cid = c["id"]
    if cid in seen:
        raise ValueError(f"claim {cid} is given twice")
    seen.add(cid)
    if c.get("holds") not in (True, False, None) or "holds" not in c:
        raise ValueError(f"{cid}: holds must be true, false or null")
    value = c.get("our_value")
    if value is not None and (
        isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
    ):
        raise ValueError(f"{cid}: our_value must be a finite number or null (got {value!r})")
    if not isinstance(c.get("ours", ""), str):
        raise ValueError(f"{cid}: ours must be text")


def check_claims(
    *, current: list[dict[str, Any]], expected: list[dict[str, Any]]
) -> tuple[list[str], list[str]]:
    """``(problems, notes)`` of ``current`` against ``expected`` claim records.

    A problem: an expected claim that is gone, a current claim the expected file lacks (every
    claim is checked), one that held and does not now, a categorical result (a body) that
    changed, a number that moved by more than its check tolerance. The tolerance is the claim
    definition's (the current record's), never the expected file's. A note: a claim that
    failed and now holds (update the expected file).
    """
    now = {r["id"]: r for r in current}
    known = {e["id"] for e in expected}
    problems = [
        f"{r['id']}: evaluated, but not in the expected file (write it again with --write-expected)"
        for r in current
        if r["id"] not in known
    ]
    notes = []
    for exp in expected:
        cid = exp["id"]
        cur = now.get(cid)
        if cur is None:
            problems.append(f"{cid}: expected, but no longer evaluated")
            continue
        if exp.get("holds") is True and cur.get("holds") is not True:
            problems.append(
                f"{cid}: held ({exp.get('ours')}) and now {_verdict_of(cur)} ({cur.get('ours')})"
            )
        elif exp.get("holds") is not True and cur.get("holds") is True:
            notes.append(f"{cid}: now holds ({cur.get('ours')}); was {_verdict_of(exp)}")
        if cur.get("test") in CATEGORICAL and _body_of(exp) != _body_of(cur):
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
    unit = cur.get("unit", "")
    if b is None:
        return f"our value was {a:g} {unit}, now none"
    # the claim definition's tolerance: the file checked against cannot widen it
    tol = float(cur.get("check_tolerance") or 0.0)
    relative = cur.get("check_tolerance_kind") == "relative"
    allowed = tol * abs(a) if relative else tol
    if abs(b - a) > allowed + EPS * max(1.0, abs(a)):
        shown = f"{100 * tol:g} %" if relative else f"{tol:g} {unit}"
        return f"our value moved from {a:g} to {b:g} {unit} (tolerance {shown})"
    return ""
