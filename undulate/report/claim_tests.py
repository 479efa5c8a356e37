"""The tests of the paper's claims: each takes a claim, its study id and the study's
``points.parquet`` table and gives our side of the claim (:class:`Outcome`) from the finished
points (``ok`` and ``not_converged``, :func:`~undulate.sweeps.tables.used_runs`), each with
the bound of its speed's remaining error (``steady_error_mm_s``; missing or failed rows are
``no data``, never a pass). Our numbers are the runs' speeds; the verdict takes the bounds in:
a claim holds when it holds for every steady speed inside the bounds, fails when it fails for
every one, and is otherwise ``inconclusive`` (``holds`` None), with the bodies that leave it
open in ``detail``. Orderings are decided by :func:`~undulate.sweeps.tables.faster`.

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

A curve whose fastest point (any point that may be the fastest within the bounds) is at the
first or last frequency of its grid, or has no finished run beyond it, has its true maximum
there or beyond: its peak frequency and height are
bounds, not values. The frequency tests decide
on the other curves where they can (a bound that already breaks the claim breaks it) and are
otherwise ``inconclusive`` (``holds`` None), never ``holds``.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
import pandas as pd

from undulate.config import body_label
from undulate.report.spec import Claim
from undulate.sweeps.tables import BOUND_COLUMN, faster, is_folded, speed_range, used_runs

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
    """The finished rows, fastest first, with their bounds (the one rule of every ordering)."""
    return used_runs(table)


def _ranked(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.sort_values(["speed_mm_s", "point"], ascending=[False, True])


def _within(lo: float, hi: float, a: float, b: float) -> bool | None:
    """Is every value of ``[lo, hi]`` inside ``[a, b]`` (True), none (False), or some (None)?"""
    if a <= lo and hi <= b:
        return True
    if hi < a or lo > b:
        return False
    return None


def _interval(row: pd.Series) -> tuple[float, float]:
    v, e = float(row["speed_mm_s"]), float(row[BOUND_COLUMN])
    return v - e, v + e


def _speed_of_row(row: pd.Series) -> str:
    """``24.43 mm/s``, or ``54.09 mm/s, folded`` for a body that folded (:func:`is_folded`)."""
    return f"{row['speed_mm_s']:.2f} mm/s" + (", folded" if is_folded(row.get("message")) else "")


def _open_by(holds: bool | None, rivals: pd.DataFrame, what: str, limit: int = 4) -> str:
    """``; left open by (5,5,5) 24.31 ± 0.20, (1,1,5) 54.09 folded, ...``: for an open
    verdict, the runs whose bounds keep the claim from being decided, fastest first."""
    if holds is not None or not len(rivals):
        return ""
    shown = ", ".join(
        f"{r['combination']} {r['speed_mm_s']:.2f} "
        + ("folded" if is_folded(r.get("message")) else f"± {r[BOUND_COLUMN]:.2g}")
        for _, r in rivals.head(limit).iterrows()
    )
    more = f" and {len(rivals) - limit} more" if len(rivals) > limit else ""
    return f"; {what}: {shown}{more} mm/s (speed ± estimated remaining error)"


def _verdict(holds: bool | None) -> dict[str, Any]:
    """Outcome keywords of a verdict that may be open."""
    return {"holds": holds, "inconclusive": holds is None}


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


def _speed_of(
    claim: Claim, study: str, table: pd.DataFrame
) -> tuple[pd.Series | None, tuple[float, float], str]:
    """The row of ``claim.body`` (or the optimum) on its substrate, if finished, and the range
    its steady speed (for the optimum: the fastest steady speed) may have."""
    on = _on(table, claim.substrate)
    nothing = (math.nan, math.nan)
    if claim.body is None:
        used = _used(on)
        if not len(used):
            return None, nothing, "no finished point"
        return used.iloc[0], speed_range(used), ""
    rows = _body(on, claim.body)
    if not len(rows):
        return None, nothing, f"{body_label(claim.body)} is not in study {study}"
    used = _used(rows)
    if not len(used):
        return None, nothing, f"{body_label(claim.body)} did not finish ({rows.iloc[0]['status']})"
    return used.iloc[0], _interval(used.iloc[0]), ""


def _row_refs(study: str, *rows: pd.Series) -> list[tuple[str, int, str]]:
    return [(study, int(r["point"]), str(r["config_hash"])) for r in rows]


# ------------------------------------------------------------------------------------ tests
def _optimum(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    used = _used(_on(table, claim.substrate))
    if not len(used):
        return no_data(f"no finished point on {claim.substrate}")
    best = used.iloc[0]
    ours = str(best["combination"])
    name = body_label(claim.body or [])
    is_paper = used["combination"] == name
    paper = used[is_paper]
    if len(paper):
        rank = int(list(used["combination"]).index(name) + 1)
        holds, rivals = faster(paper, used[~is_paper])
        detail = f"the paper's {name} ranks {rank} of {len(used)} in ours"
        detail += _open_by(holds, rivals, "left open by")
        refs = _row_refs(study, best, paper.iloc[0])
    else:
        holds, rank, detail = False, math.nan, f"{name} not among ours"
        refs = _row_refs(study, best)
    return Outcome(
        ours=f"{ours} ({_speed_of_row(best)})",
        our_value=float(rank),
        rows=refs,
        detail=detail,
        **_verdict(holds),
    )


def _against_paper(
    claim: Claim,
    study: str,
    table: pd.DataFrame,
    accepted: tuple[float, float],
    judge: Callable[[float], str],
    *,
    name_optimum: bool,
) -> Outcome:
    """Our speed of ``claim.body`` (or of our optimum) against the paper's: the claim holds
    when ours / paper is inside ``accepted`` for every steady speed inside the bounds;
    ``judge`` gives the detail of the ratio of our speed."""
    row, (lo, hi), why = _speed_of(claim, study, table)
    if row is None:
        return no_data(why)
    v = float(row["speed_mm_s"])
    paper = float(claim.paper_value or math.nan)
    holds = _within(lo / paper, hi / paper, *accepted)
    detail = judge(v / paper)
    if holds is None:
        detail += f"; our steady speed may be {lo:.2f} to {hi:.2f} mm/s: inconclusive"
    who = f" at our optimum {row['combination']}" if name_optimum and claim.body is None else ""
    return Outcome(
        ours=f"{v:.2f} mm/s{who}",
        our_value=v,
        rows=_row_refs(study, row),
        detail=detail,
        **_verdict(holds),
    )


def _speed(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    tol = float(claim.tolerance or 0.0)
    return _against_paper(
        claim,
        study,
        table,
        (1.0 - tol, 1.0 + tol),
        lambda ratio: f"{100 * (ratio - 1.0):+.0f} % from the paper's",
        name_optimum=True,
    )


def _factor(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    f = float(claim.tolerance or 1.0)
    return _against_paper(
        claim,
        study,
        table,
        (1.0 / f, f),
        lambda ratio: f"ours / paper = {ratio:.2f}",
        name_optimum=False,
    )


def _gain_positive(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    row, _, why = _speed_of(claim, study, table)
    if row is None:
        return no_data(why)
    used = _used(_on(table, claim.substrate))
    uniform = _uniform(used)
    if not len(uniform):
        return no_data(f"no finished uniform body on {claim.substrate}")
    best_u = uniform.iloc[0]
    gain = 100.0 * (float(row["speed_mm_s"]) / float(best_u["speed_mm_s"]) - 1.0)
    # our optimum gains over the uniform bodies when some other body is faster than all of them
    fast = used.loc[[row.name]] if claim.body is not None else used.drop(index=uniform.index)
    if fast.index.isin(uniform.index).any():  # a uniform body never gains over the best one
        holds, rivals = False, uniform.iloc[:0]
    else:
        holds, rivals = faster(fast, uniform) if len(fast) else (False, uniform.iloc[:0])
    return Outcome(
        ours=f"{gain:+.0f} %",
        our_value=gain,
        rows=_row_refs(study, row, best_u),
        detail=f"{row['speed_mm_s']:.2f} mm/s against our best uniform "
        f"{best_u['combination']} {best_u['speed_mm_s']:.2f} mm/s"
        + _open_by(holds, rivals, "left open by"),
        **_verdict(holds),
    )


def _top_places(used: pd.DataFrame, top: int) -> tuple[np.ndarray, np.ndarray]:
    """For each row of ``used``: may it be among the ``top`` fastest for some steady speeds
    inside the bounds, and is it among them for all?"""
    v, e = used["speed_mm_s"].to_numpy(float), used[BOUND_COLUMN].to_numpy(float)
    lo, hi = v - e, v + e
    others = ~np.eye(len(v), dtype=bool)
    surely_faster = ((lo[None, :] > hi[:, None]) & others).sum(axis=1)
    maybe_faster = ((hi[None, :] >= lo[:, None]) & others).sum(axis=1)
    return surely_faster < top, maybe_faster < top


def _law_top(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    top = int(claim.top or 5)
    if "law_k1_le_k2_gt_k3" not in table:
        return no_data("the law is defined for 5-link bodies only")
    counts, refs, open_, breaks = [], [], [], False
    for substrate, sub in table.groupby("substrate", sort=False):
        used = _used(sub)
        best = used.head(top)
        if len(best) < top:
            return no_data(f"fewer than {top} finished points on {substrate}")
        counts.append((str(substrate), int(best["law_k1_le_k2_gt_k3"].sum())))
        refs += _refs(study, best)
        may, must = _top_places(used, top)
        law = used["law_k1_le_k2_gt_k3"].to_numpy(bool)
        breaks |= bool((must & ~law).any())
        open_.append(used[may & ~law])
    if not counts:
        return no_data("no points")
    fewest = min(n for _, n in counts)
    rivals = _ranked(pd.concat(open_))
    holds = False if breaks else (True if not len(rivals) else None)
    return Outcome(
        ours=", ".join(f"{s} {n}/{top}" for s, n in counts),
        our_value=float(fewest),
        rows=refs,
        detail=f"of the {top} fastest combinations per substrate"
        + _open_by(holds, rivals, "law breakers that may be in them"),
        **_verdict(holds),
    )


def _best_uniform(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    uniform = _uniform(_used(_on(table, claim.substrate)))
    if not len(uniform):
        return no_data(f"no finished uniform body on {claim.substrate}")
    best = uniform.iloc[0]
    label = best.get("k1_label")
    label = float(label) if label is not None and not _isna(label) else math.nan
    order = ", ".join(f"{r['combination']} {r['speed_mm_s']:.2f}" for _, r in uniform.iterrows())
    labels = pd.to_numeric(uniform["k1_label"], errors="coerce").astype(float)
    accepted = labels.isin([float(a) for a in (claim.accepted or [])])
    if accepted.any():
        holds, rivals = faster(uniform[accepted], uniform[~accepted])
    else:
        holds, rivals = False, uniform.iloc[:0]
    return Outcome(
        ours=f"{best['combination']} ({_speed_of_row(best)})",
        our_value=label,
        rows=_refs(study, uniform),
        detail=f"ours, fastest first: {order} (mm/s)" + _open_by(holds, rivals, "left open by"),
        **_verdict(holds),
    )


def _false_law(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    on = _on(table, claim.substrate)
    k = [on[f"k{j}_stiffness_N_m_per_rad"] for j in (1, 2, 3)] if _n_joints(on) == 3 else None
    if k is None:
        return no_data("the false law is defined for 5-link bodies only")
    false = on[(k[0] > k[1]) & (k[1] <= k[2])]
    ref = _used(_body(on, claim.against))
    if not len(ref):
        return no_data(f"{body_label(claim.against or [])} is missing or did not finish")
    ref_row = ref.iloc[0]
    v_ref = float(ref_row["speed_mm_s"])
    used = _used(false)
    n_expected = int(claim.paper_value) if claim.paper_value is not None else len(false)
    # every one slower: the reference is faster than the fastest of them, within the bounds
    slower_all, rivals = faster(ref, used)
    if len(used) < len(false) or len(false) != n_expected:  # a failed one decides nothing
        slower_all = False
    slower = int((used["speed_mm_s"] < v_ref).sum())
    n_unsettled = int((used["status"] == "not_converged").sum())
    detail = f"{n_unsettled} of them did not settle" if n_unsettled else ""
    if len(used) < len(false):
        detail += ("; " if detail else "") + f"{len(false) - len(used)} did not finish"
    if len(used):
        sep = "; " if detail else ""
        fastest = used.iloc[0]
        detail += (
            f"{sep}the fastest is {fastest['combination']} at {fastest['speed_mm_s']:.2f} mm/s"
        )
    detail += _open_by(
        slower_all,
        rivals,
        f"within their errors of {v_ref:.2f} ± {ref_row[BOUND_COLUMN]:.2g} mm/s",
    )
    return Outcome(
        ours=f"{slower} of {len(false)} slower than {body_label(claim.against or [])} "
        f"({v_ref:.2f} mm/s)",
        our_value=float(slower),
        rows=_row_refs(study, ref_row) + _refs(study, false),
        detail=detail,
        **_verdict(slower_all),
    )


class Top(NamedTuple):
    """A curve's fastest point, and what the bounds allow: the drive frequencies of every point
    that may be the fastest (``omega_lo`` to ``omega_hi``) and the range of the top speed."""

    omega: float
    speed: float
    omega_lo: float
    omega_hi: float
    speed_lo: float
    speed_hi: float


def _candidates(used: pd.DataFrame) -> pd.DataFrame:
    """The rows of a curve (:func:`_used`) that may be its fastest within the bounds."""
    lo, _ = speed_range(used)
    return used[used["speed_mm_s"] + used[BOUND_COLUMN] >= lo]


def _fastest_omegas(table: pd.DataFrame, study: str) -> tuple[dict[str, dict[str, Top]], list]:
    """Per body, per substrate: the curve's :class:`Top`."""
    out: dict[str, dict[str, Top]] = {}
    refs = []
    for (substrate, body), curve in table.groupby(["substrate", "combination"], sort=False):
        used = _used(curve)
        if not len(used):
            continue
        best, cand = used.iloc[0], _candidates(used)
        w = cand["omega_rad_s"]
        out.setdefault(str(body), {})[str(substrate)] = Top(
            float(best["omega_rad_s"]),
            float(best["speed_mm_s"]),
            float(w.min()),
            float(w.max()),
            *speed_range(used),
        )
        refs += _row_refs(study, best)
    return out, refs


