"""The paper's claims on hand-made tables with known answers, the regression check, the README
block, and the shipped study manifest and claims file."""

from __future__ import annotations

import copy
import itertools
import json
from pathlib import Path

import pandas as pd
import pytest

from undulate import config as cfg
from undulate.report import build, claims
from undulate.report.spec import PAPER_DIR, Claim, load_claims, load_manifest, resolve
from undulate.sweeps.kinds import get_kind

ROOT = Path(__file__).resolve().parents[2]
STIFFNESS = {1: 0.0064, 2: 0.017, 3: 0.02, 4: 0.05, 5: 0.2}


def table(entries: list[tuple], omega: float = 15.7) -> pd.DataFrame:
    """Rows ``(substrate, (k1, k2, k3), speed[, status[, omega[, steady_error_mm_s]]])`` as a
    points table; without any error the table has no ``steady_error_mm_s`` column (as before
    the column: an ok run's bound is 0, a not_converged one's infinite)."""
    rows = []
    for i, entry in enumerate(entries):
        substrate, body, speed = entry[:3]
        status = entry[3] if len(entry) > 3 else "ok"
        w = entry[4] if len(entry) > 4 else omega
        k = [STIFFNESS[b] for b in body]
        rows.append(
            {
                "point": i,
                "substrate": substrate,
                "combination": cfg.body_label(body),
                "omega_rad_s": w,
                "status": status,
                "speed_mm_s": speed,
                "config_hash": f"{i:064x}",
                **{f"k{j + 1}_label": b for j, b in enumerate(body)},
                **{f"k{j + 1}_stiffness_N_m_per_rad": s for j, s in enumerate(k)},
                "law_k1_le_k2_gt_k3": k[0] <= k[1] > k[2],
                **({"steady_error_mm_s": entry[5]} if len(entry) > 5 else {}),
            }
        )
    frame = pd.DataFrame(rows)
    if "steady_error_mm_s" in frame:
        frame["steady_error_mm_s"] = frame["steady_error_mm_s"].fillna(0.0)
    return frame


def claim(**kw) -> Claim:
    base = {"id": "c", "study": "s", "source": "here", "statement": "it", "paper": "p"}
    return Claim.model_validate({**base, **kw})


def evaluate(c: Claim, t: pd.DataFrame) -> dict:
    (record,) = claims.evaluate_claims(claims=[c], tables={"s": t})
    return record


def test_optimum_holds_only_where_every_rival_is_slower_by_more_than_the_bounds():
    rows = [
        ("panel", (3, 5, 4), 30.0),
        ("panel", (5, 5, 4), 31.0, "not_converged"),  # faster, no estimate of its error
        ("panel", (1, 1, 1), 10.0),
        ("cloth", (5, 5, 4), 99.0),  # another substrate
    ]
    c = claim(test="optimum", substrate="panel", body=[3, 5, 4])
    r = evaluate(c, table(rows))  # an infinite bound: it may be faster or slower
    assert r["verdict"] == "inconclusive" and r["our_value"] == 2
    assert "left open by: (5,5,4) 31.00" in r["detail"]
    r = evaluate(claim(test="optimum", substrate="panel", body=[1, 1, 1]), table(rows))
    assert r["holds"] is False and r["our_value"] == 3 and r["verdict"] == "fails"
    assert set(r["rows"]) == {"s/1", "s/2"}
    assert (
        evaluate(claim(test="optimum", substrate="pomc", body=[1, 1, 1]), table(rows))["holds"]
        is None
    )
    # its bound reaches the optimum's speed: open; far below or far above: decided
    rows[1] = ("panel", (5, 5, 4), 29.8, "not_converged", 15.7, 0.3)
    assert evaluate(c, table(rows))["verdict"] == "inconclusive"
    rows[1] = ("panel", (5, 5, 4), 20.0, "not_converged", 15.7, 0.3)
    r = evaluate(c, table(rows))
    assert r["holds"] is True and r["our_value"] == 1 and r["ours"].startswith("(3,5,4)")
    rows[1] = ("panel", (5, 5, 4), 31.0, "not_converged", 15.7, 0.3)
    assert evaluate(c, table(rows))["verdict"] == "fails"
    # an ok run's own bound counts too
    rows[1] = ("panel", (5, 5, 4), 29.995, "ok", 15.7, 0.004)
    rows[0] = ("panel", (3, 5, 4), 30.0, "ok", 15.7, 0.004)
    assert evaluate(c, table(rows))["verdict"] == "inconclusive"
    # a failed run never takes part, however fast
    rows[1] = ("panel", (5, 5, 4), 99.0, "failed", 15.7)
    assert evaluate(c, table(rows))["holds"] is True


