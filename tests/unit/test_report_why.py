"""Why a claim fails: the calibration's fit.json and the reach scans' tables, read as they are
written, and what the report says when they are absent."""

from __future__ import annotations

import json

import pandas as pd

from undulate.report import why


def _term(faster: str, other: str, predicted: float) -> dict:
    return {
        "kind": "order",
        "label": f"cardboard grid optimum: {faster} > {other}",
        "margin": 0.0,
        "predicted": predicted,
        "unit": "fraction",
    }


def _fit(tmp_path):
    folder = tmp_path / "calibrate"
    folder.mkdir()
    terms = [
        {"kind": "speed", "label": "cardboard optimum speed", "predicted": 22.9},
        _term("(3,5,4)", "(1,1,1)", 0.39),
        _term("(3,5,4)", "(4,5,4)", -0.105),
        _term("(3,5,4)", "(5,5,4)", -0.02),
    ]
    params = [
        {"name": "mu_t_inf[cardboard]", "substrate": "cardboard", "estimate": 0.0558},
        {"name": "mu_t_inf[pomc]", "substrate": "pomc", "estimate": 0.3},
        {"name": "beta", "estimate": 6.2},
    ]
    doc = {"best": 0, "alternatives": [{"terms": terms, "parameters": params}]}
    (folder / "fit.json").write_text(json.dumps(doc))
    return folder


def _reach(tmp_path):
    folder = tmp_path / "reach" / "absolute"
    folder.mkdir(parents=True)
    rows = []
    for mu_n, fastest in ((0.3, "(5,5,2)"), (0.6, "(5,5,3)"), (1.2, "(5,5,4)")):
        for mu_t in (0.02, 0.1):
            rows.append(
                {
                    "observation": "cardboard grid optimum",
                    "substrate": "cardboard",
                    "substrate.normal.mu_inf": mu_n,
                    "substrate.tangential.mu_inf": mu_t,
                    "faster": "(3,5,4)",
                    "rank": 3.0 if mu_n == 1.2 else 5.0,
                    "n_bodies": 125,
                    "holds": False,
                    "fastest": fastest,
                    "gap_mm_s": 1.0,
                }
            )
    pd.DataFrame(rows).to_parquet(folder / "reach.parquet")
    return tmp_path / "reach"


def _record(test="optimum", verdict="fails", substrate="cardboard"):
    return {"test": test, "verdict": verdict, "substrate": substrate}


def test_a_failing_optimum_says_what_the_calibration_and_the_reach_scan_found(tmp_path):
    ev = why.load_evidence(calibration_dirs=[_fit(tmp_path)], reach_dir=_reach(tmp_path))
    assert ev.orders["cardboard grid optimum"] == "(3,5,4)" and not ev.problems
    text = " ".join(why.explain(_record(), [3, 5, 4], ev))
    assert "(3,5,4) beats 1 of the 3 bodies" in text and "ranks 3" in text
    assert "closest challenger (4,5,4) is 10.5 % faster" in text
    assert "mu_t_inf[cardboard] 0.0558" in text and "pomc" not in text  # its substrate's only
    assert "holds at none of its 6 points; best rank 3 of 125" in text
    assert "set mostly by normal.mu_inf: 0.3 (5,5,2), 0.6 (5,5,3), 1.2 (5,5,4)" in text


def test_without_the_studies_it_names_the_make_targets(tmp_path):
    ev = why.load_evidence(calibration_dirs=[tmp_path / "none"], reach_dir=tmp_path / "none")
    text = " ".join(why.explain(_record(), [3, 5, 4], ev))
    assert "make calibrate" in text and "make reach" in text


def test_claims_that_hold_or_that_no_study_orders_are_said_so(tmp_path):
    ev = why.load_evidence(calibration_dirs=[_fit(tmp_path)], reach_dir=None)
    assert why.explain(_record(verdict="holds"), [3, 5, 4], ev) == []
    # the robot's optimum (3,4,2) is no ordering of the targets file
    (only,) = why.explain(_record(test="factor"), [3, 4, 2], ev)
    assert only.startswith("No study of undulate examines this claim")
    (only,) = why.explain(_record(test="peak_height_spread", substrate=None), None, ev)
    assert only.startswith("No study")


def test_an_unreadable_fit_is_a_note_not_a_crash(tmp_path):
    folder = tmp_path / "calibrate"
    folder.mkdir()
    (folder / "fit.json").write_text("{not json")
    ev = why.load_evidence(calibration_dirs=[folder], reach_dir=None)
    assert ev.fit is None and ev.problems and "cannot be read" in ev.problems[0]
    assert "make calibrate" in " ".join(why.explain(_record(), [3, 5, 4], ev))


def test_a_failing_held_out_claim_says_what_the_calibration_did_to_it(tmp_path):
    folder = _fit(tmp_path)
    doc = json.loads((folder / "fit.json").read_text())
    doc["alternatives"][0]["held_out"] = {
        "claims": [
            {"claim": "fig10.law", "before": "holds", "after": "fails", "lost": True,
             "gained": False, "ours_before": "5 of 5", "ours_after": "3 of 5"},
        ]
    }  # fmt: skip
    (folder / "fit.json").write_text(json.dumps(doc))
    ev = why.load_evidence(calibration_dirs=[folder], reach_dir=None)
    record = {"id": "fig10.law", "test": "law_top", "verdict": "fails", "substrate": None}
    (text,) = why.explain(record, None, ev)
    assert "holds this claim out of its targets and loses it" in text
    assert "holds at the initial values (ours 5 of 5) and fails at the fit (ours 3 of 5)" in text
    # a claim the calibration did not judge: as before
    other = {"id": "fig12.x", "test": "frequency_range", "verdict": "fails", "substrate": None}
    assert why.explain(other, None, ev)[0].startswith("No study of undulate examines")
