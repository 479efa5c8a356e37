"""Metrics on synthetic trajectories whose answer is known in closed form."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.conftest import load_experiment
from undulate import storage
from undulate.metrics import body_wave, compute_metrics, flat_columns
from undulate.simulation import Trajectory, sample_times

N = 5
LENGTHS = np.full(N, 0.287 / N)
MASSES = np.full(N, 0.132 / N)


def trajectory(t: np.ndarray, q: np.ndarray, dq: np.ndarray) -> Trajectory:
    return Trajectory(
        t_s=t,
        q=q,
        dq=dq,
        ddq=np.zeros_like(q),
        tau_N_m=np.zeros(t.size),
        lengths_m=LENGTHS,
        masses_kg=MASSES,
        n_rhs_evals=0,
        integrator="synthetic",
        integration_wall_s=0.0,
    )


@pytest.fixture(scope="module")
def experiment():
    return load_experiment()


def times(exp) -> np.ndarray:
    p = exp.protocol
    return sample_times(exp.actuation.omega_rad_s, p.n_periods, p.samples_per_period)


def travelling_wave(exp, wavelength_m: float, link_amplitude_rad: float, speed_m_s: float):
    """Link angles ``theta_i = B sin(omega t + k s_i)`` (``s_i`` the centre of link ``i``), a
    wave running from head to tail; the tail tip moves along +x at ``speed_m_s``."""
    t = times(exp)
    omega = exp.actuation.omega_rad_s
    k = 2 * math.pi / wavelength_m
    s_centre = np.cumsum(LENGTHS) - LENGTHS / 2
    arg = omega * t[:, None] + k * s_centre
    q = np.zeros((t.size, N + 2))
    dq = np.zeros_like(q)
    q[:, 0], dq[:, 0] = speed_m_s * t, speed_m_s
    q[:, 2:] = link_amplitude_rad * np.sin(arg)
    dq[:, 2:] = link_amplitude_rad * omega * np.cos(arg)
    return t, q, dq, k


def test_travelling_wave_gives_its_wavelength_phase_lag_and_bend_amplitude(experiment):
    wavelength, b = 0.2, 0.05
    t, q, dq, k = travelling_wave(experiment, wavelength, b, 0.01)
    m = compute_metrics(trajectory(t, q, dq), experiment)
    link = LENGTHS[0]
    # neighbouring link angles differ by 2 B sin(k l / 2) in amplitude, by k l in phase
    bend = 2 * b * math.sin(k * link / 2)
    assert m.joint_bend_amplitudes_rad == pytest.approx([bend] * (N - 1))
    expected_lags = [k * link * (N - 1 - j) for j in range(1, N)]
    assert m.joint_phase_lags_rad == pytest.approx(expected_lags, abs=1e-12)
    assert m.phase_lag_rad == pytest.approx(k * link * (N - 2))
    assert m.body_wavelength_mm == pytest.approx(1e3 * wavelength)
    assert m.waves_on_body == pytest.approx(0.287 / wavelength)


def test_wave_travelling_towards_the_head_has_no_body_wavelength(experiment):
    t, q, _, _ = travelling_wave(experiment, 0.3, 0.05, 0.0)
    omega = experiment.actuation.omega_rad_s
    s_centre = np.cumsum(LENGTHS) - LENGTHS / 2
    q[:, 2:] = 0.05 * np.sin(omega * t[:, None] - 2 * math.pi / 0.3 * s_centre)
    wave = body_wave(t[:-1], q[:-1, 2:], LENGTHS, omega)
    assert wave.waves_on_body == pytest.approx(-0.287 / 0.3)
    assert math.isnan(wave.body_wavelength_m) and wave.phase_lag_rad < 0


def test_first_harmonic_ignores_offsets_and_higher_harmonics(experiment):
    t, q, _, _ = travelling_wave(experiment, 0.25, 0.04, 0.0)
    omega = experiment.actuation.omega_rad_s
    ref = body_wave(t[:-1], q[:-1, 2:], LENGTHS, omega)
    bent = q[:-1, 2:] + np.arange(N) * (0.3 + 0.02 * np.sin(3 * omega * t[:-1, None]))
    wave = body_wave(t[:-1], bent, LENGTHS, omega)
    assert wave.phase_lags_rad == pytest.approx(ref.phase_lags_rad, abs=1e-12)
    assert wave.bend_amplitudes_rad == pytest.approx(ref.bend_amplitudes_rad, abs=1e-12)


def test_rigid_body_translated_at_known_speed(experiment):
    t = times(experiment)
    v = 0.023  # m/s along +x, straight body, no bending
    q = np.zeros((t.size, N + 2))
    dq = np.zeros_like(q)
    q[:, 0], dq[:, 0] = v * t, v
    m = compute_metrics(trajectory(t, q, dq), experiment)
    assert m.speed_mm_s == pytest.approx(1e3 * v)
    assert m.stride_length_mm == pytest.approx(1e3 * v * m.period_s)
    assert m.wavelength_mm == m.stride_length_mm  # the alias
    assert m.link_amplitudes_mm == pytest.approx([0.0] * N, abs=1e-12)
    assert m.point_amplitudes_mm == pytest.approx([0.0] * (N + 1), abs=1e-12)
    assert m.joint_bend_amplitudes_rad == pytest.approx([0.0] * (N - 1), abs=1e-15)
    # a joint that does not bend has no phase: no wave, not a wave of zero lag
    assert all(math.isnan(x) for x in m.joint_phase_lags_rad)
    assert math.isnan(m.phase_lag_rad) and math.isnan(m.body_wavelength_mm)
    assert math.isnan(m.waves_on_body) and m.converged


def test_lateral_envelope_of_a_yawing_rigid_body(experiment):
    """A straight body yawing about its middle by ``a sin(omega t)`` while moving along +x:
    the point at arc length ``s`` swings laterally by ``|s - L/2| sin a``, a V from tail to head."""
    t = times(experiment)
    omega = experiment.actuation.omega_rad_s
    a, v, half = 0.1, 0.02, 0.287 / 2
    th = a * np.sin(omega * t)
    q = np.zeros((t.size, N + 2))
    dq = np.zeros_like(q)
    q[:, 0] = v * t - half * np.cos(th)
    q[:, 1] = -half * np.sin(th)
    q[:, 2:] = th[:, None]
    dq[:, 0] = v + half * np.sin(th) * a * omega * np.cos(omega * t)
    dq[:, 1] = -half * np.cos(th) * a * omega * np.cos(omega * t)
    dq[:, 2:] = (a * omega * np.cos(omega * t))[:, None]
    m = compute_metrics(trajectory(t, q, dq), experiment)
    s_points = np.asarray(m.point_arc_length_mm) / 1e3
    assert s_points == pytest.approx(np.concatenate([[0.0], np.cumsum(LENGTHS)]))
    expected = 1e3 * np.abs(s_points - half) * math.sin(a)
    assert m.point_amplitudes_mm == pytest.approx(expected, rel=1e-9, abs=1e-9)
    s_centres = np.cumsum(LENGTHS) - LENGTHS / 2
    assert m.link_amplitudes_mm == pytest.approx(1e3 * np.abs(s_centres - half) * math.sin(a))
    assert m.speed_mm_s == pytest.approx(1e3 * v)


def test_summary_keys_and_table_columns_agree_and_have_units(experiment):
    t, q, dq, _ = travelling_wave(experiment, 0.2, 0.05, 0.01)
    m = compute_metrics(trajectory(t, q, dq), experiment)
    flat, full = m.flat(), m.as_dict()
    assert list(flat) == flat_columns(N)
    assert {k: full[k] for k in flat} == flat  # summary.json holds every table column by name
    assert full["link_amplitudes_mm"] == [flat[f"amplitude_link{i}_mm"] for i in range(1, N + 1)]
    assert full["point_amplitudes_mm"] == [flat[f"amplitude_p{j}_mm"] for j in range(N + 1)]
    units = m.units()
    assert set(units) == set(full)
    assert units["stride_length_mm"] == units["body_wavelength_mm"] == "mm"
    assert units["phase_lag_joint1_rad"] == "rad" and units["waves_on_body"] == "1"
    assert units["froude"] == units["cost_of_transport"] == "1" and units["converged"] == ""


def test_column_units_spell_dimensionless_one_way():
    units = storage.column_units(
        [
            "n_rhs_evals",
            "n_not_converged",
            "froude",
            "law_all",
            "gain_over_uniform_pct",
            "k1_damping_N_m_s_per_rad",
            "k1_stiffness_N_m_per_rad",
            "prominence_mm_s",
            "integration_wall_s",
            "k1_material_hash",
            "is_curve_maximum",
            "status",
        ]
    )
    assert units == {
        "n_rhs_evals": "1",
        "n_not_converged": "1",
        "froude": "1",
        "law_all": "1",
        "gain_over_uniform_pct": "%",
        "k1_damping_N_m_s_per_rad": "N m s/rad",
        "k1_stiffness_N_m_per_rad": "N m/rad",
        "prominence_mm_s": "mm/s",
        "integration_wall_s": "s",
        "k1_material_hash": "",
        "is_curve_maximum": "",
        "status": "",
    }


def test_every_summary_key_is_documented_in_the_readme(experiment):
    t, q, dq, _ = travelling_wave(experiment, 0.2, 0.05, 0.01)
    keys = compute_metrics(trajectory(t, q, dq), experiment).as_dict()
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    outputs = readme[readme.index("## Outputs") : readme.index("## Results with the shipped")]
    documented = set(re.findall(r"`([a-z][A-Za-z0-9_{}]*)`", outputs))
    patterns = [re.compile(re.sub(r"\\{[ij]\\}", r"\\d+", re.escape(n))) for n in documented]
    missing = [k for k in keys if not any(p.fullmatch(k) for p in patterns)]
    assert not missing, missing


def test_servo_measures_of_a_known_lag_and_saturation(experiment):
    """Head angle ``phi = B sin(omega t - d)`` against the command ``B sin(omega t)``: achieved
    amplitude ``B``, tracking error ``2 B sin(d / 2) |cos(.)|`` (RMS ``sqrt 2 B sin(d / 2)``, max
    ``2 B sin(d / 2)``), peak rate ``B omega``, and the saturation flags' share of the window."""
    from dataclasses import replace

    t, q, dq, _ = travelling_wave(experiment, 0.2, 0.05, 0.01)
    omega = experiment.actuation.omega_rad_s
    b, d = 0.4, 0.3
    q[:, -1] = b * np.sin(omega * t - d)
    dq[:, -1] = b * omega * np.cos(omega * t - d)
    ideal = compute_metrics(trajectory(t, q, dq), experiment)
    assert ideal.tracking_error_rms_rad == 0.0 and ideal.servo_saturated_pct == 0.0
    assert ideal.servo_amplitude_rad == pytest.approx(b, rel=1e-3)
    assert ideal.servo_rate_max_rad_s == pytest.approx(b * omega, rel=1e-3)
    saturated = np.zeros(t.size, dtype=bool)
    saturated[::4] = True  # a quarter of the samples
    servo = replace(
        trajectory(t, q, dq),
        phi_cmd_rad=b * np.sin(omega * t),
        phi_rad=q[:, -1],
        dphi_rad_s=dq[:, -1],
        servo_saturated=saturated,
    )
    m = compute_metrics(servo, experiment)
    gap = 2 * b * math.sin(d / 2)
    assert m.tracking_error_rms_rad == pytest.approx(gap / math.sqrt(2), rel=1e-12)
    assert m.tracking_error_max_rad == pytest.approx(gap, rel=1e-3)
    assert m.servo_saturated_pct == pytest.approx(25.0)
    assert m.servo_amplitude_rad == ideal.servo_amplitude_rad