def test_speed_within_relative_tolerance_of_the_optimum():
    t = table([("panel", (3, 5, 4), 30.0), ("panel", (1, 1, 1), 10.0)])
    c = dict(test="speed", substrate="panel", tolerance=0.25)
    assert evaluate(claim(paper_value=24.5, **c), t)["holds"] is True  # 30 / 24.5 = 1.22
    assert evaluate(claim(paper_value=23.9, **c), t)["holds"] is False  # 1.255
    r = evaluate(claim(paper_value=10.0, body=[1, 1, 1], **c), t)
    assert r["holds"] is True and r["our_value"] == 10.0 and r["rows"] == ["s/1"]


def test_factor_of_two_both_ways_and_an_unsettled_run_decides_within_its_bound():
    t = table([("panel", (3, 5, 4), 20.0), ("panel", (4, 5, 2), 20.0, "not_converged")])
    c = dict(test="factor", substrate="panel", tolerance=2.0)
    assert evaluate(claim(paper_value=39.9, body=[3, 5, 4], **c), t)["holds"] is True
    assert evaluate(claim(paper_value=40.1, body=[3, 5, 4], **c), t)["holds"] is False
    assert evaluate(claim(paper_value=10.1, body=[3, 5, 4], **c), t)["holds"] is True
    assert evaluate(claim(paper_value=9.9, body=[3, 5, 4], **c), t)["holds"] is False
    r = evaluate(claim(paper_value=20.0, body=[4, 5, 2], **c), t)
    assert r["verdict"] == "inconclusive" and r["our_value"] == 20.0  # no estimate: any speed
    settled_enough = table([("panel", (4, 5, 2), 20.0, "not_converged", 15.7, 1.0)])
    assert evaluate(claim(paper_value=20.0, body=[4, 5, 2], **c), settled_enough)["holds"]
    r = evaluate(claim(paper_value=10.2, body=[4, 5, 2], **c), settled_enough)
    assert r["verdict"] == "inconclusive" and "19.00 to 21.00 mm/s" in r["detail"]
    failed = table([("panel", (4, 5, 2), 20.0, "failed")])
    r = evaluate(claim(paper_value=20.0, body=[4, 5, 2], **c), failed)
    assert r["verdict"] == "no data"
    assert evaluate(claim(paper_value=20.0, body=[1, 2, 3], **c), t)["holds"] is None


def test_gain_over_the_fastest_converged_uniform_body():
    t = table(
        [
            ("panel", (3, 5, 4), 20.0),
            ("panel", (3, 3, 3), 16.0),
            ("panel", (4, 4, 4), 25.0, "failed"),
            ("panel", (5, 5, 2), 15.0),
        ]
    )
    r = evaluate(claim(test="gain_positive", substrate="panel", body=[3, 5, 4]), t)
    assert r["holds"] is True and r["our_value"] == pytest.approx(25.0)
    assert set(r["rows"]) == {"s/0", "s/1"}
    r = evaluate(claim(test="gain_positive", substrate="panel", body=[5, 5, 2]), t)
    assert r["holds"] is False and r["our_value"] == pytest.approx(-6.25)


def test_law_top_needs_every_top_body_of_every_substrate_to_obey():
    obey = [(1, 2, 1), (2, 3, 1), (3, 5, 4), (1, 5, 4), (2, 2, 1)]
    assert all(cfg.body_label(b) for b in obey)
    rows = [("cardboard", b, 30.0 - i) for i, b in enumerate(obey)]
    rows += [("cardboard", (5, 1, 5), 1.0)]  # breaks the law but is slow
    rows += [("panel", b, 30.0 - i) for i, b in enumerate(obey)]
    r = evaluate(claim(test="law_top", top=5), table(rows))
    assert r["holds"] is True and r["our_value"] == 5
    rows[-1] = ("panel", (5, 1, 5), 29.5)  # a law breaker among the panel's top 5
    r = evaluate(claim(test="law_top", top=5), table(rows))
    assert r["holds"] is False and r["our_value"] == 4 and "panel 4/5" in r["ours"]


