"""Physics by physics: conservation laws, analytic limits, symmetry, tolerance convergence."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tests.conftest import load_experiment, packed, reference_model
from tests.reference_rhs import energy_and_momenta
from undulate.physics.actuation import drive
from undulate.physics.rhs import rhs

NO_FRICTION = (
    "substrate.normal={law: constant, mu0: 0.0}",
    "substrate.tangential={law: constant, mu0: 0.0}",
)
NO_DAMPING = tuple(f"joints.{j}.damping_N_m_s_per_rad=0.0" for j in range(3))


def _integrate(exp, y0, t_end, rtol=1e-11, atol=1e-13, n=200):
    p = packed(exp)
    t = np.linspace(0.0, t_end, n)
    sol = solve_ivp(
        lambda tt, y: rhs(tt, y, p),
        (0.0, t_end),
        y0,
        method="DOP853",
        rtol=rtol,
        atol=atol,
        t_eval=t,
    )
    assert sol.success
    return sol.t, sol.y.T


def _excited_state(rng, n_links):
    nf = n_links + 1
    return np.concatenate(
        [
            rng.normal(0, 0.01, 2),
            rng.normal(0, 0.3, nf - 2),
            rng.normal(0, 0.05, 2),
            rng.normal(0, 2.0, nf - 2),
        ]
    )


def test_energy_is_conserved_in_free_vibration_with_locked_servo():
    exp = load_experiment(*NO_FRICTION, *NO_DAMPING, "actuation.amplitude_rad=0.0")
    model = reference_model(exp)
    y0 = _excited_state(np.random.default_rng(7), exp.body.n_links)
    t, ys = _integrate(exp, y0, 2.0)
    energy = np.array([energy_and_momenta(model, ti, yi)[0] for ti, yi in zip(t, ys)])
    assert energy[0] > 1e-4  # a real vibration: tenths of a mJ
    assert np.max(np.abs(energy - energy[0])) / energy[0] < 1e-8


def test_energy_is_conserved_with_locked_relative_servo():
    exp = load_experiment(
        *NO_FRICTION, *NO_DAMPING, "actuation=relative", "actuation.amplitude_rad=0.0"
    )
    model = reference_model(exp)
    y0 = _excited_state(np.random.default_rng(8), exp.body.n_links)
    t, ys = _integrate(exp, y0, 2.0)
    energy = np.array([energy_and_momenta(model, ti, yi)[0] for ti, yi in zip(t, ys)])
    assert np.max(np.abs(energy - energy[0])) / energy[0] < 1e-8


def test_damping_dissipates_energy_monotonically():
    exp = load_experiment(*NO_FRICTION, "actuation.amplitude_rad=0.0")
    model = reference_model(exp)
    y0 = _excited_state(np.random.default_rng(9), exp.body.n_links)
    t, ys = _integrate(exp, y0, 1.0)
    energy = np.array([energy_and_momenta(model, ti, yi)[0] for ti, yi in zip(t, ys)])
    assert np.all(np.diff(energy) <= 1e-12) and energy[-1] < 0.999 * energy[0]


def test_relative_mode_conserves_linear_and_angular_momentum_without_friction():
    exp = load_experiment(*NO_FRICTION, "actuation=relative")  # drive and damping on
    model = reference_model(exp)
    y0 = _excited_state(np.random.default_rng(3), exp.body.n_links)
    t, ys = _integrate(exp, y0, 1.0)
    out = [energy_and_momenta(model, ti, yi) for ti, yi in zip(t, ys)]
    momentum = np.array([o[1] for o in out])
    angular = np.array([o[2] for o in out])
    p_scale = 0.132 * 0.1  # kg * typical link-point speed
    assert np.max(np.abs(momentum - momentum[0])) < 1e-9 * p_scale
    assert np.max(np.abs(angular - angular[0])) < 1e-9 * p_scale * 0.287
    # the drive does work: energy is not conserved, so the test above is not vacuous
    energy = np.array([o[0] for o in out])
    assert np.ptp(energy) > 1e-3 * energy.max()


def test_absolute_mode_conserves_linear_momentum_without_friction():
    exp = load_experiment(*NO_FRICTION)
    model = reference_model(exp)
    y0 = _excited_state(np.random.default_rng(4), exp.body.n_links)
    t, ys = _integrate(exp, y0, 1.0)
    out = [energy_and_momenta(model, ti, yi) for ti, yi in zip(t, ys)]
    momentum = np.array([o[1] for o in out])
    angular = np.array([o[2] for o in out])
    assert np.max(np.abs(momentum - momentum[0])) < 1e-9 * 0.132 * 0.1
    assert np.ptp(angular) > 1e-6  # the external couple changes angular momentum


@pytest.mark.parametrize("n_links", [3, 5])
@pytest.mark.parametrize("direction", ["tangent", "normal"])
def test_straight_chain_sliding_decelerates_at_g_mu(direction, n_links):
    mu_t, mu_n, eps = 0.07, 0.6, 1e-12
    joints = "[" + ",".join(["3"] * (n_links - 2)) + "]"
    exp = load_experiment(
        f"substrate.normal={{law: constant, mu0: {mu_n}}}",
        f"substrate.tangential={{law: constant, mu0: {mu_t}}}",
        f"substrate.eps_m2_s2={eps}",
        "actuation.amplitude_rad=0.0",
        f"body.n_links={n_links}",
        f"joints={joints}",
    )
    nf = n_links + 1
    v0 = 0.2  # m/s
    y0 = np.zeros(2 * nf)
    y0[nf + (0 if direction == "tangent" else 1)] = v0
    mu = mu_t if direction == "tangent" else mu_n
    g = exp.gravity_m_s2
    t_stop = v0 / (g * mu)
    t, ys = _integrate(exp, y0, 0.8 * t_stop, rtol=1e-10, atol=1e-12, n=50)
    speed = ys[:, nf + (0 if direction == "tangent" else 1)]
    expected = v0 - g * mu * t
    np.testing.assert_allclose(speed, expected, rtol=0, atol=1e-6 * v0)
    # straight and not turning
    assert np.max(np.abs(ys[:, 2:nf])) < 1e-9


def test_negated_amplitude_mirrors_the_trajectory():
    from undulate.simulation import simulate

    base = ("protocol.stop=fixed", "protocol.n_periods=6", "protocol.n_avg=2")
    a = simulate(load_experiment(*base))
    b = simulate(load_experiment(*base, "actuation.amplitude_rad=-0.4799655442984406"))
    mirror = np.ones(a.q.shape[1])
    mirror[1:] = -1.0  # u2 and every angle change sign, u1 does not
    assert np.ptp(a.q[:, 1]) > 1e-3  # there is something to mirror
    np.testing.assert_allclose(b.q, a.q * mirror, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.tau_N_m, -a.tau_N_m, rtol=0, atol=1e-9)


def test_speed_converges_as_tolerances_tighten():
    from undulate.metrics import compute_metrics
    from undulate.simulation import simulate

    speeds = []
    for rtol, atol in ((1e-6, 1e-8), (1e-9, 1e-11)):
        # the fixed stop: the converged one may stop at another period for other tolerances
        exp = load_experiment("protocol.stop=fixed", f"solver.rtol={rtol}", f"solver.atol={atol}")
        speeds.append(compute_metrics(simulate(exp), exp).speed_mm_s)
    assert speeds[1] > 10.0
    assert abs(speeds[0] - speeds[1]) < 1e-3


@pytest.mark.parametrize("case", [(), ("actuation.waveform={shape: sine}",)])
def test_drive_derivatives_match_finite_differences(case):
    p = packed(load_experiment(*case))
    from undulate.physics.layout import I_ACT

    o = int(p[I_ACT])
    h = 1e-6
    for t in np.linspace(0.0, 0.4, 17):
        _, dphi, ddphi = drive(t, p, o)
        assert abs((drive(t + h, p, o)[0] - drive(t - h, p, o)[0]) / (2 * h) - dphi) < 1e-5 * max(
            1, abs(dphi)
        )
        assert abs((drive(t + h, p, o)[1] - drive(t - h, p, o)[1]) / (2 * h) - ddphi) < 1e-4 * max(
            1, abs(ddphi)
        )
    assert drive(0.0, p, o)[0] == 0.0
