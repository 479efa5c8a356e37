"""The steady-state estimate and the ``converged`` stop (docs/model.md §7, steady state).

- The estimator (:mod:`undulate.steady`) on sequences whose limit is known: a geometric tail
  (exact), an oscillating one, a linear drift (no limit), two modes, a body at rest (the
  absolute floor); the slow mode near its turning point is the real (5, 1, 5) run below.
- ``stop: fixed`` is main's physics to the last bit: the numbers recorded from main (commit
  6a92fb3) before the stop existed, in ``data/stop_fixed_baseline.json`` (metrics as hex,
  evaluations, a hash of ``q``), made by ``_baseline_run`` (``python -m tests.unit.test_steady``
  prints them again).
- The issue's table as a test: the ``converged`` stop's window speed is within the budget of a
  long reference computed here, or the run is labelled not converged; the old 20-period run of
  (5, 1, 5) is not labelled converged.
- The bounds: at least ``min_periods``, at most ``max_periods`` / ``max_time_s``; config errors
  name the field, the value and the range.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import build_fingerprint, load_experiment
from undulate import config as cfg
from undulate import steady
from undulate.errors import ConfigError
from undulate.metrics import compute_metrics, not_converged_message
from undulate.simulation import simulate
from undulate.steady import UNSTABLE_MULTIPLIER

BASELINE = json.loads((Path(__file__).parent / "data" / "stop_fixed_baseline.json").read_text())
T = 0.4  # a drive period [s]
BUDGET = {"n_avg": 5, "period_s": T, "rtol": 1e-4, "atol_m_s": 5e-6}


# ---------------------------------------------------------------- the estimator
def test_a_geometric_tail_is_extrapolated_exactly():
    k = np.arange(1, 31)
    d = 8e-3 + 2e-3 * 0.7**k  # limit 8 mm per period: 20 mm/s
    est = steady.estimate(d, **BUDGET)
    assert est.limit_m_s == pytest.approx(8e-3 / T, rel=1e-12)
    # the window (periods 26-30) is still above the limit by the tail's mean over it
    tail = np.mean(2e-3 * 0.7 ** k[-5:]) / T
    # and it still drifts: the slope over the last quarter (8 periods), over the horizon
    slope = abs(np.polyfit(k[-8:], d[-8:], 1)[0]) / T
    expected = tail + slope * steady.DRIFT_HORIZON_PERIODS
    assert est.error_m_s == pytest.approx(expected, rel=1e-6)
    assert est.settled == (expected <= max(1e-4 * 8e-3 / T, 5e-6))


def test_the_error_falls_with_the_periods_and_the_label_follows_the_budget():
    k = np.arange(1, 81)
    d = 8e-3 + 2e-3 * 0.8**k
    labels = [steady.estimate(d[:n], **BUDGET).settled for n in range(10, 81)]
    errors = [steady.estimate(d[:n], **BUDGET).error_m_s for n in range(10, 81)]
    assert all(b < a for a, b in itertools.pairwise(errors))
    first = labels.index(True)
    assert not any(labels[:first]) and all(labels[first:])
    # where it first says settled, the true error of the window is inside the budget
    n = 10 + first
    true = abs(np.mean(d[n - 5 : n]) / T - 8e-3 / T)
    assert true <= max(1e-4 * 8e-3 / T, 5e-6)


def test_an_oscillating_tail_has_its_mean_as_limit():
    k = np.arange(1, 41)
    d = 8e-3 + 1e-3 * (-0.6) ** k
    assert steady.estimate(d, **BUDGET).limit_m_s == pytest.approx(8e-3 / T, rel=1e-12)


def test_a_linear_drift_never_settles():
    d = 8e-3 + 1e-7 * np.arange(40)  # 0.25 um/s more every period, no limit
    est = steady.estimate(d, **BUDGET)
    assert not est.settled and math.isinf(est.error_m_s)


def test_two_modes_of_similar_size_are_not_taken_for_one():
    k = np.arange(1, 13)
    d = 8e-3 + 1e-3 * 0.9**k - 1e-3 * 0.5**k
    est = steady.estimate(d, **BUDGET)
    assert not est.settled
    assert est.error_m_s >= abs(est.limit_m_s - 8e-3 / T)  # the error covers the miss


def test_a_body_at_rest_uses_the_absolute_floor():
    rng = np.random.default_rng(5)
    d = 1e-9 * rng.standard_normal(30)  # noise around zero: 2.5e-9 m/s
    est = steady.estimate(d, **BUDGET)
    assert est.budget_m_s == 5e-6 and est.settled


def test_too_few_periods_give_no_estimate():
    est = steady.estimate(np.full(4, 8e-3), **BUDGET)
    assert not est.settled and math.isnan(est.limit_m_s)


# ---------------------------------------------------------------- stop: fixed is main's
def _same_build() -> bool:
    return build_fingerprint() == BASELINE["fingerprint"]


def _baseline_run(*overrides: str) -> dict:
    exp = load_experiment(*overrides)
    traj = simulate(exp)
    m = compute_metrics(traj, exp).flat()
    return {
        "overrides": list(overrides),
        "n_rhs_evals": traj.n_rhs_evals,
        "q_sha256": hashlib.sha256(np.ascontiguousarray(traj.q).tobytes()).hexdigest(),
        "metrics": {
            k: float(v).hex() for k, v in m.items() if k in BASELINE["runs"]["default"]["metrics"]
        },
    }


@pytest.mark.parametrize("case", list(BASELINE["runs"]))
def test_stop_fixed_gives_mains_numbers(case):
    stored = BASELINE["runs"][case]
    run = _baseline_run("protocol.stop=fixed", *stored["overrides"])
    assert run["n_rhs_evals"] == stored["n_rhs_evals"]
    if _same_build():
        assert run["q_sha256"] == stored["q_sha256"]
        assert run["metrics"] == stored["metrics"]
    else:
        for key, value in stored["metrics"].items():
            got = float.fromhex(run["metrics"][key])
            np.testing.assert_allclose(got, float.fromhex(value), rtol=1e-12, atol=1e-300)


def test_a_stored_config_without_stop_is_a_fixed_run():
    # configs stored before the stop existed have no ``stop``: they keep their meaning
    doc = load_experiment("protocol.stop=fixed").model_dump(mode="json")
    assert "stop" not in doc["protocol"]
    assert cfg.Experiment.model_validate(doc).protocol.stop == "fixed"
    converged = load_experiment().model_dump(mode="json")  # the shipped configs' stop
    assert converged["protocol"]["stop"] == "converged" and "n_periods" not in converged["protocol"]
    assert cfg.Experiment.model_validate(converged).protocol.stop == "converged"


def test_n_periods_with_the_converged_stop_is_refused():
    with pytest.raises(ConfigError, match=r"n_periods \(40\) does nothing with stop: converged"):
        load_experiment("protocol.n_periods=40")
    assert load_experiment("protocol.stop=fixed", "protocol.n_periods=40").protocol.n_periods == 40


def test_stop_fixed_leaves_its_stop_fields_out_of_the_dump():
    dump = load_experiment("protocol.stop=fixed").protocol.model_dump(mode="json")
    assert not set(dump) & {"stop", "min_periods", "max_periods", "max_time_s", "steady_rtol"}
    converged = load_experiment("protocol.stop=converged").protocol.model_dump(mode="json")
    assert converged["stop"] == "converged" and converged["max_periods"] == 400
    budget = load_experiment("protocol.stop=fixed", "protocol.steady_rtol=0.001")
    assert budget.protocol.model_dump(mode="json")["steady_rtol"] == 0.001  # it changes labels


# ---------------------------------------------------------------- the table
def _speed(*overrides: str) -> tuple[float, object]:
    exp = load_experiment(*overrides)
    m = compute_metrics(simulate(exp), exp)
    return m.speed_mm_s, m


# (overrides, reference periods): the reference is the window of a long, tight run
TABLE = {
    "(3,5,4) cardboard 15.7 rad/s": ((), 300),
    "(3,5,4) cardboard 40 rad/s": (("actuation.omega_rad_s=40",), 400),
    "(3,5,4) panel relative": (("substrate=panel", "actuation=relative"), 100),
    "(5,1,5) cardboard": (("joints=[5, 1, 5]",), 120),
}


@pytest.mark.parametrize("case", list(TABLE))
def test_converged_stop_is_inside_the_budget_of_a_long_reference(case):
    overrides, long_periods = TABLE[case]
    speed, m = _speed(*overrides, "protocol.stop=converged")
    reference, _ = _speed(
        *overrides,
        "protocol.stop=fixed",
        f"protocol.n_periods={long_periods}",
        "solver.rtol=1e-10",
        "solver.atol=1e-12",
    )
    budget = max(1e-4 * abs(reference), 0.005)
    if m.converged:
        assert abs(speed - reference) <= budget, (speed, reference, m.periods_integrated)
        assert m.periods_integrated < long_periods
        # the estimate said so, and it was not far off the true error
        assert m.steady_error_mm_s <= budget
    else:  # unsettled: it ran to its most periods, or found a gait a body does not stay on
        exp = load_experiment(*overrides, "protocol.stop=converged")
        most = exp.protocol.max_periods_at(exp.actuation.omega_rad_s)
        assert m.periods_integrated == most or m.gait_multiplier > UNSTABLE_MULTIPLIER
    if case == "(5,1,5) cardboard":
        # it has no steady state within hundreds of periods: the straight gait the jump finds
        # is unstable, and a run from rest drifts away from it (tests/unit/test_orbit.py)
        assert not m.converged


def _long_reference(*overrides):
    """The speed of a 150-period rtol-1e-10 run [mm/s] and the budget around it [mm/s]."""
    reference, _ = _speed(
        *overrides,
        "protocol.stop=fixed",
        "protocol.n_periods=150",
        "solver.rtol=1e-10",
        "solver.atol=1e-12",
    )
    return reference, max(1e-4 * abs(reference), 0.005)


@pytest.mark.parametrize("substrate", ["cloth", "panel"])
def test_a_slow_drift_after_period_20_is_not_taken_for_a_steady_state(substrate):
    # (5, 1, 5) on cloth and panel settles to 1e-3 mm/s around period 20, then drifts by about
    # 1e-4 mm/s per period for hundreds of periods: the estimate without its drift term said
    # converged at period 20, 2.3-2.6 budgets off a 32 s reference and far more off longer ones
    overrides = (f"substrate={substrate}", "joints=[5, 1, 5]")
    speed, m = _speed(*overrides, "protocol.stop=converged")
    at_20, m20 = _speed(*overrides, "protocol.stop=fixed")
    reference, budget = _long_reference(*overrides)
    assert abs(at_20 - reference) > budget  # a stop at period 20 would be a wrong label
    assert not m20.converged and m20.steady_error_mm_s > budget
    if m.converged:
        assert abs(speed - reference) <= budget, (speed, reference, m.periods_integrated)
    else:  # unsettled: it ran to its most periods, or the gait it jumped to is unstable
        exp = load_experiment(*overrides, "protocol.stop=converged")
        most = exp.protocol.max_periods_at(exp.actuation.omega_rad_s)
        assert m.periods_integrated == most or m.gait_multiplier > UNSTABLE_MULTIPLIER
    # the plain stop (no jump) integrates the drift out and gives up at its most periods
    plain = load_experiment(*overrides, "protocol.stop=converged", "protocol.jump_periods=0")
    m_plain = compute_metrics(simulate(plain), plain)
    if not m_plain.converged:
        assert m_plain.periods_integrated == plain.protocol.max_periods_at(15.7)
    else:
        assert abs(m_plain.speed_mm_s - reference) <= budget


def _replayed_stops(exp, n_periods):
    """The marks where the stop would say settled, and the window speeds there [mm/s], on the
    run ``exp`` integrated in one piece for ``n_periods`` (the stop's runs step to every mark:
    another step sequence at the same tolerances)."""
    doc = exp.model_dump(mode="json")
    kept = {k: v for k, v in doc["protocol"].items() if k not in exp.protocol.stop_fields}
    doc["protocol"] = {**kept, "stop": "fixed", "n_periods": n_periods}
    q = simulate(cfg.Experiment.model_validate(doc)).q
    lengths, masses = np.asarray(exp.body.lengths_m()), np.asarray(exp.body.masses_kg())
    spp = exp.protocol.samples_per_period
    out = []
    for k in range(exp.protocol.min_periods, n_periods + 1):
        est = steady.steady_of_samples(q[: k * spp + 1], lengths, masses, exp)
        if est.settled:
            out.append((k, 1e3 * est.window_m_s))
    return out


def test_a_slow_body_at_the_floor_is_not_labelled_by_the_integrators_noise():
    # PoMC (5, 1, 5) moves at 0.05 mm/s, so its budget is the 0.005 mm/s floor; integrated in
    # one piece at rtol 1e-6 its estimate dips under the floor at periods 24-27 while the window
    # is 0.045 mm/s off a 300-period rtol-1e-12 reference (docs/model.md §6): the shipped
    # tolerances of the converged stop must not let that happen
    overrides = ("substrate=pomc", "joints=[5, 1, 5]")
    exp = load_experiment(*overrides)
    stops = _replayed_stops(exp, 60)
    reference, budget = _long_reference(*overrides)
    off = [(k, v) for k, v in stops if abs(v - reference) > budget]
    assert not off, (off, reference)


def test_the_old_fixed_run_of_515_is_not_labelled_converged():
    _, m = _speed("joints=[5, 1, 5]", "protocol.stop=fixed")
    assert m.periods_integrated == 20
    assert m.convergence_rel_change < 0.01  # what the old label looked at said converged
    assert not m.converged and m.steady_rel_change > 1e-2


def test_the_solve_ivp_path_stops_the_same_way():
    stop = ("substrate=panel", "actuation=relative", "protocol.stop=converged")
    short = ("protocol.min_periods=6", "protocol.max_periods=12")
    compiled, mc = _speed(*stop, *short)
    reference, mr = _speed(*stop, *short, "solver.integrator=solve_ivp")
    # each restart of solve_ivp at a mark changes the last digits: the stop may come later
    assert mc.converged and mr.converged and 6 <= mr.periods_integrated <= 12
    assert abs(reference - compiled) <= max(1e-4 * abs(reference), 0.005)


# ---------------------------------------------------------------- bounds and errors
def test_at_least_min_periods():
    _, m = _speed("substrate=panel", "actuation=relative", "protocol.stop=converged")
    assert m.converged and m.periods_integrated == 20  # settles before, stops at the minimum
    _, m = _speed(
        "substrate=panel",
        "actuation=relative",
        "protocol.stop=converged",
        "protocol.min_periods=23",
    )
    assert m.converged and m.periods_integrated == 23


def test_at_most_max_periods_and_max_time_unsettled_with_a_message():
    # the plain stop (no jump to the gait, which would find (5, 1, 5)'s unstable one at once)
    plain = ("joints=[5, 1, 5]", "protocol.stop=converged", "protocol.jump_periods=0")
    exp = load_experiment(*plain, "protocol.max_periods=30")
    m = compute_metrics(simulate(exp), exp)
    assert m.periods_integrated == 30 and not m.converged
    message = not_converged_message(m.steady_error_mm_s, m.periods_integrated, exp)
    assert "stopped at its most periods" in message and "after 30 periods" in message
    # 10 s of simulated time at 15.7 rad/s are 24 whole periods
    exp = load_experiment(*plain, "protocol.max_time_s=10")
    assert exp.protocol.max_periods_at(15.7) == 24
    assert compute_metrics(simulate(exp), exp).periods_integrated == 24
    # never fewer than min_periods
    assert (
        load_experiment("protocol.stop=converged", "protocol.max_time_s=1").protocol.max_periods_at(
            15.7
        )
        == 20
    )


@pytest.mark.parametrize(
    ("override", "shown"),
    [
        ("protocol.min_periods=3", "min_periods"),
        ("protocol.max_periods=4", "max_periods"),
        ("protocol.steady_rtol=0", "steady_rtol"),
        ("protocol.steady_atol_mm_s=-1", "steady_atol_mm_s"),
        ("protocol.max_time_s=0.01", "max_time_s"),
        ("protocol.stop=settled", "stop"),
    ],
)
def test_a_bad_stop_field_names_itself(override, shown):
    with pytest.raises(ConfigError) as info:
        load_experiment("protocol.stop=converged", override)
    message = str(info.value)
    assert shown in message and "Traceback" not in message


def test_min_above_max_and_too_many_samples_are_refused():
    with pytest.raises(ConfigError, match=r"min_periods \(50\) must not exceed max_periods \(40\)"):
        load_experiment(
            "protocol.stop=converged", "protocol.min_periods=50", "protocol.max_periods=40"
        )
    with pytest.raises(ConfigError, match="max_periods x samples_per_period"):
        load_experiment("protocol.stop=converged", "protocol.max_periods=20000")
    # the same protocol is fine with the fixed stop: max_periods does nothing there
    load_experiment("protocol.stop=fixed", "protocol.max_periods=20000")


if __name__ == "__main__":  # print the numbers the stored baseline holds
    runs = BASELINE["runs"].items()
    print(json.dumps({c: _baseline_run("protocol.stop=fixed", *r["overrides"]) for c, r in runs}))