def test_best_uniform_accepts_the_listed_labels():
    t = table(
        [
            ("pomc", (3, 3, 3), 20.0),
            ("pomc", (4, 4, 4), 21.0),
            ("pomc", (5, 5, 4), 40.0),  # not uniform
        ]
    )
    assert evaluate(claim(test="best_uniform", substrate="pomc", accepted=[3, 4]), t)["holds"]
    r = evaluate(claim(test="best_uniform", substrate="pomc", accepted=[3]), t)
    assert r["holds"] is False and r["our_value"] == 4 and r["ours"].startswith("(4,4,4)")


def test_orderings_of_many_bodies_are_open_only_where_a_bound_reaches_the_leader():
    obey = [(1, 2, 1), (2, 3, 1), (3, 5, 4), (1, 5, 4), (2, 2, 1)]
    rows = [("panel", b, 30.0 - i, "ok", 15.7, 0.004) for i, b in enumerate(obey)]
    rows += [("panel", (3, 3, 3), 20.0, "ok", 15.7, 0.004)]  # uniform, label 3
    rows += [("panel", (4, 4, 4), 10.0, "not_converged", 15.7, 0.5)]  # uniform, label 4
    rows += [("panel", (5, 1, 5), 1.0, "not_converged", 15.7, 0.5)]  # a law breaker
    law = claim(test="law_top", top=5)
    best_u = claim(test="best_uniform", substrate="panel", accepted=[3])
    gain = claim(test="gain_positive", substrate="panel", body=[3, 5, 4])
    assert [evaluate(c, table(rows))["verdict"] for c in (law, best_u, gain)] == ["holds"] * 3
    # the unsettled law breaker may be in the top 5 (25.5 to 26.5 against the 5th's 26.0)
    rows[-1] = ("panel", (5, 1, 5), 26.0, "not_converged", 15.7, 0.5)
    r = evaluate(law, table(rows))
    assert r["verdict"] == "inconclusive" and r["our_value"] == 5  # 5th by speed: a tie, by point
    assert "law breakers that may be in them: (5,1,5) 26.00 ± 0.5" in r["detail"]
    rows[-1] = ("panel", (5, 1, 5), 29.0, "not_converged", 15.7, 0.5)  # surely among them
    assert evaluate(law, table(rows))["verdict"] == "fails"
    # the unsettled uniform body may be faster than (3,3,3): open; surely faster: fails
    rows[-2] = ("panel", (4, 4, 4), 19.8, "not_converged", 15.7, 0.5)
    r = evaluate(best_u, table(rows))
    assert r["verdict"] == "inconclusive" and r["our_value"] == 3
    assert "left open by: (4,4,4) 19.80 ± 0.5" in r["detail"]
    rows[-2] = ("panel", (4, 4, 4), 21.0, "not_converged", 15.7, 0.5)
    assert evaluate(best_u, table(rows))["verdict"] == "fails"
    # the gain of (3,5,4) over the best uniform body: decided unless a bound reaches 28 mm/s
    assert evaluate(gain, table(rows))["verdict"] == "holds"
    rows[-2] = ("panel", (4, 4, 4), 27.9, "not_converged", 15.7, 0.5)
    assert evaluate(gain, table(rows))["verdict"] == "inconclusive"
    rows[-2] = ("panel", (4, 4, 4), 40.0, "failed", 15.7)  # a failed run never takes part
    assert [evaluate(c, table(rows))["verdict"] for c in (best_u, gain)] == ["holds"] * 2


