"""The paper's claims, evaluated on our study tables, and the regression check on them.

Each claim of ``claims.yaml`` names a study (its ``points.parquet``), a ``test`` and the
published value. A test computes our value from the study's converged points (``status ==
"ok"``; a claim whose rows are missing or did not converge is ``no data``, never a pass) and says
whether the claim holds. The tests, and what each one's ``tolerance`` means:

- ``optimum``: the fastest combination on ``substrate`` is the paper's ``body`` (exact); our
  number is the rank of the paper's body among ours.
- ``speed``: our speed of ``body`` (default: our optimum) is within ``tolerance`` (relative) of
  ``paper_value`` [mm/s].
- ``factor``: our speed of ``body`` is within a factor ``tolerance`` of ``paper_value`` [mm/s].
- ``gain_positive``: ``body`` is faster than our fastest uniform body (gain > 0, in %); the
  paper's gains are all positive.
- ``law_top``: on every substrate all of the ``top`` fastest combinations obey
  ``k1 <= k2 > k3``; our number is the fewest that do on any substrate.
- ``best_uniform``: our fastest uniform body on ``substrate`` has one of the ``accepted``
  labels; our number is its label.
- ``false_law``: every combination with ``k1 > k2 <= k3`` on ``substrate`` is slower than
  ``against`` and there are ``paper_value`` of them; our number is how many are slower.
- ``frequency_spread``: each body's fastest drive frequency varies between substrates by at most
  ``tolerance`` [rad/s]; our number is the largest spread.
- ``frequency_range``: the bodies' fastest drive frequencies (median over substrates) span more
  than ``tolerance`` [rad/s]; our number is that span.
- ``peak_height_spread``: each body's top speed differs between its slowest and fastest
  substrate by more than ``tolerance`` (relative); our number is the smallest such difference.
- ``band_wider``: on ``substrate``, ``body`` keeps a speed of at least ``tolerance`` times the
  higher of the two bodies' top speeds over a wider band of drive frequencies than ``against``
  (band = number of such grid frequencies x grid step, rad/s); our number is the difference.

``undulate report --check EXPECTED.json`` compares a new evaluation with a stored one
(:func:`check_claims`): a claim that held and now does not, a categorical result that changed,
or a number that moved by more than its check tolerance is a problem.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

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
EPS = 1e-9  # grid frequencies are rounded sums: compare with them this loosely


@dataclass
class Outcome:
    """Our side of one claim."""

    ours: str
    our_value: float = math.nan
    holds: bool | None = None  # None: no data
    rows: list[tuple[str, int, str]] = field(default_factory=list)  # (study, point, hash)
    detail: str = ""


def combo(labels: list[int] | tuple[int, ...]) -> str:
    return "(" + ",".join(str(int(x)) for x in labels) + ")"


def _used(table: pd.DataFrame) -> pd.DataFrame:
    return table[table["status"] == "ok"]


def _ranked(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.sort_values(["speed_mm_s", "point"], ascending=[False, True])


def _refs(study: str, frame: pd.DataFrame) -> list[tuple[str, int, str]]:
    return [(study, int(p), str(h)) for p, h in zip(frame["point"], frame["config_hash"])]


def _n_joints(table: pd.DataFrame) -> int:
    return sum(1 for c in table.columns if c.endswith("_stiffness_N_m_per_rad"))


def _uniform(frame: pd.DataFrame) -> pd.DataFrame:
    cols = [f"k{j}_stiffness_N_m_per_rad" for j in range(1, _n_joints(frame) + 1)]
    return frame[frame[cols].nunique(axis=1) == 1]


def _on(table: pd.DataFrame, substrate: str | None) -> pd.DataFrame:
    return table if substrate is None else table[table["substrate"] == substrate]


def _body(frame: pd.DataFrame, body: list[int] | None) -> pd.DataFrame:
    return frame if body is None else frame[frame["combination"] == combo(body)]


def _no_data(what: str) -> Outcome:
    return Outcome(ours="no data", detail=what)


def _speed_of(claim: Claim, study: str, table: pd.DataFrame) -> tuple[pd.Series | None, str]:
    """The row of ``claim.body`` (or the optimum) on its substrate, if converged."""
    on = _on(table, claim.substrate)
    if claim.body is None:
        used = _ranked(_used(on))
        return (used.iloc[0] if len(used) else None), "no converged point"
    rows = _body(on, claim.body)
    if not len(rows):
        return None, f"{combo(claim.body)} is not in study {study}"
    row = rows.iloc[0]
    if row["status"] != "ok":
        return None, f"{combo(claim.body)} did not converge ({row['status']})"
    return row, ""


def _row_refs(study: str, *rows: pd.Series) -> list[tuple[str, int, str]]:
    return [(study, int(r["point"]), str(r["config_hash"])) for r in rows]


# ------------------------------------------------------------------------------------ tests
def _optimum(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    used = _ranked(_used(_on(table, claim.substrate)))
    if not len(used):
        return _no_data(f"no converged point on {claim.substrate}")
    best = used.iloc[0]
    ours = str(best["combination"])
    paper = _body(used, claim.body)
    if len(paper):
        rank = int(list(used["combination"]).index(combo(claim.body or [])) + 1)
        detail = f"the paper's {combo(claim.body or [])} ranks {rank} of {len(used)} in ours"
        refs = _row_refs(study, best, paper.iloc[0])
    else:
        rank, detail, refs = math.nan, f"{combo(claim.body or [])} not among ours", []
        refs = _row_refs(study, best)
    return Outcome(
        ours=f"{ours} ({best['speed_mm_s']:.2f} mm/s)",
        our_value=float(rank),
        holds=ours == combo(claim.body or []),
        rows=refs,
        detail=detail,
    )


def _speed(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    row, why = _speed_of(claim, study, table)
    if row is None:
        return _no_data(why)
    v = float(row["speed_mm_s"])
    rel = v / float(claim.paper_value or math.nan) - 1.0
    who = "" if claim.body is not None else f" at our optimum {row['combination']}"
    return Outcome(
        ours=f"{v:.2f} mm/s{who}",
        our_value=v,
        holds=abs(rel) <= float(claim.tolerance or 0.0),
        rows=_row_refs(study, row),
        detail=f"{100 * rel:+.0f} % from the paper's",
    )


def _factor(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    row, why = _speed_of(claim, study, table)
    if row is None:
        return _no_data(why)
    v = float(row["speed_mm_s"])
    ratio = v / float(claim.paper_value or math.nan)
    f = float(claim.tolerance or 1.0)
    return Outcome(
        ours=f"{v:.2f} mm/s",
        our_value=v,
        holds=bool(1.0 / f <= ratio <= f),
        rows=_row_refs(study, row),
        detail=f"ours / paper = {ratio:.2f}",
    )


def _gain_positive(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    row, why = _speed_of(claim, study, table)
    if row is None:
        return _no_data(why)
    uniform = _ranked(_uniform(_used(_on(table, claim.substrate))))
    if not len(uniform):
        return _no_data(f"no converged uniform body on {claim.substrate}")
    best_u = uniform.iloc[0]
    gain = 100.0 * (float(row["speed_mm_s"]) / float(best_u["speed_mm_s"]) - 1.0)
    return Outcome(
        ours=f"{gain:+.0f} %",
        our_value=gain,
        holds=gain > 0.0,
        rows=_row_refs(study, row, best_u),
        detail=f"{row['speed_mm_s']:.2f} mm/s against our best uniform "
        f"{best_u['combination']} {best_u['speed_mm_s']:.2f} mm/s",
    )


def _law_top(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    top = int(claim.top or 5)
    if "law_k1_le_k2_gt_k3" not in table:
        return _no_data("the law is defined for 5-link bodies only")
    counts, refs = [], []
    for substrate, sub in table.groupby("substrate", sort=False):
        best = _ranked(_used(sub)).head(top)
        if len(best) < top:
            return _no_data(f"fewer than {top} converged points on {substrate}")
        counts.append((str(substrate), int(best["law_k1_le_k2_gt_k3"].sum())))
        refs += _refs(study, best)
    if not counts:
        return _no_data("no points")
    fewest = min(n for _, n in counts)
    return Outcome(
        ours=", ".join(f"{s} {n}/{top}" for s, n in counts),
        our_value=float(fewest),
        holds=fewest == top,
        rows=refs,
        detail=f"of the {top} fastest combinations per substrate",
    )


def _best_uniform(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    uniform = _ranked(_uniform(_used(_on(table, claim.substrate))))
    if not len(uniform):
        return _no_data(f"no converged uniform body on {claim.substrate}")
    best = uniform.iloc[0]
    label = best.get("k1_label")
    label = float(label) if label is not None and not _isna(label) else math.nan
    order = ", ".join(f"{r['combination']} {r['speed_mm_s']:.2f}" for _, r in uniform.iterrows())
    return Outcome(
        ours=f"{best['combination']} ({best['speed_mm_s']:.2f} mm/s)",
        our_value=label,
        holds=bool(label in [float(a) for a in (claim.accepted or [])]),
        rows=_refs(study, uniform),
        detail=f"ours, fastest first: {order} (mm/s)",
    )


def _false_law(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    on = _on(table, claim.substrate)
    k = [on[f"k{j}_stiffness_N_m_per_rad"] for j in (1, 2, 3)] if _n_joints(on) == 3 else None
    if k is None:
        return _no_data("the false law is defined for 5-link bodies only")
    false = on[(k[0] > k[1]) & (k[1] <= k[2])]
    ref = _body(on, claim.against)
    if not len(ref) or ref.iloc[0]["status"] != "ok":
        return _no_data(f"{combo(claim.against or [])} is missing or did not converge")
    ref_row = ref.iloc[0]
    v_ref = float(ref_row["speed_mm_s"])
    used = _used(false)
    slower = int((used["speed_mm_s"] < v_ref).sum())
    fastest = _ranked(used).iloc[0] if len(used) else None
    n_expected = int(claim.paper_value) if claim.paper_value is not None else len(false)
    detail = f"{len(false) - len(used)} of them did not converge" if len(used) < len(false) else ""
    if fastest is not None:
        sep = "; " if detail else ""
        detail += (
            f"{sep}the fastest is {fastest['combination']} at {fastest['speed_mm_s']:.2f} mm/s"
        )
    return Outcome(
        ours=f"{slower} of {len(false)} slower than {combo(claim.against or [])} "
        f"({v_ref:.2f} mm/s)",
        our_value=float(slower),
        holds=slower == len(false) == n_expected,
        rows=_row_refs(study, ref_row) + _refs(study, false),
        detail=detail,
    )


def _fastest_omegas(table: pd.DataFrame, study: str) -> tuple[dict[str, dict[str, Any]], list]:
    """Per body, per substrate: the drive frequency of the highest converged speed, its speed."""
    out: dict[str, dict[str, Any]] = {}
    refs = []
    for (substrate, body), curve in table.groupby(["substrate", "combination"], sort=False):
        used = _ranked(_used(curve))
        if not len(used):
            continue
        best = used.iloc[0]
        out.setdefault(str(body), {})[str(substrate)] = (
            float(best["omega_rad_s"]),
            float(best["speed_mm_s"]),
        )
        refs += _row_refs(study, best)
    return out, refs


def _at_grid_end(fastest: dict[str, dict[str, Any]], table: pd.DataFrame) -> str:
    """Which bodies are fastest at the grid's highest frequency (their optimum may lie above)."""
    top = float(table["omega_rad_s"].max())
    ends = [b for b, per in fastest.items() if any(abs(o - top) < EPS for o, _ in per.values())]
    if not ends:
        return ""
    return f"; fastest at the grid's highest frequency {top:.2f} rad/s: {', '.join(ends)}"