def test_a_folded_body_is_outside_the_model_and_has_no_bound(experiment):
    """A joint bent past body.max_bend_rad (links crossing) makes the run not_converged with no
    error bound, whatever its steady-state estimate says; below the limit nothing changes."""
    from undulate.metrics import not_converged_message
    from undulate.sweeps.tables import error_bound_mm_s

    wavelength, b = 0.2, 1.2
    t, q, dq, k = travelling_wave(experiment, wavelength, b, 0.01)
    bend = 2 * b * math.sin(k * LENGTHS[0] / 2)  # the joints' bending amplitude, 1.88 rad
    assert bend > experiment.body.max_bend_rad == pytest.approx(math.pi / 2)
    folded = compute_metrics(trajectory(t, q, dq), experiment)
    assert folded.bend_max_rad == pytest.approx(bend, rel=1e-3)  # sampled peak of a sinusoid
    assert folded.bend_max_rad <= bend * (1 + 1e-12)
    assert not folded.converged and math.isnan(folded.steady_error_mm_s)

    body = experiment.body.model_copy(update={"max_bend_rad": 2.0})
    allowed = experiment.model_copy(update={"body": body})
    kept = compute_metrics(trajectory(t, q, dq), allowed)
    assert kept.bend_max_rad == folded.bend_max_rad
    assert kept.converged and math.isfinite(kept.steady_error_mm_s)

    text = not_converged_message(
        folded.steady_error_mm_s, folded.periods_integrated, experiment, None, folded.bend_max_rad
    )
    assert text.startswith("folded body") and "body.max_bend_rad" in text
    rows = pd.DataFrame(
        {"status": ["not_converged", "ok"], "steady_error_mm_s": [folded.steady_error_mm_s, 0.001]}
    )
    assert error_bound_mm_s(rows).tolist() == [math.inf, 0.001]


def test_the_default_bend_limit_is_not_written_and_a_set_one_is(experiment):
    dump = experiment.model_dump(mode="json")
    assert "max_bend_rad" not in dump["body"]  # config hashes and run keys stay as before
    body = experiment.body.model_copy(update={"max_bend_rad": 2.0})
    assert body.model_dump(mode="json")["max_bend_rad"] == 2.0
