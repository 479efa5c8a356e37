"""The choice among a calibration's alternatives: the written rule (held-out claims, then
AICc), the notes that say what was passed over or traded, and which of the report's claims a
targets file encodes (the shipped paper_fig10.yaml)."""

from __future__ import annotations

import math
from types import SimpleNamespace

from undulate.calibration.choice import (
    RULE_AICC,
    RULE_HELD_OUT,
    HeldOut,
    Judgement,
    choice_notes,
    choose,
    compare,
)
from undulate.calibration.outputs import held_out_lines
from undulate.calibration.targets import load_targets
from undulate.config import CONFIG_ROOT
from undulate.report.heldout import targeted_claims
from undulate.report.spec import load_claims


def judged(**verdicts):
    return Judgement([{"id": k, "verdict": v, "ours": v} for k, v in verdicts.items()])


def test_without_held_out_claims_the_lowest_criterion_wins():
    assert choose([5.0, 3.0, 4.0], None) == (1, RULE_AICC)


def test_an_alternative_that_loses_a_held_out_claim_is_passed_over():
    best, rule = choose([5.0, 3.0, 4.0], [[], ["law"], []])
    assert (best, rule) == (2, RULE_HELD_OUT)
    held = [HeldOut(), HeldOut(compare(judged(law="holds"), judged(law="fails"))), HeldOut()]
    (note,) = choice_notes(["a", "b", "c"], [5.0, 3.0, 4.0], held, best)
    assert note.startswith("not chosen: b has the lowest AICc (3 against 4)") and "law" in note


def test_when_every_alternative_loses_claims_the_fewest_lost_then_aicc_and_it_is_said():
    assert choose([1.0, 2.0, 3.0], [["x", "y"], ["x"], ["y"]])[0] == 1
    assert choose([math.inf, 2.0], [["x"], ["y"]])[0] == 1
    held = [HeldOut(compare(judged(x="holds"), judged(x="inconclusive")))]
    notes = choice_notes(["a"], [1.0], held, 0)
    assert notes == ["TRADED: every alternative loses held-out claims; the chosen one loses x"]


def test_lost_and_gained_are_holds_before_and_not_after_and_the_reverse():
    changes = compare(
        judged(a="holds", b="fails", c="holds", d="no data"),
        judged(a="fails", b="holds", c="holds", d="holds", e="holds"),
    )
    held = HeldOut(changes)
    assert held.lost == ["a"] and held.gained == ["b", "d", "e"]
    assert held.counts() == (2, 4, 5)


def test_the_summary_says_when_a_fit_improves_its_targets_while_losing_a_claim():
    held = HeldOut(compare(judged(law="holds", other="fails"), judged(law="fails", other="fails")))
    improving = SimpleNamespace(chi2_initial=10.0, information=lambda: {"cost": 1.0})
    lines = held_out_lines([({"actuation.mode": "relative"}, improving)], [held], "grid")
    assert "(1) actuation.mode=relative: 1 -> 0 of 2; loses law" in lines[1]
    # per claim, before>after
    assert lines[3].split() == ["law", "h>f"] and lines[4].split() == ["other", "f>f"]
    assert lines[5] == (
        "HELD-OUT CLAIMS LOST: actuation.mode=relative improves its targets (cost 5 -> 1) "
        "while losing law (holds -> fails: ours holds -> fails)"
    )
    # no line when nothing is lost
    kept = HeldOut(compare(judged(law="holds"), judged(law="holds")))
    assert not any("LOST" in x for x in held_out_lines([({}, improving)], [kept], "grid"))


def test_the_claims_the_shipped_figure_10_targets_encode():
    targets, _ = load_targets(CONFIG_ROOT / "targets" / "paper_fig10.yaml")
    claims = load_claims().claims
    encoded = set(targeted_claims(claims, targets))
    for s in ("cardboard", "cloth", "panel", "pomc"):
        # grid optimum (than: grid), its speed, the best uniform body; table 1's simulated
        # optimum is the same body: its speed and its gain over the uniform bodies
        assert {f"fig10.optimum.{s}", f"fig10.speed.{s}", f"fig08.best-uniform.{s}"} <= encoded
        assert f"table1.simulated-optimum.gain.{s}" in encoded
    assert "false-law.panel" in encoded  # (3,5,4) faster than every other panel body
    held = {c.id for c in claims} - encoded
    assert "fig10.law" in held and "table1.experimental-optimum.speed.pomc" in held
    assert {c.id for c in claims if c.study in ("fig12", "fig13")} <= held


def test_the_alternatives_targets_compare_eight_alternatives_and_shift_the_contacts():
    from pathlib import Path

    from undulate import config as cfg
    from undulate.calibration.outputs import choice_label
    from undulate.calibration.problem import (
        SimulationEvaluator,
        build_problem,
        value_in_experiment,
    )
    from undulate.calibration.workflow import alternatives

    targets, _ = load_targets(CONFIG_ROOT / "targets" / "paper_fig10_alternatives.yaml")
    base = cfg.load_config(cfg.Experiment, CONFIG_ROOT / "experiments" / "simulate.yaml")
    evaluator = SimulationEvaluator(base=base, store_dir=Path("unused"))
    choices = alternatives(targets)
    assert len({choice_label(c) for c in choices}) == 8  # told apart in the summary
    for choice in choices:
        problem = build_problem(
            targets,
            parameters=targets.parameters,
            choice=choice,
            initial_from=value_in_experiment(evaluator),
        )
        k = problem.names.index("contact_shift_m")
        for u, shift in ((0.0, -0.01), (1.0, 0.025)):
            unit = problem.initial_unit()
            unit[k] = u
            exp = evaluator.build(problem.requests(problem.values(unit), [0])[0])
            layout = choice["body.contacts"]
            assert len(exp.body.contacts) == len(layout)
            assert all(c.along_m == shift for c in exp.body.contacts)
            assert [c.across_m for c in exp.body.contacts] == [c["across_m"] for c in layout]
            assert exp.actuation.servo.model == choice["actuation.servo"]["model"]
