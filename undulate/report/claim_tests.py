"""The tests of the paper's claims: each takes a claim, its study id and the study's
``points.parquet`` table and gives our side of the claim (:class:`Outcome`) from the converged
points (``status == "ok"``; missing or unconverged rows are ``no data``, never a pass).

The tests, and what each one's ``tolerance`` means:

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

A curve whose fastest converged point is at the first or last frequency of its grid, or has no
converged run beyond it, has its true maximum there or beyond: its peak frequency and height are
bounds, not values. The frequency tests decide
on the other curves where they can (a bound that already breaks the claim breaks it) and are
otherwise ``inconclusive`` (``holds`` None), never ``holds``.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from undulate.config import body_label
from undulate.report.spec import Claim

if TYPE_CHECKING:
    import pandas as pd

EPS = 1e-9  # grid frequencies are rounded sums: compare with them this loosely


@dataclass
class Outcome:
    """Our side of one claim."""

    ours: str
    our_value: float = math.nan
    holds: bool | None = None  # None: no data, or inconclusive
    rows: list[tuple[str, int, str]] = field(default_factory=list)  # (study, point, hash)
    detail: str = ""
    # the data are there but cannot decide: a maximum at the edge of its grid may lie beyond it
    inconclusive: bool = False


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
    return frame if body is None else frame[frame["combination"] == body_label(body)]


def no_data(what: str) -> Outcome:
    return Outcome(ours="no data", detail=what)


def _speed_of(claim: Claim, study: str, table: pd.DataFrame) -> tuple[pd.Series | None, str]:
    """The row of ``claim.body`` (or the optimum) on its substrate, if converged."""
    on = _on(table, claim.substrate)
    if claim.body is None:
        used = _ranked(_used(on))
        return (used.iloc[0] if len(used) else None), "no converged point"
    rows = _body(on, claim.body)
    if not len(rows):
        return None, f"{body_label(claim.body)} is not in study {study}"
    row = rows.iloc[0]
    if row["status"] != "ok":
        return None, f"{body_label(claim.body)} did not converge ({row['status']})"
    return row, ""


def _row_refs(study: str, *rows: pd.Series) -> list[tuple[str, int, str]]:
    return [(study, int(r["point"]), str(r["config_hash"])) for r in rows]


# ------------------------------------------------------------------------------------ tests
def _optimum(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    used = _ranked(_used(_on(table, claim.substrate)))
    if not len(used):
        return no_data(f"no converged point on {claim.substrate}")
    best = used.iloc[0]
    ours = str(best["combination"])
    paper = _body(used, claim.body)
    if len(paper):
        rank = int(list(used["combination"]).index(body_label(claim.body or [])) + 1)
        detail = f"the paper's {body_label(claim.body or [])} ranks {rank} of {len(used)} in ours"
        refs = _row_refs(study, best, paper.iloc[0])
    else:
        rank, detail, refs = math.nan, f"{body_label(claim.body or [])} not among ours", []
        refs = _row_refs(study, best)
    return Outcome(
        ours=f"{ours} ({best['speed_mm_s']:.2f} mm/s)",
        our_value=float(rank),
        holds=ours == body_label(claim.body or []),
        rows=refs,
        detail=detail,
    )


def _against_paper(
    claim: Claim,
    study: str,
    table: pd.DataFrame,
    judge: Callable[[float], tuple[bool, str]],
    *,
    name_optimum: bool,
) -> Outcome:
    """Our speed of ``claim.body`` (or of our optimum) against the paper's: ``judge`` takes
    ours / paper and says whether the claim holds, and the detail."""
    row, why = _speed_of(claim, study, table)
    if row is None:
        return no_data(why)
    v = float(row["speed_mm_s"])
    holds, detail = judge(v / float(claim.paper_value or math.nan))
    who = f" at our optimum {row['combination']}" if name_optimum and claim.body is None else ""
    return Outcome(
        ours=f"{v:.2f} mm/s{who}",
        our_value=v,
        holds=holds,
        rows=_row_refs(study, row),
        detail=detail,
    )


def _speed(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    def judge(ratio: float) -> tuple[bool, str]:
        rel = ratio - 1.0
        return abs(rel) <= float(claim.tolerance or 0.0), f"{100 * rel:+.0f} % from the paper's"

    return _against_paper(claim, study, table, judge, name_optimum=True)


def _factor(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    def judge(ratio: float) -> tuple[bool, str]:
        f = float(claim.tolerance or 1.0)
        return bool(1.0 / f <= ratio <= f), f"ours / paper = {ratio:.2f}"

    return _against_paper(claim, study, table, judge, name_optimum=False)


def _gain_positive(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    row, why = _speed_of(claim, study, table)
    if row is None:
        return no_data(why)
    uniform = _ranked(_uniform(_used(_on(table, claim.substrate))))
    if not len(uniform):
        return no_data(f"no converged uniform body on {claim.substrate}")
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
        return no_data("the law is defined for 5-link bodies only")
    counts, refs = [], []
    for substrate, sub in table.groupby("substrate", sort=False):
        best = _ranked(_used(sub)).head(top)
        if len(best) < top:
            return no_data(f"fewer than {top} converged points on {substrate}")
        counts.append((str(substrate), int(best["law_k1_le_k2_gt_k3"].sum())))
        refs += _refs(study, best)
    if not counts:
        return no_data("no points")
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
        return no_data(f"no converged uniform body on {claim.substrate}")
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
        return no_data("the false law is defined for 5-link bodies only")
    false = on[(k[0] > k[1]) & (k[1] <= k[2])]
    ref = _body(on, claim.against)
    if not len(ref) or ref.iloc[0]["status"] != "ok":
        return no_data(f"{body_label(claim.against or [])} is missing or did not converge")
    ref_row = ref.iloc[0]
    v_ref = float(ref_row["speed_mm_s"])
    used = _used(false)
    # a run that did not settle is still decidedly slower when its speed plus its estimated
    # remaining error is below the reference's speed; otherwise it cannot decide the claim
    unsettled = false[false["status"] == "not_converged"]
    if "steady_error_mm_s" in unsettled:
        bound = unsettled["speed_mm_s"] + unsettled["steady_error_mm_s"].abs().fillna(math.inf)
    else:  # a table from before the estimate was recorded: no bound
        bound = unsettled["speed_mm_s"] + math.inf
    decided = int((bound < v_ref).sum())
    undecided = len(unsettled) - decided
    slower = int((used["speed_mm_s"] < v_ref).sum()) + decided
    fastest = _ranked(used).iloc[0] if len(used) else None
    n_expected = int(claim.paper_value) if claim.paper_value is not None else len(false)
    detail = f"{len(false) - len(used)} of them did not converge" if len(used) < len(false) else ""
    if decided:
        detail += (
            f" ({decided} of those slower than {v_ref:.2f} mm/s by more than their estimated "
            "remaining error)"
        )
    holds = slower == len(false) == n_expected
    # the only bodies not counted slower are unsettled ones within their error of the reference
    open_ = not holds and undecided > 0 and slower + undecided == len(false) == n_expected
    if fastest is not None:
        sep = "; " if detail else ""
        detail += (
            f"{sep}the fastest is {fastest['combination']} at {fastest['speed_mm_s']:.2f} mm/s"
        )
    return Outcome(
        ours=f"{slower} of {len(false)} slower than {body_label(claim.against or [])} "
        f"({v_ref:.2f} mm/s)",
        our_value=float(slower),
        holds=None if open_ else holds,
        inconclusive=open_,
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


def _grid_ends(table: pd.DataFrame) -> tuple[float, float]:
    w = table["omega_rad_s"]
    return float(w.min()), float(w.max())


def _unbracketed(curve: pd.DataFrame) -> bool:
    """True when a curve's fastest converged point has no converged point on one side: at an
    end of the grid, or where the runs beyond it did not converge. Its maximum may lie beyond."""
    used = _used(curve)
    if not len(used):
        return False
    top = float(_ranked(used).iloc[0]["omega_rad_s"])
    w = used["omega_rad_s"]
    return not ((w < top - EPS).any() and (w > top + EPS).any())


def _edge_bodies(fastest: dict[str, dict[str, Any]], table: pd.DataFrame) -> list[str]:
    """The bodies whose fastest point is not bracketed by converged points on some substrate
    (:func:`_unbracketed`): their optimum may lie beyond what was computed."""
    edge = {
        str(body)
        for (_, body), curve in table.groupby(["substrate", "combination"], sort=False)
        if _unbracketed(curve)
    }
    return [b for b in fastest if b in edge]


def _edge_note(edge: list[str], table: pd.DataFrame) -> str:
    if not edge:
        return ""
    lo, hi = _grid_ends(table)
    return (
        f"; {', '.join(edge)} fastest at an end of the {lo:.2f}-{hi:.2f} rad/s grid or of its "
        "converged runs (the peak may lie beyond: inconclusive for them)"
    )


def _complete(fastest: dict[str, dict[str, Any]], table: pd.DataFrame) -> str:
    n = table["substrate"].nunique()
    missing = [b for b, per in fastest.items() if len(per) < n]
    bodies = table["combination"].nunique()
    if len(fastest) < bodies or missing:
        return "some curves have no converged point"
    return ""


def _fastest_complete(
    table: pd.DataFrame, study: str
) -> tuple[dict[str, dict[str, Any]], list, str]:
    """:func:`_fastest_omegas`, and why they do not cover every curve ("" when they do)."""
    fastest, refs = _fastest_omegas(table, study)
    return fastest, refs, _complete(fastest, table) if len(table) else "no points"


def _frequency_spread(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    fastest, refs, problem = _fastest_complete(table, study)
    if problem:
        return no_data(problem)
    spreads = {}
    for body, per in fastest.items():
        w = [o for o, _ in per.values()]
        spreads[body] = (min(w), max(w))
    # an edge maximum only widens the true spread: the spread as measured is a lower bound
    worst = max(hi - lo for lo, hi in spreads.values())
    edge = _edge_bodies(fastest, table)
    fails = worst > float(claim.tolerance or 0.0) + EPS
    return Outcome(
        ours=", ".join(f"{b} {lo:.2f}-{hi:.2f}" for b, (lo, hi) in spreads.items()) + " rad/s",
        our_value=worst,
        holds=None if edge and not fails else not fails,
        inconclusive=bool(edge) and not fails,
        rows=refs,
        detail=f"largest spread between substrates {worst:.2f} rad/s" + _edge_note(edge, table),
    )


def _frequency_range(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    fastest, refs, problem = _fastest_complete(table, study)
    if problem or len(fastest) < 2:
        return no_data(problem or "fewer than two bodies")
    medians = {b: statistics.median(o for o, _ in per.values()) for b, per in fastest.items()}
    edge = _edge_bodies(fastest, table)
    inside = {b: w for b, w in medians.items() if b not in edge}
    # decided on the bodies whose peaks lie inside the grid
    span = max(inside.values()) - min(inside.values()) if len(inside) >= 2 else 0.0
    holds = span > float(claim.tolerance or 0.0) + EPS
    undecided = bool(edge) and not holds
    on = (
        f"span over the bodies peaking inside the grid {span:.2f} rad/s"
        if edge
        else (f"span {span:.2f} rad/s")
    )
    return Outcome(
        ours=", ".join(f"{b} {w:.2f}" for b, w in medians.items()) + " rad/s",
        our_value=span,
        holds=None if undecided else holds,
        inconclusive=undecided,
        rows=refs,
        detail=f"median fastest frequency per body; {on}" + _edge_note(edge, table),
    )


def _peak_height_spread(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    fastest, refs, problem = _fastest_complete(table, study)
    if problem:
        return no_data(problem)
    rel = {}
    for body, per in fastest.items():
        v = [s for _, s in per.values()]
        rel[body] = max(v) / min(v) - 1.0 if min(v) > 0 else math.inf
    edge = _edge_bodies(fastest, table)
    inside = [r for b, r in rel.items() if b not in edge]
    # an edge body's top speeds are lower bounds: its ratio decides nothing
    smallest = min(inside) if inside else math.nan
    fails = bool(inside) and not smallest > float(claim.tolerance or 0.0)
    undecided = bool(edge) and not fails
    return Outcome(
        ours=", ".join(f"{b} +{100 * r:.0f} %" for b, r in rel.items()),
        our_value=smallest,
        holds=None if undecided else not fails,
        inconclusive=undecided,
        rows=refs,
        detail="fastest over slowest substrate's top speed, per body"
        + (f"; smallest inside the grid +{100 * smallest:.0f} %" if edge and inside else "")
        + _edge_note(edge, table),
    )


def _band(curve: pd.DataFrame, threshold: float, step: float) -> tuple[float, pd.DataFrame]:
    keep = _used(curve)
    keep = keep[keep["speed_mm_s"] >= threshold]
    return len(keep) * step, keep


def _band_wider(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    on = _on(table, claim.substrate)
    wide, narrow = _body(on, claim.body), _body(on, claim.against)
    if not len(_used(wide)) or not len(_used(narrow)):
        return no_data("a curve has no converged point")
    omegas = np.unique(on["omega_rad_s"].to_numpy())
    if omegas.size < 2:
        return no_data("a single drive frequency")
    step = float(np.median(np.diff(omegas)))
    top = max(float(_used(wide)["speed_mm_s"].max()), float(_used(narrow)["speed_mm_s"].max()))
    threshold = float(claim.tolerance or 0.5) * top
    w_band, w_rows = _band(wide, threshold, step)
    n_band, n_rows = _band(narrow, threshold, step)
    holds = w_band > n_band
    # a top speed at an end of what converged may be exceeded beyond it (raising the
    # threshold), and a band that reaches an end of the grid may go on: undecided when that
    # could turn the verdict
    ends = (float(omegas[0]), float(omegas[-1]))
    unbracketed = [
        body_label(b or [])
        for b, c in ((claim.body, wide), (claim.against, narrow))
        if _unbracketed(c)
    ]
    could_grow = n_rows if holds else w_rows
    reaches_end = any(abs(float(w) - e) < EPS for w in could_grow["omega_rad_s"] for e in ends)
    undecided = bool(unbracketed) or reaches_end
    why = ""
    if unbracketed:
        why = (
            f"; {', '.join(unbracketed)} fastest at an end of the {ends[0]:.2f}-{ends[1]:.2f} "
            "rad/s grid or of its converged runs (a higher top speed beyond would raise the "
            "threshold): inconclusive"
        )
    elif reaches_end:
        why = "; a band reaches an end of the grid (it may go on beyond): inconclusive"
    return Outcome(
        ours=f"{body_label(claim.body or [])} {w_band:.2f} rad/s, "
        f"{body_label(claim.against or [])} {n_band:.2f} rad/s",
        our_value=w_band - n_band,
        holds=None if undecided else holds,
        inconclusive=undecided,
        rows=_refs(study, w_rows) + _refs(study, n_rows),
        detail=f"speed >= {threshold:.2f} mm/s ({claim.tolerance or 0.5:g} x {top:.2f})" + why,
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