def _grid_ends(table: pd.DataFrame) -> tuple[float, float]:
    w = table["omega_rad_s"]
    return float(w.min()), float(w.max())


def _unbracketed(curve: pd.DataFrame) -> bool:
    """True when a point that may be a curve's fastest (within the bounds) has no finished
    point on one side: at an end of the grid, or where the runs beyond it did not finish. Its
    maximum may lie beyond."""
    used = _used(curve)
    if not len(used):
        return False
    cand = _candidates(used)["omega_rad_s"]
    w = used["omega_rad_s"]
    return not ((w < cand.min() - EPS).any() and (w > cand.max() + EPS).any())


def _edge_bodies(fastest: dict[str, dict[str, Top]], table: pd.DataFrame) -> list[str]:
    """The bodies whose fastest point is not bracketed by finished points on some substrate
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
        "finished runs (the peak may lie beyond: inconclusive for them)"
    )


def _open_peaks(fastest: dict[str, dict[str, Top]], bodies: list[str]) -> str:
    """Where the bounds leave a curve's fastest frequency open: ``; ... (1,1,1) on cloth
    14.20-15.52 rad/s``."""
    shown = [
        f"{b} on {sub} {t.omega_lo:.2f}-{t.omega_hi:.2f}"
        for b in bodies
        for sub, t in fastest[b].items()
        if t.omega_hi - t.omega_lo > EPS
    ]
    if not shown:
        return ""
    return "; fastest frequency open within the error bounds: " + ", ".join(shown) + " rad/s"


def _complete(fastest: dict[str, dict[str, Top]], table: pd.DataFrame) -> str:
    n = table["substrate"].nunique()
    missing = [b for b, per in fastest.items() if len(per) < n]
    bodies = table["combination"].nunique()
    if len(fastest) < bodies or missing:
        return "some curves have no finished point"
    return ""


def _fastest_complete(
    table: pd.DataFrame, study: str
) -> tuple[dict[str, dict[str, Top]], list, str]:
    """:func:`_fastest_omegas`, and why they do not cover every curve ("" when they do)."""
    fastest, refs = _fastest_omegas(table, study)
    return fastest, refs, _complete(fastest, table) if len(table) else "no points"


def _frequency_spread(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    fastest, refs, problem = _fastest_complete(table, study)
    if problem:
        return no_data(problem)
    tol = float(claim.tolerance or 0.0) + EPS
    spreads, least, most = {}, {}, {}
    for body, per in fastest.items():
        tops = list(per.values())
        spreads[body] = (min(t.omega for t in tops), max(t.omega for t in tops))
        # the spread the bounds allow: every substrate's fastest frequency in its range
        least[body] = max(0.0, max(t.omega_lo for t in tops) - min(t.omega_hi for t in tops))
        most[body] = max(t.omega_hi for t in tops) - min(t.omega_lo for t in tops)
    worst = max(hi - lo for lo, hi in spreads.values())
    # an edge maximum only widens the true spread: the least spread stays a lower bound
    edge = _edge_bodies(fastest, table)
    fails = max(least.values()) > tol
    holds = False if fails else (True if not edge and max(most.values()) <= tol else None)
    return Outcome(
        ours=", ".join(f"{b} {lo:.2f}-{hi:.2f}" for b, (lo, hi) in spreads.items()) + " rad/s",
        our_value=worst,
        rows=refs,
        detail=f"largest spread between substrates {worst:.2f} rad/s"
        + _edge_note(edge, table)
        + ("" if holds is not None else _open_peaks(fastest, [b for b in most if most[b] > tol])),
        **_verdict(holds),
    )


def _frequency_range(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    fastest, refs, problem = _fastest_complete(table, study)
    if problem or len(fastest) < 2:
        return no_data(problem or "fewer than two bodies")
    tol = float(claim.tolerance or 0.0) + EPS
    medians = {b: statistics.median(t.omega for t in per.values()) for b, per in fastest.items()}
    low = {b: statistics.median(t.omega_lo for t in per.values()) for b, per in fastest.items()}
    high = {b: statistics.median(t.omega_hi for t in per.values()) for b, per in fastest.items()}
    edge = _edge_bodies(fastest, table)
    inside = [b for b in medians if b not in edge]
    # decided on the bodies whose peaks lie inside the grid (more bodies only widen the span)
    span = (
        max(medians[b] for b in inside) - min(medians[b] for b in inside)
        if len(inside) >= 2
        else 0.0
    )
    least = max(low[b] for b in inside) - min(high[b] for b in inside) if len(inside) >= 2 else 0.0
    most = max(high.values()) - min(low.values())
    holds = True if least > tol else (False if not edge and most <= tol else None)
    on = (
        f"span over the bodies peaking inside the grid {span:.2f} rad/s"
        if edge
        else (f"span {span:.2f} rad/s")
    )
    return Outcome(
        ours=", ".join(f"{b} {w:.2f}" for b, w in medians.items()) + " rad/s",
        our_value=span,
        rows=refs,
        detail=f"median fastest frequency per body; {on}"
        + _edge_note(edge, table)
        + ("" if holds is not None else _open_peaks(fastest, list(fastest))),
        **_verdict(holds),
    )


def _peak_height_spread(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    fastest, refs, problem = _fastest_complete(table, study)
    if problem:
        return no_data(problem)
    tol = float(claim.tolerance or 0.0)
    rel, least, most = {}, {}, {}
    for body, per in fastest.items():
        tops = list(per.values())
        v = [t.speed for t in tops]
        rel[body] = max(v) / min(v) - 1.0 if min(v) > 0 else math.inf
        hi_min, lo_min = min(t.speed_hi for t in tops), min(t.speed_lo for t in tops)
        lo_max, hi_max = max(t.speed_lo for t in tops), max(t.speed_hi for t in tops)
        least[body] = max(0.0, lo_max / hi_min - 1.0) if hi_min > 0 else math.inf
        most[body] = hi_max / lo_min - 1.0 if lo_min > 0 else math.inf
    edge = _edge_bodies(fastest, table)
    inside = [b for b in rel if b not in edge]
    # an edge body's top speeds are lower bounds: its ratio decides nothing
    smallest = min(rel[b] for b in inside) if inside else math.nan
    fails = any(not most[b] > tol for b in inside)
    holds = False if fails else (True if not edge and all(least[b] > tol for b in rel) else None)
    close = [b for b in inside if not least[b] > tol]
    return Outcome(
        ours=", ".join(f"{b} +{100 * r:.0f} %" for b, r in rel.items()),
        our_value=smallest,
        rows=refs,
        detail="fastest over slowest substrate's top speed, per body"
        + (f"; smallest inside the grid +{100 * smallest:.0f} %" if edge and inside else "")
        + _edge_note(edge, table)
        + (
            f"; {', '.join(close)} within the error bounds of +{100 * tol:.0f} %"
            if holds is None and close
            else ""
        ),
        **_verdict(holds),
    )


def _band(curve: pd.DataFrame, threshold: float, step: float) -> tuple[float, pd.DataFrame]:
    keep = _used(curve)
    keep = keep[keep["speed_mm_s"] >= threshold]
    return len(keep) * step, keep


def _band_range(curve: pd.DataFrame, low: float, high: float) -> tuple[int, int]:
    """The fewest and most grid frequencies of a curve at or above a threshold that may be
    anywhere in ``[low, high]``, for steady speeds inside the bounds."""
    used = _used(curve)
    v, e = used["speed_mm_s"], used[BOUND_COLUMN]
    return int((v - e >= high).sum()), int((v + e >= low).sum())


def _band_wider(claim: Claim, study: str, table: pd.DataFrame) -> Outcome:
    on = _on(table, claim.substrate)
    wide, narrow = _body(on, claim.body), _body(on, claim.against)
    if not len(_used(wide)) or not len(_used(narrow)):
        return no_data("a curve has no finished point")
    omegas = np.unique(on["omega_rad_s"].to_numpy())
    if omegas.size < 2:
        return no_data("a single drive frequency")
    step = float(np.median(np.diff(omegas)))
    frac = float(claim.tolerance or 0.5)
    top = max(float(_used(wide)["speed_mm_s"].max()), float(_used(narrow)["speed_mm_s"].max()))
    threshold = frac * top
    w_band, w_rows = _band(wide, threshold, step)
    n_band, n_rows = _band(narrow, threshold, step)
    # the verdict for every steady speed inside the bounds: they move the top speed (and so
    # the threshold) and each point's side of it
    t_lo, t_hi = (frac * x for x in speed_range(_used(pd.concat([wide, narrow]))))
    w_least, w_most = _band_range(wide, t_lo, t_hi)
    n_least, n_most = _band_range(narrow, t_lo, t_hi)
    bounded = True if w_least > n_most else (False if w_most <= n_least else None)
    holds = w_band > n_band
    # a top speed at an end of what finished may be exceeded beyond it (raising the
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
    undecided = bounded is None or bool(unbracketed) or reaches_end
    why = ""
    if unbracketed:
        why = (
            f"; {', '.join(unbracketed)} fastest at an end of the {ends[0]:.2f}-{ends[1]:.2f} "
            "rad/s grid or of its finished runs (a higher top speed beyond would raise the "
            "threshold): inconclusive"
        )
    elif reaches_end:
        why = "; a band reaches an end of the grid (it may go on beyond): inconclusive"
    elif bounded is None:
        why = (
            f"; within the error bounds the bands may be {w_least * step:.2f}-"
            f"{w_most * step:.2f} and {n_least * step:.2f}-{n_most * step:.2f} rad/s: "
            "inconclusive"
        )
    return Outcome(
        ours=f"{body_label(claim.body or [])} {w_band:.2f} rad/s, "
        f"{body_label(claim.against or [])} {n_band:.2f} rad/s",
        our_value=w_band - n_band,
        holds=None if undecided else bounded,
        inconclusive=undecided,
        rows=_refs(study, w_rows) + _refs(study, n_rows),
        detail=f"speed >= {threshold:.2f} mm/s ({frac:g} x {top:.2f})" + why,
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