def test_a_frequency_peak_is_open_where_a_bound_reaches_it():
    def curves(err: float) -> pd.DataFrame:
        rows = []
        for substrate in ("cardboard", "panel"):
            for w, v in ((5.0, 10.0), (10.0, 20.0), (15.0, 19.0), (20.0, 10.0), (25.0, 5.0)):
                status = "not_converged" if (substrate, w) == ("panel", 15.0) else "ok"
                rows.append((substrate, (1, 1, 1), v, status, w, err if status != "ok" else 0.0))
        return table(rows)

    spread = claim(test="frequency_spread", tolerance=1.0)
    r = evaluate(spread, curves(0.1))  # 18.9 to 19.1 cannot reach 20: peak at 10 on both
    assert r["verdict"] == "holds" and r["our_value"] == 0
    r = evaluate(spread, curves(2.0))  # it may be the panel's peak: 10 or 15 rad/s
    assert r["verdict"] == "inconclusive" and r["our_value"] == 0
    assert "(1,1,1) on panel 10.00-15.00" in r["detail"]


def _false_law_table(slow: bool) -> pd.DataFrame:
    false = [c for c in itertools.product(range(1, 6), repeat=3) if c[0] > c[1] <= c[2]]
    rows = [("panel", (3, 5, 4), 25.0)]
    rows += [("panel", c, 10.0 + 0.1 * i) for i, c in enumerate(false)]
    if not slow:
        rows[7] = ("panel", rows[7][1], 26.0)
    return table(rows)


def test_false_law_all_forty_slower_than_the_reference():
    c = claim(test="false_law", substrate="panel", against=[3, 5, 4], paper_value=40)
    r = evaluate(c, _false_law_table(slow=True))
    assert r["holds"] is True and r["our_value"] == 40 and len(r["rows"]) == 41
    r = evaluate(c, _false_law_table(slow=False))
    assert r["holds"] is False and r["our_value"] == 39
    fewer = _false_law_table(slow=True).iloc[:30]  # 29 of the 40: not the paper's test
    assert evaluate(c, fewer)["holds"] is False


def test_false_law_counts_an_unsettled_run_slower_only_beyond_its_remaining_error():
    c = claim(test="false_law", substrate="panel", against=[3, 5, 4], paper_value=40)
    t = _false_law_table(slow=True)
    t["steady_error_mm_s"] = 0.001
    unsettled = t.index[t["combination"] == "(5,1,5)"]
    t.loc[unsettled, "status"] = "not_converged"
    r = evaluate(c, t)  # 10-14 mm/s, 0.001 mm/s from its limit: decidedly below 25 mm/s
    assert r["holds"] is True and r["our_value"] == 40
    t.loc[unsettled, ["speed_mm_s", "steady_error_mm_s"]] = [24.9, 0.5]  # may be faster
    r = evaluate(c, t)
    assert r["holds"] is None and r["verdict"] == "inconclusive" and r["our_value"] == 40
    assert "(5,1,5) 24.90 ± 0.5" in r["detail"]
    t.loc[unsettled, "status"] = "failed"  # a failed run decides nothing either: not counted
    assert evaluate(c, t)["holds"] is False


def _frequency_table(peaks: dict[tuple[str, tuple], float], heights: dict | None = None):
    rows = []
    for (substrate, body), peak in peaks.items():
        top = (heights or {}).get((substrate, body), 20.0)
        for w in (5.0, 10.0, 15.0, 20.0, 25.0):
            rows.append((substrate, body, top - abs(w - peak), "ok", w))
    return table(rows)


def test_optimum_frequency_depends_on_stiffness_not_substrate():
    same = {
        ("cardboard", (1, 1, 1)): 10.0,
        ("panel", (1, 1, 1)): 10.0,
        ("cardboard", (5, 5, 5)): 20.0,
        ("panel", (5, 5, 5)): 20.0,
    }
    t = _frequency_table(same)
    spread = claim(test="frequency_spread", tolerance=1.32)
    span = claim(test="frequency_range", tolerance=1.32)
    assert evaluate(spread, t)["holds"] is True and evaluate(spread, t)["our_value"] == 0
    assert evaluate(span, t)["holds"] is True and evaluate(span, t)["our_value"] == 10
    moved = {**same, ("panel", (5, 5, 5)): 25.0}
    assert evaluate(spread, _frequency_table(moved))["holds"] is False
    flat = {k: 15.0 for k in same}
    assert evaluate(span, _frequency_table(flat))["holds"] is False


