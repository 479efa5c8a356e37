"""The compiled Runge-Kutta integrator: accuracy against known solutions, step-for-step agreement
with scipy's solve_ivp, failure paths, one compiled signature, and the acceptance test (the
default run's speed from both integrators agrees to 1e-3 mm/s)."""

from __future__ import annotations

import time

import numpy as np
import pytest
import scipy.linalg

from tests.conftest import load_experiment, packed
from undulate.config import Solver
from undulate.errors import ConfigError, IntegrationError
from undulate.metrics import compute_metrics
from undulate.physics import integrator
from undulate.physics.integrator import METHODS, integrate_compiled
from undulate.simulation import initial_state, integrate_solve_ivp, sample_times, simulate

NO_FRICTION = (
    "substrate.normal={law: constant, mu0: 0.0}",
    "substrate.tangential={law: constant, mu0: 0.0}",
)
NO_DAMPING = tuple(f"joints.{j}.damping_N_m_s_per_rad=0.0" for j in range(3))
FREE = (*NO_FRICTION, *NO_DAMPING, "actuation.amplitude_rad=0.0")  # locked head, conservative

# Measured max over time of the RMS over components of (y - y_true) / (atol + rtol |y_true|) on
# the harmonic problem below over 0.21 s (about 7 periods of the fastest mode, 50-1800 steps),
# for rtol 1e-3 .. 1e-7: RK23 345-537, RK45 79-107, DOP853 14-41; scipy's solve_ivp gives the
# same numbers. This is global error in units of the local tolerance; the bounds leave ~2x.
ERROR_BOUND = {"RK23": 1200.0, "RK45": 250.0, "DOP853": 100.0}


def _error_in_tolerances(y, y_true, rtol, atol):
    e = (y - y_true) / (atol + rtol * np.abs(y_true))
    return np.sqrt(np.mean(e**2, axis=1))  # scipy's compute_error: RMS over components


def _harmonic_problem(amplitude=1e-9, seed=3):
    """Small free vibration of the chain (no friction, no damping, head locked straight): to
    first order ``M0 ddq + K0 q = 0`` with ``M0`` from the kinetic energy at the straight
    configuration and ``K0`` from the joint springs, solved in closed form by normal modes.
    At angles ~1e-6 rad the nonlinear terms are ~1e-12 relative, far below any tolerance used.
    Returns ``p`` and ``truth(t) -> (samples, 2N + 2)``."""
    exp = load_experiment(*FREE)
    lengths = np.array(exp.body.lengths_m())
    masses = np.array(exp.body.masses_kg())
    inertias = np.array(exp.body.inertias_kg_m2())
    stiffness = np.array([j.stiffness_N_m_per_rad for j in exp.joints])
    n = lengths.size
    mass = np.diag(np.r_[0.0, 0.0, inertias])
    for i in range(n):  # centre velocity Jacobian (du1, du2, dtheta_0..), n_k = (0, 1) at theta = 0
        jac = np.zeros((2, n + 2))
        jac[:, :2] = np.eye(2)
        for k in range(i + 1):
            jac[1, 2 + k] = lengths[k] if k < i else lengths[i] / 2
        mass += masses[i] * jac.T @ jac
    stiff = np.zeros((n + 2, n + 2))
    for j in range(n - 2):
        d = np.zeros(n + 2)
        d[2 + j + 1], d[2 + j] = 1.0, -1.0
        stiff += stiffness[j] * np.outer(d, d)
    mass, stiff = mass[:-1, :-1], stiff[:-1, :-1]  # the head angle is prescribed (0)
    w2, modes = scipy.linalg.eigh(stiff, mass)
    osc = w2 > 1e-8 * w2.max()  # rigid modes are left at rest
    omega = np.sqrt(w2[osc])
    rng = np.random.default_rng(seed)
    a = rng.normal(size=omega.size) * amplitude
    b = rng.normal(size=omega.size) * amplitude * omega

    def truth(t):
        wt = omega[:, None] * np.asarray(t)[None, :]
        eta = a[:, None] * np.cos(wt) + (b / omega)[:, None] * np.sin(wt)
        deta = -(a * omega)[:, None] * np.sin(wt) + b[:, None] * np.cos(wt)
        return np.ascontiguousarray(np.vstack([modes[:, osc] @ eta, modes[:, osc] @ deta]).T)

    return packed(exp), truth


