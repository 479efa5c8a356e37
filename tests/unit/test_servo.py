"""Servo models (docs/model.md §3.1): the kernel against the independent reference, the limits
that give back the ideal servo, the constraints along whole runs and the power balance."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tests.conftest import load_experiment, packed, reference_model
from tests.reference_rhs import energy_and_momenta, newton_euler, power_terms, reference_rhs
from undulate.physics.layout import state_size
from undulate.physics.rhs import dynamics, rhs

RATE = "actuation.servo={model: rate_limited, time_constant_s: 0.02, max_rate_rad_s: 8.0}"
MOTOR = (
    "actuation.servo={model: motor, kp_N_m_per_rad: 0.5, kd_N_m_s_per_rad: 0.004, "
    "stall_torque_N_m: 0.15, no_load_rate_rad_s: 9.0, rotor_inertia_kg_m2: 2.0e-6}"
)
SQUARE = "actuation.waveform={shape: square, beta: 25.0}"
SEVEN = ("body.n_links=7", "joints=[1, 2, 3, 4, 5]")
THREE = ("body.n_links=3", "joints=[4]")
LINEAR_FRICTION = "substrate.normal={law: linear, mu0: 0.5, slope_s_per_m: 2.0}"

CASES = {
    "rate-absolute": (RATE,),
    "rate-relative-square": ("actuation=relative", RATE, SQUARE),
    "rate-relative-7-links": ("actuation=relative", RATE, *SEVEN),
    "motor-absolute": (MOTOR,),
    "motor-relative": ("actuation=relative", MOTOR, LINEAR_FRICTION),
    "motor-absolute-square-3-links": (MOTOR, SQUARE, *THREE),
    "motor-relative-7-links": ("actuation=relative", MOTOR, *SEVEN),
}  # a whole-actuation override (actuation=relative) comes first: it replaces the servo too


def _random_state(rng, exp, p):
    nf = exp.body.n_links + 1
    free = [
        rng.normal(0, 0.05, 2),
        rng.normal(0, 0.6, nf - 2),
        rng.normal(0, 0.05, 2),
        rng.normal(0, 3.0, nf - 2),
    ]
    servo = [rng.normal(0, 0.4, 1), rng.normal(0, 6.0, 1)][: state_size(p) - 2 * nf]
    return np.concatenate(free + servo)


@pytest.mark.parametrize("case", list(CASES))
def test_kernel_matches_the_reference_for_every_servo(case):
    exp = load_experiment(*CASES[case])
    assert exp.actuation.servo.model == case.split("-")[0].replace("rate", "rate_limited")
    assert exp.actuation.mode == ("relative" if "relative" in case else "absolute")
    p = packed(exp)
    model = reference_model(exp)
    rng = np.random.default_rng(4321)
    clipped = 0
    for _ in range(20):
        y = _random_state(rng, exp, p)
        t = rng.uniform(0, 2.0)
        dy_fast = rhs(t, y, p)
        dy_ref = reference_rhs(model, t, y)
        assert dy_fast.shape == y.shape == dy_ref.shape
        scale = max(1.0, np.max(np.abs(dy_ref)))
        np.testing.assert_allclose(dy_fast, dy_ref, rtol=0, atol=1e-9 * scale)
        _, tau_fast = dynamics(t, y, p)
        tau_ref = newton_euler(model, t, y)[1]
        assert abs(tau_fast - tau_ref) <= 1e-9 * max(1.0, abs(tau_ref))
        if model.servo == "motor":
            phi, dphi, _ = model.servo_angle(t, y)
            torque, demand, _ = model.motor_torque(t, phi, dphi)
            clipped += torque != demand
    if model.servo == "motor":  # both branches of the envelope were compared
        assert 0 < clipped < 20


def test_the_servo_cases_have_damping_friction_and_every_servo_state():
    exp = load_experiment(*CASES["motor-relative"])
    assert all(m.damping_N_m_s_per_rad > 0 for m in exp.joints)
    assert exp.substrate.tangential.mu0 > 0
    n = exp.body.n_links
    assert state_size(packed(exp)) == 2 * (n + 1) + 2
    assert state_size(packed(load_experiment(RATE))) == 2 * (n + 1) + 1
    assert state_size(packed(load_experiment())) == 2 * (n + 1)


def test_the_reference_rate_limited_acceleration_is_the_derivative_of_its_rate():
    """phi'' in closed form is d/dt phi' along the motion (finite differences)."""
    model = reference_model(load_experiment(RATE, SQUARE))
    rng = np.random.default_rng(5)
    nf = len(model.lengths) + 1
    for _ in range(10):
        y = np.zeros(2 * nf + 1)
        y[-1] = rng.normal(0, 0.3)
        t = rng.uniform(0, 1)
        _, dphi, ddphi = model.servo_angle(t, y)
        h = 1e-7
        yp, ym = y.copy(), y.copy()
        yp[-1] += h * dphi
        ym[-1] -= h * dphi
        fd = (model.servo_angle(t + h, yp)[1] - model.servo_angle(t - h, ym)[1]) / (2 * h)
        assert abs(fd - ddphi) <= 1e-5 * max(1.0, abs(ddphi))