def test_a_peak_at_the_edge_of_the_frequency_grid_is_inconclusive_never_holds():
    # (5,5,5) is fastest at 25 rad/s, the grid's last point, on both substrates: its optimum
    # may lie beyond, so "the same on every substrate" cannot be decided for it
    edge = {
        ("cardboard", (1, 1, 1)): 10.0,
        ("panel", (1, 1, 1)): 10.0,
        ("cardboard", (5, 5, 5)): 25.0,
        ("panel", (5, 5, 5)): 25.0,
    }
    spread = claim(test="frequency_spread", tolerance=1.32)
    r = evaluate(spread, _frequency_table(edge))
    assert r["verdict"] == "inconclusive" and r["holds"] is None
    assert "(5,5,5) fastest at an end of the 5.00-25.00 rad/s grid" in r["detail"]
    # a bound that already breaks the claim decides it: (1,1,1) moves by 10 rad/s
    broken = {**edge, ("panel", (1, 1, 1)): 20.0}
    assert evaluate(spread, _frequency_table(broken))["verdict"] == "fails"
    # "depends on stiffness" decided by bodies peaking inside the grid, never by edge ones
    span = claim(test="frequency_range", tolerance=1.32)
    r = evaluate(span, _frequency_table(edge))
    assert r["verdict"] == "inconclusive"  # only (1,1,1) peaks inside
    inside = {**edge, ("cardboard", (3, 3, 3)): 20.0, ("panel", (3, 3, 3)): 20.0}
    r = evaluate(span, _frequency_table(inside))
    assert r["verdict"] == "holds" and r["our_value"] == 10  # (1,1,1) against (3,3,3)
    # the peak height of an edge body is a lower bound: it cannot make the claim hold
    heights = {k: 20.0 for k in edge} | {("panel", (5, 5, 5)): 30.0, ("panel", (1, 1, 1)): 30.0}
    height = claim(test="peak_height_spread", tolerance=0.10)
    assert evaluate(height, _frequency_table(edge, heights))["verdict"] == "inconclusive"
    heights[("panel", (1, 1, 1))] = 20.5  # an inside body breaks it: decided
    assert evaluate(height, _frequency_table(edge, heights))["verdict"] == "fails"


def test_a_peak_with_no_finished_run_beyond_it_is_inconclusive_too():
    rows = []
    for w in (1.0, 2.0, 3.0, 4.0, 5.0):
        # (3,5,4) rises on; its runs above 3 rad/s failed
        rows.append(("panel", (3, 5, 4), 10.0 * w, "ok" if w <= 3.0 else "failed", w))
        rows.append(("panel", (5, 1, 5), 30.0 - 5.0 * abs(w - 2.0), "ok", w))
    c = claim(
        test="band_wider", substrate="panel", body=[3, 5, 4], against=[5, 1, 5], tolerance=0.5
    )
    r = evaluate(c, table(rows))
    assert r["verdict"] == "inconclusive" and "(3,5,4) fastest at an end" in r["detail"]
    rows[-4] = ("panel", (3, 5, 4), 20.0, "ok", 4.0)  # finished beyond its top: bracketed
    assert evaluate(c, table(rows))["verdict"] in ("holds", "fails")
    # unsettled beyond its top, with no estimate of its error: it may be the top
    rows[-4] = ("panel", (3, 5, 4), 20.0, "not_converged", 4.0)
    r = evaluate(c, table(rows))
    assert r["verdict"] == "inconclusive" and "(3,5,4) fastest at an end" in r["detail"]


def test_inconclusive_is_counted_apart_and_a_check_names_it():
    edge = {("cardboard", (5, 5, 5)): 25.0, ("panel", (5, 5, 5)): 25.0}
    c = claim(test="frequency_spread", tolerance=1.32, basis="qualitative")
    (r,) = claims.evaluate_claims(claims=[c], tables={"s": _frequency_table(edge)})
    s = claims.summary([r])
    assert (s["n_hold"], s["n_inconclusive"], s["n_no_data"]) == (0, 1, 0)
    assert claims.summary_sentences([r]) == ["of 1 qualitative claims, 0 hold, 1 inconclusive"]
    held = {**r, "holds": True, "verdict": "holds"}
    problems, _ = claims.check_claims(current=[r], expected=[held])
    assert problems and "now inconclusive" in problems[0]