@pytest.mark.parametrize("method", list(METHODS))
@pytest.mark.parametrize("rtol", [1e-3, 1e-5, 1e-7])
def test_harmonic_error_in_units_of_tolerance(method, rtol):
    p, truth = _harmonic_problem()
    t = np.linspace(0.0, 0.21, 201)
    y_true = truth(t)
    assert 1e-7 < np.abs(y_true[:, 2:6]).max() < 1e-5  # angles ~1e-6 rad: linear regime
    atol = rtol * 1e-6
    ys, nfev = integrate_compiled(
        p, y_true[0], t, method=method, rtol=rtol, atol=atol, max_wall_s=30
    )
    err = _error_in_tolerances(ys, y_true, rtol, atol)
    assert err.max() < ERROR_BOUND[method]
    ys_ref, nfev_ref = integrate_solve_ivp(
        p, y_true[0], t, method=method, rtol=rtol, atol=atol, max_wall_s=30
    )
    # the same algorithm: the same steps, so the same error and the same evaluations
    assert nfev == nfev_ref
    assert (
        abs(err.max() - _error_in_tolerances(ys_ref, y_true, rtol, atol).max()) < 0.01 * err.max()
    )


def test_error_is_proportional_to_tolerance():
    """Tolerance proportionality: the error measured in tolerances stays the same size while
    the tolerance changes by four decades (the controller really controls the error)."""
    p, truth = _harmonic_problem()
    t = np.linspace(0.0, 0.21, 201)
    y_true = truth(t)
    errs = []
    for rtol in (1e-3, 1e-5, 1e-7):
        ys, _ = integrate_compiled(
            p, y_true[0], t, method="DOP853", rtol=rtol, atol=rtol * 1e-6, max_wall_s=30
        )
        errs.append(_error_in_tolerances(ys, y_true, rtol, rtol * 1e-6).max())
    assert max(errs) / min(errs) < 5.0


@pytest.mark.parametrize("method", list(METHODS))
def test_follows_scipy_step_for_step_with_dense_output(method):
    """Nonlinear free vibration, many output samples per step (dense output exercised): the
    same evaluation count as solve_ivp and samples that agree to a small fraction of the
    tolerance. DOP853's count may differ by its 3 extra interpolant evaluations on a step whose
    only sample is exactly at its end (solve_ivp evaluates the interpolant there, we don't)."""
    exp = load_experiment(*FREE)
    p = packed(exp)
    rng = np.random.default_rng(7)
    y0 = np.concatenate(
        [
            rng.normal(0, 0.01, 2),
            rng.normal(0, 0.3, 4),
            rng.normal(0, 0.05, 2),
            rng.normal(0, 2.0, 4),
        ]
    )
    t = np.linspace(0.0, 0.5, 2001)  # 0.25 ms apart, several samples per step
    rtol, atol = 1e-6, 1e-9
    ys, nfev = integrate_compiled(p, y0, t, method=method, rtol=rtol, atol=atol, max_wall_s=30)
    ys_ref, nfev_ref = integrate_solve_ivp(
        p, y0, t, method=method, rtol=rtol, atol=atol, max_wall_s=30
    )
    assert abs(nfev - nfev_ref) <= (6 if method == "DOP853" else 0)
    assert np.max(np.abs(ys - ys_ref) / (atol + rtol * np.abs(ys_ref))) < 0.05


def test_sample_at_the_end_is_the_final_state_whatever_the_grid():
    """Every requested time gets a sample, the last one exactly at t_end: the step sequence does
    not depend on t_eval, so the final sample is bit-identical for a coarse and a fine grid."""
    exp = load_experiment()
    p = packed(exp)
    y0 = initial_state(exp.body.n_links)
    fine = sample_times(exp.actuation.omega_rad_s, 2, 100)
    coarse = fine[[0, -1]]
    ys_fine, _ = integrate_compiled(
        p, y0, fine, method="DOP853", rtol=1e-8, atol=1e-10, max_wall_s=30
    )
    ys_coarse, _ = integrate_compiled(
        p, y0, coarse, method="DOP853", rtol=1e-8, atol=1e-10, max_wall_s=30
    )
    assert ys_fine.shape == (fine.size, y0.size)
    np.testing.assert_array_equal(ys_fine[-1], ys_coarse[-1])
    np.testing.assert_array_equal(ys_fine[0], y0)


