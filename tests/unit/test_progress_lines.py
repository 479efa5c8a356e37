"""Progress that says where a long search is: optimize's line after each generation."""

from __future__ import annotations

from undulate.studies.optimize import _generation_line


def test_the_generation_line_gives_the_generation_evaluations_and_best_so_far():
    state = {
        "generation": 2,
        "records": [
            {"feasible": True, "speed_mm_s": 20.0, "cost_of_transport": 1.5},
            {"feasible": False, "speed_mm_s": 40.0, "cost_of_transport": 0.5},
            {"feasible": True, "speed_mm_s": 23.5, "cost_of_transport": 1.2},
        ],
    }
    line = _generation_line(state, 10, "speed", 4.21)
    assert line == (
        "generation 2/10: 3 evaluations (2 feasible), 4.2 s; fastest so far: 23.50 mm/s"
    )  # the infeasible 40 mm/s is not a best
    cot = _generation_line(state, 10, "cost_of_transport", 1.0)
    assert cot.endswith("best so far: cost of transport 1.2")
    none = _generation_line({"generation": 1, "records": [{"feasible": False}]}, 5, "speed", 1.0)
    assert none.endswith("no feasible design yet")