def test_strength_follows_the_tolerance_and_the_header_counts_each_basis_apart():
    assert claims.claim_strength(claim(test="factor", tolerance=2.0)) == "weak"
    assert claims.claim_strength(claim(test="factor", tolerance=1.05)) == "strong"
    assert claims.claim_strength(claim(test="speed", tolerance=0.25)) == "weak"
    assert claims.claim_strength(claim(test="speed", tolerance=0.05)) == "strong"
    assert claims.claim_strength(claim(test="optimum")) == "strong"
    assert claims.claim_strength(claim(test="optimum", strength="weak")) == "weak"
    t = table([("panel", (3, 5, 4), 30.0), ("panel", (3, 3, 3), 20.0)])
    cs = [
        claim(id="a", test="optimum", substrate="panel", body=[3, 5, 4]),
        claim(
            id="b",
            test="factor",
            substrate="panel",
            body=[3, 3, 3],
            paper_value=35.0,
            tolerance=2.0,
        ),
        claim(
            id="c",
            test="speed",
            substrate="panel",
            paper_value=29.0,
            tolerance=0.25,
            basis="range-fitted",
        ),
        claim(id="d", test="gain_positive", substrate="panel", body=[3, 5, 4], basis="qualitative"),
    ]
    records = claims.evaluate_claims(claims=cs, tables={"s": t})
    assert [r["verdict"] for r in records] == ["holds"] * 4
    assert [r["strength"] for r in records] == ["strong", "weak", "weak", "strong"]
    by = claims.summary(records)["by_basis"]
    assert list(by) == ["prediction", "range-fitted", "qualitative"]
    assert (by["prediction"]["n_hold"], by["prediction"]["n_hold_weak"]) == (2, 1)
    assert claims.summary_sentences(records) == [
        "of 2 independent predictions, 2 hold (1 of them weakly)",
        "of 1 range-fitted numbers, 1 hold (all weakly)",
        "of 1 qualitative claims, 1 hold",
    ]


def test_the_shipped_claims_have_a_basis_each_and_the_loose_ones_are_weak():
    spec = load_claims()
    by_test = {c.test: c.basis for c in spec.claims}
    assert by_test["factor"] == "prediction" and by_test["optimum"] == "prediction"
    assert by_test["speed"] == "range-fitted" and by_test["law_top"] == "qualitative"
    assert all(claims.claim_strength(c) == "weak" for c in spec.claims if c.test == "factor")


def test_the_substrate_sets_the_height_of_the_peak():
    peaks = {(s, b): 15.0 for s in ("cardboard", "panel") for b in ((1, 1, 1), (5, 5, 5))}
    heights = {
        ("cardboard", (1, 1, 1)): 20.0,
        ("panel", (1, 1, 1)): 25.0,
        ("cardboard", (5, 5, 5)): 20.0,
        ("panel", (5, 5, 5)): 23.0,
    }
    c = claim(test="peak_height_spread", tolerance=0.10)
    r = evaluate(c, _frequency_table(peaks, heights))
    assert r["holds"] is True and r["our_value"] == pytest.approx(0.15)
    heights[("panel", (5, 5, 5))] = 21.0
    assert evaluate(c, _frequency_table(peaks, heights))["holds"] is False


def test_band_of_effective_frequencies():
    rows = []
    for w, wide, narrow in [(1.0, 5, 1), (1.66, 12, 11), (2.32, 11, 2), (2.98, 2, 1)]:
        rows += [("panel", (3, 5, 4), float(wide), "ok", w)]
        rows += [("panel", (5, 1, 5), float(narrow), "ok", w)]
    c = claim(
        test="band_wider", substrate="panel", body=[3, 5, 4], against=[5, 1, 5], tolerance=0.5
    )
    r = evaluate(c, table(rows))  # threshold 6 mm/s: 2 points against 1
    assert r["holds"] is True and r["our_value"] == pytest.approx(0.66)
    rows[5] = ("panel", (5, 1, 5), 7.0, "ok", 2.32)  # now 2 against 2
    assert evaluate(c, table(rows))["holds"] is False