def test_chunking_does_not_change_the_result(monkeypatch):
    """The wall-clock check splits the run into jitted calls; the carried state makes the
    result independent of where the splits fall."""
    exp = load_experiment()
    p = packed(exp)
    y0 = initial_state(exp.body.n_links)
    t = sample_times(exp.actuation.omega_rad_s, 2, 100)
    ys, nfev = integrate_compiled(p, y0, t, method="RK45", rtol=1e-8, atol=1e-10, max_wall_s=30)
    monkeypatch.setattr(integrator, "STEPS_PER_CALL", 7)
    ys_chunked, nfev_chunked = integrate_compiled(
        p, y0, t, method="RK45", rtol=1e-8, atol=1e-10, max_wall_s=30
    )
    np.testing.assert_array_equal(ys, ys_chunked)
    assert nfev == nfev_chunked


def test_non_finite_initial_state_raises():
    exp = load_experiment()
    y0 = initial_state(exp.body.n_links)
    y0[3] = np.nan
    with pytest.raises(IntegrationError, match="non-finite"):
        integrate_compiled(
            packed(exp),
            y0,
            np.linspace(0, 1, 11),
            method="DOP853",
            rtol=1e-8,
            atol=1e-10,
            max_wall_s=10,
        )


def test_singular_mass_matrix_raises():
    """A parameter vector whose mass matrix is not positive-definite (negative link inertias)
    makes the kernel return NaN; the integrator stops with a clear error instead of looping."""
    from undulate.physics.layout import I_INERTIA

    exp = load_experiment()
    p = packed(exp)
    o = int(p[I_INERTIA])
    p[o : o + exp.body.n_links] = -1.0
    with pytest.raises(IntegrationError, match="non-finite"):
        integrate_compiled(
            p,
            initial_state(exp.body.n_links),
            np.linspace(0, 1, 11),
            method="RK45",
            rtol=1e-8,
            atol=1e-10,
            max_wall_s=10,
        )


def test_time_limit_raises_promptly():
    exp = load_experiment()
    t = sample_times(exp.actuation.omega_rad_s, 1000, 10)  # 400 s simulated: seconds of work
    start = time.perf_counter()
    with pytest.raises(IntegrationError, match="time limit"):
        integrate_compiled(
            packed(exp),
            initial_state(exp.body.n_links),
            t,
            method="DOP853",
            rtol=1e-8,
            atol=1e-10,
            max_wall_s=0.05,
        )
    assert time.perf_counter() - start < 1.5


def test_step_limit_raises():
    exp = load_experiment()
    with pytest.raises(IntegrationError, match="more than 50 steps"):
        integrate_compiled(
            packed(exp),
            initial_state(exp.body.n_links),
            np.linspace(0, 1.0, 11),
            method="DOP853",
            rtol=1e-8,
            atol=1e-10,
            max_wall_s=10,
            max_steps=50,
        )


def test_unknown_method_raises():
    exp = load_experiment()
    with pytest.raises(IntegrationError, match="use integrator: solve_ivp"):
        integrate_compiled(
            packed(exp),
            initial_state(exp.body.n_links),
            np.linspace(0, 1, 11),
            method="LSODA",
            rtol=1e-8,
            atol=1e-10,
            max_wall_s=10,
        )


@pytest.mark.parametrize("method", ["LSODA", "Radau", "BDF"])
def test_config_rejects_methods_the_compiled_path_lacks(method):
    with pytest.raises(ConfigError, match="use integrator: solve_ivp"):
        load_experiment("solver.integrator=compiled", f"solver.method={method}")
    assert (
        load_experiment("solver.integrator=solve_ivp", f"solver.method={method}").solver.method
        == method
    )


def test_config_and_integrator_agree_on_methods():
    assert set(Solver.compiled_methods) == set(METHODS)


