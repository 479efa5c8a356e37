"""``undulate calibrate`` with discrete alternatives and held-out claims, through real
simulations on a tiny problem (an 8-body stiffness study on cardboard, a short settling
protocol): every alternative's search effort is recorded, the report's claims that the targets
do not encode are judged before and after each fit by the report's own tests, a lost claim is
said in the summary, and the shipped alternative follows the written rule."""

from __future__ import annotations

import json
import textwrap

import pytest
import yaml

from undulate import config as cfg
from undulate.calibration.choice import choose
from undulate.config.loading import experiment_at
from undulate.sweeps.batch import evaluate
from undulate.sweeps.execution import ExecutionSettings

from .helpers import ROOT, run_cli, settling

SIMULATE = ROOT / "configs" / "experiments" / "simulate.yaml"
PROTOCOL = settling(0.1)
OVERRIDES = [s for s in PROTOCOL if s != "--set"]
MU0, MU_TARGET = 0.06, 0.12  # the experiment's tangential plateau, and the targets'


def speed(body, mu, store):
    base = cfg.load_config(cfg.Experiment, SIMULATE, OVERRIDES)
    exp = experiment_at(base, {"substrate.tangential.mu_inf": mu, "joints": list(body)})
    (row,) = evaluate([exp], ExecutionSettings(n_jobs=1), store_dir=store)
    assert row["status"] == "ok", row
    return row["speed_mm_s"]


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    """Targets: the speed of (5,1,5) at mu_t = 0.12 (the fit moves mu_t from 0.06 there).
    Claims: that speed itself (targeted), the speed of (1,1,1) within 2 % of its value at the
    initial mu_t (held out: holds before, is lost by the fit) and the optimum of the study
    (held out)."""
    tmp = tmp_path_factory.mktemp("heldout")
    v_target = speed([5, 1, 5], MU_TARGET, tmp / "truth")
    v_111 = speed([1, 1, 1], MU0, tmp / "truth")
    sweep = yaml.safe_load((ROOT / "configs" / "experiments" / "paper" / "fig10.yaml").read_text())
    sweep.update(substrates=["cardboard"], materials=[1, 5])
    (tmp / "grid.yaml").write_text(yaml.safe_dump(sweep))
    (tmp / "studies.yaml").write_text(
        textwrap.dedent(
            """\
            paper: "a tiny test paper"
            claims: claims.yaml
            studies:
              - {id: grid, title: "grid", kind: sweep-stiffness, config: grid.yaml}
            """
        )
    )
    claims = [
        {"id": "grid.speed.cardboard", "study": "grid", "source": "s", "statement": "s",
         "test": "speed", "paper": "x", "paper_value": v_target, "substrate": "cardboard",
         "tolerance": 0.25},
        {"id": "grid.factor.cardboard", "study": "grid", "source": "s", "statement": "s",
         "test": "factor", "paper": "x", "paper_value": v_111, "substrate": "cardboard",
         "body": [1, 1, 1], "tolerance": 1.3},
        {"id": "grid.optimum.cardboard", "study": "grid", "source": "s", "statement": "s",
         "test": "optimum", "paper": "x", "substrate": "cardboard", "body": [5, 1, 5]},
    ]  # fmt: skip
    (tmp / "claims.yaml").write_text(yaml.safe_dump({"paper": "x", "claims": claims}))
    targets = tmp / "targets.yaml"
    targets.write_text(
        "observations:\n"
        f"  - {{kind: speed, substrate: cardboard, joints: [5, 1, 5], value_mm_s: {v_target!r},"
        " sigma_mm_s: 0.1}\n"
        "parameters:\n"
        "  - {name: mu_t, paths: [substrate.tangential.mu_inf], low: 0.02, high: 0.2,"
        f" scale: log, initial: {MU0!r}}}\n"
        "alternatives:\n"
        "  body: [default, wheels]\n"
    )
    out = tmp / "fit"
    code, output = run_cli(
        "calibrate", "--targets", str(targets), *PROTOCOL, "--n-starts", "1",
        "--max-nfev", "8", "--no-profiles", "--n-jobs", "1", "--held-out", "grid",
        "--manifest", str(tmp / "studies.yaml"), "--out", str(out),
    )  # fmt: skip
    assert code == 0, output
    return json.loads((out / "fit.json").read_text()), (out / "summary.txt").read_text(), output