# ------------------------------------------------------------------------- the regression check
def _records() -> list[dict]:
    t = table([("panel", (3, 5, 4), 30.0), ("panel", (3, 3, 3), 20.0)])
    cs = [
        claim(id="a", test="optimum", substrate="panel", body=[3, 5, 4]),
        claim(id="b", test="speed", substrate="panel", paper_value=29.0, tolerance=0.25),
        claim(id="c", test="optimum", substrate="panel", body=[3, 3, 3]),
    ]
    return claims.evaluate_claims(claims=cs, tables={"s": t})


def test_check_passes_on_itself_and_fails_when_an_expected_claim_flips():
    current = _records()
    assert [r["holds"] for r in current] == [True, True, False]
    assert claims.check_claims(current=current, expected=current) == ([], [])
    flipped = copy.deepcopy(current)
    flipped[0]["holds"] = False  # what held now fails
    problems, _ = claims.check_claims(current=flipped, expected=current)
    assert len(problems) == 1 and problems[0].startswith("a: held")
    # a claim that failed and now holds is a note, not a problem
    expected = copy.deepcopy(current)
    expected[2]["holds"] = False
    now = copy.deepcopy(current)
    now[2]["holds"] = True
    assert claims.check_claims(current=now, expected=expected)[0] == []


def test_check_flags_a_number_moved_beyond_its_tolerance_and_a_changed_body():
    current = _records()
    moved = copy.deepcopy(current)
    moved[1]["our_value"] *= 1.009  # within 1 %
    assert claims.check_claims(current=moved, expected=current)[0] == []
    moved[1]["our_value"] = current[1]["our_value"] * 1.02
    problems, _ = claims.check_claims(current=moved, expected=current)
    assert problems and problems[0].startswith("b: our value moved")
    changed = copy.deepcopy(current)
    changed[2]["ours"] = "(4,4,4) (20.00 mm/s)"
    assert any(
        "changed from" in p for p in claims.check_claims(current=changed, expected=current)[0]
    )
    gone = current[:2]
    assert claims.check_claims(current=gone, expected=current)[0] == [
        "c: expected, but no longer evaluated"
    ]


def test_claims_frame_keeps_verdicts_and_rows():
    frame = claims.claims_frame(_records())
    assert list(frame["claim"]) == ["a", "b", "c"]
    assert list(frame["verdict"]) == ["holds", "holds", "fails"]
    assert frame["holds"].dtype == "boolean" and list(frame["rows"][0]) == ["s/0"]


# ------------------------------------------------------------------------------ README block
def _with_titles(records: list[dict]) -> list[dict]:
    return [{**r, "study_title": "Figure 10: the stiffness grid"} for r in records]


def test_readme_block_is_deterministic_and_replaces_only_its_block(tmp_path):
    records = _with_titles(_records())
    block = build.readme_block(records)
    assert block == build.readme_block(copy.deepcopy(records))
    assert block.startswith(build.README_BEGIN) and block.endswith(build.README_END)
    assert "of 3 independent predictions, 2 hold (1 of them weakly), 1 fail" in block
    assert "| it | p | (3,5,4) (30.00 mm/s) | exact | prediction | **holds** |" in block
    assert (
        "| it | p | 30.00 mm/s at our optimum (3,5,4) | within ±25 % | prediction, weak |" in block
    )
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\nbefore\n\n{build.README_BEGIN}\nold\n{build.README_END}\n\nafter\n")
    assert build.update_readme(readme, block) is True
    text = readme.read_text()
    assert text.startswith("# x\n\nbefore\n\n") and text.endswith("\n\nafter\n")
    assert build.readme_block_of(text) == block
    assert build.update_readme(readme, block) is False  # unchanged: not rewritten