def test_one_compiled_signature_across_configurations():
    """Different bodies, modes and substrates reuse one compiled signature (no recompilation
    across sweep points)."""
    for case in [
        (),
        ("actuation=relative",),
        ("substrate=pomc", "body.n_links=7", "joints=[1, 2, 3, 4, 5]"),
    ]:
        exp = load_experiment(*case)
        for method in METHODS:
            integrate_compiled(
                list(packed(exp)),
                initial_state(exp.body.n_links).astype(np.float32),
                np.linspace(0, 0.05, 6)[::1],
                method=method,
                rtol=1e-6,
                atol=1e-9,
                max_wall_s=10,
            )
    for fn in (integrator._start, integrator._advance):  # the kernel is compiled inside these
        assert len(fn.signatures) == 1, fn


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
@pytest.mark.parametrize(
    "case", [(), ("actuation=relative",), ("substrate=pomc",)], ids=["default", "relative", "pomc"]
)
def test_both_integrators_give_the_same_speed(case):
    """Acceptance: the shipped default run (and two variants) from both integrators."""
    speeds = {}
    for name in ("compiled", "solve_ivp"):
        # the fixed stop: solve_ivp's restarts at period marks may stop the converged one later
        exp = load_experiment(*case, "protocol.stop=fixed", f"solver.integrator={name}")
        traj = simulate(exp)
        assert traj.integrator == f"{name}:{exp.solver.method}"
        speeds[name] = compute_metrics(traj, exp).speed_mm_s
    assert speeds["compiled"] > 5.0  # a real gait, not a body at rest
    assert abs(speeds["compiled"] - speeds["solve_ivp"]) < 1e-3


@pytest.mark.parametrize("case", [(), ("actuation=relative",)], ids=["absolute", "relative"])
def test_the_integrator_runs_the_current_kernel(case):
    """numba's cache only watches each function's own file: after an edit of the kernel, a
    stale cached integrator would keep the old one. Its first evaluation must match the
    independent reference right-hand side."""
    from tests.conftest import reference_model
    from tests.reference_rhs import reference_rhs

    exp = load_experiment(*case)
    p = packed(exp)
    rng = np.random.default_rng(11)
    y0 = np.concatenate(
        [
            rng.normal(0, 0.05, 2),
            rng.normal(0, 0.6, 4),
            rng.normal(0, 0.05, 2),
            rng.normal(0, 3.0, 4),
        ]
    )
    t_eval = np.array([0.37, 0.38])
    f = np.empty_like(y0)
    state = np.zeros(integrator.N_STATE)
    ys = np.empty((2, y0.size))
    integrator._start(METHODS["DOP853"], p, t_eval, y0, f, state, ys, 1e-8, 1e-10)
    ref = reference_rhs(reference_model(exp), 0.37, y0)
    np.testing.assert_allclose(f, ref, rtol=0, atol=1e-9 * max(1.0, np.max(np.abs(ref))))


def test_the_integrator_runs_scipys_coefficients_bit_for_bit():
    """The tableaux the compiled core sees (frozen into numba's cache) are scipy's arrays, to
    the last bit, and the error-estimator order is scipy's."""
    from scipy.integrate import DOP853, RK23, RK45

    def same(ours, theirs):
        theirs = np.asarray(theirs, dtype=np.float64)
        assert ours.shape == theirs.shape
        assert ours.tobytes() == theirs.tobytes()

    for name, solver in (("RK23", RK23), ("RK45", RK45), ("DOP853", DOP853)):
        tab = integrator._tableau(METHODS[name])
        assert (tab.n_stages, tab.error_order) == (solver.n_stages, solver.error_estimator_order)
        same(tab.b, solver.B)
        if name == "DOP853":
            s = solver.n_stages
            same(tab.a[:s, :s], solver.A)
            same(tab.a[s, :s], solver.B)  # the FSAL stage
            same(tab.a[s + 1 :], solver.A_EXTRA)
            assert not tab.a[:s, s:].any() and not tab.a[s, s:].any()
            same(tab.c, np.concatenate([solver.C, [1.0], solver.C_EXTRA]))
            same(tab.e, solver.E5)
            same(tab.e3, solver.E3)
            same(tab.dense, solver.D)
        else:
            same(tab.a, solver.A)
            same(tab.c, solver.C)
            same(tab.e, solver.E)
            same(tab.dense, solver.P)