# ---------------------------------------------------------------- limits: back to the ideal servo
FAST_RATE = "actuation.servo={model: rate_limited, time_constant_s: 1.0e-4, max_rate_rad_s: 1.0e4}"
STRONG_MOTOR = (
    "actuation.servo={model: motor, kp_N_m_per_rad: 100.0, kd_N_m_s_per_rad: 0.5, "
    "stall_torque_N_m: 100.0, no_load_rate_rad_s: 1000.0}"
)
SHORT = ("protocol.stop=fixed", "protocol.n_periods=4", "protocol.n_avg=2")


def _speed_from(exp, t0, y0):
    """Speed [mm/s] of ``exp`` integrated from state ``y0`` at ``t0`` over its protocol."""
    from undulate.metrics import compute_metrics
    from undulate.physics.integrator import integrate_compiled
    from undulate.simulation import sample_times, trajectory

    proto, solver = exp.protocol, exp.solver
    p = packed(exp)
    t = t0 + sample_times(exp.actuation.omega_rad_s, proto.n_periods, proto.samples_per_period)
    ys, nfev = integrate_compiled(
        p, y0, t, method=solver.method, rtol=solver.rtol, atol=solver.atol, max_wall_s=60
    )
    traj = trajectory(exp, p, t, ys, n_rhs_evals=nfev, integrator="c", integration_wall_s=0.0)
    return compute_metrics(traj, exp).speed_mm_s, ys


@pytest.mark.parametrize("mode", ["absolute", "relative"])
@pytest.mark.parametrize("servo", [FAST_RATE, STRONG_MOTOR], ids=["rate_limited", "motor"])
def test_a_fast_strong_servo_reproduces_the_ideal_speed(servo, mode):
    """From the same state, a servo with a huge rate (tiny time constant) or a huge gain, torque
    and no-load rate moves the body as the ideal servo does. The state is taken from the servo
    run a quarter period in: from rest, the physical servo spins the head up in a few time
    constants (an impulsive start) where the ideal one starts with the head already turning,
    and these two starts decay into the same gait only over many periods."""
    from undulate.simulation import simulate

    mode_set = ("actuation=relative",) if mode == "relative" else ()
    physical = load_experiment(*mode_set, servo, *SHORT)
    ideal = load_experiment(*mode_set, *SHORT)
    start = simulate(
        load_experiment(
            *mode_set, servo, "protocol.stop=fixed", "protocol.n_periods=2", "protocol.n_avg=2"
        )
    )
    spp = physical.protocol.samples_per_period
    k = spp // 4
    nf = physical.body.n_links + 1
    t0 = float(start.t_s[k])
    y_servo = np.concatenate(
        [start.q[k, :nf], start.dq[k, :nf], [start.phi_rad[k], start.dphi_rad_s[k]]]
    )[: state_size(packed(physical))]
    v_physical, _ = _speed_from(physical, t0, y_servo)
    v_ideal, _ = _speed_from(ideal, t0, y_servo[: 2 * nf])
    assert v_ideal > 10.0
    assert abs(v_physical - v_ideal) <= 1e-3 * abs(v_ideal), (v_physical, v_ideal)


# ---------------------------------------------------------------- constraints along whole runs
def test_the_rate_limited_servo_never_exceeds_its_rate():
    from undulate.simulation import simulate

    exp = load_experiment(RATE, SQUARE, *SHORT)
    traj = simulate(exp)
    r = exp.actuation.servo.max_rate_rad_s
    assert np.max(np.abs(traj.dphi_rad_s)) <= r  # tanh < 1: no smoothing excess at all
    assert np.max(np.abs(traj.dphi_rad_s)) > 0.999 * r  # and it does reach it
    assert 0.2 < traj.servo_saturated.mean() < 0.8
    # the servo angle is the prescribed coordinate: the head's world angle
    np.testing.assert_array_equal(traj.q[:, -1], traj.phi_rad)