def test_readme_block_needs_its_markers_once(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("no markers\n")
    with pytest.raises(Exception, match="markers exactly once"):
        build.update_readme(readme, build.readme_block(_with_titles(_records())))


def test_the_readme_shows_the_tables_of_the_shipped_expected_claims():
    """The README's generated block is what the report makes of expected.json, the claims of the
    last full `make reproduce` (both are written by it)."""
    expected = json.loads((PAPER_DIR / "expected.json").read_text())
    text = (ROOT / "README.md").read_text()
    block = build.readme_block(expected["claims"], expected.get("robustness"))
    assert build.readme_block_of(text) == block


# ---------------------------------------------------------------------- the shipped studies
def test_shipped_manifest_and_claims_validate_and_name_known_studies():
    manifest = load_manifest()
    spec = load_claims()
    ids = [s.id for s in manifest.studies]
    assert ids == ["fig08", "fig10", "fig11", "fig12", "fig13", "table1", "false_law"]
    assert {c.study for c in spec.claims} <= set(ids)
    assert len(spec.claims) == len({c.id for c in spec.claims}) == 35
    for c in spec.claims:
        assert c.test in claims.TESTS and c.source


def _points(study):
    kind = get_kind(study.kind)
    sweep = cfg.load_config(kind.config_model(), resolve(PAPER_DIR / "studies.yaml", study.config))
    return sweep, kind.points(sweep)


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
def test_shipped_study_configs_share_their_points_with_the_stiffness_grid():
    manifest = load_manifest()
    keys = {}
    for study in manifest.studies:
        if study.kind == "optima-runs":
            cfg.load_config(cfg.Experiment, resolve(PAPER_DIR / "studies.yaml", study.config))
            continue
        _sweep, points = _points(study)
        keys[study.id] = {p.key for p in points}
    for subset in ("fig08", "table1", "false_law"):
        assert keys[subset] <= keys["fig10"], subset
    assert len(keys["fig10"]) == 500 and len(keys["fig12"]) == 880 and len(keys["fig13"]) == 300
    assert len(set().union(*keys.values())) == 1680


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
def test_shipped_frequency_grids_are_the_papers():
    manifest = load_manifest()
    sweep, _ = _points(manifest.study("fig12"))
    w = sweep.omega.values()
    assert (w[0], w[-1], len(w)) == (1.0, 29.38, 44)
    assert [s.name for s in sweep.substrates] == ["cardboard", "cloth", "panel", "pomc"]
    sweep, _ = _points(manifest.study("fig13"))
    w = sweep.omega.values()
    assert (w[0], w[-1], len(w)) == (1.0, 49.84, 75)
    sweep, _ = _points(manifest.study("false_law"))
    bodies = [tuple(m.label for m in js) for js in sweep.joint_sets]
    assert bodies[0] == (3, 5, 4) and len(bodies) == 41
    assert all(a > b <= c for a, b, c in bodies[1:])


def test_a_folded_rival_leaves_the_optimum_open_and_is_named_folded():
    """A folded body (no error bound) faster than the paper's one keeps its optimum claim open,
    however far ahead it is, and the report says it folded instead of giving a bound."""
    rows = [
        ("panel", (3, 5, 4), 30.0, "ok", 15.7, 0.001),
        ("panel", (1, 1, 5), 54.0, "not_converged", 15.7, None),
        ("panel", (1, 1, 1), 10.0, "ok", 15.7, 0.001),
    ]
    t = table(rows)
    t.loc[1, "steady_error_mm_s"] = float("nan")  # as a folded run's row has it
    t["message"] = ["", "folded body: a joint bends by 2.70 rad ...", ""]
    r = evaluate(claim(test="optimum", substrate="panel", body=[3, 5, 4]), t)
    assert r["verdict"] == "inconclusive" and r["our_value"] == 2
    assert r["ours"] == "(1,1,5) (54.00 mm/s, folded)"
    assert "left open by: (1,1,5) 54.00 folded mm/s" in r["detail"]
    t["message"] = ""  # the same row unsettled for another reason reads as an infinite bound
    r = evaluate(claim(test="optimum", substrate="panel", body=[3, 5, 4]), t)
    assert r["ours"] == "(1,1,5) (54.00 mm/s)" and "(1,1,5) 54.00 ± inf" in r["detail"]