def test_every_alternative_gets_the_same_search_and_says_what_it_used(case):
    doc, summary, _ = case
    alts = doc["alternatives"]
    assert [a["label"] for a in alts] == ["body=default", "body=wheels"]
    for a in alts:
        s = a["search"]
        assert s["n_evaluations"] == a["n_evaluations"] > 1  # no profiles: the search only
        assert s["n_runs_requested"] >= s["n_evaluations"] and s["n_starts_run"] == 1
        assert a["starts"][0]["initial_unit"] == alts[0]["starts"][0]["initial_unit"]
        # the table's columns: evaluations and runs, per alternative
        row = next(line for line in summary.splitlines() if line.startswith(a["label"]))
        assert f" {s['n_evaluations']} " in row and f" {s['n_runs_requested']} " in row
    assert "equal search for every alternative: 1 start(s)" in summary
    assert "at most 8 residual evaluations per start" in doc["equal_search"]


def test_held_out_claims_are_judged_before_and_after_each_fit(case):
    doc, summary, _ = case
    assert doc["held_out_mode"] == "grid"
    assert doc["targeted_claims"] == ["grid.speed.cardboard"]
    assert doc["held_out_claims"] == ["grid.factor.cardboard", "grid.optimum.cardboard"]
    default = doc["alternatives"][0]
    est = default["parameters"][0]["estimate"]
    assert est == pytest.approx(MU_TARGET, rel=0.05)  # the fit reached its target
    claims = {c["claim"]: c for c in default["held_out"]["claims"]}
    assert set(claims) == {"grid.factor.cardboard", "grid.optimum.cardboard"}
    factor = claims["grid.factor.cardboard"]
    # at the initial values (1,1,1) runs at the speed the claim states: it holds; at the fit
    # the doubled tangential friction changes that speed by more than 30 %: it is lost (the
    # tolerance is wider than the short protocol's error bounds, 10 %, so "holds" is decided)
    assert factor["before"] == "holds" and factor["after"] == "fails" and factor["lost"]
    assert factor["ours_before"] != factor["ours_after"]
    assert "grid.factor.cardboard" in default["held_out"]["lost"]
    assert default["chi2"] < default["chi2_initial"]
    assert "HELD-OUT CLAIMS LOST: body=default improves its targets" in summary
    assert "grid.factor.cardboard (holds -> fails" in summary
    (row,) = [x for x in summary.splitlines() if x.strip().startswith("grid.factor.cardboard ")]
    assert row.split() == ["grid.factor.cardboard", "h>f", "h>f"]  # both layouts lose it
    # the study's (5,1,5) at the initial values and at the fit is the fit's own run, found in
    # the point store: only the bodies the fit did not run are new
    assert default["held_out"]["n_runs_requested"] == 16  # 8 bodies, before and after
    assert default["held_out"]["n_runs_computed"] == 14  # (5,1,5) twice from the fit's runs


def test_the_shipped_alternative_follows_the_written_rule(case):
    doc, summary, _ = case
    alts = doc["alternatives"]
    lost = [a["held_out"]["lost"] for a in alts]
    best, rule = choose([a["search"]["criterion"] for a in alts], lost)
    assert doc["best"] == best and doc["best_by"] == rule
    assert "among the alternatives that lose no held-out claim" in rule
    assert f"best (*): {alts[best]['label']} (chosen by" in summary


def test_a_contact_layout_alternative_and_a_contact_shift_are_written_to_the_body_file(tmp_path):
    from .helpers import SHORT

    targets = tmp_path / "targets.yaml"
    targets.write_text(
        textwrap.dedent(
            """\
            observations:
              - {kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 1.0,
                 sigma_mm_s: 1.0}
            parameters:
              - {name: shift, paths: [body.contacts.*.along_m], low: -0.01, high: 0.025,
                 initial: 0.0}
            alternatives:
              body.contacts:
                - [{along_m: 0.0, across_m: 0.0, share: 1.0}]
                - [{along_m: 0.0, across_m: 0.02, share: 0.5},
                   {along_m: 0.0, across_m: -0.02, share: 0.5}]
            """
        )
    )
    out = tmp_path / "fit"
    code, output = run_cli(
        "calibrate", "--targets", str(targets), *SHORT, "--n-starts", "1", "--max-nfev", "2",
        "--no-profiles", "--n-jobs", "1", "--out", str(out),
    )  # fmt: skip
    assert code == 0, output
    doc = json.loads((out / "fit.json").read_text())
    chosen = doc["alternatives"][doc["best"]]
    body = cfg.load_config(cfg.Body, out / "configs" / "body" / "default.yaml")
    layout = chosen["alternative"]["body.contacts"]
    assert [c.across_m for c in body.contacts] == [c["across_m"] for c in layout]
    (shift,) = chosen["parameters"]
    assert all(c.along_m == pytest.approx(shift["estimate"]) for c in body.contacts)
    assert all(c.source == "fitted" for c in body.contacts)
    # the two layouts stay apart in the summary's table
    rows = {line.split(">")[0] for line in output.splitlines() if line.startswith("body.contacts=")}
    assert rows == {"body.contacts=<list of 1 #a7ccd6", "body.contacts=<list of 2 #52fd32"}, output