@pytest.mark.parametrize("mode", ["absolute", "relative"])
def test_the_motor_torque_never_leaves_its_envelope(mode):
    from undulate.simulation import simulate

    mode_set = ("actuation=relative",) if mode == "relative" else ()
    exp = load_experiment(*mode_set, MOTOR, SQUARE, *SHORT)
    traj = simulate(exp)
    servo = exp.actuation.servo
    bound = servo.stall_torque_N_m * np.maximum(
        0.0, 1.0 - np.abs(traj.dphi_rad_s) / servo.no_load_rate_rad_s
    )
    assert np.all(np.abs(traj.tau_N_m) <= bound + 1e-15)
    assert 0.05 < traj.servo_saturated.mean() < 0.95  # the envelope acts, and not always
    bend = traj.q[:, -1] - (traj.q[:, -2] if mode == "relative" else 0.0)
    np.testing.assert_allclose(bend, traj.phi_rad, rtol=0, atol=1e-15)


# ---------------------------------------------------------------- power balance
POWER_CASES = {
    "ideal-absolute": (),
    "ideal-relative": ("actuation=relative",),
    "rate-absolute": (RATE, SQUARE),
    "rate-relative": ("actuation=relative", RATE),
    "motor-absolute": (MOTOR,),
    "motor-relative": ("actuation=relative", MOTOR, SQUARE),
    # friction at contact points (docs/model.md §5.1): lateral wheels, and axial contacts whose
    # couple brakes every turn of a link
    "ideal-absolute-wheels": ("body=wheels",),
    "motor-relative-axial-contacts": (
        "actuation=relative",
        MOTOR,
        "body.contacts=[{along_m: 0.02, across_m: 0.005, share: 0.5},"
        " {along_m: -0.02, across_m: -0.01, share: 0.5}]",
    ),
}


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
@pytest.mark.parametrize("case", list(POWER_CASES))
def test_servo_work_is_dissipation_plus_the_change_of_energy(case):
    """Over one period from rest: the servo's work = friction dissipation + joint-damping
    dissipation + change of kinetic (with the rotor) and elastic energy. The state follows the
    kernel; the powers and energies are the reference's, integrated alongside."""
    exp = load_experiment(*POWER_CASES[case])
    p = packed(exp)
    model = reference_model(exp)
    n = state_size(p)

    def augmented(t, z):
        servo, friction, damping = power_terms(model, t, z[:n])
        return np.concatenate([rhs(t, z[:n], p), [servo, friction, damping]])

    t_end = 2 * np.pi / exp.actuation.omega_rad_s
    z0 = np.zeros(n + 3)
    sol = solve_ivp(augmented, (0.0, t_end), z0, method="DOP853", rtol=1e-10, atol=1e-12)
    assert sol.success
    z1 = sol.y[:, -1]
    work, friction, damping = z1[n:]
    e0 = energy_and_momenta(model, 0.0, z0[:n])[0]
    e1 = energy_and_momenta(model, t_end, z1[:n])[0]
    assert friction > 0.1 * work and damping > 0.0  # every term is there
    balance = work - (friction + damping + e1 - e0)
    assert abs(balance) <= 1e-7 * work, (work, friction, damping, e1 - e0)


# ---------------------------------------------------------------- bad parameters
@pytest.mark.parametrize(
    "servo, field, shown",
    [
        (
            "{model: rate_limited, time_constant_s: -0.01, max_rate_rad_s: 8.0}",
            "actuation.servo.rate_limited.time_constant_s",
            "allowed: 1e-06 <= value <= 10 (got -0.01)",
        ),
        (
            "{model: rate_limited, time_constant_s: 0.01, max_rate_rad_s: 0.0}",
            "actuation.servo.rate_limited.max_rate_rad_s",
            "allowed: 0.001 <= value <= 100000 (got 0.0)",
        ),
        (
            "{model: rate_limited, time_constant_s: .nan, max_rate_rad_s: 8.0}",
            "actuation.servo.rate_limited.time_constant_s",
            "finite number (got nan)",
        ),
        (
            "{model: motor, kp_N_m_per_rad: -1.0, stall_torque_N_m: 0.2, no_load_rate_rad_s: 9}",
            "actuation.servo.motor.kp_N_m_per_rad",
            "allowed: 1e-06 <= value <= 1e+06 (got -1.0)",
        ),
        (
            "{model: motor, kp_N_m_per_rad: 1.0, stall_torque_N_m: 0.2, no_load_rate_rad_s: 0}",
            "actuation.servo.motor.no_load_rate_rad_s",
            "allowed: 0.001 <= value <= 100000 (got 0)",
        ),
        (
            "{model: motor, kp_N_m_per_rad: 1.0, stall_torque_N_m: .nan, no_load_rate_rad_s: 9}",
            "actuation.servo.motor.stall_torque_N_m",
            "finite number (got nan)",
        ),
        (
            "{model: motor, kp_N_m_per_rad: 1.0, kd_N_m_s_per_rad: -0.1, stall_torque_N_m: 0.2, "
            "no_load_rate_rad_s: 9}",
            "actuation.servo.motor.kd_N_m_s_per_rad",
            "allowed: 0 <= value <= 1000 (got -0.1)",
        ),
        (
            "{model: motor, kp_N_m_per_rad: 1.0, stall_torque_N_m: 0.2, no_load_rate_rad_s: 9, "
            "rotor_inertia_kg_m2: -1e-6}",
            "actuation.servo.motor.rotor_inertia_kg_m2",
            "allowed: 0 <= value <= 1 (got -1e-06)",
        ),
    ],
)
def test_bad_servo_parameters_end_in_one_config_line(tmp_path, servo, field, shown):
    from typer.testing import CliRunner

    from undulate.cli import app

    result = CliRunner().invoke(
        app, ["simulate", "--set", f"actuation.servo={servo}", "--out", str(tmp_path / "run")]
    )
    assert result.exit_code == 2, result.output
    assert result.output.startswith("error: invalid configuration")
    lines = [ln.strip() for ln in result.output.splitlines()[1:] if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"{field}:") and shown in lines[0], lines
    assert not (tmp_path / "run").exists()


