"""The converged stop's jump to the periodic gait (undulate.steady.limit_state) and its stability
check (undulate.simulation.gait_multiplier): exact on maps whose fixed point is known, cheaper and
closer to a long reference than integrating the transient out, and the multiplier is the rate at
which a plain run's transient dies."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

import undulate
from tests.conftest import load_experiment
from undulate.errors import ConfigError
from undulate.metrics import compute_metrics, not_converged_message
from undulate.simulation import gait_multiplier, prepare, simulate
from undulate.steady import (
    UNSTABLE_MULTIPLIER,
    agreed_limit_state,
    expand_state,
    limit_state,
    reduce_state,
)

N_LINKS = 5
STATE = 2 * (N_LINKS + 1)  # the ideal servo's integrated state


def _affine_marks(rng, n_marks, *, radius=0.97, size=STATE - 2):
    """Marks of a linear period map ``z -> z* + A (z - z*)`` on a state of ``size``, with the
    eigenvalues of ``A`` inside ``radius``; returns the marks and the fixed point."""
    m = size
    q, _ = np.linalg.qr(rng.normal(size=(m, m)))
    a = q @ np.diag(rng.uniform(-radius, radius, m)) @ q.T
    fixed = rng.normal(scale=0.3, size=m)
    z = [fixed + rng.normal(scale=0.2, size=m)]
    for _ in range(n_marks - 1):
        z.append(fixed + a @ (z[-1] - fixed))
    return np.array(z), fixed


def test_rre_finds_the_fixed_point_of_a_linear_period_map():
    rng = np.random.default_rng(3)
    z, fixed = _affine_marks(rng, STATE)  # as many differences as the map has dimensions
    marks = np.zeros((z.shape[0], STATE))
    marks[:, 2:] = z
    marks[:, :2] = np.arange(z.shape[0])[:, None] * [0.01, 0.002]  # it moves on the ground
    got = limit_state(marks, N_LINKS, relative=False)
    np.testing.assert_allclose(got[2:], fixed, atol=1e-9)
    np.testing.assert_array_equal(got[:2], marks[-1, :2])  # the position is kept


def test_rre_with_fewer_marks_than_modes_removes_the_slow_ones():
    # a slow mode (0.995 per period) under fast ones: 12 marks get far closer than the last
    rng = np.random.default_rng(5)
    m = STATE - 2
    q, _ = np.linalg.qr(rng.normal(size=(m, m)))
    a = q @ np.diag([0.995, 0.99, *rng.uniform(-0.3, 0.3, m - 2)]) @ q.T
    fixed = rng.normal(size=m)
    z = [fixed + rng.normal(size=m)]
    for _ in range(11):
        z.append(fixed + a @ (z[-1] - fixed))
    marks = np.zeros((12, STATE))
    marks[:, 2:] = z
    got = limit_state(marks, N_LINKS, relative=False)
    assert np.linalg.norm(got[2:] - fixed) < 1e-3 * np.linalg.norm(z[-1] - fixed)


def test_relative_mode_extrapolates_in_the_body_frame_of_a_turning_body():
    # a body that turns by 0.05 rad per period while its shape settles: the angles have no
    # limit, the reduced state (angles from their mean, velocity in that frame) does, and the
    # result is in the last mark's frame
    rng = np.random.default_rng(7)
    n_angles = N_LINKS - 1
    u, fixed_u = _affine_marks(rng, STATE, size=STATE - 3)  # the map on the reduced state
    # mean-free angles: an orthonormal basis of the vectors whose entries sum to 0
    basis = np.linalg.svd(np.eye(n_angles) - 1.0 / n_angles)[0][:, : n_angles - 1]

    def embed(v):
        return np.concatenate([basis @ v[: n_angles - 1], v[n_angles - 1 :]])

    marks = np.array(
        [
            expand_state(embed(v), np.zeros(STATE), 0.05 * k, N_LINKS, relative=True)
            for k, v in enumerate(u)
        ]
    )
    _, frame = reduce_state(marks, N_LINKS, relative=True)
    np.testing.assert_allclose(frame, 0.05 * np.arange(len(marks)), atol=1e-12)
    got = limit_state(marks, N_LINKS, relative=True)
    got_z, got_frame = reduce_state(got, N_LINKS, relative=True)
    np.testing.assert_allclose(got_z[0], embed(fixed_u), atol=1e-9)
    assert got_frame[0] == pytest.approx(frame[-1], abs=1e-12)


def test_reduce_and_expand_are_inverse():
    rng = np.random.default_rng(11)
    y = rng.normal(size=STATE)
    for relative in (False, True):
        z, ref = reduce_state(y, N_LINKS, relative=relative)
        back = expand_state(z[0], y, float(ref[0]), N_LINKS, relative=relative)
        np.testing.assert_allclose(back, y, atol=1e-14)


def test_a_linear_drift_has_no_limit_state():
    marks = np.zeros((6, STATE))
    marks[:, 2:] = np.arange(6)[:, None] * np.linspace(0.1, 1.0, STATE - 2)
    got = limit_state(marks, N_LINKS, relative=False)
    # no fixed point: the estimate is either refused or far off every mark
    assert got is None or np.linalg.norm(got[2:] - marks[-1, 2:]) > 1.0


# ------------------------------------------------------------------------ on the model
def _long(*overrides, periods):
    exp = load_experiment(
        *overrides,
        "protocol.stop=fixed",
        f"protocol.n_periods={periods}",
        "solver.rtol=1e-10",
        "solver.atol=1e-12",
    )
    return compute_metrics(simulate(exp), exp).speed_mm_s


@pytest.mark.parametrize("body", ["[3, 5, 4]", "[5, 5, 5]"])
def test_the_jump_is_cheaper_and_closer_to_a_long_reference(body):
    reference = _long(f"joints={body}", periods=300)
    budget = max(1e-4 * abs(reference), 0.005)
    runs = {}
    for name, extra in {"jump": (), "plain": ("protocol.jump_periods=0",)}.items():
        exp = load_experiment(f"joints={body}", *extra)
        traj = simulate(exp)
        runs[name] = (compute_metrics(traj, exp), traj)
    (jump, jt), (plain, pt) = runs["jump"], runs["plain"]
    assert jump.converged and plain.converged
    assert jt.extrapolated_at and not pt.extrapolated_at
    assert abs(jump.speed_mm_s - reference) <= budget
    assert abs(jump.speed_mm_s - reference) < abs(plain.speed_mm_s - reference)
    assert jt.n_rhs_evals < 0.5 * pt.n_rhs_evals
    assert jump.periods_integrated < plain.periods_integrated
    assert jump.gait_multiplier < 1.0  # a stable gait
    assert math.isnan(plain.gait_multiplier)  # measured only where the run was sent to a gait


@pytest.mark.parametrize("body", ["[1, 1, 1]", "[3, 5, 4]"])
def test_the_multiplier_is_the_rate_at_which_a_plain_transient_dies(body):
    # independent of the finite differences: a run from rest, integrated plainly, approaches
    # its gait like the slowest mode, lambda^k; the late per-period changes of its
    # displacement decay at that rate
    lam = simulate(load_experiment(f"joints={body}")).gait_multiplier
    exp = load_experiment(f"joints={body}", "protocol.stop=fixed", "protocol.n_periods=120")
    d = np.array(compute_metrics(simulate(exp), exp).period_displacement_mm)
    changes = np.abs(np.diff(d))[60:110]
    rate = math.exp(np.polyfit(np.arange(changes.size), np.log(changes), 1)[0])
    assert rate == pytest.approx(lam, abs=0.01)


def test_the_multiplier_does_not_depend_on_where_the_body_points_in_relative_mode():
    # relative mode: turning the whole body is a symmetry, so its gait's stability is the same
    exp = load_experiment("actuation=relative", "substrate=panel")
    traj = simulate(exp)
    p, _, _ = prepare(exp)
    nf = N_LINKS + 1
    y = np.concatenate([traj.q[-1, :nf], traj.dq[-1, :nf]])
    period = 2 * math.pi / exp.actuation.omega_rad_s
    span = (float(traj.t_s[-1]), float(traj.t_s[-1]) + period)
    turned = y.copy()
    turned[2:nf] += 0.7
    c, s = math.cos(0.7), math.sin(0.7)
    turned[nf], turned[nf + 1] = c * y[nf] - s * y[nf + 1], s * y[nf] + c * y[nf + 1]
    a, _ = gait_multiplier(p, y, span, exp)
    b, _ = gait_multiplier(p, turned, span, exp)
    assert a == pytest.approx(b, abs=2e-3)
    assert a < 1.0


def test_a_run_sent_to_an_unstable_gait_gives_what_the_run_from_rest_gives():
    # (5, 5, 1): the jump finds a straight gait a body does not stay on (multiplier above 1);
    # the run goes back and integrates plainly, so it reports what the plain stop reports
    exp = load_experiment("joints=[5, 5, 1]")
    traj = simulate(exp)
    m = compute_metrics(traj, exp)
    plain = load_experiment("joints=[5, 5, 1]", "protocol.jump_periods=0")
    mp = compute_metrics(simulate(plain), plain)
    assert not traj.extrapolated_at and math.isnan(m.gait_multiplier)
    assert not m.converged and not mp.converged
    assert m.periods_integrated == mp.periods_integrated
    assert m.speed_mm_s == pytest.approx(mp.speed_mm_s, abs=0.01)
    assert traj.n_rhs_evals > simulate(plain).n_rhs_evals  # the jump's periods were spent too
    # the gait it was sent to first: unstable
    p, _, _ = prepare(exp)
    spp = exp.protocol.samples_per_period
    nf = N_LINKS + 1
    marks = np.concatenate(
        [traj.q[: 14 * spp + 1 : spp, :nf], traj.dq[: 14 * spp + 1 : spp, :nf]], 1
    )
    for last in range(13, 15):
        y_star = agreed_limit_state(marks[last - 12 : last + 1], N_LINKS, relative=False)
        if y_star is not None:
            break
    span = (float(traj.t_s[last * spp]), float(traj.t_s[(last + 1) * spp]))
    lam, _ = gait_multiplier(p, y_star, span, exp)
    assert lam > UNSTABLE_MULTIPLIER
    text = not_converged_message(m.steady_error_mm_s, m.periods_integrated, exp, lam)
    assert "unstable gait" in text and f"{lam:.4f}" in text


def test_jump_settings_are_checked():
    with pytest.raises(ConfigError, match=r"jump_periods \(8\) must exceed settle_periods \(8\)"):
        load_experiment("protocol.jump_periods=8")
    with pytest.raises(ConfigError, match=r"n_avg \(9\) must not exceed settle_periods \(8\)"):
        load_experiment("protocol.n_avg=9", "protocol.min_periods=20")
    assert load_experiment("protocol.jump_periods=0").protocol.jump_periods == 0
    fixed = load_experiment("protocol.stop=fixed").protocol.model_dump(mode="json")
    assert not {"jump_periods", "max_jumps", "settle_periods"} & set(fixed)


def test_a_jumped_run_is_stored_and_read_back_as_it_was_measured(tmp_path):
    overrides = {"materials": [1, 5]}
    out = tmp_path / "grid"
    first = undulate.sweep_stiffness(
        overrides=overrides, substrates=["cardboard"], out_dir=out, n_jobs=1, figures=False
    )
    t = first.table
    assert first.n_failed == 0 and (t[t["status"] == "ok"]["periods_integrated"] < 60).all()
    unstable = t[t["combination"] == "(5,1,5)"].iloc[0]  # gives what the plain stop gives
    assert unstable["status"] == "not_converged" and "most periods" in unstable["message"]
    stable = t[t["status"] == "ok"]
    assert len(stable) >= 4 and (stable["gait_multiplier"] < 1.0).all()
    again = undulate.sweep_stiffness(
        overrides=overrides, substrates=["cardboard"], out_dir=out, n_jobs=1, figures=False
    )
    assert again.n_computed == 0
    columns = [c for c in t.columns if c != "wall_time_s"]
    pd.testing.assert_frame_equal(again.table[columns], t[columns])


def test_a_run_from_rest_that_stays_folded_stops_with_the_fold_in_its_window():
    """The default run bends its joints by about 0.7 rad in every period: with a limit of
    0.3 rad it stays folded, so the converged stop ends it after FOLDED_PERIODS periods (not
    20 or more), and its metrics label it folded; the same run with a limit it never reaches
    is the run of before, to the last bit."""
    from undulate.simulation import FOLDED_PERIODS, simulate_to_steady

    low = load_experiment("protocol.stop=converged", "body.max_bend_rad=0.3")
    folded = simulate_to_steady(low)
    spp = low.protocol.samples_per_period
    assert (folded.t_s.size - 1) // spp == max(FOLDED_PERIODS, low.protocol.n_avg) == 10
    m = compute_metrics(folded, low)
    assert not m.converged and m.bend_max_rad > 0.3 and math.isnan(m.steady_error_mm_s)

    plain = load_experiment("protocol.stop=converged")
    high = load_experiment("protocol.stop=converged", "body.max_bend_rad=3.0")
    a, b = simulate_to_steady(plain), simulate_to_steady(high)
    assert a.t_s.size == b.t_s.size and a.t_s.size > folded.t_s.size
    np.testing.assert_array_equal(a.q, b.q)
    assert compute_metrics(a, plain).converged


def test_a_brief_fold_in_the_transient_does_not_stop_a_run():
    """(5,1,5) on cardboard at 46.54 rad/s bends a joint past a right angle in one period of
    its transient from rest, then settles on a gait that does not fold: the stop goes on to
    that gait, which its window judges (not folded)."""
    from undulate.simulation import simulate_to_steady

    e = load_experiment("substrate=cardboard", "joints=[5, 1, 5]", "actuation.omega_rad_s=46.54")
    traj = simulate_to_steady(e)
    spp = e.protocol.samples_per_period
    bend = np.abs(np.diff(traj.q[:, 2:], axis=1)).max(axis=1)
    assert bend[: 3 * spp].max() > e.body.max_bend_rad  # it folded early on
    m = compute_metrics(traj, e)
    assert m.periods_integrated > 50 and m.bend_max_rad < e.body.max_bend_rad
    assert m.speed_mm_s > 20.0  # the fast gait of figure 13, not a stop at the fold