def _complete(fastest: dict[str, dict[str, Any]], table: pd.DataFrame) -> str:
    n = table["substrate"].nunique()
    missing = [b for b, per in fastest.items() if len(per) < n]
    bodies = table["combination"].nunique()
    if len(fastest) < bodies or missing:
        return "some curves have no converged point"
    return ""


def _frequency_spread(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    fastest, refs = _fastest_omegas(table, study)
    problem = _complete(fastest, table) if len(table) else "no points"
    if problem:
        return _no_data(problem)
    spreads = {}
    for body, per in fastest.items():
        w = [o for o, _ in per.values()]
        spreads[body] = (min(w), max(w))
    worst = max(hi - lo for lo, hi in spreads.values())
    return Outcome(
        ours=", ".join(f"{b} {lo:.2f}-{hi:.2f}" for b, (lo, hi) in spreads.items()) + " rad/s",
        our_value=worst,
        holds=worst <= float(claim.tolerance or 0.0) + EPS,
        rows=refs,
        detail=f"largest spread between substrates {worst:.2f} rad/s"
        + _at_grid_end(fastest, table),
    )


def _frequency_range(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    import statistics

    fastest, refs = _fastest_omegas(table, study)
    problem = _complete(fastest, table) if len(table) else "no points"
    if problem or len(fastest) < 2:
        return _no_data(problem or "fewer than two bodies")
    medians = {b: statistics.median(o for o, _ in per.values()) for b, per in fastest.items()}
    span = max(medians.values()) - min(medians.values())
    return Outcome(
        ours=", ".join(f"{b} {w:.2f}" for b, w in medians.items()) + " rad/s",
        our_value=span,
        holds=span > float(claim.tolerance or 0.0) + EPS,
        rows=refs,
        detail=f"median fastest frequency per body; span {span:.2f} rad/s"
        + _at_grid_end(fastest, table),
    )


def _peak_height_spread(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    fastest, refs = _fastest_omegas(table, study)
    problem = _complete(fastest, table) if len(table) else "no points"
    if problem:
        return _no_data(problem)
    rel = {}
    for body, per in fastest.items():
        v = [s for _, s in per.values()]
        rel[body] = max(v) / min(v) - 1.0 if min(v) > 0 else math.inf
    smallest = min(rel.values())
    return Outcome(
        ours=", ".join(f"{b} +{100 * r:.0f} %" for b, r in rel.items()),
        our_value=smallest,
        holds=smallest > float(claim.tolerance or 0.0),
        rows=refs,
        detail="fastest over slowest substrate's top speed, per body",
    )


def _band(curve: pd.DataFrame, threshold: float, step: float) -> tuple[float, pd.DataFrame]:
    keep = _used(curve)
    keep = keep[keep["speed_mm_s"] >= threshold]
    return len(keep) * step, keep


def _band_wider(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    import numpy as np

    on = _on(table, claim.substrate)
    wide, narrow = _body(on, claim.body), _body(on, claim.against)
    if not len(_used(wide)) or not len(_used(narrow)):
        return _no_data("a curve has no converged point")
    omegas = np.unique(on["omega_rad_s"].to_numpy())
    if omegas.size < 2:
        return _no_data("a single drive frequency")
    step = float(np.median(np.diff(omegas)))
    top = max(float(_used(wide)["speed_mm_s"].max()), float(_used(narrow)["speed_mm_s"].max()))
    threshold = float(claim.tolerance or 0.5) * top
    w_band, w_rows = _band(wide, threshold, step)
    n_band, n_rows = _band(narrow, threshold, step)
    return Outcome(
        ours=f"{combo(claim.body or [])} {w_band:.2f} rad/s, "
        f"{combo(claim.against or [])} {n_band:.2f} rad/s",
        our_value=w_band - n_band,
        holds=w_band > n_band,
        rows=_refs(study, w_rows) + _refs(study, n_rows),
        detail=f"speed >= {threshold:.2f} mm/s ({claim.tolerance or 0.5:g} x {top:.2f})",
    )


TESTS: dict[str, Callable[[Claim, str, pd.DataFrame], Outcome]] = {
    "optimum": _optimum,
    "speed": _speed,
    "factor": _factor,
    "gain_positive": _gain_positive,
    "law_top": _law_top,
    "best_uniform": _best_uniform,
    "false_law": _false_law,
    "frequency_spread": _frequency_spread,
    "frequency_range": _frequency_range,
    "peak_height_spread": _peak_height_spread,
    "band_wider": _band_wider,
}


def _isna(value: Any) -> bool:
    try:
        return bool(value != value) or value is None  # NaN, pd.NA
    except TypeError:
        return True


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
            outcome = _no_data(f"study {claim.study} has no table")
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