# ---------------------------------------------------------------- the shipped, fitted servos
@pytest.mark.parametrize(
    "name, documented_rms_deg", [("servo_rate_limited", 1.04), ("servo_motor", 0.82)]
)
def test_the_shipped_servos_make_the_trapezoid_to_the_documented_residual(name, documented_rms_deg):
    """configs/actuation/servo_*.yaml hold the values make fit-servo found: commanded with their
    square wave they make the shipped trapezoid (beta 3) to the residual docs/parameters.md
    states, at the best lag (a small scan; the fit found 23-26 ms)."""
    from undulate import waveforms
    from undulate.simulation import simulate

    exp = load_experiment(
        f"actuation={name}", "protocol.stop=fixed", "protocol.n_periods=6", "protocol.n_avg=2"
    )
    assert exp.actuation.waveform.shape == "square"
    traj = simulate(exp)
    spp = exp.protocol.samples_per_period
    t, phi = traj.t_s[-1 - spp : -1], traj.phi_rad[-1 - spp : -1]
    trapezoid = load_experiment().actuation
    rms = min(
        np.sqrt(np.mean((phi - waveforms.command(trapezoid, t - lag)[0]) ** 2))
        for lag in np.arange(0.015, 0.035, 0.0002)
    )
    assert np.degrees(rms) <= documented_rms_deg + 0.01


@pytest.mark.parametrize("mode", ["absolute", "relative"])
@pytest.mark.parametrize("servo", [RATE, MOTOR], ids=["rate_limited", "motor"])
def test_solve_ivp_and_the_compiled_integrator_agree_for_every_servo(servo, mode):
    from undulate.metrics import compute_metrics
    from undulate.simulation import simulate

    mode_set = ("actuation=relative",) if mode == "relative" else ()
    speeds = []
    for integrator in ("compiled", "solve_ivp"):
        exp = load_experiment(*mode_set, servo, SQUARE, *SHORT, f"solver.integrator={integrator}")
        traj = simulate(exp)
        assert traj.integrator.startswith(integrator)
        speeds.append(compute_metrics(traj, exp).speed_mm_s)
    assert abs(speeds[0]) > 5.0
    assert abs(speeds[0] - speeds[1]) <= 1e-4 * abs(speeds[0]), speeds


def test_servo_peak_table_takes_the_fastest_converged_point_per_curve():
    import pandas as pd

    from undulate.servo_compare import peak_table

    rows = []
    for servo in ("ideal", "motor"):
        for omega, speed, status in ((1.0, 5.0, "ok"), (2.0, 9.0, "ok"), (3.0, 50.0, "failed")):
            rows.append(
                {
                    "servo": servo,
                    "substrate": "cardboard",
                    "combination": "(3,5,4)",
                    "omega_rad_s": omega,
                    "speed_mm_s": speed + (servo == "motor"),
                    "status": status,
                    "servo_amplitude_rad": 0.4,
                    "servo_saturated_pct": 0.0,
                }
            )
    table = peak_table(pd.DataFrame(rows))
    assert list(table["servo"]) == ["ideal", "motor"]
    assert list(table["peak_omega_rad_s"]) == [2.0, 2.0]
    assert list(table["peak_speed_mm_s"]) == [9.0, 10.0]
    assert not table["at_grid_edge"].any() and list(table["n_used"]) == [2, 2]
